"""The long run (``contactgym longrun``, :mod:`contactgym.longrun`), short: 20 s of
simulated standing under random pushes every 3-5 s, on each physics engine, keeps the CoM error, the foot
slip and the contact-force drift within the bounds of ``longrun.BOUNDS`` (it raises
otherwise). The long version (one hour) is in the README."""

import subprocess
import sys

import pytest

from contactgym.longrun import BOUNDS, long_run


@pytest.mark.parametrize("physics", ["rapier", "mujoco"])
def test_standing_under_pushes_stays_within_the_bounds(physics):
    report = long_run(20.0, seed=1, physics=physics)
    assert report.pushes >= 4
    for key, bound in BOUNDS.items():
        assert 0.0 <= report.worst[key] <= bound, key
    # The pushes move the robot: the bounds are not met by a robot left alone.
    assert report.worst["com_error_peak"] > 1e-3, report.worst


def test_an_unknown_physics_engine_is_the_librarys_error():
    with pytest.raises(ValueError, match="no_such_engine"):
        long_run(1.0, physics="no_such_engine")
    proc = subprocess.run(
        [sys.executable, "-m", "contactgym", "longrun", "--seconds", "1", "--physics", "no_such_engine"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2 and "no_such_engine" in proc.stderr, proc.stderr
