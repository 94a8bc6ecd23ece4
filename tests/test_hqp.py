"""contactgym.hqp: both backends agree, the stateful solver warm-starts, and
bad input raises ValueError naming the level and row."""

import numpy as np
import pytest

from contactgym import hqp


def random_levels(seed, n=12):
    """Three levels: box limits and a few inequalities, an infeasible-ish task,
    a posture (equalities)."""
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(3, n))
    a0 = np.vstack([np.eye(n), g])
    lb0 = np.concatenate([-0.5 * np.ones(n), -np.inf * np.ones(3)])
    ub0 = np.concatenate([0.5 * np.ones(n), np.ones(3)])
    task = rng.normal(size=(4, n))
    target = rng.normal(size=4) * 4.0
    posture = np.eye(n)
    return [(a0, lb0, ub0), (task, target, target), (posture, 0.1 * np.ones(n))]


def slack_norms(result):
    return np.array([np.linalg.norm(w) for w in result.slacks])


@pytest.mark.parametrize("seed", range(5))
def test_backends_agree(seed):
    levels = random_levels(seed)
    native = hqp.solve(levels, solver="active_set")
    reference = hqp.solve(levels, solver="clarabel")
    assert native.status == "optimal" and reference.status == "optimal"
    assert len(native.slacks) == 3
    np.testing.assert_allclose(slack_norms(native), slack_norms(reference), atol=1e-6 * 10)
    np.testing.assert_allclose(native.x, reference.x, atol=1e-5)
    # The box is met; the task level is infeasible (nonzero slack), not an error.
    assert np.all(np.abs(native.x) <= 0.5 + 1e-9)
    assert slack_norms(native)[1] > 1e-3


def test_equality_hierarchy_matches_pseudo_inverse():
    rng = np.random.default_rng(1)
    a1, a2 = rng.normal(size=(3, 8)), rng.normal(size=(4, 8))
    b1, b2 = rng.normal(size=3), rng.normal(size=4)
    result = hqp.solve([(a1, b1), (a2, b2)])
    # Eqs. (6)-(9): x = A1^+ b1 + (A2 P1)^+ (b2 - A2 A1^+ b1).
    p1 = np.eye(8) - np.linalg.pinv(a1) @ a1
    x1 = np.linalg.pinv(a1) @ b1
    x = x1 + np.linalg.pinv(a2 @ p1) @ (b2 - a2 @ x1)
    np.testing.assert_allclose(result.x, x, atol=1e-10)


def test_stateful_solver_warm_starts_on_a_moving_target():
    levels = random_levels(3, n=16)
    solver = hqp.Hqp()
    base = levels[1][1].copy()
    changes = []
    for t in range(60):
        target = base + 2.0 * np.sin(0.05 * t + np.arange(4))
        step = [levels[0], (levels[1][0], target, target), levels[2]]
        warm = solver.solve(step)
        cold = hqp.solve(step)
        assert warm.status == "optimal"
        np.testing.assert_allclose(warm.x, cold.x, atol=1e-9)
        if t > 0:
            changes.append(warm.iterations)
        # The cold solve starts from the equalities: it needs several changes.
        assert cold.iterations >= warm.iterations or t == 0
    assert np.mean(changes) <= 1.0
    solver.reset()
    assert solver.solve(levels).iterations == hqp.solve(levels).iterations


def test_active_set_reports_bounds():
    a = np.eye(2)
    result = hqp.solve([(a, np.array([-1.0, -1.0]), np.array([1.0, 1.0])), (a, np.array([3.0, 0.2]))])
    assert result.active_set[0] == [1, 0]
    assert result.active_set[1] == [2, 2]
    np.testing.assert_allclose(result.x, [1.0, 0.2])
    np.testing.assert_allclose(result.slacks[1], [2.0, 0.0])


def test_iteration_cap_is_a_status():
    n = 10
    levels = [(np.eye(n), -0.1 * np.ones(n), 0.1 * np.ones(n)), (np.eye(n), np.arange(n) - 5.0)]
    capped = hqp.solve(levels, max_iterations=2)
    assert capped.status == "max_iterations" and capped.iterations == 2
    assert hqp.solve(levels).status == "optimal"


def test_damping_option():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(3, 5)), rng.normal(size=3)
    eta = 0.3
    result = hqp.solve([(a, b)], damping=[eta])
    # Eq. (7): x = A^T (A A^T + eta^2 I)^-1 b.
    np.testing.assert_allclose(result.x, a.T @ np.linalg.solve(a @ a.T + eta**2 * np.eye(3), b), atol=1e-10)
    reference = hqp.solve([(a, b)], solver="clarabel", damping=[eta])
    np.testing.assert_allclose(reference.x, result.x, atol=1e-6)


@pytest.mark.parametrize("solver", ["active_set", "clarabel"])
def test_bad_input_names_level_and_row(solver):
    good = random_levels(0, n=4)
    a0, lb0, ub0 = good[0]

    bad = [(a0, lb0, ub0), (np.ones((2, 5)), np.zeros(2), np.zeros(2))]
    with pytest.raises(ValueError, match="level 1: A has 5 columns"):
        hqp.solve(bad, solver=solver)

    a_nan = a0.copy()
    a_nan[2, 1] = np.nan
    with pytest.raises(ValueError, match="level 0, row 2"):
        hqp.solve([(a_nan, lb0, ub0)], solver=solver)

    a_inf = good[1][0].copy()
    a_inf[3, 0] = np.inf
    with pytest.raises(ValueError, match="level 1, row 3"):
        hqp.solve([good[0], (a_inf, good[1][1], good[1][2])], solver=solver)

    lb = lb0.copy()
    lb[1] = 2.0
    with pytest.raises(ValueError, match="level 0, row 1: lb = 2 is greater than ub = 0.5"):
        hqp.solve([(a0, lb, ub0)], solver=solver)

    with pytest.raises(ValueError, match="level 0: A has 7 rows but lb has 6"):
        hqp.solve([(a0, lb0[:-1], ub0)], solver=solver)

    with pytest.raises(ValueError, match="damping"):
        hqp.solve(good, solver=solver, damping=[0.1])


def test_bad_arguments():
    levels = random_levels(0, n=4)
    with pytest.raises(ValueError, match="unknown solver"):
        hqp.solve(levels, solver="qpoases")
    with pytest.raises(ValueError, match="unknown option"):
        hqp.solve(levels, tolerence=1e-9)
    with pytest.raises(ValueError, match="empty"):
        hqp.solve([])
    with pytest.raises(ValueError, match="level 0"):
        hqp.solve([(np.ones(3), np.zeros(3))])
    with pytest.raises(ValueError, match="level 0"):
        hqp.Hqp().solve([("not", "a", "matrix")])
