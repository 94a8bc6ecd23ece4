//! What a solve returns: x, the slack of each level, the active set, the status.

use nalgebra::DVector;

use crate::problem::Hierarchy;

/// Which side of `lb <= a x <= ub` a row is held at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    /// The row is free: strictly inside its bounds, or not binding.
    Inactive,
    /// The row is held at (or beyond) `lb`.
    Lower,
    /// The row is held at (or beyond) `ub`.
    Upper,
    /// An equality row (`lb == ub`), always active.
    Equal,
}

/// The activity of every row, level by level.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ActiveSet {
    pub levels: Vec<Vec<Activity>>,
}

impl ActiveSet {
    /// Every inequality inactive, every equality active: the cold start.
    pub fn cold(h: &Hierarchy) -> Self {
        Self {
            levels: h
                .levels
                .iter()
                .map(|l| {
                    (0..l.rows())
                        .map(|i| if l.is_equality(i) { Activity::Equal } else { Activity::Inactive })
                        .collect()
                })
                .collect(),
        }
    }

    /// Number of rows whose activity differs between `self` and `other`
    /// (of the same shape).
    pub fn changes_from(&self, other: &ActiveSet) -> usize {
        self.levels
            .iter()
            .zip(&other.levels)
            .map(|(a, b)| a.iter().zip(b).filter(|(u, v)| u != v).count())
            .sum()
    }

    /// Number of active rows (equalities included).
    pub fn active_count(&self) -> usize {
        self.levels.iter().flatten().filter(|a| **a != Activity::Inactive).count()
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The lexicographic optimum was reached.
    Optimal,
    /// The iteration cap was hit; `x` is the last iterate.
    MaxIterations,
    /// The numerical solve of level `level` failed; `x` is the best iterate so far.
    NumericalError { level: usize },
}

/// The result of a hierarchical solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub x: DVector<f64>,
    /// The slack `w_k` of eq. (10) for every level, evaluated at `x`.
    pub slacks: Vec<DVector<f64>>,
    pub active_set: ActiveSet,
    /// Active-set changes made (ActiveSet backend), or interior-point
    /// iterations summed over the cascade (Clarabel backend).
    pub iterations: usize,
    pub status: Status,
}

impl Solution {
    /// A zeroed solution shaped like `h`.
    pub fn zeros(h: &Hierarchy) -> Self {
        Self {
            x: DVector::zeros(h.n),
            slacks: h.levels.iter().map(|l| DVector::zeros(l.rows())).collect(),
            active_set: ActiveSet::cold(h),
            iterations: 0,
            status: Status::Optimal,
        }
    }

    /// The Euclidean norm of each level's slack.
    pub fn slack_norms(&self) -> Vec<f64> {
        self.slacks.iter().map(|w| w.norm()).collect()
    }
}

/// Solver options shared by both backends.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Cap on active-set changes (ActiveSet) per solve; `None` picks
    /// `10 (n + m) + 10` for `m` rows in all.
    pub max_iterations: Option<usize>,
    /// Optional damping `eta_k` per level (eq. 7 of Saab et al.): level k
    /// minimizes `|w_k|^2 + eta_k^2 |x - x_{k-1}|^2`, `x_{k-1}` the least-norm
    /// point of the levels above. Empty means no damping. The backends agree
    /// exactly on equality-only hierarchies; with inequalities the native
    /// solver damps in the directions its active set gives level k, so a
    /// damped solution may differ slightly between backends.
    pub damping: Vec<f64>,
    /// A row is linearly dependent on the rows before it when the norm of its
    /// component outside their span is below `rank_tolerance` times the
    /// largest norm of the active rows of its level and the levels above (the
    /// cascade's rule: relative to the largest held row, not to the row itself).
    pub rank_tolerance: f64,
    /// Primal and dual sign tests use `tolerance * scale`, with `scale` the
    /// largest of 1, the finite bounds and the norms of the active rows.
    pub tolerance: f64,
    /// Clarabel cascade only: relative widening `tau` of the bounds of levels
    /// already solved, see [`crate::cascade`].
    pub fixed_slack_tolerance: f64,
    /// ActiveSet only: an active-set change updates the factorization
    /// (Escande et al. 2014, Sec. 4) instead of refactorizing from the changed
    /// level. Off (the default), every change refactorizes. Not yet the
    /// default: on, the agreement with the cascade fails on one degenerate
    /// random hierarchy of `tests/agreement.rs` (seed 376, whose level 3 slack
    /// ends 5e-5 above the optimum), where the updates' round-off leads the
    /// active search to another point that passes the dual test.
    pub factorization_updates: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: None,
            damping: Vec::new(),
            rank_tolerance: 1e-9,
            tolerance: 1e-9,
            fixed_slack_tolerance: 1e-10,
            factorization_updates: false,
        }
    }
}

impl Options {
    /// Damping of level `k` (0 when none is given).
    pub fn damping_of(&self, k: usize) -> f64 {
        self.damping.get(k).copied().unwrap_or(0.0)
    }

    /// Checks the tolerances (finite, `>= 0`) and the damping vector against a
    /// hierarchy of `levels` levels.
    pub fn validate(&self, levels: usize) -> Result<(), crate::HqpError> {
        for (name, value) in [
            ("rank_tolerance", self.rank_tolerance),
            ("tolerance", self.tolerance),
            ("fixed_slack_tolerance", self.fixed_slack_tolerance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(crate::HqpError::InvalidTolerance { name, value });
            }
        }
        if !self.damping.is_empty() && self.damping.len() != levels {
            return Err(crate::HqpError::DampingLength {
                levels,
                found: self.damping.len(),
            });
        }
        for (level, &value) in self.damping.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(crate::HqpError::InvalidDamping { level, value });
            }
        }
        Ok(())
    }
}
