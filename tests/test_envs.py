"""The Gymnasium environments: both environment checkers, determinism, vector
modes, pickling, bad input, action masks."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import contactgym
from contactgym.envs import ENV_IDS
from contactgym.envs.geometry import capture_point, convex_hull, signed_distance

IDS = list(ENV_IDS)


@pytest.mark.parametrize("env_id", IDS)
def test_both_checkers_pass_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(gym.make(env_id).unwrapped)
        sb3_check(gym.make(env_id).unwrapped)


def test_ids_are_registered_on_import():
    for env_id in ("contactgym/WallReach-v0", "contactgym/Swing-v0", "contactgym/Armchair-v0"):
        assert env_id in gym.registry
        spec = gym.spec(env_id)
        assert spec.max_episode_steps is not None
    assert contactgym.WallReachEnv.metadata["render_fps"] == 10


def _rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for k in range(200):
        a = actions[k] if k < len(actions) else 0
        obs, r, terminated, truncated, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        if terminated or truncated:
            break
    return np.array(out), np.array(rewards), info


def test_same_seed_gives_bitwise_identical_episodes():
    a = gym.make("contactgym/WallReach-v0")
    b = gym.make("contactgym/WallReach-v0")
    actions = [3, 0, 0, 4]
    oa, ra, ia = _rollout(a, 7, actions)
    ob, rb, ib = _rollout(b, 7, actions)
    assert oa.shape == ob.shape and len(ra) >= 5
    assert oa.tobytes() == ob.tobytes()
    assert ra.tobytes() == rb.tobytes()
    assert ia["params"] == ib["params"]
    # A third run on the same env object (after other episodes) is identical too.
    _rollout(a, 8, [])
    oc, rc, _ = _rollout(a, 7, actions)
    assert oc.tobytes() == oa.tobytes() and rc.tobytes() == ra.tobytes()
    # Another seed gives another episode.
    od, _, _ = _rollout(b, 9, actions)
    assert od.shape != oa.shape or od.tobytes() != oa.tobytes()


def test_reset_options_fix_the_episode():
    env = gym.make("contactgym/WallReach-v0")
    _, info = env.reset(seed=1, options={"push_force": 150.0, "wall_distance": 1.0})
    assert info["params"]["push_force"] == 150.0 and info["params"]["wall_distance"] == 1.0
    wall = [s for s in env.unwrapped.episode.surfaces() if s["name"] == "wall[0]"][0]
    # The near face is at the wall distance (rotated by the small yaw).
    assert np.hypot(*wall["position"][:2]) == pytest.approx(1.05, abs=1e-9)


def test_wall_reach_first_decision_senses_the_push():
    """The first observation comes ``reaction_delay`` (50 ms) into the push: its CoM
    velocity grows with the push's force, and the episode clock has started."""
    env = gym.make("contactgym/WallReach-v0")
    assert env.unwrapped.reaction_delay == pytest.approx(0.05)
    vx = []
    for force in (130.0, 200.0, 250.0):
        obs, _ = env.reset(seed=3, options={"push_force": force, "wall_distance": 1.0})
        assert env.unwrapped.time == pytest.approx(0.05, abs=1e-9)
        assert obs[32] == pytest.approx(0.05 / env.unwrapped.time_limit, abs=1e-6)
        vx.append(float(obs[3]))
    # About 0.07, 0.12 and 0.14 m/s (measured): forward, increasing with the force.
    assert 0.05 < vx[0] < vx[1] < vx[2] < 0.2, vx
    assert vx[1] - vx[0] > 0.03 and vx[2] - vx[1] > 0.015, vx


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec("contactgym/WallReach-v0", num_envs=2, vectorization_mode=mode)
    try:
        obs, info = envs.reset(seed=[1, 2])
        assert obs.shape == (2, contactgym.WallReachEnv.OBS_SIZE) and obs.dtype == np.float32
        for _ in range(3):
            obs, r, term, trunc, info = envs.step(np.array([0, 3]))
        assert r.shape == (2,) and np.all(np.isfinite(r))
    finally:
        envs.close()


def test_pickle_and_close():
    env = contactgym.WallReachEnv()
    env.reset(seed=3)
    clone = pickle.loads(pickle.dumps(env))
    o1, _ = clone.reset(seed=3)
    o2, _ = env.reset(seed=3)
    assert o1.tobytes() == o2.tobytes()
    env.close()
    env.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        env.step(0)
    clone.close()


def test_bad_input_raises_and_the_env_stays_usable():
    env = gym.make("contactgym/WallReach-v0")
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(0)
    env.reset(seed=0)
    for bad in (5, -1, 2.5, "left", None):
        with pytest.raises(ValueError):
            env.step(bad)
    env.step(0)  # still usable
    for opts in ({"push_force": float("nan")}, {"wall_distance": float("inf")}, {"wall_distance": 9.0}, {"no_such": 1.0}):
        with pytest.raises(ValueError):
            env.reset(seed=0, options=opts)
    obs, _ = env.reset(seed=0, options={"push_force": 120.0})
    assert np.all(np.isfinite(obs))
    # Run to the end (a 120 N push is absorbed: success), then a step without reset.
    while True:
        obs, r, terminated, truncated, info = env.step(0)
        if terminated or truncated:
            break
    assert info["success"] and info["fall"] is None
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.unwrapped.step(0)
    env.reset(seed=1)
    env.step(0)


def test_action_masks_follow_the_hands():
    env = contactgym.WallReachEnv()
    env.reset(seed=0, options={"push_force": 120.0})
    m = env.action_masks()
    assert m.dtype == bool and m.tolist() == [True, True, True, True, False]
    env.step(1)  # reach left
    assert env.action_masks().tolist() == [True, False, True, False, True]
    env.step(4)  # release
    assert env.action_masks()[1]


def test_swing_and_armchair_step():
    swing = contactgym.SwingEnv()
    obs, info = swing.reset(seed=0, options={"frequency": 0.3})
    assert sorted(info["contacts"]) == ["l_foot_square", "r_foot_square"]
    for _ in range(5):
        obs, r, term, trunc, info = swing.step(0)
    assert not term and r < 0 and info["head_error"] < 0.02
    chair = contactgym.ArmchairEnv()
    obs, info = chair.reset(seed=0)
    assert chair.action_masks().tolist() == [True, True, True, False]
    obs, r, term, trunc, info = chair.step(0)
    assert obs.shape == (contactgym.ArmchairEnv.OBS_SIZE,) and r == pytest.approx(-0.01)


def test_geometry():
    square = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4
    assert signed_distance([0.5, 0.5], square) == pytest.approx(0.5)
    assert signed_distance([0.5, 0.9], square) == pytest.approx(0.1)
    assert signed_distance([2.0, 0.5], square) == pytest.approx(-1.0)
    assert signed_distance([2.0, 2.0], square) == pytest.approx(-np.sqrt(2))
    # Capture point of a pendulum at 0.81 m height: omega = sqrt(9.81 / 0.81).
    cp = capture_point(np.array([0.0, 0.0, 0.81]), np.array([0.35, 0.0, 0.0]))
    assert cp[0] == pytest.approx(0.35 / np.sqrt(9.81 / 0.81))


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_rendering(env_id):
    from gymnasium.utils.env_checker import check_env as gym_check

    env = gym.make(env_id, render_mode="rgb_array", render_size=(160, 120))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(env.unwrapped)
    env.reset(seed=0)
    a = env.render()
    assert a.shape == (120, 160, 3) and a.dtype == np.uint8
    env.step(0)
    assert not np.array_equal(a, env.render()) or env_id.endswith("Armchair-v0")
    plain = gym.make(env_id).unwrapped
    plain.reset(seed=0)
    assert plain.render() is None
