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

``contactgym/Armchair-v0`` (:data:`ARMCHAIR_BASELINES`):

* ``greedy``: each sub-goal as soon as the mask allows it (grasp left, grasp
  right, lower), what a new user tries first;
* ``grasp_then_lower``: grasps both armrests at once and lowers the pelvis once
  both hands hold.

``contactgym/Swing-v0`` (:data:`SWING_BASELINES`):

* ``no_contact``: never adds the hand contact;
* ``contact_at_start``: adds it at the first decision;
* ``zmp_saturation``: adds it when the ZMP comes within ``margin`` of the support
  square's front or back edge (the paper's reason for the contact: it widens the
  support when the ZMP saturates).

Each policy is a callable ``policy(obs, env) -> action`` (``env`` the
unwrapped environment, for the action mask) with a ``reset()`` method;
:func:`for_env` gives an environment's set.
"""

from __future__ import annotations

import numpy as np

from contactgym.envs.armchair import ArmchairEnv
from contactgym.envs.brace import SLOT_SIZE, SURFACES, BraceEnv
from contactgym.envs.swing import SwingEnv

WAIT, REACH_LEFT, REACH_RIGHT, REACH_BOTH, RELEASE = range(5)
#: Observation index of the capture point's signed distance to the support polygon.
CP_MARGIN = 9


class _Stateless:
    """A policy with nothing to reset between episodes."""

    def reset(self) -> None:
        pass


class _Constant(_Stateless):
    """Always ``action``."""

    action: int

    def __call__(self, obs: np.ndarray, env) -> int:
        return self.action


class _AtFirstDecision:
    """``action`` at the first decision of an episode, ``then`` afterwards."""

    action: int
    then: int

    def reset(self) -> None:
        self._done = False

    def __call__(self, obs: np.ndarray, env) -> int:
        if not self._done:
            self._done = True
            return self.action
        return self.then


class NeverReach(_Constant):
    name = "never_reach"
    action = WAIT


class ReachImmediately(_AtFirstDecision):
    name = "reach_immediately"
    action, then = REACH_BOTH, WAIT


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


# ---------------------------------------------------------------- Armchair-v0
#: Armchair-v0's actions.
ARM_WAIT, GRASP_LEFT, GRASP_RIGHT, LOWER = range(len(ArmchairEnv.ACTIONS))
#: Observation value of a hand phase "contact" (``PHASES["contact"] / 3``).
IN_CONTACT = 1.0


def _holding(obs: np.ndarray) -> np.ndarray:
    """Whether each hand (left, right) is in contact, from the observation's phases."""
    return np.asarray(obs[HAND_PHASES]) > IN_CONTACT - 1e-3


class ArmchairGreedy(_Stateless):
    """Each sub-goal as soon as the mask allows it: grasp left, grasp right, lower."""

    name = "greedy"

    def __call__(self, obs: np.ndarray, env) -> int:
        mask = env.action_masks()
        return next((a for a in (GRASP_LEFT, GRASP_RIGHT, LOWER) if mask[a]), ARM_WAIT)


class GraspThenLower(_Stateless):
    """Grasps both armrests (one per decision), then lowers once both hands hold."""

    name = "grasp_then_lower"

    def __call__(self, obs: np.ndarray, env) -> int:
        mask = env.action_masks()
        for a in (GRASP_LEFT, GRASP_RIGHT):
            if mask[a]:
                return a
        if _holding(obs).all() and mask[LOWER]:
            return LOWER
        return ARM_WAIT


ARMCHAIR_BASELINES = {p.name: p for p in (ArmchairGreedy, GraspThenLower)}


# ---------------------------------------------------------------- Swing-v0
#: Swing-v0's actions.
NO_CHANGE, ADD_HAND, RELEASE_HAND = range(len(SwingEnv.ACTIONS))
#: Observation entries of the ZMP (x, y) relative to the support's centre.
ZMP = slice(10, 12)


class NoContact(_Constant):
    name = "no_contact"
    action = NO_CHANGE


class ContactAtStart(_AtFirstDecision):
    name = "contact_at_start"
    action, then = ADD_HAND, NO_CHANGE


class ZmpSaturation:
    """Adds the hand contact once the ZMP comes within ``margin`` (m) of the
    support square's front or back edge (half-size ``SwingEnv.support_size / 2``)."""

    name = "zmp_saturation"

    def __init__(self, margin: float = 0.004):
        self.margin = margin

    def reset(self) -> None:
        self._done = False

    def __call__(self, obs: np.ndarray, env) -> int:
        if not self._done and abs(float(obs[ZMP][0])) > SwingEnv.support_size / 2 - self.margin:
            self._done = True
            return ADD_HAND
        return NO_CHANGE


SWING_BASELINES = {p.name: p for p in (NoContact, ContactAtStart, ZmpSaturation)}
#: The scripted policies of each environment id.
ENV_BASELINES = {
    "contactgym/WallReach-v0": BASELINES,
    "contactgym/Brace-v0": BRACE_BASELINES,
    "contactgym/Armchair-v0": ARMCHAIR_BASELINES,
    "contactgym/Swing-v0": SWING_BASELINES,
}


def for_env(env_id: str) -> dict:
    """The baselines of ``env_id``: name -> class (empty for an unknown id)."""
    return ENV_BASELINES.get(env_id, {})


def make_baseline(name: str, env_id: str = "contactgym/WallReach-v0"):
    """A fresh instance of ``env_id``'s baseline ``name``; ``ValueError`` if unknown."""
    table = for_env(env_id)
    try:
        return table[name]()
    except KeyError:
        raise ValueError(f"unknown baseline {name!r} for {env_id}; expected one of {sorted(table)}") from None
