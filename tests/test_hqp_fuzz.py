"""Fuzzing ``contactgym.hqp``: seeded malformed and extreme inputs to ``hqp.solve``
(both backends) and to the warm-started ``hqp.Hqp``.

Each case is a random valid hierarchy (1-12 variables, 1-4 levels of 0-6 rows:
equalities, two-sided, one-sided and inert rows), then 1-3 mutations among NaN and
inf in ``A`` or the bounds, contradictory bounds (``lb > ub``, ``lb = +inf``),
wrong shapes and types (columns, bound lengths, 1-D or 3-D ``A``, ragged lists,
strings, ``None``, a level of the wrong length, no levels), huge and tiny values,
and bad options (damping, tolerances, iteration caps). Each case must end in a
``ValueError`` with a message (naming the option, or a malformed level found before
it, for an invalid option), or in a result of a documented status
whose ``x`` and slacks have the hierarchy's shapes and are finite when the status
is ``"optimal"``; never a panic (pyo3's ``PanicException``, or the bindings'
``RuntimeError`` for a caught one), another exception, or a hang (each case has
``TIME_BOUND`` s: faulthandler then dumps the stacks and exits). After every case
the warm-started solver that saw it still solves a fixed valid hierarchy as a fresh
cold solve does (to 1e-9).

``HQP_FUZZ_CASES=n`` sets the number of cases (default 3000).
"""

from __future__ import annotations

import faulthandler
import os

import numpy as np
from contactgym import hqp

CASES = int(os.environ.get("HQP_FUZZ_CASES", "3000"))
#: Longest a case may take before it counts as a hang, s.
TIME_BOUND = 20.0
STATUSES = {"optimal", "max_iterations", "numerical_error"}
EXTREMES = (np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-300, 1e155, 0.0)


def valid_levels(rng: np.random.Generator) -> list:
    """A random valid hierarchy as a list of ``[A, lb, ub]`` (mutable)."""
    n = int(rng.integers(1, 13))
    levels = []
    for _ in range(int(rng.integers(1, 5))):
        m = int(rng.integers(0, 7))
        a = rng.normal(size=(m, n)) * 10.0 ** rng.integers(-3, 4)
        lb = rng.normal(size=m)
        ub = lb + np.abs(rng.normal(size=m))
        kind = rng.integers(4, size=m)
        ub[kind == 0] = lb[kind == 0]  # equalities
        lb[kind == 1] = -np.inf  # one-sided
        ub[kind == 2] = np.inf
        levels.append([a, lb, ub])
    return levels


def _entry(rng, arr):
    """A random index of a non-empty array, or None."""
    return tuple(int(rng.integers(s)) for s in arr.shape) if arr.size else None


def mutate(rng: np.random.Generator, levels: list, options: dict) -> tuple[list | object, dict]:
    """Applies one random mutation; returns the (possibly replaced) levels and options.
    Levels already replaced by a malformed object are left as they are."""
    if not isinstance(levels, list) or not levels:
        return levels, options
    k = int(rng.integers(len(levels)))
    if not (isinstance(levels[k], list) and len(levels[k]) == 3 and all(isinstance(x, np.ndarray) for x in levels[k])):
        return levels, options
    a, lb, ub = levels[k]
    if a.ndim != 2:
        return levels, options
    m = min(lb.size, ub.size)
    kind = int(rng.integers(16))
    if kind == 0 and _entry(rng, a) is not None:
        a[_entry(rng, a)] = rng.choice(EXTREMES)
    elif kind == 1 and m:
        (lb if rng.random() < 0.5 else ub)[int(rng.integers(m))] = rng.choice(EXTREMES)
    elif kind == 2 and m:  # contradictory bounds
        i = int(rng.integers(m))
        lb[i], ub[i] = (ub[i] + 1.0, lb[i]) if rng.random() < 0.5 else (np.inf, -np.inf)
    elif kind == 3:  # wrong number of columns
        levels[k][0] = rng.normal(size=(a.shape[0], max(a.shape[1] + int(rng.choice([-1, 1, 3])), 0)))
    elif kind == 4:  # wrong bound length
        levels[k][1 if rng.random() < 0.5 else 2] = np.zeros(max(lb.size + int(rng.choice([-1, 1])), 0))
    elif kind == 5:  # A of the wrong rank
        levels[k][0] = a.ravel() if rng.random() < 0.5 else a[None]
    elif kind == 6:  # a level of the wrong length or type
        levels[k] = [(), (a,), (a, lb, ub, ub), "abc", None, 3.0, {"A": a}][int(rng.integers(7))]
    elif kind == 7:  # ragged or non-numeric entries
        levels[k][int(rng.integers(3))] = [[1.0, 2.0], [3.0]] if rng.random() < 0.5 else ["x"] * max(lb.size, 1)
    elif kind == 8:  # empty level (0 rows) or 0 variables
        levels[k] = [np.zeros((0, a.shape[1])), np.zeros(0), np.zeros(0)] if rng.random() < 0.5 else [np.zeros((0, 0)), np.zeros(0), np.zeros(0)]
    elif kind == 9:  # huge data everywhere
        levels[k][0] = a * 1e150
    elif kind == 10:  # equalities only, as (A, b)
        levels[k] = [a, lb if np.all(np.isfinite(lb)) else np.zeros(lb.size)]
    elif kind == 11:  # other dtypes and memory layouts (valid)
        levels[k][0] = [np.asfortranarray(a), a.astype(np.float32), (a > 0).astype(int), a[:, ::-1]][int(rng.integers(4))]
    elif kind == 12:
        options["damping"] = [list(rng.choice([0.1, -1.0, np.nan, np.inf], size=len(levels))), [0.1] * (len(levels) + 1), "0.1"][int(rng.integers(3))]
    elif kind == 13:
        options[str(rng.choice(["tolerance", "rank_tolerance", "fixed_slack_tolerance"]))] = rng.choice([np.nan, -1.0, 0.0, np.inf, 1e300, "1e-9", None])
    elif kind == 14:
        options["max_iterations"] = [0, 1, -1, 2**70, 1.5, "10", None][int(rng.integers(7))]
    else:
        return [(), None, "levels", 7, {}][int(rng.integers(5))], options  # no or non-sequence levels
    return levels, options


def reference_levels() -> list:
    """The fixed valid hierarchy that checks a solver after each case."""
    rng = np.random.default_rng(12345)
    n = 8
    return [
        (np.vstack([np.eye(n), rng.normal(size=(2, n))]), -0.5 * np.ones(n + 2), 0.5 * np.ones(n + 2)),
        (rng.normal(size=(3, n)), 3.0 * rng.normal(size=3)),
        (np.eye(n), 0.1 * np.ones(n)),
    ]


def shape_of(levels) -> tuple[int, list[int]] | None:
    """``(n, rows per level)`` of well-formed ``levels``, else None."""
    try:
        n = np.asarray(levels[0][0]).shape[1]
        return n, [np.asarray(l[0]).shape[0] for l in levels]
    except Exception:
        return None


def bad_options(options: dict) -> list[str]:
    """The names of the invalid options in ``options``."""
    bad = []
    for name, value in options.items():
        if name == "max_iterations":
            ok = value is None or (type(value) is int and 0 <= value < 2**64)
        elif name == "damping":
            ok = isinstance(value, list) and all(isinstance(x, float) and np.isfinite(x) and x >= 0 for x in value)
        else:
            ok = isinstance(value, float) and np.isfinite(value) and value >= 0
        if not ok:
            bad.append(name)
    return bad


def check_outcome(call, levels, where: str, bad: list[str] = ()) -> str:
    """Runs ``call()``; returns ``"rejected"`` or the status, or raises AssertionError.
    With ``bad`` (invalid options' names) it must be rejected, naming one of them or
    a malformed level found first."""
    try:
        result = call()
    except ValueError as e:
        assert str(e), f"{where}: ValueError without a message"
        named = not bad or "level" in str(e) or any(b in str(e) for b in bad)
        assert named, f"{where}: the error names neither {bad} nor a level: {e}"
        return "rejected"
    except Exception as e:  # a RuntimeError is the bindings' caught panic
        raise AssertionError(f"{where}: {type(e).__name__} instead of ValueError: {e}") from e
    except BaseException as e:  # pyo3's PanicException
        raise AssertionError(f"{where}: {type(e).__name__}: {e}") from e
    assert not bad, f"{where}: the invalid options {bad} were accepted"
    assert result.status in STATUSES, f"{where}: status {result.status!r}"
    shape = shape_of(levels)
    assert shape is not None, f"{where}: malformed levels accepted"
    n, rows = shape
    assert result.x.shape == (n,), where
    assert [w.shape for w in result.slacks] == [(m,) for m in rows], where
    if result.status == "optimal":
        assert np.all(np.isfinite(result.x)) and all(np.all(np.isfinite(w)) for w in result.slacks), f"{where}: {result.x}"
    return result.status


def test_fuzz_hqp_inputs():
    rng = np.random.default_rng(2024)
    ref = reference_levels()
    fresh = hqp.solve(ref)
    assert fresh.status == "optimal"
    warm = hqp.Hqp()
    outcomes: dict[str, int] = {}
    failures: list[str] = []
    for case in range(CASES):
        levels, options = valid_levels(rng), {}
        with np.errstate(over="ignore"):  # huge values overflow to inf on purpose
            for _ in range(int(rng.integers(1, 4))):
                levels, options = mutate(rng, levels, options)
        solver = "active_set" if rng.random() < 0.7 else "clarabel"
        where = f"case {case} ({solver}, options {options})"
        faulthandler.dump_traceback_later(TIME_BOUND, exit=True)
        try:
            got = check_outcome(lambda: hqp.solve(levels, solver=solver, **options), levels, where, bad_options(options))
            check_outcome(lambda: warm.solve(levels), levels, where + ", warm solver")
            after = warm.solve(ref)
            assert after.status == "optimal", f"{where}: the warm solver then gives {after.status}"
            np.testing.assert_allclose(after.x, fresh.x, atol=1e-9, err_msg=f"{where}: the warm solver then differs")
        except AssertionError as e:
            failures.append(str(e))
            got = "failed"
        finally:
            faulthandler.cancel_dump_traceback_later()
        outcomes[got] = outcomes.get(got, 0) + 1
    print(f"{CASES} HQP cases: {outcomes}")
    assert not failures, f"{len(failures)} failures, the first ones:\n" + "\n".join(failures[:10])
    # The generator reaches every outcome class it is meant to: a test of the fuzzer.
    assert outcomes.get("rejected", 0) > CASES // 4 and outcomes.get("optimal", 0) > CASES // 10, outcomes
