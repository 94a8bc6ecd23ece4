"""Report section D on the hands (issue 17): with the eq. 37 controller the robot
stands on its two hands on the section's supports, the feet off the floor, with
steady contact forces; moving its CoM over one hand, to free the other, stops at the
supporting arm's limits, which the report names."""

import numpy as np
import pytest

from contactgym.report import bars
from contactgym.report.multicontact import MC_LIFT, MC_ON_TOP


@pytest.fixture(scope="module")
def run():
    return bars.run_bars()


def test_the_robot_stands_on_its_two_hands(run):
    c = bars.bars_checks(run)
    assert c["contacts"] == ["l_hand", "r_hand"], c  # the controller's stack: the hands only
    assert c["duration"] == pytest.approx(2.0, abs=0.01)
    # Over the whole stance, from the simulator: the feet touch nothing, 4 cm or more
    # up (measured 4.5 cm), the hands carry the weight (measured 100.0 %, each 276 N
    # or more) and stay on their tops (measured 0.1 mm).
    assert c["feet_force"] == 0.0, c
    assert c["sole_height"] >= 0.8 * MC_LIFT, c
    assert c["hands_share"] == pytest.approx(1.0, abs=0.02), c
    assert min(c["hand_min"]) >= 200.0, c
    assert c["pad_offset"] <= MC_ON_TOP, c
    assert c["ok"]
    # Every controller tick up to the stance's end was feasible.
    t1 = [b for name, _, b, _ in run["phases"] if name == bars.BARS_HOLD][0]
    assert not np.any(run["ctrl_status"][run["ctrl_time"] <= t1]), "a tick failed before the side shift"


def test_the_forces_on_the_hands_are_continuous(run):
    """Issue 17's 2 % of m g per tick, on this stance too (measured 0.01 %; up to
    2.0 % when the chest-upright task was kept, infeasible on the hands)."""
    assert bars.bars_checks(run)["force_step"] <= 0.02


def test_the_side_shift_is_stopped_by_the_supporting_arm(run):
    """The move toward the left hand ends the run before the CoM is over the hand, the
    joint-limit level infeasible; the evidence names the left shoulder's roll, at its
    position limit early in the move and there on most of the later samples, and a
    torque limit reached after it."""
    ev = bars.side_shift_evidence(run)
    assert run["status"] == "controller_failed" and run["detail"] == "joint limits (52)", run["detail"]
    assert ev["largest_progress"] < 1.0, ev  # measured 0.62
    lim, sat = ev["limit"], ev["saturation"]
    assert lim["joint"] == "l_shoulder_roll" and lim["position"] == pytest.approx(lim["range"][0], abs=bars.BARS_AT_LIMIT), lim
    assert lim["progress"] < 0.25 and lim["held"] > 0.6, lim  # measured 13 % and 74 %
    assert abs(sat["torque"]) >= bars.BARS_SATURATED * sat["effort"], sat
    assert sat["at"] > lim["at"] and sat["progress"] < ev["largest_progress"], sat
    text = "\n".join(bars.bars_lines(run))
    assert "l_shoulder_roll" in text and sat["joint"] in text and "joint limits (52)" in text and "Achieved: yes" in text


def test_side_shift_evidence_reads_limits_and_torques():
    """On a synthetic run: a joint at its limit before the move is not the move's first
    limit; a head torque saturating is not a limb's; ``held`` counts the later samples."""
    t = np.arange(10) * 0.1
    data = np.zeros((10, 12))
    data[:, 0] = t
    data[:, 2] = np.linspace(0.0, 0.2, 10)
    names = ["a", "b", "head_yaw"]
    q = np.zeros((10, 3))
    q[:, 0] = -1.0  # a: at its lower limit throughout
    q[6:, 1] = 1.0  # b: at its upper limit from sample 6 on
    tau = np.zeros((10, 3))
    tau[4:, 2] = 20.0  # the head saturates first
    tau[7:9, 0] = -50.0  # then a, for two of the three samples from 7 on
    res = dict(data=data, phases=[("hold", 0.0, 0.25, []), (bars.BARS_SHIFT, 0.25, 0.9, [])], joint_names=names, q=q, tau=tau,
               effort=np.array([50.0, 50.0, 20.0]), lower=np.array([-1.0, -1.0, -1.0]), upper=np.array([1.0, 1.0, 1.0]),
               status="controller_failed", detail="x")
    ev = bars.side_shift_evidence(res)
    assert ev["limit"]["joint"] == "b" and ev["limit"]["at"] == pytest.approx(0.6) and ev["limit"]["held"] == 1.0
    assert ev["saturation"]["joint"] == "a" and ev["saturation"]["at"] == pytest.approx(0.7)
    assert ev["saturation"]["held"] == pytest.approx(2 / 3)  # samples 7 and 8 of 7-9
    assert ev["saturation"]["progress"] == pytest.approx(data[7, 2] / 0.25)
    assert ev["largest_progress"] == pytest.approx(0.8)  # 0.2 m of the 0.25 m
