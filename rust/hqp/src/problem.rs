//! The hierarchy of levels `lb_k <= A_k x <= ub_k` (Sec. II-E of Saab et al.).

use nalgebra::{DMatrix, DVector};

use crate::error::HqpError;

/// One priority level: the rows `lb <= A x <= ub`.
///
/// A row with `lb == ub` is an equality; `lb = -inf` or `ub = +inf` makes it
/// one-sided; both infinite makes it inert.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub a: DMatrix<f64>,
    pub lb: DVector<f64>,
    pub ub: DVector<f64>,
}

impl Level {
    /// Rows `lb <= A x <= ub`.
    pub fn new(a: DMatrix<f64>, lb: DVector<f64>, ub: DVector<f64>) -> Self {
        Self { a, lb, ub }
    }

    /// Equality rows `A x = b`.
    pub fn equality(a: DMatrix<f64>, b: DVector<f64>) -> Self {
        Self {
            a,
            lb: b.clone(),
            ub: b,
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.a.nrows()
    }

    /// Whether row `i` is an equality (`lb == ub`).
    pub fn is_equality(&self, i: usize) -> bool {
        self.lb[i] == self.ub[i]
    }

    /// The slack of eq. (10) of Saab et al.: the smallest `w` with
    /// `lb <= A x + w <= ub`, i.e. `w = proj_[lb, ub](A x) - A x`.
    /// `ax` must hold `A x`; the slack is written into `w`.
    pub fn slack_from_product(&self, ax: &[f64], w: &mut [f64]) {
        for i in 0..self.rows() {
            let v = ax[i];
            w[i] = if v < self.lb[i] {
                self.lb[i] - v
            } else if v > self.ub[i] {
                self.ub[i] - v
            } else {
                0.0
            };
        }
    }

    /// The slack `w` of eq. (10) at `x` (allocates; see [`Level::slack_from_product`]).
    pub fn slack(&self, x: &DVector<f64>) -> DVector<f64> {
        let ax = &self.a * x;
        let mut w = DVector::zeros(self.rows());
        self.slack_from_product(ax.as_slice(), w.as_mut_slice());
        w
    }
}

/// Whether every entry is finite (`v * 0` is NaN exactly for NaN and +-inf).
fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let tail = chunks.remainder().iter().fold(0.0, |s, x| s + x * 0.0);
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k] * 0.0;
        }
    }
    (acc.iter().sum::<f64>() + tail).is_finite()
}

/// A strict hierarchy of levels over `n` variables; level 0 has the highest priority.
#[derive(Debug, Clone, PartialEq)]
pub struct Hierarchy {
    pub n: usize,
    pub levels: Vec<Level>,
}

impl Hierarchy {
    /// Builds and validates a hierarchy.
    pub fn new(n: usize, levels: Vec<Level>) -> Result<Self, HqpError> {
        let h = Self { n, levels };
        h.validate()?;
        Ok(h)
    }

    /// Checks shapes, finiteness of every `A_k` and the bounds; names the level
    /// and row of the first problem found. Allocation-free.
    pub fn validate(&self) -> Result<(), HqpError> {
        for (level, l) in self.levels.iter().enumerate() {
            if l.a.ncols() != self.n {
                return Err(HqpError::ColumnMismatch {
                    level,
                    expected: self.n,
                    found: l.a.ncols(),
                });
            }
            if l.lb.len() != l.rows() || l.ub.len() != l.rows() {
                return Err(HqpError::BoundLengthMismatch {
                    level,
                    rows: l.rows(),
                    lb: l.lb.len(),
                    ub: l.ub.len(),
                });
            }
            // A vectorized scan; the first culprit (by row) is located only on failure.
            if !all_finite(l.a.as_slice()) {
                let (row, col) = (0..l.rows())
                    .flat_map(|r| (0..self.n).map(move |c| (r, c)))
                    .find(|&rc| !l.a[rc].is_finite())
                    .expect("a non-finite entry exists");
                return Err(HqpError::NonFiniteMatrix {
                    level,
                    row,
                    col,
                    value: l.a[(row, col)],
                });
            }
            for row in 0..l.rows() {
                let (lb, ub) = (l.lb[row], l.ub[row]);
                if lb.is_nan() || ub.is_nan() || lb == f64::INFINITY || ub == f64::NEG_INFINITY {
                    return Err(HqpError::InvalidBound { level, row, lb, ub });
                }
                if lb > ub {
                    return Err(HqpError::InvertedBounds { level, row, lb, ub });
                }
            }
        }
        Ok(())
    }

    /// Number of rows of every level.
    pub fn rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.levels.iter().map(Level::rows)
    }

    /// Whether `other` has the same number of variables and rows per level.
    pub fn same_shape(&self, n: usize, rows: &[usize]) -> bool {
        self.n == n && self.levels.len() == rows.len() && self.rows().zip(rows).all(|(a, &b)| a == b)
    }

    /// Magnitude of the data, `max(1, |finite bound|, |A_ij|)`: tolerances and
    /// test comparisons are taken relative to it.
    pub fn scale(&self) -> f64 {
        let mut s: f64 = 1.0;
        for l in &self.levels {
            s = l.a.iter().fold(s, |s, v| s.max(v.abs()));
            for v in l.lb.iter().chain(l.ub.iter()) {
                if v.is_finite() {
                    s = s.max(v.abs());
                }
            }
        }
        s
    }

    /// The slack of every level at `x` (eq. 10), allocating.
    pub fn slacks(&self, x: &DVector<f64>) -> Vec<DVector<f64>> {
        self.levels.iter().map(|l| l.slack(x)).collect()
    }
}
