//! The eHQP solve on the factorization ([`Hcod::solve`]: eq. (9) of Saab et
//! al., damped as in eq. (7)) and the Lagrange multipliers of the levels
//! above a level ([`Hcod::multipliers`]).

use super::kernels::{dot, reflect};
use super::Hcod;

impl Hcod {
    /// Entry `(i, j)`, `i < j`, of `R_k` (leading dimension `ma`).
    #[inline(always)]
    pub(super) fn r_upper(qr: &[f64], ma: usize, i: usize, j: usize) -> f64 {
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
            } else if self.tri[k] {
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
        // x = Y y: the rotations of the updates, then the reflections (only
        // those of the first `upto` levels act on y when there are no updates).
        let reflections = if self.updates == 0 { self.col0[upto] } else { self.nref };
        self.rotate_back(x);
        for t in (0..reflections).rev() {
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
            let reflections = if self.updates == 0 { c0k } else { self.nref };
            Self::apply_reflections(self.hv.as_slice(), &self.hbeta, &self.hpair, n, reflections, &mut self.g);
            Self::rotate_forward(&self.givens, &mut self.g);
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
            if self.tri[i] {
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
