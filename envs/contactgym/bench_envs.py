"""Benchmarks of the closed loop and of the environments, in the
``contactgym bench --json`` format (one dict per result):

* ``closed_loop.standing``: the humanoid standing on the floor under the
  controller, at the simulator's validated default rates (control 2 ms,
  physics 1 ms) and at the environments' rates (control 10 ms, each engine's
  physics step of :data:`contactgym.envs.base.PHYSICS_DT`), on each engine
  (``size.physics``); per control tick, with the real-time factor ``rtf``;
* ``env.step``: one agent decision of each environment on each engine
  (``size.physics``; ``per_s`` = agent
  steps per second on one core, ``rtf`` = simulated / wall time; ``size.policy``
  names the policy). WallReach is played twice by the baselines of
  :mod:`contactgym.baselines`: capture point (late reaches: falls and many
  active-set changes per tick, the controller's worst case) and
  reach-immediately (the catch the trained agent makes); Swing and Armchair by
  "wait" (never-reach: action 0 waits in every environment).
"""

from __future__ import annotations

import time

import numpy as np

from contactgym import _core, paths
from contactgym.robot import humanoid_model, humanoid_profile
from contactgym.baselines import CapturePoint, NeverReach, ReachImmediately
from contactgym.envs.base import PHYSICS_DT

#: The engines benchmarked side by side.
ENGINES = tuple(PHYSICS_DT)


def _stats(name: str, model: str, size: dict, samples_us: list[float], **extra) -> dict:
    a = np.asarray(samples_us, dtype=float)
    return dict(
        name=name, model=model, size=size, mean_us=float(a.mean()), median_us=float(np.median(a)),
        p99_us=float(np.percentile(a, 99)), n=int(a.size), **extra,
    )


def bench_closed_loop(seconds: float) -> list[dict]:
    model = humanoid_model()
    env_rates = dict(self_collisions=False, forces_first=True)
    runs = [(engine, 0.002, 0.001, {}) for engine in ENGINES]
    runs += [(engine, 0.01, PHYSICS_DT[engine], env_rates) for engine in ENGINES]
    out = []
    for engine, control_dt, physics_dt, extra in runs:
        ep = _core.Episode(
            model, humanoid_profile(), str(paths.scene_file("floor")), control_dt=control_dt, physics_dt=physics_dt,
            physics=engine, **extra,
        )
        ep.step(int(0.2 / control_dt))
        ep.clear_records()
        samples, sim = [], 0.0
        t_end = time.perf_counter() + seconds
        while time.perf_counter() < t_end:
            t = time.perf_counter()
            ep.step(10)
            samples.append((time.perf_counter() - t) * 1e6 / 10)
            sim += 10 * control_dt
        wall = sum(samples) * 10 / 1e6
        size = dict(nv=model.nv, control_dt=control_dt, physics_dt=physics_dt, contacts=len(ep.controller.contact_names), physics=engine)
        out.append(_stats("closed_loop.standing", "humanoid", size, samples, rtf=sim / wall, per_s=len(samples) * 10 / wall))
    return out


def bench_envs(seconds: float) -> list[dict]:
    import gymnasium as gym

    import contactgym  # noqa: F401
    from contactgym.envs import ENV_IDS

    out = []
    runs = []
    for env_id in ENV_IDS:
        if env_id.endswith("WallReach-v0"):
            runs += [(env_id, "capture_point", CapturePoint()), (env_id, "reach_immediately", ReachImmediately())]
        else:
            runs.append((env_id, "wait", NeverReach()))
    for (env_id, policy_name, policy), engine in ((run, engine) for run in runs for engine in ENGINES):
        env = gym.make(env_id, physics=engine)
        samples, seed = [], 0
        t_end = time.perf_counter() + seconds
        while time.perf_counter() < t_end or not samples:
            obs, _ = env.reset(seed=seed)
            seed += 1
            policy.reset()
            while True:
                a = policy(obs, env.unwrapped)
                t = time.perf_counter()
                obs, r, term, trunc, info = env.step(a)
                samples.append((time.perf_counter() - t) * 1e6)
                if term or trunc or time.perf_counter() > t_end:
                    break
        hz = env.unwrapped.decision_hz
        per_s = 1e6 / float(np.mean(samples))
        size = dict(decision_hz=hz, ticks_per_step=env.unwrapped.ticks_per_decision, obs=env.observation_space.shape[0],
                    actions=int(env.action_space.n), episodes=seed, policy=policy_name, physics=engine)
        out.append(_stats("env.step", env_id, size, samples, per_s=per_s, rtf=per_s / hz))
        env.close()
    return out
