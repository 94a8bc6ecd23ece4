"""Scripted policies, the references a trained agent must beat.

``contactgym/WallReach-v0`` (:data:`BASELINES`):

* ``never_reach``: always waits;
* ``reach_immediately``: reaches with both hands at the first decision;
* ``capture_point``: reaches with both hands as soon as the capture point of the
  linear inverted pendulum leaves the support polygon (observation entry 9, its
  signed distance to the polygon's edge, goes negative).

``contactgym/Brace-v0`` (:data:`BRACE_BASELINES`), each reaching to the standing
surface whose direction from the CoM is closest to the CoM velocity's (the
direction of the fall), with both hands ahead and the near hand to the sides:

* ``never_reach``: always waits;
* ``brace_and_hold``: reaches when the capture point first leaves the support
  polygon, and never lets go;
* ``capture_point``: reaches whenever the capture point leaves the support
  polygon with the hands free, and recovers after 0.5 s of calm (CoM speed below
  5 cm/s) with the hands in contact.

Each policy is a callable ``policy(obs, env) -> action`` (``env`` the
unwrapped environment, for the action mask) with a ``reset()`` method;
:func:`for_env` gives an environment's set.
"""

from __future__ import annotations

import numpy as np

from contactgym.envs.brace import SLOT_SIZE, SURFACES, BraceEnv

WAIT, REACH_LEFT, REACH_RIGHT, REACH_BOTH, RELEASE = range(5)
#: Observation index of the capture point's signed distance to the support polygon.
CP_MARGIN = 9


class NeverReach:
    name = "never_reach"

    def reset(self) -> None:
        pass

    def __call__(self, obs: np.ndarray, env) -> int:
        return WAIT


class ReachImmediately:
    name = "reach_immediately"

    def reset(self) -> None:
        self._done = False

    def __call__(self, obs: np.ndarray, env) -> int:
        if not self._done:
            self._done = True
            return REACH_BOTH
        return WAIT


class CapturePoint:
    """Reaches with both hands when the capture point leaves the support polygon
    by more than ``margin`` m."""

    name = "capture_point"

    def __init__(self, margin: float = 0.0):
        self.margin = margin

    def reset(self) -> None:
        self._done = False

    def __call__(self, obs: np.ndarray, env) -> int:
        if not self._done and obs[CP_MARGIN] < -self.margin and env.action_masks()[REACH_BOTH]:
            self._done = True
            return REACH_BOTH
        return WAIT


BASELINES = {p.name: p for p in (NeverReach, ReachImmediately, CapturePoint)}


# ---------------------------------------------------------------- Brace-v0
#: Brace-v0's actions: reach surface s with hand(s) k is 1 + 3 s + k; then release left,
#: release right, recover.
BRACE_RECOVER = BraceEnv.ACTIONS.index("recover")
#: Observation entries of Brace-v0: the CoM velocity (x, y), the hands' phases, the surface slots.
COM_VELOCITY, HAND_PHASES, SLOTS, N_SLOTS = slice(3, 5), slice(30, 32), 33, len(SURFACES)


def fall_surface(obs: np.ndarray, min_cos: float = 0.7, min_speed: float = 0.1) -> int | None:
    """The standing surface slot whose direction from the CoM is closest to the
    CoM velocity's (within ``acos(min_cos)``), or ``None`` (nothing in the fall's
    direction, or the CoM slower than ``min_speed`` m/s)."""
    v = np.asarray(obs[COM_VELOCITY], float)
    speed = float(np.linalg.norm(v))
    if speed < min_speed:
        return None
    best, best_cos = None, min_cos
    for s in range(N_SLOTS):
        k = SLOTS + SLOT_SIZE * s
        if obs[k] > 0.5:
            c = float(obs[k + 1:k + 3] @ v) / speed
            if c > best_cos:
                best, best_cos = s, c
    return best


#: The hands a baseline reaches a wall with (0 left, 1 right, 2 both): both ahead, the
#: near hand to the side (the far arm would cross the chest).
BRACE_HANDS = {"wall_ahead": 2, "wall_left": 0, "wall_right": 1}


class _BraceReach:
    """Reaches toward the fall when the capture point leaves the support."""

    def _reach(self, obs: np.ndarray, env) -> int | None:
        if obs[CP_MARGIN] >= 0.0:
            return None
        s = fall_surface(obs)
        if s is None:
            return None
        a = 1 + 3 * s + BRACE_HANDS[SURFACES[s]]
        return a if env.action_masks()[a] else None


class BraceNeverReach(NeverReach):
    pass


class BraceAndHold(_BraceReach):
    name = "brace_and_hold"

    def reset(self) -> None:
        self._done = False

    def __call__(self, obs: np.ndarray, env) -> int:
        if not self._done:
            a = self._reach(obs, env)
            if a is not None:
                self._done = True
                return a
        return WAIT


class BraceCapturePoint(_BraceReach):
    """Reaches toward the fall when the capture point leaves the support with the
    hands free; recovers after ``calm`` s with the CoM slower than ``calm_speed``
    and a hand in contact."""

    name = "capture_point"

    def __init__(self, calm: float = 0.5, calm_speed: float = 0.05, decision_dt: float = 0.1):
        self.calm_steps = int(round(calm / decision_dt))
        self.calm_speed = calm_speed

    def reset(self) -> None:
        self._calm = 0

    def __call__(self, obs: np.ndarray, env) -> int:
        mask = env.action_masks()
        in_contact = bool(np.any(np.asarray(obs[HAND_PHASES]) > 0.99))
        if in_contact and np.linalg.norm(obs[3:6]) < self.calm_speed:
            self._calm += 1
        else:
            self._calm = 0
        if self._calm >= self.calm_steps and mask[BRACE_RECOVER]:
            self._calm = 0
            return BRACE_RECOVER
        a = self._reach(obs, env)
        return WAIT if a is None else a


BRACE_BASELINES = {p.name: p for p in (BraceNeverReach, BraceAndHold, BraceCapturePoint)}
#: The scripted policies of each environment id (others have none).
ENV_BASELINES = {"contactgym/WallReach-v0": BASELINES, "contactgym/Brace-v0": BRACE_BASELINES}


def for_env(env_id: str) -> dict:
    """The baselines of ``env_id``: name -> class (empty for an environment without any)."""
    return ENV_BASELINES.get(env_id, {})


def make_baseline(name: str, env_id: str = "contactgym/WallReach-v0"):
    """A fresh instance of ``env_id``'s baseline ``name``; ``ValueError`` if unknown."""
    table = for_env(env_id)
    try:
        return table[name]()
    except KeyError:
        raise ValueError(f"unknown baseline {name!r} for {env_id}; expected one of {sorted(table)}") from None
