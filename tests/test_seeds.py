"""IQM and its stratified bootstrap interval (:mod:`contactgym.seeds`), against
scipy's trimmed mean and an exact enumeration of the bootstrap distribution."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.stats import trim_mean

from contactgym.seeds import iqm, stratified_bootstrap_ci, summarize_seeds


def test_iqm_is_scipys_trimmed_mean():
    rng = np.random.default_rng(1)
    for n in (1, 2, 3, 4, 5, 8, 13, 100):
        x = rng.normal(size=n)
        assert iqm(x) == pytest.approx(trim_mean(x, 0.25), abs=1e-12), n
    # Pooled over the tasks of a score matrix.
    m = {"a": [0.1, 0.9, 0.5, 0.4], "b": [0.2, 0.3, 0.95, 0.6]}
    assert iqm(m) == pytest.approx(trim_mean(np.concatenate(list(m.values())), 0.25), abs=1e-12)
    # Four runs: the lowest and the highest are dropped.
    assert iqm([0.0, 0.8, 0.9, 1.0]) == pytest.approx(0.85)


def test_bootstrap_matches_the_exact_resampling_distribution():
    """Three runs: the 27 equally likely resamples give the exact distribution of the
    statistic; the bootstrap's percentiles land on it within the sampling error."""
    runs = [0.86, 0.90, 0.92]
    exact = np.sort([np.mean(c) for c in itertools.product(runs, repeat=3)])
    lo, hi = stratified_bootstrap_ci({"wall": runs}, reps=20000, seed=3)
    # The exact 2.5 % and 97.5 % quantiles of the 27 resample means (of the discrete
    # distribution: the smallest value whose probability up to it reaches the level).
    q_lo, q_hi = np.quantile(exact, [0.025, 0.975], method="inverted_cdf")
    assert lo == pytest.approx(q_lo, abs=0.005) and hi == pytest.approx(q_hi, abs=0.005)
    assert min(runs) <= lo <= iqm(runs) <= hi <= max(runs)


def test_bootstrap_is_stratified_and_reproducible():
    # Each task keeps its own runs: a constant task contributes a constant.
    m = {"a": [1.0, 1.0, 1.0], "b": [0.0, 0.5, 1.0]}
    lo, hi = stratified_bootstrap_ci(m, statistic=lambda s: float(np.mean(s["a"])), reps=200)
    assert lo == hi == 1.0
    assert stratified_bootstrap_ci(m, seed=5) == stratified_bootstrap_ci(m, seed=5)
    s = summarize_seeds({0: 0.92, 1: 0.90, 2: 0.86})
    assert s["per_seed"] == {0: 0.92, 1: 0.90, 2: 0.86} and s["iqm"] == pytest.approx(0.8933333, abs=1e-6)
    assert s["ci95"][0] <= s["iqm"] <= s["ci95"][1]


def test_bad_scores_are_clear_errors():
    with pytest.raises(ValueError, match="at least one"):
        iqm({"a": []})
    with pytest.raises(ValueError, match="finite"):
        iqm([0.5, float("nan")])
    with pytest.raises(ValueError, match="reps"):
        stratified_bootstrap_ci({"a": [1.0]}, reps=0)
