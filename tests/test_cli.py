"""The ``contactgym`` command line, run as a user runs it (a subprocess)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import contactgym

HUMANOID = Path(__file__).resolve().parent.parent / "models" / "humanoid" / "humanoid.urdf"
DYNAMICS = {
    "dynamics.rnea", "dynamics.crba", "dynamics.aba", "dynamics.nle", "dynamics.frame_jacobians",
    "dynamics.gauss_mass_n", "dynamics.gauss_forward",
}
HQP = {"hqp.active_set.cold", "hqp.active_set.warm", "hqp.clarabel"}
#: The hard ticks of the corpus (after pushes, touches, releases), with the factorization
#: updates and without (".refactorize").
HQP_HARD = {f"hqp.hard.{k}{s}" for k in ("cold", "warm") for s in ("", ".refactorize")}


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Runs ``python -m contactgym ARGS`` with this interpreter."""
    proc = subprocess.run(
        [sys.executable, "-m", "contactgym", *args], capture_output=True, text=True, timeout=300
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"contactgym {' '.join(args)} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


def test_bench_json_schema_and_positive_numbers():
    proc = cli("bench", "--json", "--seconds", "0.05", "--models", "humanoid")
    report = json.loads(proc.stdout)  # exactly one JSON document on stdout
    assert set(report) == {"machine", "results"}

    machine = report["machine"]
    for key in ("cpu", "cores", "python", "platform", "contactgym"):
        assert machine[key], key
    assert machine["contactgym"] == contactgym.__version__
    assert isinstance(machine["cores"], int) and machine["cores"] >= 1

    results = report["results"]
    assert {r["name"] for r in results} >= DYNAMICS | HQP | HQP_HARD | {
        "controller.tick", "control.robustness", "control.robustness.reference", "closed_loop.standing", "env.step"}
    model = contactgym.Model.from_urdf(str(HUMANOID))
    for r in results:
        assert set(r) >= {"name", "model", "size", "mean_us", "median_us", "p99_us", "n"}, r
        assert isinstance(r["size"], dict) and r["size"], r
        for k in ("mean_us", "median_us", "p99_us"):
            assert isinstance(r[k], float) and math.isfinite(r[k]) and r[k] > 0, (r["name"], k, r[k])
        assert r["median_us"] <= r["p99_us"], r
        assert isinstance(r["n"], int) and r["n"] >= 1, r
        if r["name"].startswith("dynamics."):
            assert r["model"] == "humanoid" and r["n"] >= 100
            assert r["size"]["nq"] == model.nq and r["size"]["nv"] == model.nv
        elif r["name"] == "controller.tick":
            assert r["model"].startswith(("humanoid stack (a)", "talos_reduced stack (b)")), r
            assert r["size"]["nv"] >= model.nv and r["size"]["variables"] > r["size"]["nv"], r
        elif r["name"].startswith("control.robustness"):
            assert r["size"]["contacts"] == 4 and r["size"]["generators"] == 64, r
        elif r["name"] == "closed_loop.standing":
            assert r["rtf"] > 0 and r["per_s"] > 0 and r["size"]["contacts"] == 2, r
        elif r["name"] == "env.step":
            assert r["model"].startswith("contactgym/") and r["per_s"] > 0, r
            assert r["rtf"] == r["per_s"] / r["size"]["decision_hz"], r
        else:
            assert r["name"] in HQP | HQP_HARD, r
            assert set(r["size"]) == {"n", "levels", "equalities", "inequalities"}, r
            assert r["size"]["n"] > 0 and r["size"]["levels"] > 0, r
    assert {(r["model"], r["size"]["policy"]) for r in results if r["name"] == "env.step"} == {
        ("contactgym/WallReach-v0", "capture_point"), ("contactgym/WallReach-v0", "reach_immediately"),
        ("contactgym/Swing-v0", "wait"), ("contactgym/Armchair-v0", "wait"), ("contactgym/Brace-v0", "capture_point")}
    (jac,) = [r for r in results if r["name"] == "dynamics.frame_jacobians"]
    assert jac["size"]["frames"] == len(model.frame_names)


def test_bench_ticks_suite():
    """``--suites ticks``: every controller tick of whole WallReach episodes (the
    settling after each reset included), one record per engine, with its maximum."""
    proc = cli("bench", "--json", "--suites", "ticks", "--episodes", "1")
    results = json.loads(proc.stdout)["results"]
    assert [r["size"]["physics"] for r in results] == ["rapier", "mujoco"]
    for r in results:
        assert r["name"] == "controller.episode_ticks" and r["model"] == "humanoid", r
        assert r["size"]["episodes"] == 1 and r["size"]["policy"] == "capture_point", r
        # 0.3 s of settling at 10 ms and at least one decision of 10 ticks.
        assert r["n"] == r["size"]["ticks"] >= 40, r
        assert 0 < r["median_us"] <= r["p99_us"] <= r["max_us"], r
        assert 0.0 <= r["size"]["over_2ms"] <= 1.0 and r["size"]["max_iterations"] >= 0, r
    proc = cli("bench", "--suites", "ticks", "--episodes", "0", check=False)
    assert proc.returncode == 2 and "--episodes" in proc.stderr


def test_bench_table_and_model_by_path():
    proc = cli("bench", "--seconds", "0.02", "--models", str(HUMANOID), "--suites", "dynamics")
    for name in DYNAMICS:
        assert name in proc.stdout
    assert "humanoid" in proc.stdout  # the label is the file's stem


def test_bench_rejects_bad_input():
    proc = cli("bench", "--models", "no_such_robot", check=False)
    assert proc.returncode == 2 and "no_such_robot" in proc.stderr and proc.stdout == ""
    proc = cli("bench", "--seconds", "0", "--models", "humanoid", check=False)
    assert proc.returncode == 2 and "--seconds" in proc.stderr
    proc = cli("bench", "--suites", "dynamics,physics", check=False)
    assert proc.returncode == 2 and "physics" in proc.stderr


def test_bench_dynamics_rejects_bad_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ValueError, match="bad.urdf"):
        contactgym._core.bench_dynamics(str(bad), "bad", 0.01)
    with pytest.raises(ValueError, match="seconds"):
        contactgym._core.bench_dynamics(str(HUMANOID), "humanoid", -1.0)
    with pytest.raises(ValueError, match="corpus"):
        contactgym._core.bench_hqp(str(tmp_path / "missing"), 0.01)


def test_info_prints_the_humanoid_summary():
    out = cli("info").stdout
    model = contactgym.Model.from_urdf(str(HUMANOID))
    assert f"nq = {model.nq}, nv = {model.nv}" in out
    assert f"mass = {model.mass:.3f} kg" in out
    lo, hi = model.position_limits()
    for k, name in enumerate(model.joint_names):
        line = next(l for l in out.splitlines() if l.split()[1:2] == [name])
        assert f"{lo[k]:.3f}" in line and f"{hi[k]:.3f}" in line, line
    for frame in ("l_sole", "r_sole", "l_gripper_pad", "r_gripper_pad", "chest", "head_camera"):
        assert frame in out.split()


def test_info_unknown_model_is_a_clear_error():
    proc = cli("info", "nowhere.urdf", check=False)
    assert proc.returncode == 2
    assert "nowhere.urdf" in proc.stderr and "humanoid" in proc.stderr


def test_eval_runs_the_agents_evaluation(tmp_path):
    out = tmp_path / "eval.json"
    proc = cli("eval", "--baselines", "never_reach", "--episodes", "1", "--workers", "1", "--out", str(out))
    assert "never_reach" in proc.stdout
    assert json.loads(out.read_text())["agents"]["never_reach"]["falls"] in (0, 1)


def test_demo_writes_a_video(tmp_path):
    out = tmp_path / "demo.gif"
    proc = cli("demo", "--policy", "never_reach", "--video", str(out), "--size", "96x72",
               "--reset-option", "push_force=120")
    assert "frames written" in proc.stdout and out.stat().st_size > 1000
    import imageio.v2 as imageio

    frames = imageio.mimread(out)
    assert len(frames) >= 2 and frames[0].shape[:2] == (72, 96)
    bad = cli("demo", "--policy", "no_such_policy", "--video", str(out), check=False)
    assert bad.returncode == 2 and "neither a baseline" in bad.stderr


def test_report_runs_end_to_end(tmp_path):
    proc = cli("report", "--quick", "--out", str(tmp_path))
    assert "report written" in proc.stdout
    text = (tmp_path / "report.md").read_text()
    for section in ("## A. Swing", "## B. Armchair", "## C. Reach the wall", "## D. The multi-contact motions of Bouyarmane & Kheddar",
                    "### D, on the hands: feet off the floor"):
        assert section in text
    for fig in ("a_zmp.png", "a_tick_time.png", "b_armchair.png", "c_wall.png", "d_multicontact.png", "d_forces.png", "d_bars.png"):
        assert (tmp_path / fig).stat().st_size > 10_000 and fig in text
    # Experiment C's qualitative result, which does reproduce: the CoM leaves the
    # feet's support in both runs; without the hands the robot falls, with both
    # hands on the wall it does not.
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in text.splitlines() if line.startswith(("| with", "| without"))}
    assert rows["without hands"][0] != "never" and rows["with both hands"][0] != "never"
    assert rows["without hands"][3] != "no"
    assert rows["with both hands"][3] == "no" and int(rows["with both hands"][2]) == 2
