//! Typed errors for malformed hierarchies. Levels and rows are numbered from 0.

use thiserror::Error;

/// A hierarchy that cannot be solved because its data is malformed.
///
/// An infeasible level is *not* an error: it is solved with a nonzero slack.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HqpError {
    /// `A_k` does not have one column per variable.
    #[error("level {level}: A has {found} columns but the problem has {expected} variables")]
    ColumnMismatch {
        level: usize,
        expected: usize,
        found: usize,
    },
    /// `lb_k` or `ub_k` does not have one entry per row of `A_k`.
    #[error("level {level}: A has {rows} rows but lb has {lb} entries and ub has {ub}")]
    BoundLengthMismatch {
        level: usize,
        rows: usize,
        lb: usize,
        ub: usize,
    },
    /// An entry of `A_k` is NaN or infinite.
    #[error("level {level}, row {row}: A[{row}, {col}] = {value} is not finite")]
    NonFiniteMatrix {
        level: usize,
        row: usize,
        col: usize,
        value: f64,
    },
    /// A bound is NaN, or infinite on the side where it can never be met
    /// (`lb = +inf` or `ub = -inf`).
    #[error("level {level}, row {row}: invalid bounds lb = {lb}, ub = {ub}")]
    InvalidBound {
        level: usize,
        row: usize,
        lb: f64,
        ub: f64,
    },
    /// `lb > ub`.
    #[error("level {level}, row {row}: lb = {lb} is greater than ub = {ub}")]
    InvertedBounds {
        level: usize,
        row: usize,
        lb: f64,
        ub: f64,
    },
    /// The damping vector does not have one entry per level.
    #[error("damping has {found} entries but the hierarchy has {levels} levels")]
    DampingLength { levels: usize, found: usize },
    /// A tolerance option is negative or not finite.
    #[error("option {name} = {value} must be finite and >= 0")]
    InvalidTolerance { name: &'static str, value: f64 },
    /// A damping factor is negative or not finite.
    #[error("level {level}: damping {value} must be finite and >= 0")]
    InvalidDamping { level: usize, value: f64 },
}
