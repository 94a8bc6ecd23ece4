"""Hierarchical quadratic programs with strict priorities (``contactgym.hqp``).

A hierarchy is a list of levels, highest priority first; level ``k`` is a tuple
``(A, lb, ub)`` of rows ``lb <= A x <= ub`` (``lb == ub`` makes a row an
equality, ``-inf``/``inf`` one-sided) or ``(A, b)`` for equalities only. The
solution is the lexicographic optimum of Saab et al. (T-RO 2013), eq. (10):
each level minimizes the norm of its slack while the levels above keep
theirs, and the least-norm ``x`` is returned. An infeasible level is not an
error: its slack is nonzero.

Two solvers: ``"active_set"``, the native warm-startable active search, and
``"clarabel"``, the reference cascade of one interior-point QP per level.

Options (keyword arguments): ``max_iterations`` (active-set changes, ``None``
for the default), ``damping`` (one ``eta_k`` per level, eq. 7),
``rank_tolerance``, ``tolerance``, ``fixed_slack_tolerance`` (clarabel).

The result has ``x``, ``slacks`` (one array per level), ``status``
(``"optimal"``, ``"max_iterations"``, ``"numerical_error"`` with
``error_level``), ``iterations`` and ``active_set`` (per level and row: 0
inactive, -1 at ``lb``, +1 at ``ub``, 2 equality). Malformed input raises
``ValueError`` naming the level and row.
"""

from contactgym import _core

__all__ = ["Hqp", "solve"]


def solve(levels, solver="active_set", **options):
    """Solves ``levels`` once, from a cold start, with ``solver``."""
    return _core.hqp_solve(levels, solver, **options)


class Hqp:
    """The native solver keeping its active set between calls (warm start).

    >>> hqp = Hqp()
    >>> result = hqp.solve(levels)        # cold
    >>> result = hqp.solve(next_levels)   # warm-started from the last solve
    """

    def __init__(self, **options):
        self._solver = _core.HqpSolver(**options)

    def solve(self, levels):
        """Solves ``levels``, warm-started when the shape matches the last solve."""
        return self._solver.solve(levels)

    def reset(self):
        """Forgets the warm start."""
        self._solver.reset()
