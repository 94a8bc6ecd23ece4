"""Seed 000's multi-contact motions (issue 7, report section D) at a reduced length:
with the eq. 37 controller (``Episode(formulation="gauss")``, Bouyarmane & Kheddar,
quaternion chart) the weight moves onto one foot, the other foot leaves the floor and
the robot stays balanced in single support, on each foot in turn; then it stands on
its feet and both hands (on two supports); along the run the eq. 37 torques agree
with the tangent controller's on the same states."""

import numpy as np
import pytest

import contactgym
from contactgym import report
from contactgym.paths import humanoid_urdf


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
    # than 2 cm over the run (measured 1.5 cm, in the stances on the hands).
    z = run["data"][:, 3]
    assert np.ptp(z) < 0.02


def test_the_stance_on_the_feet_and_both_hands(run):
    by = {c["label"]: c for c in report.multicontact_checks(run)}
    both = by["feet + two hands"]
    assert both["contacts"] == ["l_foot", "l_hand", "r_foot", "r_hand"], both
    assert min(both["hand_forces"]) > 20.0, both  # each hand carries part of the weight
    assert max(abs(z) for z in both["pads_above_top"]) <= report.MC_ON_TOP, both  # both pads on their tops
    assert both["ok"]
    # (The one-hand stances after it are reported as not achieved and not asserted.)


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
        contactgym.Episode(model, formulation="euler")
    ep = contactgym.Episode(model, formulation="gauss")
    assert ep.formulation == "gauss" and contactgym.Episode(model).formulation == "tangent"
    ep.step(5)
    assert "tau_gap" not in ep.records()  # only with compare_tangent
