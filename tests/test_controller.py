"""The whole-body controller through the Python bindings: standing
QP-integrated, an infeasible stack and recovery, options, bad input."""

from pathlib import Path

import numpy as np
import pytest

import contactgym
from contactgym.specs import ComTask, Contact, LookAt, PoseTask, PostureTask

HUMANOID = Path(__file__).resolve().parent.parent / "models" / "humanoid" / "humanoid.urdf"


@pytest.fixture(scope="module")
def model():
    return contactgym.Model.from_urdf(HUMANOID)


#: The humanoid's robot profile (models/humanoid/humanoid.profile.toml).
PROFILE = contactgym.robot.humanoid_profile()


def standing_state(model):
    return PROFILE.standing_configuration(model), np.zeros(model.nv)


def standing_controller(model, q):
    ctrl = contactgym.Controller(model)
    for foot in PROFILE.feet:
        ctrl.add_contact(Contact(foot["name"], foot["frame"], size=foot["size"], offset=foot["offset"], established=True))
    ctrl.add_task(ComTask("com", model.com(q), priority=10, kp=100.0))
    ctrl.add_task(PostureTask("posture", q[7:], priority=30, kp=25.0))
    return ctrl


def test_standing_carries_the_weight(model):
    q, v = standing_state(model)
    ctrl = standing_controller(model, q)
    for _ in range(200):
        r = ctrl.compute(q, v)
        assert r.status == "ok"
        v = v + r.ddq * ctrl.dt
        q = model.integrate(q, v * ctrl.dt)
    r = ctrl.compute(q, v)
    total = sum(f.sum() for f in r.normal_forces)
    assert abs(total - model.mass * 9.81) < 1e-6
    assert all((f >= -1e-9).all() for f in r.normal_forces)
    assert r.zmp is not None and r.robustness > 0
    assert r.tau.shape == (30,) and r.contact_wrenches.shape == (2, 6)
    assert r.level_names[0].startswith("dynamics")


def test_hierarchy_is_the_tick_problem(model):
    """``Controller.hierarchy()`` is the problem the last tick solved: solved again
    (native, cold) it gives the tick's accelerations and slacks, and the clarabel
    cascade agrees on its slacks (its optimum is unique here: the damping level fixes
    every acceleration and the least-norm split of the forces is strictly convex)."""
    from contactgym import hqp

    q, v = standing_state(model)
    ctrl = standing_controller(model, q)
    ctrl.add_task(PoseTask("l_hand", "l_gripper_pad", [0.3, 0.3, 1.0], priority=20, kp=60.0, mask=[True, True, True, False, False, False]))
    r = ctrl.compute(q, v + 0.1)
    levels = ctrl.hierarchy()
    assert len(levels) == len(r.level_names)
    for a, lb, ub in levels:
        assert a.shape == (lb.shape[0], model.nv + 32) and lb.shape == ub.shape
    nat = hqp.solve(levels)
    ref = hqp.solve(levels, solver="clarabel")
    assert nat.status == "optimal" and ref.status == "optimal"
    np.testing.assert_allclose(nat.x[: model.nv], r.ddq, rtol=0, atol=1e-9 * (1 + np.abs(r.ddq).max()))
    np.testing.assert_allclose([np.linalg.norm(s) for s in nat.slacks], r.slacks, rtol=0, atol=1e-9)
    np.testing.assert_allclose([np.linalg.norm(s) for s in ref.slacks], r.slacks, rtol=0, atol=1e-6 * (1 + max(r.slacks)))
    # Copies: editing them leaves the controller's next tick unchanged.
    levels[0][0][:] = 0.0
    assert ctrl.hierarchy()[0][0].any()


def test_infeasible_stack_names_the_level_and_recovers(model):
    q, v = standing_state(model)
    ctrl = standing_controller(model, q)
    # A knee rushing at its lower limit while the foot must not move needs more
    # torque than the actuators have: the torque-limit level (51) yields, and
    # the tick reports it by name.
    k = model.joint_names.index("r_knee")
    lower, _ = model.position_limits()
    bad_q, bad_v = q.copy(), v.copy()
    bad_q[7 + k] = lower[k] + 0.01
    bad_v[6 + k] = -40.0
    r = ctrl.compute(bad_q, bad_v)
    assert r.status == "infeasible"
    assert r.failing_level == "torque limits (51)"
    assert r.slacks[r.level_names.index(r.failing_level)] > 1e-3
    # The next feasible tick is fine again.
    r = ctrl.compute(q, v)
    assert r.status == "ok" and r.failing_level is None


def test_options_and_events(model):
    q, v = standing_state(model)
    ctrl = standing_controller(model, q)
    oid = ctrl.start_option(LookAt(PROFILE.camera, [1.0, 0.3, 1.0], priority=25, timeout=3.0))
    events = []
    for _ in range(3000):
        r = ctrl.compute(q, v)
        v = v + r.ddq * ctrl.dt
        q = model.integrate(q, v * ctrl.dt)
        events += ctrl.drain_events()
        if events:
            break
    assert events == [(oid, "converged")]
    assert ctrl.option_status(oid) == "converged"


def test_bad_input_raises_value_error(model):
    q, v = standing_state(model)
    ctrl = standing_controller(model, q)
    with pytest.raises(ValueError, match="unknown frame"):
        ctrl.add_task(PoseTask("h", "no_such_frame", [0, 0, 1]))
    with pytest.raises(ValueError, match="target"):
        ctrl.add_task(PoseTask("h", "r_gripper_pad", [0, 0, np.nan]))
    with pytest.raises(ValueError, match="posture"):
        ctrl.add_task(PostureTask("p2", np.zeros(5)))
    with pytest.raises(ValueError, match="kind"):
        ctrl.add_task(Contact("x", "r_gripper_pad"))
    with pytest.raises(ValueError, match="mask has 2 entries"):
        ctrl.add_task(PoseTask("h", "r_gripper_pad", [0, 0, 1], mask=(True, False)))
    with pytest.raises(ValueError, match=r"v has length|v must"):
        ctrl.compute(q, np.zeros(3))
    bad_v = v.copy()
    bad_v[7] = np.inf
    with pytest.raises(ValueError, match=r"v\[7\]"):
        ctrl.compute(q, bad_v)
    with pytest.raises(ValueError, match="already exists"):
        ctrl.add_task(ComTask("com", [0, 0, 0.8]))
    # The controller is still usable.
    assert ctrl.compute(q, v).status == "ok"
