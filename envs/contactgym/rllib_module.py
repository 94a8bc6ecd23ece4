"""The RLModule of :mod:`contactgym.rllib` (its own module: it imports RLlib and
torch at import time, and Ray's workers unpickle the class by its module path)."""

from __future__ import annotations

import torch
from ray.rllib.examples.rl_modules.classes.action_masking_rlm import ActionMaskingTorchRLModule


class PriorMaskingModule(ActionMaskingTorchRLModule):
    """RLlib's action-masking PPO module whose action head starts with the bias
    ``model_config["action_prior"]`` (logits, one per action; absent or ``None``:
    zero, as RLlib's), the prior of the SB3 agent's ``PriorMlpPolicy``."""

    def setup(self):
        super().setup()
        prior = self.model_config.get("action_prior") if isinstance(self.model_config, dict) else None
        if prior is not None:
            last = self.pi.net.mlp[-1]
            if tuple(last.bias.shape) != (len(prior),):
                raise ValueError(f"action_prior has {len(prior)} logits, the action head {tuple(last.bias.shape)}")
            with torch.no_grad():
                last.bias.copy_(torch.as_tensor(prior, dtype=last.bias.dtype))
