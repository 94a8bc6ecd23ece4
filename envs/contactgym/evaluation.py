"""Headless evaluation on held-out seeds: a trained agent and the scripted baselines.

    python agents/evaluate.py [--env contactgym/WallReach-v0] [--model runs/latest/model.zip]
        [--algo ppo] [--episodes 100] [--baselines all|none|a,b] [--workers 2] [--out runs/latest/eval.json]
        [--physics rapier|mujoco|rapier,mujoco] [--ray [ADDRESS]] [--actors N]
        [--seeds 0 1 2  (with --model 'runs/name_s{seed}')]

(``contactgym eval`` takes the same options; both run :func:`main`.)

``--ray`` spreads the episodes over the actors of a Ray cluster instead of
``--workers`` local processes (:mod:`contactgym.distributed`): without ADDRESS on
a new local Ray instance, else on the cluster at ADDRESS (``host:port`` of its
head, or ``auto``), with ``--actors`` actors (default: one per CPU of the
cluster). The outcomes are those of a serial run; the report gains ``"ray":
{"address", "gcs_address", "actors", "nodes", "retried", "lost"}`` (episodes
re-run after a worker died, and episodes lost: always 0 in a written report).

Every agent plays the same ``--episodes`` episodes, seeded ``HELD_OUT_SEED + i``
(never used in training), the trained one deterministically, on each engine of
``--physics`` (sim-to-sim: an agent trained on one engine evaluated on both). The
JSON report (``--out``) is ``{"env_id", "episodes", "seeds", "physics", "agents":
{name: {"success_rate", "ci95" (Wilson score interval), "mean_return", "falls",
"contacts_used" (contacts made per episode, mean), "hand_seconds" (seconds per episode
with a hand in contact, mean, from the episode's ``info``, which Brace-v0 fills;
``None`` for the environments that do not), "mean_length", "by_physics":
{engine: the same}}}, "outcomes": {engine: {name: [success per seed]}},
"agreement": {name: fraction of seeds with the same outcome on both engines}}``
(the top-level figures are the first engine's; ``agreement`` only with two
engines); a table is printed.

``--seeds S ...`` evaluates one trained model per training seed, ``--model``
naming them with ``{seed}`` (``runs/ppo_s{seed}/model.zip``), on the same episodes:
the report's agents are ``"<algo> seed S"`` (and the baselines, once), and
``"training_seeds": {"algo", "seeds", "models", "by_physics": {engine:
{"success_rate", "mean_return": {"per_seed", "iqm", "ci95"}}}}`` gives the
interquartile mean over the seeds with its stratified bootstrap interval
(:mod:`contactgym.seeds`).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import sys
import time
from pathlib import Path

from contactgym import baselines
from contactgym.algorithms import ALGOS, algorithms

#: Seeds: training environments start at 0, the evaluation callback's at
#: EVAL_CALLBACK_SEED, held-out evaluation at HELD_OUT_SEED (never seen in training).
EVAL_CALLBACK_SEED = 50_000
HELD_OUT_SEED = 1_000_000
#: The observation statistics of a run trained with ``normalize`` (next to ``model.zip``).
NORMALIZATION_FILE = "vecnormalize.pkl"


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def normalization_of(model: Path) -> Path | None:
    """The ``VecNormalize`` statistics a model was trained with, if any: those of
    its checkpoint (``<algo>_vecnormalize_<N>_steps.pkl`` beside ``<algo>_<N>_steps.zip``),
    else ``vecnormalize.pkl`` beside the model or one directory up (``best/``)."""
    model = Path(model).resolve()
    head, sep, tail = model.stem.rpartition("_")
    prefix, _, steps = head.rpartition("_")
    candidates = [model.parent / f"{prefix}_vecnormalize_{steps}_steps.pkl"] if sep and tail == "steps" and steps.isdigit() else []
    candidates += [model.parent / NORMALIZATION_FILE, model.parent.parent / NORMALIZATION_FILE]
    return next((c for c in candidates if c.is_file()), None)


class ModelPolicy:
    """A saved SB3 model as a policy ``(obs, env) -> action`` (deterministic). A
    model trained with ``normalize`` sees its observations normalised with the
    saved training statistics (:func:`normalization_of`)."""

    def __init__(self, path: Path, algo: str):
        import pickle

        self.model = algorithms()[algo].load(str(path), device="cpu")
        self.masked = algo == "maskable_ppo"
        self.name = algo
        stats = normalization_of(path)
        # A VecNormalize pickles without its environments; normalize_obs needs only its statistics.
        self.normalization = pickle.loads(stats.read_bytes()) if stats else None

    def reset(self) -> None:
        pass

    def __call__(self, obs, env) -> int:
        kw = {"action_masks": env.action_masks()} if self.masked else {}
        if self.normalization is not None:
            obs = self.normalization.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True, **kw)
        return int(action)


#: The algorithms ``--algo`` names: those of SB3 (``agents/train.py``) and RLlib's PPO (``agents/train_rllib.py``).
EVAL_ALGOS = ALGOS + ("rllib_ppo",)


def load_policy(path: Path, algo: str):
    """A trained agent as a policy: an SB3 model file (:class:`ModelPolicy`) or, for
    ``rllib_ppo``, an RLlib checkpoint or run directory (:class:`contactgym.rllib.RLlibPolicy`)."""
    if algo == "rllib_ppo":
        from contactgym.rllib import RLlibPolicy

        return RLlibPolicy(Path(path))
    return ModelPolicy(Path(path), algo)


def play(env, policy, seed: int) -> dict:
    """One episode; its outcome."""
    obs, info = env.reset(seed=seed)
    policy.reset()
    total, steps = 0.0, 0
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs, env.unwrapped))
        total += r
        steps += 1
        if terminated or truncated:
            break
    return dict(
        seed=seed, success=bool(info.get("success", False)), fall=info.get("fall") is not None, ret=total, length=steps,
        contacts=int(info.get("contacts_made", sum(info.get("touches", {}).values()))),
        hand_seconds=info.get("hand_seconds"),
    )


# Worker state: one environment per (process, engine), the policies built on first use.
_W: dict = {"policies": {}, "envs": {}}


def _init_worker(env_id: str, model: str | None, algo: str | None) -> None:
    import contactgym  # noqa: F401

    # A process may evaluate several models or environments in turn (workers=1, or
    # evaluate_seeds): the policies are those of this model, the environments this id's.
    if _W.get("env_id") != env_id:
        for env in _W["envs"].values():
            env.close()
        _W["envs"] = {}
    _W.update(env_id=env_id, model=model, algo=algo, policies={})


def _env(physics: str):
    import gymnasium as gym

    if physics not in _W["envs"]:
        _W["envs"][physics] = gym.make(_W["env_id"], physics=physics)
    return _W["envs"][physics]


def _play_one(job: tuple[str, int, str]) -> dict:
    agent, seed, physics = job
    policies = _W["policies"]
    if agent not in policies:
        policies[agent] = load_policy(Path(_W["model"]), _W["algo"]) if agent == "__model__" else baselines.make_baseline(agent, _W["env_id"])
    return play(_env(physics), policies[agent], seed)


def run_episodes(
    env_id: str, jobs: list[tuple[str, int, str]], workers: int, model: Path | None, algo: str | None, progress: bool = True
) -> list[dict]:
    """Plays every ``(agent, seed, physics)`` job (agent a baseline name, or
    ``"__model__"`` for the saved model) on ``workers`` processes; outcomes in job
    order. ``progress``: a progress bar of the episodes on a terminal."""
    from tqdm import tqdm

    args = (env_id, str(model) if model else None, algo)
    bar = dict(total=len(jobs), desc="episodes", unit="ep", disable=None if progress else True)
    if workers <= 1:
        _init_worker(*args)
        return [_play_one(j) for j in tqdm(jobs, **bar)]
    with mp.get_context("spawn").Pool(workers, initializer=_init_worker, initargs=args) as pool:
        return list(tqdm(pool.imap(_play_one, jobs, chunksize=1), **bar))


def _mean_of_reported(values: list) -> float | None:
    """The mean of ``values``, or ``None`` if an episode did not report it."""
    if not values or any(v is None for v in values):
        return None
    return sum(values) / len(values)


def summarize(outcomes: list[dict]) -> dict:
    n = len(outcomes)
    s = sum(o["success"] for o in outcomes)
    lo, hi = wilson_interval(s, n)
    return dict(
        success_rate=s / n if n else 0.0,
        ci95=[lo, hi],
        mean_return=sum(o["ret"] for o in outcomes) / n if n else 0.0,
        falls=sum(o["fall"] for o in outcomes),
        contacts_used=sum(o["contacts"] for o in outcomes) / n if n else 0.0,
        hand_seconds=_mean_of_reported([o.get("hand_seconds") for o in outcomes]),
        mean_length=sum(o["length"] for o in outcomes) / n if n else 0.0,
    )


def format_table(report: dict) -> str:
    engines = report["physics"]
    rows = [f"{report['env_id']}: {report['episodes']} held-out episodes (seeds {report['seeds'][0]}..{report['seeds'][-1]}), "
            f"physics: {', '.join(engines)}"]
    head = f"{'agent':<20} {'physics':<8} {'success':>8} {'95% CI':>15} {'return':>8} {'falls':>6} {'contacts':>9} {'length':>7}"
    hands = any(a["by_physics"][e].get("hand_seconds") is not None for a in report["agents"].values() for e in engines)
    if hands:
        head += f" {'hand s':>7}"
    if len(engines) > 1:
        head += f" {'same outcome':>13}"
    rows.append(head)
    for name, agent in report["agents"].items():
        for engine in engines:
            r = agent["by_physics"][engine]
            ci = f"[{r['ci95'][0]:.2f}, {r['ci95'][1]:.2f}]"
            row = (f"{name:<20} {engine:<8} {r['success_rate']:>8.2f} {ci:>15} {r['mean_return']:>8.2f} {r['falls']:>6d} "
                   f"{r['contacts_used']:>9.2f} {r['mean_length']:>7.1f}")
            if hands:
                h = r.get("hand_seconds")
                row += f" {h:>7.2f}" if h is not None else f" {'-':>7}"
            if len(engines) > 1 and engine == engines[0]:
                row += f" {report['agreement'][name]:>13.2f}"
            rows.append(row)
    return "\n".join(rows)


def evaluation_jobs(agents: list[str], episodes: int, physics: list[str]) -> list[tuple[str, int, str]]:
    """The ``(agent, seed, physics)`` jobs of an evaluation, in the order
    :func:`report_of` reads their outcomes: per engine, per agent, per seed."""
    seeds = [HELD_OUT_SEED + i for i in range(episodes)]
    return [(agent, s, engine) for engine in physics for agent in agents for s in seeds]


def report_of(env_id: str, episodes: int, physics: list[str], agents: list[str], algo: str | None, outcomes: list[dict]) -> dict:
    """The report of the outcomes of :func:`evaluation_jobs` (``agents`` holding
    ``"__model__"`` for the model, reported under ``algo``); :func:`evaluate`
    describes it."""
    seeds = [HELD_OUT_SEED + i for i in range(episodes)]
    report = {"env_id": env_id, "episodes": episodes, "seeds": seeds, "physics": list(physics), "agents": {}, "outcomes": {}}
    n_agents = len(agents)
    for e, engine in enumerate(physics):
        report["outcomes"][engine] = {}
        for k, agent in enumerate(agents):
            label = algo if agent == "__model__" else agent
            chunk = outcomes[(e * n_agents + k) * episodes:(e * n_agents + k + 1) * episodes]
            summary = summarize(chunk)
            entry = report["agents"].setdefault(label, {**summary, "by_physics": {}})
            entry["by_physics"][engine] = summary
            report["outcomes"][engine][label] = [int(o["success"]) for o in chunk]
    if len(physics) > 1:
        a, b = physics[0], physics[1]
        report["agreement"] = {
            label: sum(x == y for x, y in zip(report["outcomes"][a][label], report["outcomes"][b][label])) / episodes
            for label in report["agents"]
        }
    return report


def evaluate(
    env_id: str, model: Path | None, algo: str | None, episodes: int, baseline_names: list[str], workers: int, out: Path | None,
    physics: list[str] | tuple[str, ...] = ("rapier",), ray=None,
) -> dict:
    """Plays the model (if any) and the baselines on ``episodes`` held-out seeds on
    every engine of ``physics``. Per agent, ``report["agents"][name]`` holds the first
    engine's summary and ``by_physics`` every engine's; ``outcomes`` the per-episode
    successes (per engine, per agent); with two engines, ``agreement[name]`` is the
    fraction of seeds whose episode ends the same way (success or not) on both.
    ``ray``: a :class:`contactgym.distributed.RaySettings` to play the episodes on
    Ray actors instead of ``workers`` processes (same outcomes), recorded in
    ``report["ray"]``."""
    physics = list(physics)
    agents = (["__model__"] if model else []) + list(baseline_names)
    t = time.perf_counter()
    jobs = evaluation_jobs(agents, episodes, physics)
    record = None
    if ray is None:
        outcomes = run_episodes(env_id, jobs, workers, model, algo)
    else:
        from contactgym.distributed import run_episodes_ray

        outcomes, record = run_episodes_ray(env_id, jobs, model, algo, ray)
    report = report_of(env_id, episodes, physics, agents, algo, outcomes)
    if record is not None:
        report["ray"] = record
    report["wall_time_s"] = time.perf_counter() - t
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2))
    return report


def evaluate_seeds(
    env_id: str, model_pattern: str, seeds: list[int], algo: str, episodes: int, baseline_names: list[str], workers: int,
    out: Path | None, physics: list[str] | tuple[str, ...] = ("rapier",), ray=None,
) -> dict:
    """:func:`evaluate` of the model of each training seed (``model_pattern`` with
    ``{seed}``; the baselines once), merged into one report with the IQM over the
    seeds and its interval (``report["training_seeds"]``, see the module docs)."""
    from contactgym.seeds import summarize_seeds

    physics = list(physics)
    merged: dict | None = None
    models = []
    for i, seed in enumerate(seeds):
        model = Path(model_pattern.format(seed=seed))
        models.append(str(model))
        r = evaluate(env_id, model, algo, episodes, baseline_names if i == 0 else [], workers, None, physics, ray)
        label = f"{algo} seed {seed}"
        r["agents"] = {(label if k == algo else k): v for k, v in r["agents"].items()}
        for engine in physics:
            r["outcomes"][engine] = {(label if k == algo else k): v for k, v in r["outcomes"][engine].items()}
        if "agreement" in r:
            r["agreement"] = {(label if k == algo else k): v for k, v in r["agreement"].items()}
        if merged is None:
            merged = r
            continue
        merged["agents"][label] = r["agents"][label]
        for engine in physics:
            merged["outcomes"][engine][label] = r["outcomes"][engine][label]
        if "agreement" in r:
            merged["agreement"][label] = r["agreement"][label]
        merged["wall_time_s"] += r["wall_time_s"]
    assert merged is not None
    labels = [f"{algo} seed {s}" for s in seeds]
    merged["agents"] = {**{k: merged["agents"][k] for k in labels}, **{k: v for k, v in merged["agents"].items() if k not in labels}}
    merged["training_seeds"] = {
        "algo": algo, "seeds": list(seeds), "models": models,
        "by_physics": {
            engine: {
                key: summarize_seeds({s: merged["agents"][f"{algo} seed {s}"]["by_physics"][engine][key] for s in seeds}, task=env_id)
                for key in ("success_rate", "mean_return")
            }
            for engine in physics
        },
    }
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(merged, indent=2))
    return merged


def format_seeds(report: dict) -> str:
    """The lines of the training-seeds aggregate of a :func:`evaluate_seeds` report."""
    t = report["training_seeds"]
    rows = []
    for engine, r in t["by_physics"].items():
        s, ret = r["success_rate"], r["mean_return"]
        rows.append(f"{t['algo']} over seeds {', '.join(map(str, t['seeds']))} ({engine}): success IQM {s['iqm']:.3f} "
                    f"[{s['ci95'][0]:.3f}, {s['ci95'][1]:.3f}], return IQM {ret['iqm']:.2f} "
                    f"[{ret['ci95'][0]:.2f}, {ret['ci95'][1]:.2f}] (stratified bootstrap, 95 %)")
    return "\n".join(rows)


def algo_of(model: Path) -> str | None:
    """The algorithm recorded in the run's config.json (next to the model or one up;
    in the directory itself for an RLlib run directory)."""
    for d in (model.resolve(), model.resolve().parent, model.resolve().parent.parent):
        if (d / "config.json").is_file():
            return json.loads((d / "config.json").read_text()).get("algo")
    return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="contactgym/WallReach-v0")
    p.add_argument("--model", type=Path, default=None,
                   help="a saved model (an SB3 zip, or an RLlib checkpoint or run directory); none evaluates the baselines only")
    p.add_argument("--algo", choices=EVAL_ALGOS, default=None, help="the model's algorithm (default: from its run's config.json)")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--baselines", default="all", help="all, none, or a comma-separated list")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--physics", default="rapier",
                   help="the engine(s) to evaluate on, comma-separated: rapier, mujoco or rapier,mujoco (sim-to-sim)")
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="play the episodes on Ray actors: on a new local Ray instance, or on the cluster at ADDRESS "
                        "(host:port of its head node, or auto); needs ray installed")
    p.add_argument("--actors", type=int, default=None,
                   help="with --ray: the number of actors (default: one per CPU of the cluster)")
    p.add_argument("--seeds", type=int, nargs="+", default=None, metavar="S",
                   help="training seeds: evaluate the model of each, --model naming them with {seed}; "
                        "reports the IQM over the seeds and its stratified bootstrap interval")
    a = p.parse_args(argv)
    if a.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    if a.actors is not None and (a.ray is None or a.actors < 1):
        print("error: --actors needs --ray and must be >= 1", file=sys.stderr)
        return 2
    settings = None
    if a.ray is not None:
        from contactgym import distributed

        try:
            distributed.import_ray()
            distributed.gcs_endpoint(a.ray)
        except (distributed.RayNotInstalled, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        settings = distributed.RaySettings(address=a.ray, actors=a.actors)
    known = baselines.for_env(a.env)
    names = list(known) if a.baselines == "all" else [] if a.baselines == "none" else a.baselines.split(",")
    for n in names:
        if n not in known:
            print(f"error: unknown baseline {n!r} for {a.env}; expected one of {', '.join(known) or 'none'}", file=sys.stderr)
            return 2
    from contactgym.envs.base import PHYSICS_DT

    engines = a.physics.split(",")
    for e in engines:
        if e not in PHYSICS_DT:
            print(f"error: unknown physics engine {e!r}; expected one of {', '.join(PHYSICS_DT)}", file=sys.stderr)
            return 2
    algo = a.algo
    if a.seeds is not None:
        pattern = str(a.model) if a.model is not None else ""
        if "{seed}" not in pattern:
            print("error: --seeds needs --model with {seed} in it (runs/name_s{seed}/model.zip)", file=sys.stderr)
            return 2
        if len(set(a.seeds)) != len(a.seeds):
            print(f"error: --seeds {a.seeds} repeats a seed", file=sys.stderr)
            return 2
        paths = [Path(pattern.format(seed=s)) for s in a.seeds]
        missing = [str(m) for m in paths if not m.exists()]
        if missing:
            print(f"error: no model at {', '.join(missing)}", file=sys.stderr)
            return 2
        algo = algo or algo_of(paths[0]) or "ppo"
        try:
            report = evaluate_seeds(a.env, pattern, a.seeds, algo, a.episodes, names, a.workers, a.out, physics=engines, ray=settings)
        except ConnectionError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(format_table(report))
        print(format_seeds(report))
        if a.out:
            print(f"report written to {a.out}")
        return 0
    if a.model is not None:
        if not a.model.exists():
            print(f"error: model {a.model} not found", file=sys.stderr)
            return 2
        algo = algo or algo_of(a.model) or "ppo"
        if a.model.is_dir() != (algo == "rllib_ppo"):
            print(f"error: model {a.model}: an SB3 model is a file, an RLlib checkpoint ({algo!r} given) a directory", file=sys.stderr)
            return 2
    try:
        report = evaluate(a.env, a.model, algo, a.episodes, names, a.workers, a.out, physics=engines, ray=settings)
    except ConnectionError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(format_table(report))
    if "ray" in report:
        r = report["ray"]
        print(f"ray: {r['actors']} actor(s) on {r['nodes']} node(s) of {r['gcs_address']}; "
              f"{r['retried']} episode(s) re-run after a worker died, {r['lost']} lost")
    if a.out:
        print(f"report written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
