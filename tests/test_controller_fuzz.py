"""Fuzzing ``contactgym.Controller``: seeded malformed and extreme inputs to every
method that takes data (``compute``, ``add_task``, ``add_contact``,
``start_option``, ``set_task_reference``, ``reach_gain``, the constructor).

Each case takes the standing controller (feet, CoM, posture) and one call whose
spec has 1-2 fields replaced by NaN, inf, a negative, zero or huge number, a
vector of the wrong length or rank, a string or ``None``, or by an odd but maybe
valid value (a contact of 40 vertices, 0 or 1000 generators, an unnormalized
quaternion, joints beyond their limits). The call must raise ``ValueError`` with a
message (``TypeError`` only where pyo3 converts a Python argument of the wrong
type, a string for a number), or be accepted, and then a tick at the standing
state must give a documented status; a NaN anywhere is always rejected. Never a
panic (pyo3's ``PanicException``), another exception, or a hang (``TIME_BOUND`` s
a case: faulthandler dumps the stacks and exits). After a rejected call the
controller is not corrupted: it ticks bitwise like a twin that never saw the call.

``CONTROLLER_FUZZ_CASES=n`` sets the number of cases (default 1500).
"""

from __future__ import annotations

import dataclasses
import faulthandler
import math
import os

import numpy as np

import contactgym
from contactgym.specs import ComTask, Contact, GazeTask, LookAt, LowerPelvis, MoveCom, PoseTask, Posture, PostureTask, Reach, Release

CASES = int(os.environ.get("CONTROLLER_FUZZ_CASES", "1500"))
TIME_BOUND = 20.0
STATUSES = {"ok", "infeasible", "solver_failed", "max_iterations"}
PROFILE = contactgym.robot.humanoid_profile()
MODEL = contactgym.robot.humanoid_model()
NJ = MODEL.nv - 6
Q0 = PROFILE.standing_configuration(MODEL)
V0 = np.zeros(MODEL.nv)


def standing() -> contactgym.Controller:
    """The standing controller of ``tests/test_controller.py``, after one tick."""
    ctrl = contactgym.Controller(MODEL)
    for foot in PROFILE.feet:
        ctrl.add_contact(Contact(foot["name"], foot["frame"], size=foot["size"], offset=foot["offset"], established=True))
    ctrl.add_task(ComTask("com", MODEL.com(Q0), priority=10, kp=100.0))
    ctrl.add_task(PostureTask("posture", Q0[7:], priority=30, kp=25.0))
    ctrl.compute(Q0, V0)
    return ctrl


def bad_number(rng):
    return [math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, -1e300, "1", None][int(rng.integers(9))]


def bad_vector(rng, n: int):
    """A vector of length ``n`` with a bad entry, or of the wrong length or rank."""
    kind = int(rng.integers(6))
    v = np.ones(n)
    if kind == 0 and n:
        v[int(rng.integers(n))] = rng.choice([np.nan, np.inf, -np.inf, 1e300])
        return v
    if kind == 1:
        return np.ones(max(n + int(rng.choice([-1, 1, 5])), 0))
    if kind == 2:
        return np.ones((n, 2))
    if kind == 3:
        return [] if rng.random() < 0.5 else ["a"] * n
    if kind == 4:
        return None
    return 1e300 * v


#: The valid base spec of each kind, and the fields the fuzzer may replace (with
#: their vector length, or None for a number).
TASKS = [
    (PoseTask("hand", "r_gripper_pad", [0.4, -0.2, 1.0], rotation=np.eye(3)), {"target": 3, "rotation": 3, "mask": 6}),
    (ComTask("com2", [0.0, 0.0, 0.8], priority=40), {"target": 3, "mask": 3}),
    (PostureTask("p2", Q0[7:], priority=40), {"target": NJ, "mask": NJ}),
    (GazeTask("gaze", "head_camera", [1.0, 0.0, 1.0]), {"point": 3, "image_target": 2}),
]
TASK_NUMBERS = ("priority", "weight", "kp", "kd", "adaptive")
CONTACTS = [
    (Contact("hand", "r_gripper_pad", size=(0.05, 0.05)), {"size": 2, "offset": 3, "offset_rotation": 3}),
    (Contact("pt", "r_gripper_pad", vertices=[[0.0, 0.0]]), {"vertices": 2, "offset": 3}),
]
CONTACT_NUMBERS = ("mu", "generators", "kd", "ramp_time", "max_normal_force")
OPTIONS = [
    (Reach("r_gripper_pad", [0.4, -0.2, 1.0], rotation=np.eye(3), contact="r_hand"), {"target": 3, "rotation": 3, "size": 2}),
    (MoveCom([0.0, 0.0, 0.75]), {"target": 3}),
    (Posture(Q0[7:]), {"target": NJ}),
    (LookAt("head_camera", [1.0, 0.3, 1.0]), {"point": 3}),
    (LowerPelvis("base_link", 0.6, duration=1.0), {}),
    (Release("l_foot"), {}),
]
OPTION_NUMBERS = ("priority", "timeout", "approach", "mu", "height", "duration")


def mutated_spec(rng, base, vectors: dict, numbers: tuple):
    """``base`` with 1-2 fields replaced (see the module docstring)."""
    changes = {}
    fields = {f.name for f in dataclasses.fields(base)}
    for _ in range(int(rng.integers(1, 3))):
        choices = list(vectors) + [n for n in numbers if n in fields]
        name = choices[int(rng.integers(len(choices)))]
        if name == "vertices":
            k = int(rng.choice([0, 1, 2, 3, 40]))
            changes[name] = rng.normal(size=(k, 2)) * 0.05 if rng.random() < 0.7 else bad_vector(rng, 2)
        elif name == "generators":
            changes[name] = [0, 1, 2, 3, 1000, -1, 2.5, None][int(rng.integers(8))]
        elif name in vectors:
            changes[name] = bad_vector(rng, vectors[name])
        elif name == "adaptive":
            changes[name] = (bad_number(rng), 15.0, 100.0) if rng.random() < 0.5 else (450.0, 500.0, 1.0)
        else:
            changes[name] = bad_number(rng)
    return dataclasses.replace(base, **changes), changes


def has_nan(value) -> bool:
    """Whether ``value`` (a number or an array-like) holds a NaN."""
    if value is None:
        return False
    try:
        return bool(np.any(np.isnan(np.asarray(value, dtype=float))))
    except (TypeError, ValueError):
        return False


def _short(value) -> str:
    """A one-line description of a vector argument."""
    if isinstance(value, np.ndarray):
        bad = value[~np.isfinite(value)] if value.dtype.kind == "f" else []
        return f"array{value.shape} max |x| {np.max(np.abs(value), initial=0):.3g}, non-finite {list(bad)}"
    return repr(value)


def _fields(changes: dict) -> str:
    return ", ".join(f"{k}={_short(v)}" for k, v in changes.items())


def call_of(rng, ctrl):
    """A random fuzzed call on ``ctrl``: ``(description, thunk, nan_given)``."""
    kind = int(rng.integers(8))
    if kind == 0:
        q, v = Q0.copy(), V0.copy()
        pick = int(rng.integers(5))
        if pick == 0:
            q = bad_vector(rng, MODEL.nq)
        elif pick == 1:
            v = bad_vector(rng, MODEL.nv)
        elif pick == 2:  # an unnormalized or zero quaternion
            q[3:7] *= float(rng.choice([0.0, 1e-300, 3.0, 1e300]))
        elif pick == 3:  # joints far beyond their limits, fast
            q[7:] += rng.normal(size=NJ) * 10.0
            v += rng.normal(size=MODEL.nv) * 100.0
        else:
            v[int(rng.integers(MODEL.nv))] = float(rng.choice([1e6, -1e6, 1e150]))
        return f"compute(q={_short(q)}, v={_short(v)})", lambda: ctrl.compute(q, v), has_nan(q) or has_nan(v)
    if kind in (1, 2):
        spec, changes = mutated_spec(rng, *TASKS[int(rng.integers(len(TASKS)))], TASK_NUMBERS)
        # kp and kd are not read when adaptive is given (the specs: "kp and kd, or adaptive").
        read = {k: c for k, c in changes.items() if not (k in ("kp", "kd") and spec.adaptive is not None)}
        return f"add_task({type(spec).__name__}, {_fields(changes)})", lambda: ctrl.add_task(spec), any(has_nan(c) for c in read.values())
    if kind in (3, 4):
        spec, changes = mutated_spec(rng, *CONTACTS[int(rng.integers(len(CONTACTS)))], CONTACT_NUMBERS)
        return f"add_contact({_fields(changes)})", lambda: ctrl.add_contact(spec), any(has_nan(c) for c in changes.values())
    if kind == 5:
        spec, changes = mutated_spec(rng, *OPTIONS[int(rng.integers(len(OPTIONS)))], OPTION_NUMBERS)
        return f"start_option({type(spec).__name__}, {_fields(changes)})", lambda: ctrl.start_option(spec), any(has_nan(c) for c in changes.values())
    if kind == 6:
        name, n = [("com", 3), ("posture", NJ)][int(rng.integers(2))]
        part = str(rng.choice(["target", "velocity", "acceleration", "rotation", "point"]))
        value = bad_vector(rng, n if part == "target" else 3)
        return f"set_task_reference({name}, {part}={_short(value)})", lambda: ctrl.set_task_reference(name, **{part: value}), has_nan(value)
    gain = (bad_number(rng), 15.0, 100.0) if rng.random() < 0.5 else (450.0, bad_number(rng), bad_number(rng))
    return f"reach_gain = {gain}", lambda: setattr(ctrl, "reach_gain", gain), has_nan(gain)


def outcome(call, where: str, nan_given: bool) -> str:
    """``"rejected"`` or ``"accepted"``; AssertionError for anything else."""
    try:
        result = call()
    except (ValueError, TypeError) as e:
        # pyo3 raises TypeError for an argument of the wrong Python type.
        assert str(e), f"{where}: {type(e).__name__} without a message"
        return "rejected"
    except Exception as e:
        raise AssertionError(f"{where}: {type(e).__name__} instead of ValueError: {e}") from e
    except BaseException as e:  # pyo3's PanicException
        raise AssertionError(f"{where}: {type(e).__name__}: {e}") from e
    assert not nan_given, f"{where}: a NaN was accepted"
    if isinstance(result, contactgym.ControlResult):
        assert result.status in STATUSES, f"{where}: status {result.status!r}"
    return "accepted"


def same_tick(a: contactgym.Controller, b: contactgym.Controller, where: str) -> None:
    """``a`` and ``b`` tick bitwise alike at the standing state."""
    ra, rb = a.compute(Q0, V0), b.compute(Q0, V0)
    assert ra.status == rb.status == "ok", f"{where}: {ra.status} / {rb.status}"
    assert np.array_equal(ra.tau, rb.tau) and np.array_equal(ra.ddq, rb.ddq), f"{where}: the rejected call changed the controller"


def test_fuzz_controller_inputs():
    rng = np.random.default_rng(7)
    subject, twin = standing(), standing()
    counts = {"rejected": 0, "accepted": 0, "failed": 0}
    failures: list[str] = []
    for case in range(CASES):
        what, call, nan_given = call_of(rng, subject)
        where = f"case {case}: {what}"
        faulthandler.dump_traceback_later(TIME_BOUND, exit=True)
        try:
            got = outcome(call, where, nan_given)
            if got == "rejected":
                same_tick(subject, twin, where)
            else:
                outcome(lambda: subject.compute(Q0, V0), where + ", then compute", False)
                subject, twin = standing(), standing()
        except AssertionError as e:
            failures.append(str(e)[:600])
            got = "failed"
            subject, twin = standing(), standing()
        finally:
            faulthandler.cancel_dump_traceback_later()
        counts[got] += 1
    for bad in ({"dt": math.nan}, {"dt": 0.0}, {"dt": -1e-3}, {"damping_gain": math.inf}, {"lambda_s": math.nan}):
        got = outcome(lambda: contactgym.Controller(MODEL, **bad), f"Controller(**{bad})", False)
        assert got == "rejected", bad
    print(f"{CASES} controller cases: {counts}")
    assert not failures, f"{len(failures)} failures, the first ones:\n" + "\n".join(failures[:10])
    assert counts["rejected"] > CASES // 4 and counts["accepted"] > CASES // 10, counts
