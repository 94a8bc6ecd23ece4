//! Hierarchical complete orthogonal decomposition of the active rows, in the
//! manner of Escande, Mansard & Wieber (IJRR 2014), and the equality-only HQP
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

use nalgebra::DMatrix;

use crate::problem::Hierarchy;
use crate::solution::Activity;

/// `x -> x - beta v (v^T x)`.
#[inline(always)]
fn reflect(beta: f64, v: &[f64], x: &mut [f64]) {
    let s = beta * dot(v, x);
    if s != 0.0 {
        for (xi, vi) in x.iter_mut().zip(v) {
            *xi -= s * vi;
        }
    }
}

/// Two reflections in one pass, `x -> H2 H1 x`: `H1 = I - b1 v1 v1^T` on all of
/// `x`, `H2 = I - b2 v2 v2^T` on `x[1..]`, with `v21 = v2 . v1[1..]`.
#[inline(always)]
fn reflect2(b1: f64, v1: &[f64], b2: f64, v2: &[f64], v21: f64, x: &mut [f64]) {
    let (x0, xr) = x.split_first_mut().expect("x has the length of v1");
    let (d1, d2) = dot2(&v1[1..], v2, xr);
    let s1 = b1 * (v1[0] * *x0 + d1);
    let s2 = b2 * (d2 - s1 * v21);
    *x0 -= s1 * v1[0];
    for ((xi, a), b) in xr.iter_mut().zip(&v1[1..]).zip(v2) {
        *xi -= s1 * a + s2 * b;
    }
}

/// `x -> H2 H1 x` for two reflections stored at full length from a common
/// start `q0`: `v1`, `v2` and `x` have one length, a vector's entries before
/// its own start being zero, and `v12 = v1 . v2`. With `q0` a multiple of
/// four, the vector loops have no remainder when `n` is one too.
#[inline(always)]
fn reflect2_aligned(b1: f64, v1: &[f64], b2: f64, v2: &[f64], v12: f64, x: &mut [f64]) {
    let (d1, d2) = dot2(v1, v2, x);
    let s1 = b1 * d1;
    let s2 = b2 * (d2 - s1 * v12);
    for ((xi, a), b) in x.iter_mut().zip(v1).zip(v2) {
        *xi -= s1 * a + s2 * b;
    }
}

/// [`reflect2_aligned`] on two columns `x` and `y`: four independent dot
/// products, and an update that loads each reflection vector once for both.
#[inline(always)]
fn reflect2_aligned_two(b1: f64, v1: &[f64], b2: f64, v2: &[f64], v12: f64, x: &mut [f64], y: &mut [f64]) {
    let ((dx1, dx2), (dy1, dy2)) = (dot2(v1, v2, x), dot2(v1, v2, y));
    let (s1x, s1y) = (b1 * dx1, b1 * dy1);
    let (s2x, s2y) = (b2 * (dx2 - s1x * v12), b2 * (dy2 - s1y * v12));
    for (((xi, yi), a), b) in x.iter_mut().zip(y.iter_mut()).zip(v1).zip(v2) {
        *xi -= s1x * a + s2x * b;
        *yi -= s1y * a + s2y * b;
    }
}

/// `(a . x, b . x)` in one pass, over independent vector sums.
#[inline(always)]
fn dot2(a: &[f64], b: &[f64], x: &[f64]) -> (f64, f64) {
    let n = x.len().min(a.len()).min(b.len());
    let (a, b, x) = (&a[..n], &b[..n], &x[..n]);
    let (mut p, mut q) = ([0.0; 8], [0.0; 8]);
    let (ca, cb, cx) = (a.chunks_exact(8), b.chunks_exact(8), x.chunks_exact(8));
    let (ra, rb, rx) = (ca.remainder(), cb.remainder(), cx.remainder());
    for ((u, v), y) in ca.zip(cb).zip(cx) {
        for k in 0..8 {
            p[k] += u[k] * y[k];
            q[k] += v[k] * y[k];
        }
    }
    let (ca, cb, cx) = (ra.chunks_exact(4), rb.chunks_exact(4), rx.chunks_exact(4));
    let (ra, rb, rx) = (ca.remainder(), cb.remainder(), cx.remainder());
    for ((u, v), y) in ca.zip(cb).zip(cx) {
        for k in 0..4 {
            p[k] += u[k] * y[k];
            q[k] += v[k] * y[k];
        }
    }
    let (mut tp, mut tq) = (0.0, 0.0);
    for ((u, v), y) in ra.iter().zip(rb).zip(rx) {
        tp += u * y;
        tq += v * y;
    }
    (sum8(&p) + tp, sum8(&q) + tq)
}

/// Pairwise sum of eight partial sums.
#[inline(always)]
fn sum8(a: &[f64; 8]) -> f64 {
    ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]))
}

/// Dot product with sixteen accumulators (four independent vector sums), so
/// that the sum vectorizes and is not bound by the latency of the additions.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 16];
    let (ca, cb) = (a.chunks_exact(16), b.chunks_exact(16));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..16 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = [0.0; 4];
    let (ta, tb) = (ra.chunks_exact(4), rb.chunks_exact(4));
    let rest: f64 = ta.remainder().iter().zip(tb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ta.zip(tb) {
        for k in 0..4 {
            tail[k] += x[k] * y[k];
        }
    }
    let sum4 = |a: &[f64]| (a[0] + a[1]) + (a[2] + a[3]);
    ((sum4(&acc[0..4]) + sum4(&acc[4..8])) + (sum4(&acc[8..12]) + sum4(&acc[12..16]))) + (sum4(&tail) + rest)
}

/// Turns `x` into the Householder vector `v` (in place) of the reflection
/// `I - beta v v^T` that maps `x` onto `alpha e_1`; returns `(beta, alpha)`.
#[inline]
fn householder(x: &mut [f64]) -> (f64, f64) {
    let norm = dot(x, x).sqrt();
    if norm == 0.0 {
        return (0.0, 0.0);
    }
    let alpha = if x[0] > 0.0 { -norm } else { norm };
    x[0] -= alpha;
    let vv = dot(x, x);
    (if vv > 0.0 { 2.0 / vv } else { 0.0 }, alpha)
}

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

    /// Loads the active rows of levels `from..` (`state[g] != Inactive`,
    /// `offset[k]` = global index of level k's first row) and factorizes them,
    /// keeping the factorization of the levels above `from` as it is.
    ///
    /// The HCOD is computed level by level (Escande et al., IJRR 2014,
    /// Sec. 3): the factors of levels `0..k` depend only on their own rows,
    /// so an active-set change in level `k` leaves them valid and only levels
    /// `k..` are refactorized. The columns of level `k` are then taken from the
    /// snapshot made when the level was last entered (its rows transformed by
    /// the reflections of the levels above, which have not changed); a row new
    /// to the level is transformed afresh. `from = 0` is a full factorization
    /// of `h` (required whenever `h` changed).
    ///
    /// Factorization, level by level: a row whose part outside the span of the
    /// rows pivoted before it is below `rank_tol` times the largest norm of
    /// the rows of its level and the levels above is dependent and moves to the
    /// end of its level. A level whose rows all lie in the span of the rows
    /// pivoted above it, known from the sparsity alone, gets no direction and
    /// is not transformed: its rows are kept untransformed ([`Hcod::raw`]),
    /// their residuals and multipliers are computed from `x` and `Y^T`. That
    /// is the case once the rank is `n`, and whenever the level's rows are
    /// supported on the first `e` columns and `e` pivoted rows above are too
    /// (independent, they span every such row): the final damping (40) of a
    /// controller whose tasks already fix every acceleration, the
    /// accelerations being the first columns. Runs the AVX2/FMA build of the
    /// kernels when the processor has them.
    pub fn factorize_from(&mut self, h: &Hierarchy, offset: &[usize], state: &[Activity], from: usize, rank_tol: f64) {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is set only when AVX2 and FMA were detected.
            return unsafe { self.factorize_avx2(h, offset, state, from, rank_tol) };
        }
        self.factorize_impl(h, offset, state, from, rank_tol)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn factorize_avx2(&mut self, h: &Hierarchy, offset: &[usize], state: &[Activity], from: usize, rank_tol: f64) {
        self.factorize_impl(h, offset, state, from, rank_tol)
    }

    fn swap_columns(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        self.w.swap_columns(a, b);
        self.row.swap(a, b);
        self.target.swap(a, b);
        self.sqnorm.swap(a, b);
    }

    /// Applies the reflections `0..t` of `Y^T` to the full-length column `x`,
    /// two at a time.
    #[inline(always)]
    fn apply_reflections(hv: &[f64], hbeta: &[f64], hpair: &[f64], n: usize, t: usize, x: &mut [f64]) {
        let mut q = 0;
        while q + 1 < t {
            let q0 = q & !3;
            let v1 = &hv[q * n + q0..(q + 1) * n];
            let v2 = &hv[(q + 1) * n + q0..(q + 2) * n];
            reflect2_aligned(hbeta[q], v1, hbeta[q + 1], v2, hpair[q], &mut x[q0..]);
            q += 2;
        }
        if q < t {
            reflect(hbeta[q], &hv[q * n + q..(q + 1) * n], &mut x[q..]);
        }
    }

    /// [`Hcod::apply_reflections`] on two columns at once.
    #[inline(always)]
    fn apply_reflections_two(hv: &[f64], hbeta: &[f64], hpair: &[f64], n: usize, t: usize, x: &mut [f64], y: &mut [f64]) {
        let mut q = 0;
        while q + 1 < t {
            let q0 = q & !3;
            let v1 = &hv[q * n + q0..(q + 1) * n];
            let v2 = &hv[(q + 1) * n + q0..(q + 2) * n];
            reflect2_aligned_two(hbeta[q], v1, hbeta[q + 1], v2, hpair[q], &mut x[q0..], &mut y[q0..]);
            q += 2;
        }
        if q < t {
            let v = &hv[q * n + q..(q + 1) * n];
            reflect(hbeta[q], v, &mut x[q..]);
            reflect(hbeta[q], v, &mut y[q..]);
        }
    }

    /// Gathers row `i` of `level` (A column-major) into column `j` of `w`;
    /// returns the row's extent (one past its last nonzero column).
    #[inline(always)]
    fn gather(w: &mut [f64], n: usize, level: &crate::problem::Level, i: usize, j: usize) -> usize {
        let m = level.rows();
        let a = level.a.as_slice();
        let col = &mut w[j * n..(j + 1) * n];
        for (c, wc) in col.iter_mut().enumerate() {
            *wc = a[c * m + i];
        }
        col.iter().rposition(|v| *v != 0.0).map_or(0, |c| c + 1)
    }

    #[inline(always)]
    fn factorize_impl(&mut self, h: &Hierarchy, offset: &[usize], state: &[Activity], from: usize, rank_tol: f64) {
        let n = self.n;
        let p = self.levels();
        let from = if self.factorized { from.min(p) } else { 0 };
        self.factorized = true;
        let tol2 = rank_tol * rank_tol;
        self.row.truncate(self.start[from]);
        self.target.truncate(self.start[from]);
        let mut t = self.col0[from];
        // Squared norm of the largest row of the levels so far: the rank test
        // is relative to it, as the reference cascade's, not to the row's own
        // norm. A row whose new direction is tiny next to the rows above (say a
        // posture row almost in the span of the contact constraints near a
        // kinematic singularity) would otherwise get a pivot of round-off size
        // and an enormous, meaningless step along it.
        let mut big = self.big[from];
        // hpair is valid below `pairs` (the pair straddling `from` is new).
        let mut pairs = t.saturating_sub(1);
        for k in from..p {
            let level = &h.levels[k];
            let s = self.row.len();
            self.start[k] = s;
            self.col0[k] = t;
            self.big[k] = big;
            for i in 0..level.rows() {
                let g = offset[k] + i;
                let b = match state[g] {
                    Activity::Inactive => continue,
                    Activity::Lower | Activity::Equal => level.lb[i],
                    Activity::Upper => level.ub[i],
                };
                self.row.push(g);
                self.target.push(b);
            }
            let e = self.row.len();
            self.start[k + 1] = e;
            if k != from {
                self.update_pairs(pairs, t);
                pairs = t.saturating_sub(1);
            }
            let mut extent = 0;
            for j in s..e {
                let g = self.row[j];
                self.extent[g] = Self::gather(self.w.as_mut_slice(), n, level, g - offset[k], j);
                extent = extent.max(self.extent[g]);
                let col = &self.w.as_slice()[j * n..(j + 1) * n];
                self.sqnorm[j] = dot(col, col);
            }
            big = self.sqnorm[s..e].iter().fold(big, |a, &b| a.max(b));
            self.raw[k] = t == n || self.pivot_extent[..t].iter().filter(|&&x| x <= extent).count() >= extent;
            if self.raw[k] {
                // No direction of its own: the rows stay as they are.
                self.rank[k] = 0;
                self.entry_end[k] = s;
                continue;
            }
            // The level's columns at entry: from the snapshot when the
            // reflections above are those it was taken with, else afresh.
            // The others are transformed two at a time.
            let reuse = k == from && k > 0;
            let (old_s, old_e) = (s, self.entry_end[k]);
            let mut pending = None;
            for j in s..e {
                let g = self.row[j];
                let q = self.pos[g];
                let w = self.w.as_mut_slice();
                if reuse && (old_s..old_e).contains(&q) && self.entry_row[q] == g {
                    w[j * n..(j + 1) * n].copy_from_slice(&self.entry.as_slice()[q * n..(q + 1) * n]);
                } else if let Some(i) = pending.take() {
                    let (head, tail) = w.split_at_mut(j * n);
                    Self::apply_reflections_two(self.hv.as_slice(), &self.hbeta, &self.hpair, n, t, &mut head[i * n..(i + 1) * n], &mut tail[..n]);
                } else {
                    pending = Some(j);
                }
            }
            if let Some(i) = pending {
                Self::apply_reflections(self.hv.as_slice(), &self.hbeta, &self.hpair, n, t, &mut self.w.as_mut_slice()[i * n..(i + 1) * n]);
            }
            self.entry.as_mut_slice()[s * n..e * n].copy_from_slice(&self.w.as_slice()[s * n..e * n]);
            for j in s..e {
                self.entry_row[j] = self.row[j];
                self.pos[self.row[j]] = j;
            }
            self.entry_end[k] = e;
            let dep = tol2 * big;
            // Columns piv..end are still to be pivoted; end..e are dependent.
            let mut piv = s;
            let mut end = e;
            while piv < end {
                let col = &mut self.w.as_mut_slice()[piv * n + t..(piv + 1) * n];
                if t == n || dot(col, col) <= dep {
                    // Dependent on the rows pivoted so far: its part outside their
                    // span is round-off, set to zero.
                    col.fill(0.0);
                    end -= 1;
                    self.swap_columns(piv, end);
                    continue;
                }
                let w = self.w.as_mut_slice();
                let (head, tail) = w.split_at_mut((piv + 1) * n);
                let pcol = &mut head[piv * n + t..];
                let (hv_t, hv_next) = self.hv.as_mut_slice().split_at_mut((t + 1) * n);
                let v = &mut hv_t[t * n + t..];
                v.copy_from_slice(pcol);
                let (beta, alpha) = householder(v);
                self.hbeta[t] = beta;
                self.pivot_extent[t] = self.extent[self.row[piv]];
                pcol[0] = alpha;
                pcol[1..].fill(0.0);
                // Only the undecided columns of this level: the levels below
                // are transformed when they are entered.
                let rest = end - piv - 1;
                if rest > 0 && t + 1 < n {
                    // Pair H_t with the reflection of the next column, when that
                    // one is independent, and apply both in one pass.
                    let (next, others) = tail.split_at_mut(n);
                    reflect(beta, v, &mut next[t..]);
                    if dot(&next[t + 1..], &next[t + 1..]) > dep {
                        let v2 = &mut hv_next[t + 1..n];
                        v2.copy_from_slice(&next[t + 1..]);
                        let (beta2, alpha2) = householder(v2);
                        self.hbeta[t + 1] = beta2;
                        self.pivot_extent[t + 1] = self.extent[self.row[piv + 1]];
                        next[t + 1] = alpha2;
                        next[t + 2..].fill(0.0);
                        let v21 = dot(v2, &v[1..]);
                        for col in others.chunks_exact_mut(n).take(rest - 1) {
                            reflect2(beta, v, beta2, v2, v21, &mut col[t..]);
                        }
                        t += 2;
                        piv += 2;
                        continue;
                    }
                    for col in others.chunks_exact_mut(n).take(rest - 1) {
                        reflect(beta, v, &mut col[t..]);
                    }
                } else {
                    for col in tail.chunks_exact_mut(n).take(rest) {
                        reflect(beta, v, &mut col[t..]);
                    }
                }
                t += 1;
                piv += 1;
            }
            self.rank[k] = piv - s;
            self.factorize_level(k);
        }
        self.col0[p] = t;
        self.update_pairs(pairs, t);
    }

    /// `hpair[q] = v_{q+1} . v_q[1..]` for the consecutive reflections
    /// `q, q + 1 < t`, from `q = from` on.
    fn update_pairs(&mut self, from: usize, t: usize) {
        let n = self.n;
        for q in from..t.saturating_sub(1) {
            let v1 = &self.hv.as_slice()[q * n + q + 1..(q + 1) * n];
            let v2 = &self.hv.as_slice()[(q + 1) * n + q + 1..(q + 2) * n];
            self.hpair[q] = dot(v2, v1);
        }
    }

    /// Householder QR of `M_k` into the level's scratch, when the level has
    /// dependent rows; otherwise `M_k` is square lower-triangular (its rows in
    /// pivot order) and is used as it is.
    #[inline(always)]
    fn factorize_level(&mut self, k: usize) {
        let n = self.n;
        let (s, e) = (self.start[k], self.start[k + 1]);
        let (ma, r, c0) = (e - s, self.rank[k], self.col0[k]);
        if ma == r || r == 0 {
            return;
        }
        let qr = &mut self.qr[k][..ma * r];
        let w = self.w.as_slice();
        for c in 0..r {
            for i in 0..ma {
                qr[c * ma + i] = w[(s + i) * n + c0 + c];
            }
        }
        for c in 0..r {
            let (head, tail) = qr.split_at_mut((c + 1) * ma);
            let v = &mut head[c * ma + c..];
            let (beta, alpha) = householder(v);
            self.qbeta[k][c] = beta;
            self.rdiag[k][c] = alpha;
            for col in tail.chunks_exact_mut(ma) {
                reflect(beta, v, &mut col[c..]);
            }
        }
    }

    /// Entry `(i, j)`, `i < j`, of `R_k` (leading dimension `ma`).
    #[inline(always)]
    fn r_upper(qr: &[f64], ma: usize, i: usize, j: usize) -> f64 {
        qr[j * ma + i]
    }

    /// Solves the eHQP of the loaded active rows: level after level, the
    /// least-squares step of eq. (9), damped as in eq. (7) when `damping(k) > 0`;
    /// writes the least-norm `x`. Fails with the level whose solve is not finite.
    pub fn solve(&mut self, damping: impl Fn(usize) -> f64, x: &mut [f64]) -> Result<(), usize> {
        self.solve_levels(damping, self.levels(), x)
    }

    /// [`Hcod::solve`] of the hierarchy truncated to its first `upto` levels:
    /// the factorization being in level order, the coordinates of those levels
    /// do not depend on the rows below.
    pub fn solve_levels(&mut self, damping: impl Fn(usize) -> f64, upto: usize, x: &mut [f64]) -> Result<(), usize> {
        let n = self.n;
        self.y.fill(0.0);
        for k in 0..upto {
            if self.raw[k] {
                continue;
            }
            let (s, e) = (self.start[k], self.start[k + 1]);
            let (ma, r, c0) = (e - s, self.rank[k], self.col0[k]);
            let w = self.w.as_slice();
            // M_k[i][c] = w[(s + i) n + c0 + c].
            let m = |i: usize, c: usize| w[(s + i) * n + c0 + c];
            for i in 0..ma {
                let col = &w[(s + i) * n..(s + i) * n + c0];
                self.c[i] = self.target[s + i] - dot(col, &self.y[..c0]);
            }
            let c = &mut self.c[..ma];
            let yk = &mut self.y[c0..c0 + r];
            let eta = damping(k);
            if eta > 0.0 {
                // (M^T M + eta^2 I) y = M^T c, by Cholesky (row-major lower L).
                let l = &mut self.chol[..r * r];
                for a in 0..r {
                    for b in 0..=a {
                        let mut sum = if a == b { eta * eta } else { 0.0 };
                        for i in 0..ma {
                            sum += m(i, a) * m(i, b);
                        }
                        l[a * r + b] = sum;
                    }
                    yk[a] = (0..ma).map(|i| m(i, a) * c[i]).sum();
                }
                for j in 0..r {
                    let d = (l[j * r + j] - dot(&l[j * r..j * r + j], &l[j * r..j * r + j])).sqrt();
                    l[j * r + j] = d;
                    for i in j + 1..r {
                        let v = l[i * r + j] - dot(&l[i * r..i * r + j], &l[j * r..j * r + j]);
                        l[i * r + j] = v / d;
                    }
                }
                for i in 0..r {
                    yk[i] = (yk[i] - dot(&l[i * r..i * r + i], &yk[..i])) / l[i * r + i];
                }
                for i in (0..r).rev() {
                    let mut v = yk[i];
                    for q in i + 1..r {
                        v -= l[q * r + i] * yk[q];
                    }
                    yk[i] = v / l[i * r + i];
                }
            } else if ma == r {
                // M_k is lower-triangular: forward substitution.
                for i in 0..r {
                    let mut v = c[i];
                    for q in 0..i {
                        v -= m(i, q) * yk[q];
                    }
                    yk[i] = v / m(i, i);
                }
            } else {
                // Least squares through M_k = U_k [R_k; 0].
                let qr = &self.qr[k][..ma * r];
                for cc in 0..r {
                    reflect(self.qbeta[k][cc], &qr[cc * ma + cc..(cc + 1) * ma], &mut c[cc..]);
                }
                let rd = &self.rdiag[k];
                for i in (0..r).rev() {
                    let mut v = c[i];
                    for j in i + 1..r {
                        v -= Self::r_upper(qr, ma, i, j) * yk[j];
                    }
                    yk[i] = v / rd[i];
                }
            }
            if yk.iter().any(|v| !v.is_finite()) {
                return Err(k);
            }
            for i in 0..ma {
                let col = &w[(s + i) * n..(s + i) * n + c0 + r];
                self.rho[s + i] = dot(col, &self.y[..c0 + r]) - self.target[s + i];
            }
        }
        x.copy_from_slice(&self.y);
        for t in (0..self.col0[upto]).rev() {
            reflect(self.hbeta[t], &self.hv.as_slice()[t * n + t..(t + 1) * n], &mut x[t..]);
        }
        // The levels without a direction of their own (untransformed rows):
        // in the span of the rows above, their residuals `a_j x - b_j` do not
        // depend on the coordinates below them.
        let w = self.w.as_slice();
        for k in (0..upto).filter(|&k| self.raw[k]) {
            for j in self.start[k]..self.start[k + 1] {
                self.rho[j] = dot(&w[j * n..(j + 1) * n], x) - self.target[j];
            }
        }
        Ok(())
    }

    /// Lagrange multipliers, in [`Hcod::lambda`], of the active rows of the
    /// levels above `k` for the problem of level `k` (for `k == levels()`, the
    /// final least-norm regularization `min |x|^2`). Stationarity
    /// `A_k^T rho_k + sum_{i<k} A_i^T lambda_i = 0` is solved by
    /// back-substitution through the blocks `M_i`, with the least-norm
    /// `lambda_i` when level i has dependent rows.
    pub fn multipliers(&mut self, k: usize) {
        let n = self.n;
        let w = self.w.as_slice();
        let c0k = self.col0[k];
        if k < self.levels() && self.raw[k] {
            // Untransformed rows: g = Y^T (A_k^T rho_k), all n coordinates.
            self.g.fill(0.0);
            for j in self.start[k]..self.start[k + 1] {
                let rj = self.rho[j];
                for (gt, wt) in self.g.iter_mut().zip(&w[j * n..(j + 1) * n]) {
                    *gt += wt * rj;
                }
            }
            Self::apply_reflections(self.hv.as_slice(), &self.hbeta, &self.hpair, n, c0k, &mut self.g);
        } else if k < self.levels() {
            self.g[..c0k].fill(0.0);
            for j in self.start[k]..self.start[k + 1] {
                let col = &w[j * n..j * n + c0k];
                let rj = self.rho[j];
                for (gt, wt) in self.g[..c0k].iter_mut().zip(col) {
                    *gt += wt * rj;
                }
            }
        } else {
            self.g[..c0k].copy_from_slice(&self.y[..c0k]);
        }
        for i in (0..k).rev() {
            let (s, e) = (self.start[i], self.start[i + 1]);
            let (ma, r, c0) = (e - s, self.rank[i], self.col0[i]);
            let lam = &mut self.lambda[s..e];
            if self.raw[i] {
                // No direction of its own: the least-norm multipliers are zero.
                lam.fill(0.0);
                continue;
            }
            if ma == r {
                // L^T lambda = -g_i, L = M_i lower-triangular: back substitution.
                let m = |a: usize, c: usize| w[(s + a) * n + c0 + c];
                for q in (0..r).rev() {
                    let mut v = -self.g[c0 + q];
                    for a in q + 1..r {
                        v -= m(a, q) * lam[a];
                    }
                    lam[q] = v / m(q, q);
                }
            } else {
                // R^T u = -g_i, then lambda = U [u; 0].
                let qr = &self.qr[i][..ma * r];
                let rd = &self.rdiag[i];
                for q in 0..r {
                    let mut v = -self.g[c0 + q];
                    for j in 0..q {
                        v -= Self::r_upper(qr, ma, j, q) * lam[j];
                    }
                    lam[q] = v / rd[q];
                }
                lam[r..].fill(0.0);
                for cc in (0..r).rev() {
                    reflect(self.qbeta[i][cc], &qr[cc * ma + cc..(cc + 1) * ma], &mut lam[cc..]);
                }
            }
            for (jj, &lj) in lam.iter().enumerate() {
                let col = &w[(s + jj) * n..(s + jj) * n + c0];
                for (gt, wt) in self.g[..c0].iter_mut().zip(col) {
                    *gt += wt * lj;
                }
            }
        }
    }
}
