"""The soak (``contactgym soak``, :mod:`contactgym.soak`), short: every environment
takes 40 steps of random valid actions, in episodes truncated after 12 steps at the
latest, with random reset options (edges included,
invalid ones rejected naming the option), rendering on for the first episode and a
share of the others, and every invariant of :mod:`contactgym.soak` holds (it raises
otherwise). The long version (20 000 steps per environment) is in the README."""

import json
import subprocess
import sys

import numpy as np
import pytest

from contactgym.envs import ENV_IDS
from contactgym.soak import draw_options, invalid_option, soak

STEPS = 40


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_soak_short(env_id):
    report = soak(env_id, steps=STEPS, seed=1, render_fraction=0.2, baseline_steps=10, max_episode_steps=12)
    assert report.steps == STEPS
    assert report.episodes >= 1 and sum(report.endings.values()) == report.episodes
    assert report.rejected_options >= 1 and report.edge_resets >= 1
    assert report.rendered_frames >= 1
    assert report.rss_change <= 0.05


def test_option_draws_reach_the_edges_and_invalid_values_leave_the_ranges():
    rng = np.random.default_rng(0)
    ranges = {"a": (0.0, 1.0), "b": (-5.0, 5.0)}
    draws = [draw_options(rng, ranges) for _ in range(200)]
    for k, (lo, hi) in ranges.items():
        values = [d[k] for d in draws if k in d]
        assert lo in values and hi in values and all(lo <= x <= hi for x in values)
        assert len(values) < 200  # sometimes left to the environment's own draw
    for _ in range(200):
        name, value = invalid_option(rng, ranges)
        if name in ranges:
            lo, hi = ranges[name]
            assert not (isinstance(value, float) and lo <= value <= hi), (name, value)


def test_soak_command_prints_json():
    proc = subprocess.run(
        [sys.executable, "-m", "contactgym", "soak", "--steps", "3", "--envs", "contactgym/Armchair-v0", "--json"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    (report,) = json.loads(proc.stdout)["soak"]
    assert report["env_id"] == "contactgym/Armchair-v0" and report["steps"] == 3
