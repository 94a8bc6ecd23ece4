"""The RLModule and the observation filter of :mod:`contactgym.rllib` (their own
module: it imports RLlib and torch at import time, and Ray's workers unpickle the
classes by their module path)."""

from __future__ import annotations

import numpy as np
import torch
from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter
from ray.rllib.examples.rl_modules.classes.action_masking_rlm import ActionMaskingTorchRLModule
from ray.rllib.utils.filter import MeanStdFilter as _MeanStdFilter


class PriorMaskingModule(ActionMaskingTorchRLModule):
    """RLlib's action-masking PPO module whose action head starts with the bias
    ``model_config["action_prior"]`` (logits, one per action; absent or ``None``:
    zero, as RLlib's), the prior of the SB3 agent's ``PriorMlpPolicy``.

    ``model_config["action_head_gain"]``: the head's weights start orthogonal with
    this gain, as SB3's policy head (gain 0.01), so that the first policy is the
    prior in every state; ``None`` keeps RLlib's initialisation (PyTorch's
    ``Linear``: uniform in +-1/sqrt(64) with 64 hidden units, logits that move by
    a few tenths from state to state)."""

    def setup(self):
        super().setup()
        config = self.model_config if isinstance(self.model_config, dict) else {}
        prior, gain = config.get("action_prior"), config.get("action_head_gain")
        last = self.pi.net.mlp[-1]
        with torch.no_grad():
            if gain is not None:
                torch.nn.init.orthogonal_(last.weight, gain=float(gain))
            if prior is not None:
                if tuple(last.bias.shape) != (len(prior),):
                    raise ValueError(f"action_prior has {len(prior)} logits, the action head {tuple(last.bias.shape)}")
                last.bias.copy_(torch.as_tensor(prior, dtype=last.bias.dtype))


class ObservationsFilter(MeanStdFilter):
    """RLlib's running mean/std filter (``MeanStdFilter``: Welford statistics,
    synchronised across the env runners after each iteration, clipped to +-10) on
    the ``"observations"`` entry of :class:`contactgym.rllib.MaskedObservations`
    only: the action mask goes through as it is. (RLlib's own filter of a Dict
    observation fails on a ``MultiDiscrete`` entry, and would normalise a ``Box``
    mask.) The output is ``float32``, as the environment's observation."""

    def recompute_output_observation_space(self, input_observation_space, input_action_space):
        return input_observation_space

    def _init_new_filters(self):
        space = self.input_observation_space["observations"]
        self._filters = {None: _MeanStdFilter(space.shape, demean=self.de_mean_to_zero, destd=self.de_std_to_one, clip=self.clip_by_value)}

    def __call__(self, *, rl_module, batch, episodes, explore=None, persistent_data=None, **kwargs):
        if self._filters is None:
            self._init_new_filters()
        for episode in self.single_agent_episode_iterator(episodes):
            obs = dict(episode.get_observations(indices=-1))
            filtered = self._filters[episode.agent_id](obs["observations"], update=self._update_stats)
            obs["observations"] = np.asarray(filtered, dtype=np.float32)
            episode.set_observations(at_indices=-1, new_data=obs)
        return batch
