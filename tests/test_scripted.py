"""The scripted baselines of Armchair-v0 and Swing-v0 (:mod:`contactgym.baselines`):
their decisions on made-up observations, and what they do in the closed loop
(MuJoCo, the faster engine, on held-out seeds)."""

from __future__ import annotations

import numpy as np
import pytest

from contactgym import baselines
from contactgym.envs.armchair import ArmchairEnv
from contactgym.envs.swing import SUCCESS_BONUS, SwingEnv

ARMCHAIR, SWING = "contactgym/Armchair-v0", "contactgym/Swing-v0"
HELD_OUT = 1_000_000


class _Masks:
    def __init__(self, mask):
        self.mask = np.asarray(mask, bool)

    def action_masks(self):
        return self.mask


def _play(env, policy, seed: int, max_steps: int) -> dict:
    """Plays one episode (at most ``max_steps``, the registered limit); its last
    ``info`` with the return under ``"return"``."""
    policy.reset()
    obs, info = env.reset(seed=seed)
    total = 0.0
    for _ in range(max_steps):
        a = policy(obs, env)
        assert env.action_masks()[a], f"{policy.name} chose masked action {a}"
        obs, r, terminated, truncated, info = env.step(a)
        total += r
        if terminated or truncated:
            break
    return dict(info, **{"return": total, "last_reward": r})


def test_sets_per_environment():
    assert set(baselines.for_env(ARMCHAIR)) == {"greedy", "grasp_then_lower"}
    assert set(baselines.for_env(SWING)) == {"no_contact", "contact_at_start", "zmp_saturation"}
    with pytest.raises(ValueError, match="unknown baseline"):
        baselines.make_baseline("never_reach", ARMCHAIR)


def test_grasp_then_lower_waits_for_both_hands():
    obs = np.zeros(33, dtype=np.float32)
    p = baselines.make_baseline("grasp_then_lower", ARMCHAIR)
    p.reset()
    assert p(obs, _Masks([1, 1, 1, 0])) == baselines.GRASP_LEFT
    assert p(obs, _Masks([1, 0, 1, 1])) == baselines.GRASP_RIGHT
    obs[baselines.HAND_PHASES] = [1.0, 2.0 / 3.0]  # left holds, right still reaching
    assert p(obs, _Masks([1, 0, 0, 1])) == baselines.ARM_WAIT
    obs[baselines.HAND_PHASES] = [1.0, 1.0]
    assert p(obs, _Masks([1, 0, 0, 1])) == baselines.LOWER
    greedy = baselines.make_baseline("greedy", ARMCHAIR)
    assert greedy(obs, _Masks([1, 0, 0, 1])) == baselines.LOWER  # lowers as soon as it may


def test_swing_rules():
    obs = np.zeros(33, dtype=np.float32)
    z = baselines.make_baseline("zmp_saturation", SWING)
    z.reset()
    edge = SwingEnv.support_size / 2
    obs[baselines.ZMP] = [edge - 0.01, 0.0]
    assert z(obs, None) == baselines.NO_CHANGE
    obs[baselines.ZMP] = [-(edge - 0.002), 0.0]
    assert z(obs, None) == baselines.ADD_HAND and z(obs, None) == baselines.NO_CHANGE  # once
    s = baselines.make_baseline("contact_at_start", SWING)
    s.reset()
    assert s(obs, None) == baselines.ADD_HAND and s(obs, None) == baselines.NO_CHANGE


def test_armchair_in_the_loop():
    """Lowering as soon as one hand is on its way puts a knee into the chair; waiting
    for both hands to hold seats the robot."""
    env = ArmchairEnv(physics="mujoco")
    try:
        seated = _play(env, baselines.make_baseline("grasp_then_lower", ARMCHAIR), HELD_OUT, 80)
        assert seated["success"] and seated["fall"] is None
        greedy = _play(env, baselines.make_baseline("greedy", ARMCHAIR), HELD_OUT, 80)
        assert not greedy["success"] and greedy["fall"] is not None
    finally:
        env.close()


def test_swing_success_is_the_time_limit_without_a_fall():
    """Without the hand the swing stands to the time limit (a success, rewarded with
    ``SUCCESS_BONUS`` at the last step); the hand on
    the table from the start tracks the head worse on the same seed (README,
    "Swing-v0 and Armchair-v0")."""
    env = SwingEnv(physics="mujoco")
    try:
        free = _play(env, baselines.make_baseline("no_contact", SWING), HELD_OUT, 80)
        assert free["fall"] is None and free["success"] and env.time == pytest.approx(env.time_limit)
        # The success is rewarded at the last step, beside that step's tracking term.
        assert SUCCESS_BONUS - 1.0 < free["last_reward"] <= SUCCESS_BONUS
        hand = _play(env, baselines.make_baseline("contact_at_start", SWING), HELD_OUT, 80)
        assert hand["return"] < free["return"]
        assert hand["success"] == (hand["fall"] is None)
    finally:
        env.close()
