//! Hierarchical complete orthogonal decomposition of the active rows, in the
//! manner of Escande, Mansard & Wieber (2014), and the equality-only HQP
//! (eHQP) it solves: the prioritized pseudo-inverses of eqs. (2)-(9) of Saab et
//! al., computed without forming any projector.
//!
//! With the active rows of level k stacked as `A_k`, one orthogonal `Y` (a
//! product of Householder reflections) gives
//!
//! ```text
//! A_k Y = [ N_k  M_k  0 ],    M_k = U_k [R_k; 0]  (full column rank r_k)
//! ```
//!
//! where the columns of `M_k` are the directions level k adds to the levels
//! above. Rows found dependent (rank deficiency, duplicated rows) get no new
//! direction; their residual is shared in the least-squares sense. In the
//! coordinates `y = Y^T x`, level k fixes `y_k` by a small least-squares solve
//! (eq. 9), the free coordinates stay zero (the least-norm `x`), and the
//! Lagrange multipliers of the levels above follow by back-substitution.
//!
//! Everything is preallocated for a shape; no method allocates.

mod factorize;
mod kernels;
mod solve;
mod update;

use nalgebra::DMatrix;

pub(crate) struct Hcod {
    n: usize,
    /// AVX2 and FMA are available.
    simd: bool,
    /// Column j is active row j, transformed: `(A Y)^T` column by column.
    w: DMatrix<f64>,
    /// Global index of the row behind each active column.
    pub row: Vec<usize>,
    /// The bound each active column is held at.
    target: Vec<f64>,
    /// Squared norm of each active row.
    sqnorm: Vec<f64>,
    /// Active columns of level k: `start[k]..start[k + 1]`.
    pub start: Vec<usize>,
    /// Coordinates of level k: `col0[k]..col0[k] + rank[k]`; `col0[p]` is the total rank.
    col0: Vec<usize>,
    rank: Vec<usize>,
    /// Householder vectors of `Y` (column t acts on coordinates t..n; its
    /// entries 0..t are never written and stay zero, so that the reflections
    /// can be applied from an aligned start).
    hv: DMatrix<f64>,
    hbeta: Vec<f64>,
    /// `hpair[q] = v_{q+1} . v_q[1..]`, to apply reflections two at a time.
    hpair: Vec<f64>,
    /// Per level, its active columns as they were when the level was entered
    /// (transformed by the reflections of the levels above only), in load
    /// order: `entry` columns `start[k]..entry_end[k]`, with their global rows
    /// in `entry_row`; `pos[g]` is the entry column of global row `g`.
    entry: DMatrix<f64>,
    entry_row: Vec<usize>,
    entry_end: Vec<usize>,
    pos: Vec<usize>,
    /// Per level, the largest squared row norm of the levels above it.
    big: Vec<f64>,
    /// Per level, whether its rows are known to add no direction (see
    /// [`Hcod::factorize_from`]): they are stored untransformed, rank 0.
    raw: Vec<bool>,
    /// Per global row, one past its last nonzero column (its support is
    /// `0..extent`), set when the row is gathered.
    extent: Vec<usize>,
    /// Per coordinate `t` of `Y`, the extent of the row pivoted there.
    pivot_extent: Vec<usize>,
    /// A factorization exists (the next one may keep its upper levels).
    factorized: bool,
    /// Number of Householder reflections in `Y` (the rank at the last factorization).
    nref: usize,
    /// The Givens rotations `(i, c, s)` of the updates since the last
    /// factorization, `Y = H_0 ... H_{nref-1} G_1 ... G_s` (see [`update`]);
    /// preallocated for [`update::MAX_UPDATES`] updates.
    givens: Vec<(usize, f64, f64)>,
    /// Updates since the last factorization.
    updates: usize,
    /// Squared rank tolerance of the last factorization.
    tol2: f64,
    /// Per level, whether `M_k` is square lower-triangular in pivot order
    /// (solved by substitution); otherwise through its QR.
    tri: Vec<bool>,
    /// Scratch of a level's length (the updates' null vectors and columns).
    scratch: Vec<f64>,
    /// Scratch of length `n`: a vector carried onto a coordinate by rotations.
    z: Vec<f64>,
    /// Per level with dependent rows, the Householder QR of `M_k`
    /// (column-major, leading dimension the level's active count): reflections
    /// below and on the diagonal, strict upper part of `R_k` above, its
    /// diagonal in `rdiag`.
    qr: Vec<Vec<f64>>,
    qbeta: Vec<Vec<f64>>,
    rdiag: Vec<Vec<f64>>,
    /// Cholesky scratch of the damped normal matrix (eq. 7), row-major.
    chol: Vec<f64>,
    /// Coordinates `y = Y^T x` of the last eHQP solution.
    y: Vec<f64>,
    /// Residual `a_j x - b_j` of each active column.
    pub rho: Vec<f64>,
    /// Multipliers of each active column from the last [`Hcod::multipliers`].
    pub lambda: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
}

impl Hcod {
    /// Workspace for `n` variables and levels of `rows[k]` rows.
    pub fn new(n: usize, rows: &[usize]) -> Self {
        let m: usize = rows.iter().sum();
        let p = rows.len();
        #[cfg(target_arch = "x86_64")]
        let simd = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let simd = false;
        Self {
            n,
            simd,
            w: DMatrix::zeros(n, m),
            row: Vec::with_capacity(m),
            target: Vec::with_capacity(m),
            sqnorm: vec![0.0; m],
            start: vec![0; p + 1],
            col0: vec![0; p + 1],
            rank: vec![0; p],
            hv: DMatrix::zeros(n, n),
            hbeta: vec![0.0; n],
            hpair: vec![0.0; n],
            entry: DMatrix::zeros(n, m),
            entry_row: vec![usize::MAX; m],
            entry_end: vec![0; p],
            pos: vec![usize::MAX; m],
            big: vec![0.0; p + 1],
            raw: vec![false; p],
            extent: vec![0; m],
            pivot_extent: vec![0; n],
            factorized: false,
            nref: 0,
            givens: Vec::with_capacity(update::MAX_UPDATES * n),
            updates: 0,
            tol2: 0.0,
            tri: vec![false; p],
            scratch: vec![0.0; rows.iter().copied().max().unwrap_or(0)],
            z: vec![0.0; n],
            qr: rows.iter().map(|&r| vec![0.0; r * r.min(n)]).collect(),
            qbeta: rows.iter().map(|&r| vec![0.0; r.min(n)]).collect(),
            rdiag: rows.iter().map(|&r| vec![0.0; r.min(n)]).collect(),
            chol: vec![0.0; n * n],
            y: vec![0.0; n],
            rho: vec![0.0; m],
            lambda: vec![0.0; m],
            g: vec![0.0; n],
            c: vec![0.0; m],
        }
    }

    /// Largest norm of the loaded rows.
    pub fn max_row_norm(&self) -> f64 {
        self.sqnorm[..self.row.len()].iter().fold(0.0, |a: f64, &b| a.max(b)).sqrt()
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.rank.len()
    }
}
