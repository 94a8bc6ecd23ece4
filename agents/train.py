"""Train an agent on a contactgym environment (rl-baselines3-zoo style).

    python agents/train.py --algo ppo --env contactgym/WallReach-v0 [--timesteps N]
        [--n-envs K] [--vec subproc|dummy] [--seed S] [--runs-dir runs] [--name NAME]
        [--physics rapier|mujoco]

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (the entry of the
environment id); ``--timesteps`` and ``--n-envs`` override theirs. The entry's
``env_kwargs`` (rl-zoo's key) go to ``gymnasium.make``; ``--physics`` overrides
their engine. A run writes,
under ``<runs-dir>/<name>/``:

* ``model.zip`` (the final model) and ``best/best_model.zip`` (best evaluation);
* ``vecnormalize.pkl``, with ``normalize`` in the hyperparameters: the running
  observation statistics of SB3's ``VecNormalize`` that the model's inputs were
  normalised with (``evaluate.py`` and ``contactgym demo`` apply them);
* ``checkpoints/`` (every ``--checkpoint-freq`` steps);
* ``tb/`` TensorBoard logs (``tensorboard --logdir runs``);
* ``config.json``: algorithm, environment, hyperparameters, seed, wall time,
  environment steps per second.

``<runs-dir>/latest`` is pointed at the run. A progress bar shows the steps.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import yaml

from contactgym.algorithms import ALGOS, algorithms
from contactgym.evaluation import EVAL_CALLBACK_SEED, NORMALIZATION_FILE

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


def load_hyperparams(algo: str, env_id: str, path: Path | None = None) -> dict:
    """The entry of ``env_id`` in ``hyperparams/<algo>.yml`` (or ``path``);
    ``ValueError`` if the algorithm or the environment has none."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {', '.join(ALGOS)}")
    path = path or HYPERPARAMS / f"{algo}.yml"
    with open(path) as f:
        table = yaml.safe_load(f) or {}
    if env_id not in table:
        raise ValueError(f"{path} has no entry for {env_id!r} (has: {', '.join(table)})")
    return dict(table[env_id])


def make_env_fn(env_id: str, env_kwargs: dict | None = None):
    """A picklable factory of ``gymnasium.make(env_id)`` wrapped in SB3's Monitor."""

    def make():
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        import contactgym  # noqa: F401  (registers the ids in subprocesses)

        return Monitor(gym.make(env_id, **(env_kwargs or {})))

    return make


def make_vec(env_id: str, n_envs: int, seed: int, vec: str, env_kwargs: dict | None = None):
    """``n_envs`` copies of the environment in a Dummy- or SubprocVecEnv, seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [make_env_fn(env_id, env_kwargs) for _ in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="spawn") if vec == "subproc" else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


def linear_schedule(initial: float):
    """rl-zoo's ``lin_<value>``: ``value`` times the remaining fraction of training (1 -> 0)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def schedules(hp: dict) -> dict:
    """``hp`` with rl-zoo's ``lin_<value>`` strings (``learning_rate``, ``clip_range``)
    turned into linear schedules, and numbers YAML left as strings (``1e-3``: YAML 1.1
    wants ``1.0e-3``) into numbers; ``ValueError`` for anything else."""
    out = dict(hp)
    for key in ("learning_rate", "clip_range"):
        v = out.get(key)
        if isinstance(v, str):
            linear = v.startswith("lin_")
            try:
                value = float(v[4:] if linear else v)
            except ValueError:
                raise ValueError(f"{key}: expected a number or 'lin_<number>' (got {v!r})") from None
            if not value > 0:
                raise ValueError(f"{key}: {v!r} must be > 0")
            out[key] = linear_schedule(value) if linear else value
    return out


def train(
    algo: str,
    env_id: str,
    timesteps: int | None = None,
    n_envs: int | None = None,
    vec: str = "subproc",
    seed: int = 0,
    runs_dir: Path = Path("runs"),
    name: str | None = None,
    eval_freq: int = 2000,
    eval_episodes: int = 10,
    checkpoint_freq: int = 5000,
    progress: bool = True,
    hyperparams_file: Path | None = None,
    verbose: int = 0,
    physics: str | None = None,
) -> Path:
    """Trains and saves; returns the run directory."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback

    from contactgym.policies import POLICIES

    hp = load_hyperparams(algo, env_id, hyperparams_file)
    n_envs = int(n_envs or hp.pop("n_envs", 1))
    hp.pop("n_envs", None)
    env_kwargs = dict(hp.pop("env_kwargs", None) or {})
    if physics is not None:
        env_kwargs["physics"] = physics
    timesteps = int(timesteps or hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    policy = hp.pop("policy", "MlpPolicy")
    policy_cls = POLICIES.get(policy, policy)  # our classes by name, else SB3's ("MlpPolicy", ...)
    # rl-zoo's `normalize`: true, or VecNormalize's keyword arguments.
    normalize = hp.pop("normalize", False)
    if not (isinstance(normalize, bool) or isinstance(normalize, dict)):
        raise ValueError(f"normalize must be true, false or a mapping of VecNormalize arguments (got {normalize!r})")
    model_kwargs = schedules(hp)  # before any environment starts: a malformed schedule is a ValueError
    name = name or f"{algo}_{env_id.split('/')[-1]}_{time.strftime('%Y%m%d-%H%M%S')}"
    run = Path(runs_dir) / name
    run.mkdir(parents=True, exist_ok=True)

    venv = make_vec(env_id, n_envs, seed, vec, env_kwargs)
    eval_env = make_vec(env_id, 1, EVAL_CALLBACK_SEED + seed, vec, env_kwargs)
    if normalize:
        from stable_baselines3.common.vec_env import VecNormalize

        norm = {"gamma": hp.get("gamma", 0.99), **(normalize if isinstance(normalize, dict) else {})}
        try:
            venv = VecNormalize(venv, **norm)
        except TypeError as e:
            venv.close()
            eval_env.close()
            raise ValueError(f"normalize: {e}") from None
        # The evaluation callback copies the training statistics into it before each evaluation.
        eval_env = VecNormalize(eval_env, training=False, norm_obs=norm.get("norm_obs", True), norm_reward=False)
    cls = algorithms()[algo]
    model = cls(policy_cls, venv, seed=seed, verbose=verbose, tensorboard_log=str(run / "tb"), device="cpu", **model_kwargs)
    if algo == "maskable_ppo":
        from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback as Eval
    else:
        Eval = EvalCallback
    callbacks = [
        CheckpointCallback(
            save_freq=max(1, checkpoint_freq // n_envs), save_path=str(run / "checkpoints"), name_prefix=algo,
            save_vecnormalize=bool(normalize),
        ),
        Eval(
            eval_env,
            best_model_save_path=str(run / "best"),
            log_path=str(run / "eval_log"),
            eval_freq=max(1, eval_freq // n_envs),
            n_eval_episodes=eval_episodes,
            deterministic=True,
        ),
    ]
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=callbacks, progress_bar=progress, tb_log_name=algo)
    wall = time.perf_counter() - t0
    model.save(run / "model.zip")
    if normalize:
        venv.save(str(run / NORMALIZATION_FILE))
    venv.close()
    eval_env.close()
    config = dict(
        algo=algo, env_id=env_id, env_kwargs=env_kwargs, timesteps=timesteps, n_envs=n_envs, vec=vec, seed=seed, policy=policy,
        hyperparams=hp, normalize=normalize, wall_time_s=wall, steps_per_s=timesteps / wall,
    )
    (run / "config.json").write_text(json.dumps(config, indent=2))
    latest = Path(runs_dir) / "latest"
    if latest.is_symlink() or latest.exists():
        latest.unlink()
    os.symlink(name, latest)
    print(f"trained {algo} on {env_id} {env_kwargs}: {timesteps} steps in {wall:.0f} s ({timesteps / wall:.0f} steps/s); saved to {run}")
    return run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--env", default="contactgym/WallReach-v0")
    p.add_argument("--timesteps", type=int, default=None, help="override the YAML budget")
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--vec", choices=("subproc", "dummy"), default="subproc")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--runs-dir", type=Path, default=Path("runs"))
    p.add_argument("--name", default=None)
    p.add_argument("--eval-freq", type=int, default=2000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--checkpoint-freq", type=int, default=5000)
    p.add_argument("--hyperparams", type=Path, default=None, help="a YAML file instead of hyperparams/<algo>.yml")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("-v", "--verbose", type=int, default=0)
    p.add_argument("--physics", default=None, help="the engine to train on (default: the hyperparameters' env_kwargs, else rapier)")
    a = p.parse_args(argv)
    try:
        train(
            a.algo, a.env, a.timesteps, a.n_envs, a.vec, a.seed, a.runs_dir, a.name, a.eval_freq, a.eval_episodes,
            a.checkpoint_freq, not a.no_progress, a.hyperparams, a.verbose, a.physics,
        )
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
