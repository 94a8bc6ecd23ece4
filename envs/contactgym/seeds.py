"""Results over training seeds: the interquartile mean (IQM) of the runs' scores and
its stratified bootstrap confidence interval, as Agarwal et al. (2021) recommend for
a few runs per task (their ``rliable`` library; the method is written out here).

A *score matrix* maps each task (an environment id, or an environment and engine)
to the scores of its runs (one per training seed), e.g. the success rates of three
agents trained with seeds 0, 1, 2 on the same held-out episodes.

* :func:`iqm`: the mean of the middle half of all scores pooled over the tasks,
  ``scipy.stats.trim_mean(scores, 0.25)``: the lowest and highest quarter are
  dropped (``floor(0.25 n)`` scores at each end; with fewer than four runs nothing
  is dropped and the IQM is the mean).
* :func:`stratified_bootstrap_ci`: the percentile interval of a statistic over
  ``reps`` resamplings that draw, within each task, as many runs as it has, with
  replacement.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np


def _pooled(scores: Mapping[str, Sequence[float]]) -> np.ndarray:
    values = [np.asarray(v, float).ravel() for v in scores.values()]
    if not values or any(len(v) == 0 for v in values):
        raise ValueError("every task needs at least one run's score")
    x = np.concatenate(values)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"scores must be finite (got {x.tolist()})")
    return x


def iqm(scores: Mapping[str, Sequence[float]] | Sequence[float]) -> float:
    """The interquartile mean of the scores (pooled over the tasks of a score matrix)."""
    x = _pooled(scores if isinstance(scores, Mapping) else {"": scores})
    x = np.sort(x)
    cut = int(np.floor(0.25 * len(x)))
    return float(np.mean(x[cut:len(x) - cut]))


def stratified_bootstrap_ci(
    scores: Mapping[str, Sequence[float]],
    statistic: Callable[[Mapping[str, Sequence[float]]], float] = iqm,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """The ``confidence`` percentile interval of ``statistic`` (default :func:`iqm`)
    over ``reps`` stratified bootstrap resamplings of the runs of each task
    (reproducible: ``seed`` seeds the resampling)."""
    _pooled(scores)
    if reps < 1 or not 0.0 < confidence < 1.0:
        raise ValueError(f"need reps >= 1 and 0 < confidence < 1 (got {reps}, {confidence})")
    rng = np.random.default_rng(seed)
    tasks = {k: np.asarray(v, float).ravel() for k, v in scores.items()}
    stats = np.empty(reps)
    for r in range(reps):
        stats[r] = statistic({k: v[rng.integers(len(v), size=len(v))] for k, v in tasks.items()})
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(stats, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def summarize_seeds(per_seed: Mapping[int, float], task: str = "", reps: int = 2000) -> dict:
    """``{"per_seed": {seed: score}, "iqm": ..., "ci95": [lo, hi]}`` of one task's runs."""
    scores = {task: [float(v) for v in per_seed.values()]}
    lo, hi = stratified_bootstrap_ci(scores, reps=reps)
    return {"per_seed": {int(k): float(v) for k, v in per_seed.items()}, "iqm": iqm(scores), "ci95": [lo, hi]}
