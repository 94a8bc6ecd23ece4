"""Experiment A of Saab et al. (section VII-B, Fig. 4): its qualitative result, at a
reduced length (6 s of swing instead of the report's 10 s).

The measured quantity is the ZMP of the feet's contact forces (controller), on
the 4 cm squares under the ankles (:func:`contactgym.report.feet_zmp`); a sample
is saturated when it is within 0.5 mm of a square's front or back edge, counted
from 1.5 s after the swing starts. Measured with these settings (seed 0): 2pt-low
0 %, 2pt-medium 41 % (at the front edge), 3pt-medium 0 %.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from contactgym.report import feet_zmp, run_swing_case, saturation_share
from contactgym.report.swing import back_saturation_evidence

SWING = 6.0
#: "Does not saturate": at most this share of saturated samples.
NO_SATURATION = 0.01
#: "Saturates": at least this share (the ZMP stays on an edge for a part of each period).
SATURATION = 0.15


@pytest.fixture(scope="module")
def runs():
    return {
        "2pt-low": run_swing_case(0.3, False, SWING),
        "2pt-medium": run_swing_case(0.56, False, SWING),
        "3pt-medium": run_swing_case(0.56, True, SWING),
    }


def test_the_head_swings_and_nobody_falls(runs):
    for name, r in runs.items():
        assert r["fall"] is None, name
        assert r["t"][-1] == pytest.approx(SWING, abs=0.05), name
        # The head follows its 5 cm sinusoid within 3 mm on average (so the
        # ZMP's behaviour is not bought by giving up the swing).
        assert r["head_error"] < 3e-3, name
        swing = r["t"] >= r["window_start"]
        assert np.isfinite(r["zmp_x"][swing]).all(), name


def test_zmp_does_not_saturate_at_low_frequency(runs):
    r = runs["2pt-low"]
    assert r["saturation"] <= NO_SATURATION
    swing = r["t"] >= r["window_start"]
    # And it moves: at least +-5 mm of the +-20 mm.
    assert np.ptp(r["zmp_x"][swing]) > 0.01


def test_zmp_saturates_at_medium_frequency(runs):
    assert runs["2pt-medium"]["saturation"] >= SATURATION


def test_the_hand_contact_removes_the_saturation(runs):
    r = runs["3pt-medium"]
    assert r["hand_contact_at"] is not None and r["hand_contact_at"] < 0  # made before the swing
    assert r["hand_in_contact"]
    assert r["hand_slip"] < 0.01  # the pad stays where it touched (within 1 cm)
    assert r["saturation"] <= NO_SATURATION


def test_feet_zmp_ignores_the_hand_and_saturation_share():
    square = np.array([[0.02, 0.1, 0.0], [-0.02, 0.1, 0.0], [-0.02, 0.06, 0.0], [0.02, 0.06, 0.0]])
    ctrl = SimpleNamespace(
        contact_names=["l_foot_square", "r_foot_square", "r_hand"],
        vertex_positions=[square, square * [1, -1, 1], square + [0.3, 0.0, 0.6]],
        normal_forces=[np.array([3.0, 1.0, 1.0, 3.0]), np.array([3.0, 1.0, 1.0, 3.0]), np.array([50.0] * 4)],
    )
    z = feet_zmp(ctrl)
    # x: (3 * 0.02 - 1 * 0.02) * 2 / 8 per foot -> 0.01; y: symmetric feet -> 0; the hand is not counted.
    np.testing.assert_allclose(z, [0.01, 0.0, 0.0], atol=1e-12)
    ctrl.normal_forces = [np.zeros(4), np.zeros(4), np.array([50.0] * 4)]
    assert feet_zmp(ctrl) is None
    assert saturation_share(np.array([0.0, 0.0196, -0.0199, 0.019]), 0.02) == pytest.approx(0.5)


def test_back_saturation_evidence():
    """The evidence report A gives for a backward fall, on synthetic samples: the
    first sample at the back edge after the swing starts, the hand idle on 2 of the 3
    back-saturated samples, the CoM at the start and 1 s before the end."""
    r = dict(
        t=np.array([-0.1, 0.0, 0.5, 1.0, 1.5, 2.0]),
        zmp_x=np.array([-0.02, 0.0, -0.0199, -0.02, 0.01, -0.0196]),
        hand_force=np.array([0.0, 30.0, 0.0, 5.0, 0.0, 0.5]),
        com_x=np.array([0.01, 0.009, 0.0, -0.02, -0.03, -0.05]),
        half_support=0.02, fall_at=2.0,
    )
    ev = back_saturation_evidence(r)
    assert ev["first_back"] == 0.5
    assert ev["hand_idle"] == pytest.approx(2 / 3)
    # The CoM 1 s before the last sample (t = 1.0), not at the fall.
    assert (ev["com_start"], ev["com_before_end"], ev["fall_at"]) == (0.009, -0.02, 2.0)


def test_3pt_high_does_not_fall():
    """3pt-high (0.9 Hz, the hand on the table), over the report's whole 10 s swing:
    no fall, as in the paper, and the head keeps its swing (measured: head error
    0.7 mm, feet ZMP at the squares' back edge on 82 % of the samples, the hand
    contact held)."""
    r = run_swing_case(0.9, True, 10.0)
    assert r["fall"] is None
    assert r["t"][-1] == pytest.approx(10.0, abs=0.05)
    assert r["head_error"] < 3e-3
    assert r["hand_contact_at"] is not None and r["hand_contact_at"] < 0
