"""Learning curves (``contactgym.learning_curves``, ``contactgym curves``) from run
directories laid out as the two trainers write them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from contactgym import learning_curves as lc


def sb3_run(path, steps, results):
    (path / "eval_log").mkdir(parents=True)
    np.savez(path / "eval_log" / "evaluations.npz", timesteps=np.asarray(steps), results=np.asarray(results),
             ep_lengths=np.ones_like(np.asarray(results)))
    return path


def rllib_run(path, history):
    path.mkdir(parents=True)
    (path / "summary.json").write_text(json.dumps({"history": [{"steps": s, "episode_return_mean": r} for s, r in history]}))
    return path


def test_sb3_curve_is_the_mean_over_evaluation_episodes(tmp_path):
    run = sb3_run(tmp_path / "s0", [1000, 2000], [[1.0, 3.0, 5.0], [4.0, 4.0, 7.0]])
    c = lc.load(run)
    assert c.kind == "evaluation"
    np.testing.assert_array_equal(c.steps, [1000, 2000])
    np.testing.assert_allclose(c.returns, [3.0, 5.0], rtol=0, atol=1e-12)


def test_rllib_curve_skips_iterations_without_an_episode(tmp_path):
    c = lc.load(rllib_run(tmp_path / "r", [(512, None), (1024, -2.0), (1536, 1.5)]))
    assert c.kind == "training"
    np.testing.assert_array_equal(c.steps, [1024, 1536])
    np.testing.assert_array_equal(c.returns, [-2.0, 1.5])


def test_mean_curve_interpolates_each_seed_where_all_have_data(tmp_path):
    a = lc.load(sb3_run(tmp_path / "a", [0, 100, 200], [[0.0], [10.0], [20.0]]))
    b = lc.load(rllib_run(tmp_path / "b", [(50, 1.0), (150, 3.0), (300, 5.0)]))
    grid, mean = lc.mean_curve([a, b])
    np.testing.assert_array_equal(grid, [50, 100, 150, 200])
    # a is 0.1 * steps; b goes linearly 1 -> 3 on [50, 150] and 3 -> 5 on [150, 300].
    b_at = np.array([1.0, 2.0, 3.0, 3.0 + 2.0 * 50 / 150])
    np.testing.assert_allclose(mean, (0.1 * grid + b_at) / 2, rtol=0, atol=1e-12)


def test_disjoint_runs_and_empty_runs_are_errors(tmp_path):
    a = lc.load(sb3_run(tmp_path / "a", [0, 100], [[0.0], [1.0]]))
    b = lc.load(sb3_run(tmp_path / "b", [200, 300], [[0.0], [1.0]]))
    with pytest.raises(ValueError, match="do not overlap"):
        lc.mean_curve([a, b])
    with pytest.raises(ValueError, match="no return yet"):
        lc.load(rllib_run(tmp_path / "empty", [(512, None)]))
    with pytest.raises(FileNotFoundError, match="evaluations.npz"):
        lc.load(tmp_path / "missing")


def test_plot_writes_the_figure_and_the_summary(tmp_path):
    for s in (0, 1, 2):
        sb3_run(tmp_path / f"run_s{s}", [1000, 2000, 3000], [[s], [s + 1.0], [s + 2.0]])
    out = tmp_path / "fig" / "curve.png"
    summary = lc.plot({"ppo": [tmp_path / f"run_s{s}" for s in (0, 1, 2)]}, out, title="t")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["ppo"]["final_returns"] == [2.0, 3.0, 4.0]
    assert summary["ppo"]["mean_final"] == {"steps": 3000.0, "return": 3.0}


def test_a_group_cannot_mix_curve_kinds(tmp_path):
    a = sb3_run(tmp_path / "a", [0, 100], [[0.0], [1.0]])
    b = rllib_run(tmp_path / "b", [(0, 1.0), (100, 2.0)])
    with pytest.raises(ValueError, match="mixes"):
        lc.plot({"both": [a, b]}, tmp_path / "x.png")


def test_the_command_line(tmp_path):
    for s in (0, 1):
        sb3_run(tmp_path / f"m_s{s}", [100, 200], [[1.0], [2.0 + s]])
        rllib_run(tmp_path / f"r_s{s}", [(100, 0.5), (220, 1.0 + s)])
    out = tmp_path / "c.png"
    proc = subprocess.run([sys.executable, "-m", "contactgym", "curves", f"sb3={tmp_path}/m_s{{seed}}",
                           f"rllib={tmp_path}/r_s{{seed}}", "--seeds", "0", "1", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "sb3: evaluation return at the end 2.00, 3.00; mean 2.50 at 200 steps" in proc.stdout
    assert "rllib: training return at the end 1.00, 2.00; mean 1.50 at 220 steps" in proc.stdout
    assert out.is_file()
    bad = subprocess.run([sys.executable, "-m", "contactgym", "curves", f"{tmp_path}/m_s{{seed}}", "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "needs --seeds" in bad.stderr
    missing = subprocess.run([sys.executable, "-m", "contactgym", "curves", f"{tmp_path}/nothing", "--out", str(out)],
                             capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2 and "no learning curve" in missing.stderr
