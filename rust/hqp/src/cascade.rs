//! The reference backend: the cascade of eq. (10) of Saab et al., one convex
//! program per level, each solved by the clarabel interior-point solver.
//!
//! Level k solves, over `(x, w_k)`,
//!
//! ```text
//! min |w_k|   (or |w_k|^2 + eta_k^2 |x - x_{k-1}|^2 when damped, eq. 7)
//! s.t. lb_j <= A_j x + w*_j <= ub_j   for j < k (slacks w*_j fixed)
//!      lb_k <= A_k x + w_k <= ub_k
//! ```
//!
//! and a last QP picks the least-norm `x` with every level held at its slack.
//! The undamped objective is the norm itself (a second-order cone), so the
//! interior-point tolerance bounds the error of `|w_k|`, not of its square.
//!
//! **Holding the slacks.** The optimal slack of a level is unique, so a row of a
//! level already solved that is an equality or has a nonzero slack
//! (`|w*_i| > 1e-7 scale`) is an equality `a_i x = a_i x_j` for every later
//! level. These rows are not handed to clarabel: the later levels are solved in
//! the affine set `x = x_j + Z u`, `Z` an orthonormal basis of their null space
//! (SVD, relative rank tolerance 1e-9), so duplicated or dependent rows cannot
//! make a later level infeasible. The other rows (zero slack) stay
//! inequalities `lb_i - w*_i - delta_i <= a_i x <= ub_i - w*_i + delta_i`
//! widened by the **tolerance** `delta_i = tau (1 + |a_i x_j|)`, with `tau` =
//! [`Options::fixed_slack_tolerance`] (default 1e-10); and a row that a later
//! solution misses by round-off is widened until it contains that solution
//! with the same margin. The previous solution is thus always feasible for the
//! next program, which interior-point round-off can never make infeasible.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

use crate::problem::Hierarchy;
use crate::solution::{Activity, ActiveSet, Options, Solution, Status};
use crate::HqpError;

/// Rows of levels already solved held as inequalities `lo <= a x <= hi`.
struct Fixed {
    level: usize,
    row: usize,
    lo: f64,
    hi: f64,
}

/// Sparse matrix assembled from triplets, then converted to clarabel's CSC.
#[derive(Default, Clone)]
struct Triplets {
    entries: Vec<(usize, usize, f64)>,
    rows: usize,
}

impl Triplets {
    /// Appends row `a` on the `x` columns, plus an optional `coef` on column `w_col`.
    fn push_row(&mut self, a: impl Iterator<Item = f64>, sign: f64, w_col: Option<(usize, f64)>) {
        let r = self.rows;
        for (c, v) in a.enumerate() {
            if v != 0.0 {
                self.entries.push((r, c, sign * v));
            }
        }
        if let Some((c, v)) = w_col {
            self.entries.push((r, c, sign * v));
        }
        self.rows += 1;
    }

    fn into_csc(mut self, ncols: usize) -> CscMatrix<f64> {
        self.entries.sort_by_key(|e| (e.1, e.0));
        let mut colptr = vec![0; ncols + 1];
        for e in &self.entries {
            colptr[e.1 + 1] += 1;
        }
        for c in 0..ncols {
            colptr[c + 1] += colptr[c];
        }
        let rowval = self.entries.iter().map(|e| e.0).collect();
        let nzval = self.entries.iter().map(|e| e.2).collect();
        CscMatrix::new(self.rows, ncols, colptr, rowval, nzval)
    }
}

/// Clarabel settings: tolerances 1e-10; the `robust` retry regularizes the
/// KKT system 10x more and accepts 1e-9.
fn settings(robust: bool) -> DefaultSettings<f64> {
    let tol = if robust { 1e-9 } else { 1e-10 };
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_feas(tol)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .static_regularization_constant(if robust { 1e-7 } else { 1e-8 })
        .build()
        .expect("constant clarabel settings are valid")
}

/// The constraints of one program of the cascade, by cone.
#[derive(Clone)]
struct Qp {
    zero: Triplets,
    zero_b: Vec<f64>,
    nonneg: Triplets,
    nonneg_b: Vec<f64>,
}

impl Qp {
    fn new() -> Self {
        Self {
            zero: Triplets::default(),
            zero_b: Vec::new(),
            nonneg: Triplets::default(),
            nonneg_b: Vec::new(),
        }
    }

    /// `lo <= a u + w <= hi` (`w` the variable in column `w`, if any) as
    /// nonnegative-cone rows, or one zero-cone row when `lo == hi` and `exact`.
    fn bound(&mut self, a: &[f64], lo: f64, hi: f64, w: Option<usize>, exact: bool) {
        let w_col = w.map(|c| (c, 1.0));
        if exact && lo == hi {
            self.zero.push_row(a.iter().copied(), 1.0, w_col);
            self.zero_b.push(hi);
            return;
        }
        if hi.is_finite() {
            self.nonneg.push_row(a.iter().copied(), 1.0, w_col);
            self.nonneg_b.push(hi);
        }
        if lo.is_finite() {
            self.nonneg.push_row(a.iter().copied(), -1.0, w_col);
            self.nonneg_b.push(-lo);
        }
    }

    /// Solves with `p_diag` on the diagonal of P and linear term `q`; with
    /// `soc = Some(c)`, the variables `c..nz` are `(w, t)` and `(t, w)` is held
    /// in the second-order cone `|w| <= t`.
    fn solve(&self, p_diag: &[f64], q: &[f64], soc: Option<usize>) -> Option<(Vec<f64>, u32)> {
        let nz = p_diag.len();
        if nz == 0 {
            return Some((Vec::new(), 0));
        }
        let mut soc_rows = Triplets::default();
        if let Some(c) = soc {
            soc_rows.entries.push((0, nz - 1, -1.0));
            for (r, col) in (c..nz - 1).enumerate() {
                soc_rows.entries.push((r + 1, col, -1.0));
            }
            soc_rows.rows = nz - c;
        }
        let p = Triplets {
            entries: (0..nz).filter(|&i| p_diag[i] != 0.0).map(|i| (i, i, p_diag[i])).collect(),
            rows: nz,
        }
        .into_csc(nz);
        // Without an inequality cone clarabel stops at its initial point,
        // which ignores P; a vacuous row `0 <= 1` makes it iterate.
        let vacuous = self.nonneg.rows == 0 && soc_rows.rows == 0;
        let (m0, m1, m2) = (self.zero.rows, self.nonneg.rows + vacuous as usize, soc_rows.rows);
        let mut a = self.zero.clone();
        a.entries
            .extend(self.nonneg.entries.iter().map(|&(r, c, v)| (r + m0, c, v)));
        a.entries
            .extend(soc_rows.entries.into_iter().map(|(r, c, v)| (r + m0 + m1, c, v)));
        a.rows = m0 + m1 + m2;
        let a = a.into_csc(nz);
        let mut b = self.zero_b.clone();
        b.extend(&self.nonneg_b);
        if vacuous {
            b.push(1.0);
        }
        b.extend(std::iter::repeat_n(0.0, m2));
        let mut cones = Vec::new();
        if m0 > 0 {
            cones.push(SupportedConeT::ZeroConeT(m0));
        }
        if m1 > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(m1));
        }
        if m2 > 0 {
            cones.push(SupportedConeT::SecondOrderConeT(m2));
        }
        [false, true].into_iter().find_map(|robust| {
            let mut solver = DefaultSolver::new(&p, q, &a, &b, &cones, settings(robust)).ok()?;
            solver.solve();
            match solver.solution.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {
                    Some((solver.solution.x.clone(), solver.solution.iterations))
                }
                _ => None,
            }
        })
    }
}

/// The affine set `x = x0 + Z u` left by the rows held as equalities.
struct Affine {
    x0: DVector<f64>,
    z: DMatrix<f64>,
}

impl Affine {
    /// Null space of the stacked rows `e` (one per row), through `x0`: the
    /// trailing columns of `Q` in the column-pivoted QR `[e^T 0] P = Q R`
    /// (padded square so that `Q` is complete), rank where
    /// `|R_ii| > 1e-9 max(1, |e_i|)`.
    fn through(x0: DVector<f64>, e: &[DVector<f64>], n: usize) -> Self {
        let cols = e.len().max(n);
        let et = DMatrix::from_fn(n, cols, |r, c| if c < e.len() { e[c][r] } else { 0.0 });
        let tol = 1e-9 * e.iter().map(|v| v.norm()).fold(1.0, f64::max);
        let qr = et.col_piv_qr();
        let r = qr.r();
        let rank = (0..n.min(cols)).take_while(|&i| r[(i, i)].abs() > tol).count();
        let z = qr.q().columns(rank, n - rank).into_owned();
        Self { x0, z }
    }

    /// `a Z` and `a x0` for a row `a`.
    fn restrict(&self, a: &DVector<f64>) -> (Vec<f64>, f64) {
        ((a.transpose() * &self.z).iter().copied().collect(), a.dot(&self.x0))
    }
}

/// Solves `h` by the cascade of eq. (10), one clarabel program per level, then
/// the least-norm regularization. A failed program ends the cascade with
/// [`Status::NumericalError`] naming its level (`levels.len()` for the last).
pub fn solve(h: &Hierarchy, options: &Options) -> Result<Solution, HqpError> {
    h.validate()?;
    options.validate(h.levels.len())?;
    let n = h.n;
    let tau = options.fixed_slack_tolerance;
    let held_tol = 1e-7 * h.scale();
    let mut x = DVector::<f64>::zeros(n);
    let mut affine = Affine::through(x.clone(), &[], n);
    let mut held: Vec<DVector<f64>> = Vec::new();
    let mut fixed: Vec<Fixed> = Vec::new();
    let mut iterations = 0usize;
    let mut status = Status::Optimal;
    for (k, level) in h.levels.iter().enumerate() {
        let eta2 = options.damping_of(k).powi(2);
        if eta2 > 0.0 && k > 0 {
            // Damping is relative to the least-norm point of the levels above,
            // as in the prioritized inverses of eqs. (7)-(9).
            match least_norm(h, &fixed, &affine) {
                Some((xn, it)) => {
                    affine.x0 = xn;
                    iterations += it as usize;
                }
                None => {
                    status = Status::NumericalError { level: k };
                    break;
                }
            }
        }
        let m = level.rows();
        let r = affine.z.ncols();
        let mut qp = Qp::new();
        add_fixed(&mut qp, h, &fixed, &affine);
        for i in 0..m {
            let (a, c) = affine.restrict(&level.a.row(i).transpose());
            qp.bound(&a, level.lb[i] - c, level.ub[i] - c, Some(r + i), true);
        }
        let mut solved = None;
        if eta2 == 0.0 {
            // Variables (u, w, t): min t with |w| <= t.
            let mut q = vec![0.0; r + m + 1];
            q[r + m] = 1.0;
            solved = qp.solve(&vec![0.0; r + m + 1], &q, Some(r));
        }
        if solved.is_none() {
            // Variables (u, w): min 1/2 (|w|^2 + eta^2 |u|^2), the damping of
            // eq. (7) as |x - x_{k-1}| = |u|; also the fallback when the cone
            // program fails at its apex (w = 0).
            let mut p_diag = vec![eta2; r + m];
            p_diag[r..].fill(1.0);
            solved = qp.solve(&p_diag, &vec![0.0; r + m], None);
        }
        match solved {
            Some((u, it)) => {
                x = &affine.x0 + &affine.z * DVector::from_column_slice(&u[..r]);
                iterations += it as usize;
                if eta2 == 0.0 {
                    if let Some(xp) = polish(h, k, &fixed, &affine, &x, held_tol) {
                        x = xp;
                    }
                }
            }
            None => {
                status = Status::NumericalError { level: k };
                break;
            }
        }
        contain(h, &mut fixed, &x, tau);
        let ax = &level.a * &x;
        let mut w = vec![0.0; m];
        level.slack_from_product(ax.as_slice(), &mut w);
        for i in 0..m {
            if level.is_equality(i) || w[i].abs() > held_tol {
                held.push(level.a.row(i).transpose());
            } else {
                let delta = tau * (1.0 + ax[i].abs());
                fixed.push(Fixed {
                    level: k,
                    row: i,
                    lo: level.lb[i] - w[i] - delta,
                    hi: level.ub[i] - w[i] + delta,
                });
            }
        }
        affine = Affine::through(x.clone(), &held, n);
    }
    if status == Status::Optimal {
        match least_norm(h, &fixed, &affine) {
            Some((xn, it)) => {
                x = xn;
                iterations += it as usize;
            }
            None => {
                status = Status::NumericalError {
                    level: h.levels.len(),
                }
            }
        }
    }
    let slacks = h.slacks(&x);
    let active_set = detect_active_set(h, &x, 1e-7 * h.scale());
    Ok(Solution {
        x,
        slacks,
        active_set,
        iterations,
        status,
    })
}

/// Polishes the interior-point solution `x` of the undamped level `k`: the
/// exact least-squares step, in the affine set, on the rows the level holds
/// (equalities and rows with a slack), with the rows found tight (fixed rows of
/// the levels above and zero-slack rows of level k at a bound) kept where they
/// are. An interior point leaves `|w_k|` accurate to its tolerance, hence `x`
/// only to about its square root along the flat directions of the norm, and
/// the next level would be held at that `x`. A row the step would push out of
/// its bounds is kept where it is too and the step recomputed (a few rounds);
/// the step is taken only when it keeps every row within its bounds and does
/// not increase `|w_k|`.
fn polish(h: &Hierarchy, k: usize, fixed: &[Fixed], affine: &Affine, x: &DVector<f64>, held_tol: f64) -> Option<DVector<f64>> {
    let level = &h.levels[k];
    let (m, r) = (level.rows(), affine.z.ncols());
    if r == 0 {
        return None;
    }
    let ax = &level.a * x;
    let mut w = vec![0.0; m];
    level.slack_from_product(ax.as_slice(), &mut w);
    let is_held = |i: usize| level.is_equality(i) || w[i].abs() > held_tol;
    let tight = |v: f64, lo: f64, hi: f64| {
        let t = 1e-7 * (1.0 + v.abs());
        (lo.is_finite() && v - lo <= t) || (hi.is_finite() && hi - v <= t)
    };
    let restrict = |a: DVector<f64>| DVector::from_vec(affine.restrict(&a).0);
    // Held rows (in the affine coordinates) and what they miss by: `w_i`.
    let held: Vec<usize> = (0..m).filter(|&i| is_held(i)).collect();
    if held.is_empty() {
        return None;
    }
    let mut ez = DMatrix::zeros(held.len(), r);
    for (a, &i) in held.iter().enumerate() {
        ez.row_mut(a).copy_from(&restrict(level.a.row(i).transpose()).transpose());
    }
    let miss = DVector::from_iterator(held.len(), held.iter().map(|&i| w[i]));
    // Rows kept where they are: of level k (`Ok`) or fixed above (`Err`).
    let mut keep: Vec<Result<usize, usize>> = (0..m)
        .filter(|&i| !is_held(i) && tight(ax[i], level.lb[i], level.ub[i]))
        .map(Ok)
        .collect();
    for (j, f) in fixed.iter().enumerate() {
        if tight(h.levels[f.level].a.row(f.row).transpose().dot(x), f.lo, f.hi) {
            keep.push(Err(j));
        }
    }
    let row_of = |e: Result<usize, usize>| match e {
        Ok(i) => level.a.row(i).transpose(),
        Err(j) => h.levels[fixed[j].level].a.row(fixed[j].row).transpose(),
    };
    let norm = |w: &[f64]| w.iter().map(|v| v * v).sum::<f64>().sqrt();
    for _ in 0..8 {
        let hold: Vec<DVector<f64>> = keep.iter().map(|&e| restrict(row_of(e))).collect();
        let free = Affine::through(DVector::zeros(r), &hold, r).z;
        if free.ncols() == 0 {
            return None;
        }
        let svd = (&ez * &free).svd(true, true);
        let eps = 1e-9 * svd.singular_values.iter().fold(1.0f64, |a, &b| a.max(b));
        let v = svd.solve(&miss, eps).ok()?;
        let xp = x + &affine.z * (&free * v);
        if !xp.iter().all(|v| v.is_finite()) {
            return None;
        }
        // Rows the step pushes out of their bounds are kept where they are next.
        let before = keep.len();
        for (j, f) in fixed.iter().enumerate() {
            let v = h.levels[f.level].a.row(f.row).transpose().dot(&xp);
            if (v < f.lo || v > f.hi) && !keep.contains(&Err(j)) {
                keep.push(Err(j));
            }
        }
        let axp = &level.a * &xp;
        let mut wp = vec![0.0; m];
        level.slack_from_product(axp.as_slice(), &mut wp);
        for i in 0..m {
            if !is_held(i) && wp[i].abs() > 1e-10 * (1.0 + axp[i].abs()) && !keep.contains(&Ok(i)) {
                keep.push(Ok(i));
            }
        }
        if keep.len() == before {
            return (norm(&wp) <= norm(&w)).then_some(xp);
        }
    }
    None
}

/// The least-norm point of the levels solved so far: `min |x0 + Z u|^2 =
/// |u|^2 + 2 (Z^T x0) u + const` under the fixed rows.
fn least_norm(h: &Hierarchy, fixed: &[Fixed], affine: &Affine) -> Option<(DVector<f64>, u32)> {
    let mut qp = Qp::new();
    add_fixed(&mut qp, h, fixed, affine);
    let q: Vec<f64> = (affine.z.transpose() * &affine.x0).iter().copied().collect();
    let (u, it) = qp.solve(&vec![1.0; affine.z.ncols()], &q, None)?;
    Some((&affine.x0 + &affine.z * DVector::from_column_slice(&u), it))
}

/// Widens the fixed rows that `x` misses (by interior-point round-off) until
/// they contain it with margin `tau (1 + |a_i x|)`.
fn contain(h: &Hierarchy, fixed: &mut [Fixed], x: &DVector<f64>, tau: f64) {
    for f in fixed {
        let v = h.levels[f.level].a.row(f.row).transpose().dot(x);
        let delta = tau * (1.0 + v.abs());
        f.lo = f.lo.min(v - delta);
        f.hi = f.hi.max(v + delta);
    }
}

fn add_fixed(qp: &mut Qp, h: &Hierarchy, fixed: &[Fixed], affine: &Affine) {
    for f in fixed {
        let (a, c) = affine.restrict(&h.levels[f.level].a.row(f.row).transpose());
        qp.bound(&a, f.lo - c, f.hi - c, None, false);
    }
}

/// The rows at or beyond a bound (within `tol`) at `x`: the active set a
/// solution of the cascade implies.
pub fn detect_active_set(h: &Hierarchy, x: &DVector<f64>, tol: f64) -> ActiveSet {
    ActiveSet {
        levels: h
            .levels
            .iter()
            .map(|l| {
                let ax = &l.a * x;
                (0..l.rows())
                    .map(|i| {
                        if l.is_equality(i) {
                            Activity::Equal
                        } else if ax[i] <= l.lb[i] + tol {
                            Activity::Lower
                        } else if ax[i] >= l.ub[i] - tol {
                            Activity::Upper
                        } else {
                            Activity::Inactive
                        }
                    })
                    .collect()
            })
            .collect(),
    }
}
