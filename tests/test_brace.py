"""``contactgym/Brace-v0``: the per-episode draws (surfaces, pushes), the action
masks, a seeded replay, the ``recover`` option from a lean on the wall, and the
baselines. (Both checkers and the rendering run in ``test_envs.py`` for every id.)"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import contactgym  # noqa: F401
from contactgym import baselines
from contactgym.envs.brace import SURFACES, BraceEnv

ENV_ID = "contactgym/Brace-v0"


def test_draws_follow_the_scene_file():
    env = BraceEnv(physics="mujoco")
    counts = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        standing = info["standing"]
        counts.add(len(standing))
        assert 2 <= len(standing) <= 3 and set(standing) <= set(SURFACES) and standing[0] == "wall_ahead"
        # The surfaces that do not stand are not in the simulated scene (whose
        # entries are numbered from 0 again).
        names = [s["name"] for s in env.episode.surfaces()]
        walls = {n.split(".")[0] for n in names if n.startswith("wall[")}
        assert len(walls) == len(standing) and not any(n.startswith("table") for n in names), (seed, names)
        pushes = info["pushes"]
        assert 3 <= len(pushes) <= 5
        onsets = [p["onset"] for p in pushes]
        assert onsets == sorted(onsets) and 0.5 <= onsets[0] <= 1.5
        assert all(abs(t * 10 - round(t * 10)) < 1e-9 for t in onsets), "onsets on the decision grid"
        for p in pushes:
            toward = [a for w, a in zip(SURFACES, BraceEnv.PUSH_SECTORS) if w in standing]
            assert min(abs(p["angle"] - a) for a in toward) <= 20 and 0.15 <= p["duration"] <= 0.3, "toward a standing wall"
            # The strength's range is that of the push's direction.
            lo, hi = (25.0, 50.0) if abs(p["angle"]) <= 20 else (15.0, 45.0)
            assert lo - 1e-9 <= p["force"] * p["duration"] <= hi + 1e-9, p
        # The observation marks the standing surfaces only.
        obs = env._observe(env._features())
        assert obs.shape == (BraceEnv.OBS_SIZE,) == (51,)
        assert [bool(obs[33 + 6 * s]) for s in range(3)] == [n in standing for n in SURFACES]
    assert len(counts) >= 2
    _, info = env.reset(seed=0, options={"surfaces": 3, "pushes": 3.5, "wall_ahead_distance": 1.0})
    assert info["standing"] == list(SURFACES) and len(info["pushes"]) == 3
    with pytest.raises(ValueError, match="surfaces"):
        env.reset(seed=0, options={"surfaces": 7})


def test_masks_follow_the_hands_and_the_lean():
    env = BraceEnv(physics="mujoco")
    env.reset(seed=3, options={"surfaces": 3})
    release_left, release_right, recover = (env.ACTIONS.index(a) for a in ("release_left", "release_right", "recover"))
    assert (release_left, release_right, recover) == (10, 11, 12)
    m = env.action_masks()
    assert m.dtype == bool and m.shape == (13,)
    assert m[:10].all() and not m[release_left] and not m[release_right] and not m[recover]
    env.step(1)  # reach the wall ahead with the left hand: the robot leans
    m = env.action_masks()
    assert not m[1] and not m[3] and m[2] and m[release_left] and not m[release_right] and m[recover]
    assert "com" not in env.episode.controller.task_names
    env.step(recover)  # the reach is cancelled, the CoM task is back
    m = env.action_masks()
    assert "com" in env.episode.controller.task_names and not m[recover] and m[1]
    # A masked action is a wait.
    obs, *_ = env.step(release_right)
    assert np.all(np.isfinite(obs))


def _play(env, seed, policy):
    policy.reset()
    obs, _ = env.reset(seed=seed)
    out, rewards = [obs], []
    while True:
        obs, r, term, trunc, info = env.step(policy(obs, env.unwrapped))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            return np.array(out), np.array(rewards), info


def test_a_seeded_episode_replays_bitwise():
    a, b = gym.make(ENV_ID, physics="mujoco"), gym.make(ENV_ID, physics="mujoco")
    pa = _play(a, 5, baselines.make_baseline("capture_point", ENV_ID))
    pb = _play(b, 5, baselines.make_baseline("capture_point", ENV_ID))
    assert pa[0].tobytes() == pb[0].tobytes() and pa[1].tobytes() == pb[1].tobytes()
    assert pa[2]["pushes"] == pb[2]["pushes"]


@pytest.mark.parametrize("physics", ["rapier", "mujoco"])
def test_recover_pushes_off_the_wall_and_frees_the_hands(physics):
    """A forward push of 48 N s with the wall ahead at 0.9 m: both hands catch the
    robot, then ``recover`` brings the CoM back over the feet and releases the hands;
    the robot stands free at the end of the episode (success)."""
    env = BraceEnv(physics=physics, time_limit=6.0)
    env.reset(seed=6, options={"surfaces": 2, "wall_ahead_distance": 0.9})
    assert "wall_ahead" in env.standing
    env.pushes = [{"onset": 0.5, "angle": 0.0, "force": 240.0, "duration": 0.2}]
    leaned = recovered = caught = False
    for _ in range(60):
        a = 0
        if env.time >= 0.55 and not leaned:
            a, leaned = 3, True  # reach the wall ahead with both hands
        elif leaned and not recovered and env.time >= 2.0:
            a, recovered = env.ACTIONS.index("recover"), True
        obs, r, term, trunc, info = env.step(a)
        caught |= set(info["options"].values()) == {"contact"}
        if term:
            break
    assert caught, "both hands held the wall before the recover"
    assert info["fall"] is None, info["fall"]
    assert info["success"], info
    assert info["options"] == {"left": "idle", "right": "idle"}
    assert set(info["contacts"]) == {"l_foot", "r_foot"}
    assert "com" in env.episode.controller.task_names and "chest" in env.episode.controller.task_names
    assert 1.0 < info["hand_seconds"] < 6.0


def test_baselines_play_and_respect_the_masks():
    env = gym.make(ENV_ID, physics="mujoco")
    assert set(baselines.for_env(ENV_ID)) == {"never_reach", "brace_and_hold", "capture_point"}
    for name in baselines.for_env(ENV_ID):
        policy = baselines.make_baseline(name, ENV_ID)
        policy.reset()
        obs, _ = env.reset(seed=2)
        while True:
            a = policy(obs, env.unwrapped)
            assert env.unwrapped.action_masks()[a], (name, a)
            obs, r, term, trunc, info = env.step(a)
            if term or trunc:
                break
        if name == "never_reach":
            assert info["hand_seconds"] == 0.0 and info["contacts_made"] == 0
    with pytest.raises(ValueError, match="unknown baseline"):
        baselines.make_baseline("reach_immediately", ENV_ID)
