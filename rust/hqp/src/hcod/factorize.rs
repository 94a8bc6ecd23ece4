//! [`Hcod::factorize_from`]: the level-by-level factorization of the active
//! rows, keeping the factors of the levels above the first changed one.

use super::kernels::{dot, householder, reflect, reflect2, reflect2_aligned, reflect2_aligned_two};
use super::Hcod;
use crate::problem::Hierarchy;
use crate::solution::Activity;

impl Hcod {
    /// Loads the active rows of levels `from..` (`state[g] != Inactive`,
    /// `offset[k]` = global index of level k's first row) and factorizes them,
    /// keeping the factorization of the levels above `from` as it is.
    ///
    /// The HCOD is computed level by level (Escande et al. 2014,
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
    pub(super) fn apply_reflections(hv: &[f64], hbeta: &[f64], hpair: &[f64], n: usize, t: usize, x: &mut [f64]) {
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
    pub(super) fn gather(w: &mut [f64], n: usize, level: &crate::problem::Level, i: usize, j: usize) -> usize {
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
        // After updates, the factors above `from` are no longer those of the
        // reflections alone: a full factorization.
        let from = if self.factorized && self.updates == 0 { from.min(p) } else { 0 };
        self.factorized = true;
        self.updates = 0;
        self.givens.clear();
        let tol2 = rank_tol * rank_tol;
        self.tol2 = tol2;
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
                self.tri[k] = false;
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
        self.nref = t;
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
        let (ma, r) = (self.start[k + 1] - self.start[k], self.rank[k]);
        self.tri[k] = ma == r;
        if ma != r && r != 0 {
            self.level_qr(k);
        }
    }

    /// Householder QR of `M_k` into the level's scratch (see [`Hcod::qr`]),
    /// also for a block an update left non-triangular.
    pub(super) fn level_qr(&mut self, k: usize) {
        let n = self.n;
        let (s, e) = (self.start[k], self.start[k + 1]);
        let (ma, r, c0) = (e - s, self.rank[k], self.col0[k]);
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
}
