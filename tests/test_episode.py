"""The closed loop through the Python bindings: standing 0.5 s, a push, bad input
(non-finite torques, divergence) ending the episode with a status, reset."""

from pathlib import Path

import numpy as np
import pytest

import contactgym
from contactgym.specs import ComTask, LookAt

#: The humanoid\'s robot profile (models/humanoid/humanoid.profile.toml).
PROFILE = contactgym.robot.humanoid_profile()

ROOT = Path(__file__).resolve().parent.parent
HUMANOID = ROOT / "models" / "humanoid" / "humanoid.urdf"
FLOOR = ROOT / "models" / "scenes" / "floor.toml"


@pytest.fixture(scope="module")
def model():
    return contactgym.Model.from_urdf(HUMANOID)


def test_stands_for_half_a_second(model):
    ep = contactgym.Episode(model, PROFILE, str(FLOOR))
    assert ep.control_dt == pytest.approx(0.002) and ep.physics_dt == pytest.approx(0.001)
    com0 = model.com(ep.q)
    out = ep.step(250)
    assert out["status"] == "running", out["status_detail"]
    assert out["ticks"] == 250 and out["time"] == pytest.approx(0.5)
    assert np.linalg.norm(out["com"] - com0) < 5e-3
    assert sorted(out["contacts"]) == ["l_foot", "r_foot"]
    rec = ep.records()
    assert rec["time"].shape == (250,) and rec["com"].shape == (250, 3)
    assert np.all(np.isfinite(rec["qdd_err"]))
    # The feet carry the weight, in the controller and in the simulator.
    weight = 9.81 * model.mass
    last = rec["contact_tick"] == 249
    assert rec["normal_force_pred"][last].sum() == pytest.approx(weight, rel=0.02)
    assert rec["normal_force_sim"][last].sum() == pytest.approx(weight, rel=0.02)
    c = ep.consistency(start=100)
    assert c["normal_force_rel"] < 0.05
    # The three readings of the qdd agreement (see rust/sim/src/episode.rs); at rest
    # |qdd_sim| is ~0 and the relative errors are large, so only their presence here.
    assert all(np.isfinite(c[k]) and c[k] >= 0.0 for k in ("qdd_rel", "qdd_rel_median", "qdd_rel_tick_mean"))


def test_push_is_recovered(model):
    ep = contactgym.Episode(model, PROFILE)
    ep.step(150)
    target = model.com(ep.q)
    ep.push("chest", [50.0, 0.0, 0.0], duration=0.1)
    out = ep.step(1000)
    assert out["status"] == "running", out["status_detail"]
    assert np.linalg.norm(out["com"] - target) < 5e-3
    assert np.abs(out["v"]).max() < 0.05


def test_bad_input_ends_the_episode_and_reset_works(model):
    ep = contactgym.Episode(model, PROFILE)
    ep.step(20)
    bias = np.zeros(len(model.joint_names))
    bias[2] = np.nan
    ep.set_torque_bias(bias)
    out = ep.step(10)
    assert out["status"] == "non_finite" and "tau[2]" in out["status_detail"]
    assert np.all(np.isfinite(out["q"])) and np.all(np.isfinite(out["v"]))
    assert ep.step(10)["ticks"] == 20  # ended: nothing runs
    ep.set_torque_bias(np.full(len(model.joint_names), 1e5))
    ep.reset()
    out = ep.step(200)
    assert out["status"] == "diverged"
    assert np.all(np.isfinite(out["q"]))
    ep.set_torque_bias(None)
    ep.reset()
    assert ep.status == "running" and ep.ticks == 0
    assert ep.step(50)["status"] == "running"
    with pytest.raises(ValueError):
        ep.set_torque_bias([1.0, 2.0])
    with pytest.raises(ValueError):
        ep.reset(q=[0.0, 1.0])
    with pytest.raises(ValueError):
        ep.push("no_such_link", [1.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        contactgym.Episode(model, PROFILE, control_dt=0.003, physics_dt=0.002)
    with pytest.raises(ValueError, match="no_such_frame"):
        ep.controller.start_option(LookAt("no_such_frame", [1.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="kind"):
        ep.controller.start_option(object())


def test_the_episodes_controller_is_a_controller(model):
    ep = contactgym.Episode(model, PROFILE)
    ctrl = ep.controller
    assert isinstance(ctrl, contactgym.Controller)
    oid = ctrl.start_option(LookAt("head_camera", [1.5, 0.3, 1.0], priority=25, timeout=0.2))
    assert ep.controller.option_status(oid) == "holding"
    out = ep.step(150)
    assert (oid, "timed_out") in out["events"] or (oid, "converged") in out["events"]
    assert "posture" in ctrl.task_names
    # The handle edits the episode's own stack: a task added through it is ticked by step.
    ctrl.add_task(ComTask("com_x", model.com(ep.q), mask=(True, False, False), priority=40, kp=10.0))
    assert "com_x" in ep.controller.task_names
    assert ep.step(5)["status"] == "running"
    assert ctrl.time == pytest.approx(ep.time - 0.0, abs=1e-9)
    ctrl.set_task_reference("com_x", target=model.com(ep.q))
    with pytest.raises(ValueError, match="rotation"):
        ctrl.set_task_reference("com_x", rotation=np.eye(3))
    with pytest.raises(ValueError, match="unknown task"):
        ctrl.set_task_reference("nope", target=[0.0, 0.0, 1.0])


def test_reset_with_a_scene_text_and_its_surfaces(model):
    ep = contactgym.Episode(model, PROFILE, self_collisions=False, forces_first=True, control_dt=0.01, physics_dt=0.005)
    wall = 'name = "w"\n[floor]\nfriction = 0.8\n[[wall]]\ndistance = 0.9\nheight = 2.0\nyaw = 0.0\nwidth = 2.0\nthickness = 0.1\nfriction = 0.7\n'
    ep.reset(scene=wall)
    surfaces = {s["name"]: s for s in ep.surfaces()}
    assert sorted(surfaces) == ["floor", "wall[0]"]
    w = surfaces["wall[0]"]
    assert w["shape"] == "box" and w["friction"] == pytest.approx(0.7)
    # The near face of the wall is at x = 0.9: centre at 0.9 + thickness / 2.
    assert w["position"] == pytest.approx([0.95, 0.0, 1.0])
    assert w["half_extents"] == pytest.approx([0.05, 1.0, 1.0])
    assert ep.step(50)["status"] == "running"
    with pytest.raises(ValueError, match="distance"):
        ep.reset(scene=wall.replace("distance = 0.9", "distance = -1.0"))
    # The failed reset left the episode usable, on its previous scene.
    assert [s["name"] for s in ep.surfaces()] == ["floor", "wall[0]"]
    ep.reset()
    assert ep.step(20)["status"] == "running"


def test_armature_keyword(model):
    ep = contactgym.Episode(model, PROFILE, control_dt=0.01, physics_dt=0.005, armature=1e-3, self_collisions=False, forces_first=True)
    ep.step(10)
    ep.push("chest", [150.0, 0.0, 0.0], duration=0.2)
    out = ep.step(200)
    assert out["status"] == "running"
    with pytest.raises(ValueError, match="armature"):
        contactgym.Episode(model, PROFILE, armature=-1.0)
    with pytest.raises(ValueError, match="armature"):
        contactgym.Episode(model, PROFILE, armature=float("nan"))


def test_task_damping_keyword(model):
    """``task_damping`` (eq. 7) reaches the controller: the damped tasks leave a
    residual where the strict ones have none; bad values and the gauss formulation
    are refused."""
    slack = {}
    for eta in (0.0, 0.5):
        ep = contactgym.Episode(model, PROFILE, task_damping=eta)
        ep.push("chest", [120.0, 0.0, 0.0], duration=0.1)
        assert ep.step(50)["status"] == "running"
        out = ep.controller.output
        slack[eta] = out.slacks[out.level_names.index("tasks (priority 10)")]
    assert slack[0.0] < 1e-9 < slack[0.5], slack
    for bad in (-0.1, float("inf")):
        with pytest.raises(ValueError, match="task_damping"):
            contactgym.Episode(model, PROFILE, task_damping=bad)
    with pytest.raises(ValueError, match="task_damping"):
        contactgym.Episode(model, PROFILE, task_damping=0.1, formulation="gauss")


def test_reach_gain_is_validated_and_reset_restores_it(model):
    paper = (450.0, 15.0, 100.0)
    for obj in (contactgym.Controller(model), contactgym.Episode(model, PROFILE).controller):
        assert obj.reach_gain == paper
        obj.reach_gain = (300.0, 300.0, 0.0)
        assert obj.reach_gain == (300.0, 300.0, 0.0)
        for bad in ((10.0, 20.0, 1.0), (300.0, 0.0, 0.0), (300.0, 300.0, -1.0), (float("nan"), 15.0, 100.0), (float("inf"), 15.0, 1.0)):
            with pytest.raises(ValueError, match="reach_gain"):
                obj.reach_gain = bad
        assert obj.reach_gain == (300.0, 300.0, 0.0)  # a rejected value changes nothing
    ep = contactgym.Episode(model, PROFILE)
    ep.controller.reach_gain = (300.0, 300.0, 0.0)
    ep.reset()
    assert ep.controller.reach_gain == paper


def test_torques_saturate_at_the_effort_limits():
    # A hard push and a stiff two-hand reach (kp 500) lift the feet while the standing
    # stack keeps their contacts: the torque limits (51) yield to the infeasible levels
    # above them and the controller asks for more than the motors give. The simulator
    # plays at most the effort limits.
    env = contactgym.WallReachEnv()
    env.reset(seed=0, options={"push_force": 209.0, "wall_distance": 1.19, "wall_height": 1.77, "wall_yaw": -3.6})
    env.episode.controller.reach_gain = (500.0, 500.0, 0.0)
    env.step(3)
    limits = np.asarray(env.model.effort_limits())
    asked = 0.0
    for _ in range(100):
        if env.episode.step(1)["status"] != "running":
            break
        asked = max(asked, float(np.max(np.abs(env.episode.last_control().tau) / limits)))
        applied = np.asarray(env.episode.applied_tau)
        assert np.all(np.abs(applied) <= limits), np.max(np.abs(applied) / limits)
    assert asked > 1.0, "the controller stayed within the limits: the test shows nothing"


def test_robustness_every_computes_the_criterion_on_the_ticks_it_names(model):
    ep = contactgym.Episode(model, PROFILE, robustness_every=4)
    for _ in range(3):
        out = ep.step(6)
        assert np.isfinite(out["robustness"]) and out["robustness"] > 0  # the step's last tick computes it
    r = ep.records()["robustness"]
    computed = np.isfinite(r)
    ticks = np.arange(len(r))
    assert np.array_equal(computed, (ticks % 4 == 0) | (ticks % 6 == 5))
    assert np.isfinite(ep.last_control().robustness)
    with pytest.raises(ValueError, match="robustness_every"):
        contactgym.Episode(model, PROFILE, robustness_every=0)
