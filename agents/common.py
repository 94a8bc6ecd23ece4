"""Shared by ``train.py`` and ``evaluate.py``: the algorithms, their
hyperparameter files, and the environment factory."""

from __future__ import annotations

from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
HYPERPARAMS = HERE / "hyperparams"
#: Seeds: training environments start at 0, the evaluation callback's at
#: EVAL_CALLBACK_SEED, held-out evaluation at HELD_OUT_SEED (never seen in training).
EVAL_CALLBACK_SEED = 50_000
HELD_OUT_SEED = 1_000_000
#: The observation statistics of a run trained with ``normalize`` (next to ``model.zip``).
NORMALIZATION_FILE = "vecnormalize.pkl"


def algorithms() -> dict:
    """``name -> class`` of the supported algorithms (imported lazily: torch is slow to import)."""
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import DQN, PPO

    return {"ppo": PPO, "maskable_ppo": MaskablePPO, "dqn": DQN}


ALGOS = ("ppo", "maskable_ppo", "dqn")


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
