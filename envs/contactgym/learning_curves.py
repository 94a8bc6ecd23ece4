"""Learning curves of training runs, one line per training seed and their mean.

A run directory is read as its trainer wrote it:

* an SB3 run (``agents/train.py``): ``eval_log/evaluations.npz``, written by the
  evaluation callback every ``eval_freq`` steps. The curve is the mean return of
  its deterministic evaluation episodes against the training steps
  (``timesteps``, ``results`` of shape ``(evaluations, episodes)``).
* an RLlib run (``agents/train_rllib.py``): ``summary.json``, whose ``history``
  holds the mean return of the training episodes that ended in each iteration
  (sampled with the stochastic policy, so a curve of this kind sits below an
  SB3 evaluation curve of the same agent); iterations where no episode ended
  (``null``) are skipped.

:func:`plot` draws several groups (for instance one per algorithm), each with its
seeds' curves and their mean. The mean is taken where every seed of the group
has data, on the union of their step grids, each seed linearly interpolated
between its own points. ``contactgym curves`` is the command line
(:mod:`contactgym.cli.curves`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

#: Where each trainer writes its curve, inside a run directory.
SB3_EVALUATIONS = Path("eval_log") / "evaluations.npz"
RLLIB_SUMMARY = Path("summary.json")


@dataclass(frozen=True)
class Curve:
    """A run's return against the environment steps it had trained on."""

    run: Path
    steps: np.ndarray
    returns: np.ndarray
    #: ``"evaluation"`` (SB3's deterministic evaluation episodes) or ``"training"``
    #: (RLlib's sampled episodes).
    kind: str


def load(run: str | Path) -> Curve:
    """The curve of one run directory; ``FileNotFoundError`` naming the files
    looked for if it holds neither, ``ValueError`` if the file holds no point."""
    run = Path(run)
    if (run / SB3_EVALUATIONS).is_file():
        with np.load(run / SB3_EVALUATIONS) as data:
            steps = np.asarray(data["timesteps"], float)
            results = np.asarray(data["results"], float)
        if results.ndim != 2 or len(results) != len(steps):
            raise ValueError(f"{run / SB3_EVALUATIONS}: results of shape {results.shape} for {len(steps)} evaluations")
        curve = Curve(run, steps, results.mean(axis=1), "evaluation")
    elif (run / RLLIB_SUMMARY).is_file():
        history = json.loads((run / RLLIB_SUMMARY).read_text()).get("history", [])
        points = [(h["steps"], h["episode_return_mean"]) for h in history if h.get("episode_return_mean") is not None]
        steps, returns = (np.asarray(v, float) for v in zip(*points)) if points else (np.empty(0), np.empty(0))
        curve = Curve(run, steps, returns, "training")
    else:
        raise FileNotFoundError(f"{run}: no learning curve (looked for {SB3_EVALUATIONS} of agents/train.py "
                                f"and {RLLIB_SUMMARY} of agents/train_rllib.py)")
    if len(curve.steps) == 0:
        raise ValueError(f"{run}: the run recorded no return yet")
    return curve


def mean_curve(curves: Sequence[Curve]) -> tuple[np.ndarray, np.ndarray]:
    """The seeds' mean return on the union of their steps, where all of them have
    data (from the latest first point to the earliest last point); ``ValueError``
    if the curves do not overlap."""
    if not curves:
        raise ValueError("no curve to average")
    lo = max(c.steps[0] for c in curves)
    hi = min(c.steps[-1] for c in curves)
    if lo > hi:
        raise ValueError("the runs' step ranges do not overlap: " + ", ".join(
            f"{c.run} [{c.steps[0]:.0f}, {c.steps[-1]:.0f}]" for c in curves))
    grid = np.unique(np.concatenate([c.steps for c in curves]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    return grid, np.mean([np.interp(grid, c.steps, c.returns) for c in curves], axis=0)


def plot(groups: Mapping[str, Sequence[str | Path]], out: str | Path, title: str = "") -> dict:
    """Draws each group's runs (thin lines) and their mean (thick) into the PNG
    ``out``; returns, per group, the runs' final returns and the mean curve's
    last point. A group mixes no curve kinds (``ValueError``)."""
    from contactgym.report._common import _plt

    loaded = {label: [load(r) for r in runs] for label, runs in groups.items()}
    if not loaded or any(not c for c in loaded.values()):
        raise ValueError("every group needs at least one run")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    summary, kinds = {}, set()
    for k, (label, curves) in enumerate(loaded.items()):
        group_kinds = {c.kind for c in curves}
        if len(group_kinds) > 1:
            raise ValueError(f"group {label!r} mixes SB3 evaluation and RLlib training curves")
        kinds |= group_kinds
        color = f"C{k}"
        for c in curves:
            ax.plot(c.steps, c.returns, color=color, lw=0.8, alpha=0.45)
        grid, mean = mean_curve(curves)
        ax.plot(grid, mean, color=color, lw=2.2, label=f"{label} (mean of {len(curves)})")
        summary[label] = {"runs": [str(c.run) for c in curves], "kind": curves[0].kind,
                          "final_returns": [float(c.returns[-1]) for c in curves],
                          "mean_final": {"steps": float(grid[-1]), "return": float(mean[-1])}}
    ax.set_xlabel("environment steps")
    ax.set_ylabel(" / ".join(sorted(f"{k} return" for k in kinds)))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return summary
