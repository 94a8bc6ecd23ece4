"""The multi-contact motions of Bouyarmane & Kheddar (report section D) at a reduced length:
with the eq. 37 controller (``Episode(formulation="gauss")``, Bouyarmane & Kheddar,
quaternion chart) the weight moves onto one foot, the other foot leaves the floor and
the robot stays balanced in single support, on each foot in turn; then it stands on
its feet and both hands (on two supports), then on its feet and one hand, each hand
lifted clear of its support and put back in turn; along the run the eq. 37 torques
agree with the tangent controller's on the same states."""

import numpy as np
import pytest

import contactgym
from contactgym.report import multicontact as report
from contactgym.paths import humanoid_urdf

#: The humanoid\'s robot profile (models/humanoid/humanoid.profile.toml).
PROFILE = contactgym.robot.humanoid_profile()


@pytest.fixture(scope="module")
def run():
    return report.run_multicontact(quick=True)


def test_the_scripted_stances_are_achieved(run):
    assert run["status"] == "running", run["detail"]
    assert not np.any(run["ctrl_status"]), "every controller tick is feasible"
    checks = report.multicontact_checks(run)
    singles = [c for c in checks if "lifted_force" in c]
    assert [c["label"] for c in singles] == ["single support on the left foot", "single support on the right foot"]
    for c in singles:
        assert c["lifted_force"] == 0.0, c  # the lifted foot carries nothing: it is off the floor
        assert c["lifted_height"] == pytest.approx(report.MC_LIFT, abs=5e-3), c
        assert c["stance_share"] == pytest.approx(1.0, abs=0.02), c  # the whole weight on the stance foot
        assert c["com_inside"], c
    # Put down again, each foot takes weight back (double support).
    downs = [c for c in checks if "down_force" in c]
    feet = [c for c in downs if "foot" in c["label"]]
    assert len(feet) == 2 and all(c["down_force"] > 50.0 for c in feet), feet
    # The robot stays up (a fall drops the CoM by tens of cm): its height moves by less
    # than 2 cm over the run (measured 0.2 cm).
    z = run["data"][:, 3]
    assert np.ptp(z) < 0.02


def test_the_stance_on_the_feet_and_both_hands(run):
    by = {c["label"]: c for c in report.multicontact_checks(run)}
    both = by["feet + two hands"]
    assert both["contacts"] == ["l_foot", "l_hand", "r_foot", "r_hand"], both
    assert min(both["hand_forces"]) > 20.0, both  # each hand carries part of the weight
    assert max(abs(z) for z in both["pads_above_top"]) <= report.MC_ON_TOP, both  # both pads on their tops
    assert both["ok"]
    again = by["feet + two hands again"]
    assert again["contacts"] == both["contacts"] and again["ok"], again


def test_force_step_reads_the_controller_forces():
    """``force_step``: the largest per-tick change of a controller contact force over a
    stance, its first ``MC_FORCE_SETTLE`` s and the absent contacts left out."""
    t = np.arange(0.0, 1.0, 0.002)
    f = np.column_stack([np.full(t.size, 100.0), np.where(t < 0.5, np.nan, 50.0)])
    f[10, 0] = 500.0  # in the settling: ignored
    f[300, 0] = 110.0  # a 10 N step up and back
    res = dict(ctrl_time=t, ctrl_forces=f, weight=100.0)
    assert report.force_step(res, 0.0, 1.0) == pytest.approx(0.10)
    assert report.force_step(res, 0.7, 1.0) == 0.0


def test_the_held_stances_have_continuous_forces(run):
    """Issue 17: on every held stance (single support, feet and one or two hands) no
    controller contact force steps by more than 2 % of m g from one 2 ms tick to the
    next (measured at most 0.2 %; 7.8 % on the hands with the supports at 0.68 m, the
    wrist pitch at its limit, see report D)."""
    checks = report.multicontact_checks(run)
    steps = {c["label"]: c["force_step"] for c in checks if "force_step" in c}
    assert len(steps) == 6 and {"single support on the left foot", "feet + two hands", "feet + left hand"} <= set(steps), steps
    assert all(v <= 0.02 for v in steps.values()), steps


def _rows(run, label):
    """The samples (every 20 ms) of the phase called ``label``."""
    (t0, t1), d = [(t0, t1) for name, t0, t1, _ in run["phases"] if name == label][0], run["data"]
    return d[(d[:, 0] > t0 + 1e-9) & (d[:, 0] <= t1 + 1e-9)]


@pytest.mark.parametrize("free, support", [("left", "right"), ("right", "left")])
def test_the_stances_on_the_feet_and_one_hand(run, free, support):
    """A hand lifted (contact removed, pose task 5 cm up): its pad clear of its top
    carrying nothing, the other pad on its top carrying weight, then put down again."""
    by = {c["label"]: c for c in report.multicontact_checks(run)}
    c = by[f"feet + {support} hand"]
    f, s = ("left", "right").index(free), ("left", "right").index(support)
    assert c["contacts"] == sorted(["l_foot", "r_foot", f"{support[0]}_hand"]), c
    assert c["pads_above_top"][f] >= report.MC_OFF, c  # measured 5.0 cm
    assert abs(c["pads_above_top"][s]) <= report.MC_ON_TOP, c  # measured 0.01 cm
    assert c["ok"], c
    # Over the whole hold, not only at its end: the free hand never touches, and the
    # supporting hand carries weight (mean over the samples measured 118-132 N; the
    # mean, as a single sample of a rapier contact's force chatters: on the full-length
    # run a supporting hand reads 0 N on 8 % of them, its pad still on its top).
    rows = _rows(run, f"feet + {support} hand")
    assert np.all(rows[:, 6 + f] == 0.0)
    assert rows[:, 6 + s].mean() > 50.0
    down = by[f"{free} hand down"]
    assert down["ok"] and down["down_force"] > 50.0, down  # measured 108-128 N


def test_eq37_torques_agree_with_the_tangent_controller(run):
    tau, qdd = run["tau_gap"], run["qdd_gap"]
    assert len(tau) == len(qdd) > 8000
    # Tolerance 1e-6 N m per tick; the ticks beyond it are the bursts of active-set
    # changes described in the report (measured 0.3 % of the ticks).
    assert np.median(tau) <= 1e-9
    assert np.mean(tau <= report.MC_AGREE_TAU) >= 0.98
    assert np.mean(qdd <= 1e-6) >= 0.99


def test_formulation_is_validated():
    model = contactgym.Model.from_urdf(str(humanoid_urdf()))
    with pytest.raises(ValueError, match="formulation"):
        contactgym.Episode(model, PROFILE, formulation="euler")
    ep = contactgym.Episode(model, PROFILE, formulation="gauss")
    assert ep.formulation == "gauss" and contactgym.Episode(model, PROFILE).formulation == "tangent"
    ep.step(5)
    assert "tau_gap" not in ep.records()  # only with compare_tangent
