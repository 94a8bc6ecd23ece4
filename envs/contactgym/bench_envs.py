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
  reach-immediately (the catch the trained agent makes); Brace by its
  capture-point baseline (reaches, leans and recoveries); Swing and Armchair by
  "wait" (never-reach: action 0 waits in every environment);
* ``controller.episode_ticks`` (suite ``ticks``): every controller tick of ``episodes``
  WallReach episodes on the held-out seeds, played by the capture-point policy
  (its late reaches are the controller's worst case), the settling ticks after
  each reset included; mean, median, p99 and max, on each engine.
"""

from __future__ import annotations

import time

import numpy as np

from contactgym import _core, paths
from contactgym.robot import humanoid_model, humanoid_profile
from contactgym.baselines import BraceCapturePoint, CapturePoint, NeverReach, ReachImmediately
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
        elif env_id.endswith("Brace-v0"):
            runs.append((env_id, "capture_point", BraceCapturePoint()))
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


def bench_ticks(episodes: int, progress: bool = True) -> list[dict]:
    """The ``controller.episode_ticks`` records: the controller's own time per tick
    (``records()["tick_time_us"]``, the physics excluded) over ``episodes``
    WallReach episodes per engine, seeds ``HELD_OUT_SEED + i`` of the evaluation,
    with the capture-point policy. ``size`` counts the ticks, the share of ticks
    over 2 ms, and the largest number of active-set changes in a tick."""
    import gymnasium as gym
    from tqdm import tqdm

    import contactgym  # noqa: F401
    from contactgym.evaluation import HELD_OUT_SEED

    if not (isinstance(episodes, int) and episodes >= 1):
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    out = []
    for engine in ENGINES:
        env = gym.make("contactgym/WallReach-v0", physics=engine)
        policy = CapturePoint()
        ticks, iterations = [], []
        for i in tqdm(range(episodes), desc=f"WallReach ticks ({engine})", unit="ep", disable=None if progress else True):
            obs, _ = env.reset(seed=HELD_OUT_SEED + i)
            ticks.append(env.unwrapped.settle_tick_time_us)
            policy.reset()
            term = trunc = False
            while not (term or trunc):
                obs, _, term, trunc, _ = env.step(policy(obs, env.unwrapped))
            rec = env.unwrapped.episode.records()
            ticks.append(rec["tick_time_us"])
            iterations.append(rec["iterations"])
        env.close()
        t = np.concatenate(ticks)
        size = dict(env="WallReach-v0", policy="capture_point", episodes=episodes, physics=engine, ticks=int(t.size),
                    over_2ms=float(np.mean(t > 2000.0)), max_iterations=int(np.concatenate(iterations).max()))
        out.append(_stats("controller.episode_ticks", "humanoid", size, t, max_us=float(t.max())))
    return out
