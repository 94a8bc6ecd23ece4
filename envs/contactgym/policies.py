"""Policy classes that the hyperparameter files can name (``policy: <name>``).

``PriorMlpPolicy`` is SB3's ``MlpPolicy`` whose action distribution starts
from given logits instead of uniform. SB3 initialises the action head with
orthogonal weights of gain 0.01 and a zero bias, so the first policy is
uniform over the actions. In WallReach-v0 that policy reaches within a step or
two in every episode (three of the five actions reach) and releases a catch
with probability 0.2 per decision (nine catches in ten within a second), so it
hardly ever sees an episode in which waiting throughout pays, or a catch that
is held. A prior (the bias of
the action head set to ``action_prior``) that mostly waits, reaches with both
hands rather than one and seldom releases lets PPO see both outcomes; training
moves the bias like any other weight. ``MaskablePriorMlpPolicy`` is the same
for ``MaskablePPO``, whose mask removes the invalid actions from the prior.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from stable_baselines3.common.policies import ActorCriticPolicy


class _ActionPrior:
    """The initial action logits ``action_prior`` (one per action of a
    ``Discrete`` space; ``None``: uniform, as ``MlpPolicy``), mixed into an
    actor-critic policy class before it.

    The initial probabilities are ``softmax(action_prior)`` for every
    observation, up to the action head's small initial weights (orthogonal,
    gain 0.01, on the last hidden layer's outputs, each in [-1, 1]). Under an
    action mask (``MaskablePPO``) they are the softmax over the valid actions.
    """

    def __init__(self, observation_space, action_space, lr_schedule, *args, action_prior: Sequence[float] | None = None, **kwargs):
        if action_prior is not None:
            if not isinstance(action_space, spaces.Discrete):
                raise ValueError(f"action_prior needs a Discrete action space, not {action_space}")
            prior = np.asarray(action_prior, dtype=np.float64)
            if prior.shape != (int(action_space.n),) or not np.all(np.isfinite(prior)):
                raise ValueError(f"action_prior must be {int(action_space.n)} finite logits, got {list(action_prior)}")
            action_prior = [float(x) for x in prior]
        # Set before the policy's __init__, which builds the network (_build).
        self.action_prior = action_prior
        super().__init__(observation_space, action_space, lr_schedule, *args, **kwargs)

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        if self.action_prior is not None:
            with th.no_grad():
                self.action_net.bias.copy_(th.as_tensor(self.action_prior, dtype=self.action_net.bias.dtype))

    def _get_constructor_parameters(self) -> dict:
        data = super()._get_constructor_parameters()
        data["action_prior"] = self.action_prior
        return data


class PriorMlpPolicy(_ActionPrior, ActorCriticPolicy):
    """``MlpPolicy`` (PPO, A2C) with the initial action logits ``action_prior``."""


class MaskablePriorMlpPolicy(_ActionPrior, MaskableActorCriticPolicy):
    """``MlpPolicy`` of ``MaskablePPO`` (sb3-contrib) with the initial action
    logits ``action_prior``; the mask removes the invalid actions from them."""


#: The names the hyperparameter files may use beside SB3's own ("MlpPolicy", ...).
POLICIES = {"PriorMlpPolicy": PriorMlpPolicy, "MaskablePriorMlpPolicy": MaskablePriorMlpPolicy}
