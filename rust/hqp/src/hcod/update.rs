//! Active-set changes by updates of the HCOD (Escande, Mansard & Wieber 2014,
//! Sec. 4): adding or removing one active row costs `O(n^2)` (the row's
//! transformation, `O(n)` Givens rotations applied to the `O(m)` loaded rows,
//! and the small QR of the levels whose block changed) instead of the
//! refactorization of the levels below it.
//!
//! `Y` becomes the Householder product of the last factorization followed by
//! the Givens rotations of the updates, `Y = H_0 ... H_{t-1} G_1 ... G_s`. The
//! invariant of the factorization is kept: the rows of level k are supported
//! on the coordinates `0..col0[k] + rank[k]`, and their block `M_k` on
//! `col0[k]..col0[k] + rank[k]` has full column rank (after an update it is no
//! longer triangular, and the level is solved through its QR).
//!
//! * Adding row `a` at level k (Sec. 4.1): with `u = Y^T a` and `c` the end of
//!   level k's coordinates, `u` is dependent when `|u[c..]|` is below the rank
//!   tolerance; else let `e` end its significant part. Rotations of the pairs
//!   `(i, i + 1)`, `i = e - 2 .. c`, fold `u[c..e]` into `u[c]`: level k gains
//!   coordinate `c`, the levels whose blocks lay in `c..e` shift by one, and the
//!   level holding coordinate `e - 1` (`a` is in its span) loses one (or the
//!   free space does, when `e` is past every level).
//! * Removing row `i` of level k (Sec. 4.2): it frees a direction when the
//!   other rows of `M_k` lose rank, along `z = R_k^{-1} Q_1^T e_i` (their null
//!   vector). Rotations bring `z` onto the last coordinate of the level, which
//!   then passes down the levels below: a level whose rows need it (their
//!   column there is outside the range of their block) takes it, the others
//!   move it past their own block the same way, the free space taking it last.
//!
//! An update that meets a case it does not cover (a level without a direction
//! of its own whose rows are stored untransformed, the rotation buffer full)
//! returns `false` and the caller refactorizes; the next factorization is a
//! full one, and it clears the rotations.

use super::kernels::{dot, reflect};
use super::Hcod;
use crate::problem::Level;

/// Updates between two factorizations, at most: a refactorization bounds the
/// growth of the round-off and of the rotation sequence.
pub(super) const MAX_UPDATES: usize = 48;

/// A rank decision is left to a refactorization unless the squared norm it
/// tests is this factor clear of the threshold, on either side: the update
/// and a fresh factorization then decide alike.
const MARGIN: f64 = 1e4;

/// The rank test `x <= dep`, when it is clear-cut: `Some(true)` negligible,
/// `Some(false)` significant, `None` too close to call.
fn negligible(x: f64, dep: f64) -> Option<bool> {
    if x * MARGIN <= dep {
        Some(true)
    } else if x > dep * MARGIN {
        Some(false)
    } else {
        None
    }
}

/// `(wG)`: the rotation `(i, c, s)` on the row vector `w` (coordinates `i`, `i + 1`).
#[inline(always)]
fn rotate_row(w: &mut [f64], (i, c, s): (usize, f64, f64)) {
    let (a, b) = (w[i], w[i + 1]);
    w[i] = c * a + s * b;
    w[i + 1] = c * b - s * a;
}

/// `(G y)`: the inverse action, for `x = Y y`.
#[inline(always)]
fn rotate_coordinates(y: &mut [f64], (i, c, s): (usize, f64, f64)) {
    let (a, b) = (y[i], y[i + 1]);
    y[i] = c * a - s * b;
    y[i + 1] = s * a + c * b;
}

/// The rotation of the pair `(i, i + 1)` that moves `(a, b)` onto `i` (`to_first`) or onto `i + 1`.
#[inline(always)]
fn givens(i: usize, a: f64, b: f64, to_first: bool) -> (usize, f64, f64) {
    let r = a.hypot(b);
    if r == 0.0 {
        (i, 1.0, 0.0)
    } else if to_first {
        (i, a / r, b / r)
    } else {
        (i, b / r, -a / r)
    }
}

impl Hcod {
    /// `w -> w G_1 ... G_s`: the rotations' part of `a^T Y`, on a row already
    /// transformed by the reflections (also `Y^T v` for a column `v`).
    pub(super) fn rotate_forward(givens: &[(usize, f64, f64)], w: &mut [f64]) {
        for &g in givens {
            rotate_row(w, g);
        }
    }

    /// `y -> G_1 ... G_s y` (the rotations' part of `x = Y y`).
    pub(super) fn rotate_back(&self, y: &mut [f64]) {
        for &g in self.givens.iter().rev() {
            rotate_coordinates(y, g);
        }
    }

    /// Applies the rotations `from..` of the buffer to the loaded columns
    /// `cols`, except those of the levels stored untransformed.
    fn rotate_columns(&mut self, from: usize, cols: std::ops::Range<usize>) {
        let n = self.n;
        let w = self.w.as_mut_slice();
        for k in (0..self.rank.len()).filter(|&k| !self.raw[k]) {
            for j in cols.start.max(self.start[k])..cols.end.min(self.start[k + 1]) {
                let col = &mut w[j * n..(j + 1) * n];
                for &g in &self.givens[from..] {
                    rotate_row(col, g);
                }
            }
        }
    }

    /// Whether `more` rotations fit, and the update budget is not spent.
    fn can_update(&self, more: usize) -> bool {
        self.factorized && self.updates < MAX_UPDATES && self.givens.len() + more <= self.givens.capacity()
    }

    /// Squared-norm scale of level k's rank test: its rows and the levels above.
    fn rank_scale(&self, k: usize) -> f64 {
        self.sqnorm[self.start[k]..self.start[k + 1]].iter().fold(self.big[k], |a, &b| a.max(b))
    }

    /// Moves the loaded columns `j..` one place on (`insert`) or back, keeping
    /// the per-column data with them, and the level starts after level k.
    fn shift_columns(&mut self, k: usize, j: usize, insert: bool) {
        let n = self.n;
        let total = self.row.len();
        let w = self.w.as_mut_slice();
        if insert {
            w.copy_within(j * n..total * n, (j + 1) * n);
            self.sqnorm.copy_within(j..total, j + 1);
        } else {
            w.copy_within((j + 1) * n..total * n, j * n);
            self.sqnorm.copy_within(j + 1..total, j);
        }
        for s in &mut self.start[k + 1..] {
            if insert {
                *s += 1;
            } else {
                *s -= 1;
            }
        }
    }

    /// Level k's block is no longer triangular: its QR, for the solve. The
    /// numerical check of an update: `false` unless every diagonal of `R_k`
    /// is clearly above the rank tolerance (the block keeps its full column rank).
    fn refresh_level(&mut self, k: usize) -> bool {
        self.tri[k] = false;
        self.level_qr(k);
        let dep = self.tol2 * self.rank_scale(k);
        self.rdiag[k][..self.rank[k]].iter().all(|d| negligible(d * d, dep) == Some(false))
    }

    /// The bound of the loaded row `g` becomes `b` (a row held at its other bound).
    pub fn set_target(&mut self, g: usize, b: f64) {
        if let Some(j) = self.row.iter().position(|&r| r == g) {
            self.target[j] = b;
        }
    }

    /// Whether the factorization was updated since it was computed.
    pub fn updated(&self) -> bool {
        self.updates > 0
    }

    /// Whether global row `g` is loaded (active).
    pub fn is_loaded(&self, g: usize) -> bool {
        self.row.contains(&g)
    }

    /// Adds row `i` of level k (global row `g`, held at `b`) to the active
    /// rows (Sec. 4.1 of Escande et al. 2014, see the module documentation).
    /// Returns `false`, the factorization left to be redone, when the update
    /// does not apply.
    pub fn add_row(&mut self, level: &Level, k: usize, i: usize, g: usize, b: f64) -> bool {
        let n = self.n;
        if (self.raw[k] && self.col0[k] < n) || !self.can_update(n) {
            return false;
        }
        if self.raw[k] {
            // Every direction is taken: the row is in the span, untransformed.
            let j = self.start[k + 1];
            self.updates += 1;
            self.shift_columns(k, j, true);
            self.row.insert(j, g);
            self.target.insert(j, b);
            Self::gather(self.w.as_mut_slice(), n, level, i, j);
            let col = &self.w.as_slice()[j * n..(j + 1) * n];
            self.sqnorm[j] = dot(col, col);
            return true;
        }
        self.updates += 1;
        let rotations = self.givens.len();
        // u = Y^T a, in the column where it will live.
        let j = self.start[k + 1];
        self.shift_columns(k, j, true);
        self.row.insert(j, g);
        self.target.insert(j, b);
        Self::gather(self.w.as_mut_slice(), n, level, i, j);
        let col = &self.w.as_slice()[j * n..(j + 1) * n];
        let sq = dot(col, col);
        self.sqnorm[j] = sq;
        for big in &mut self.big[k + 1..] {
            *big = big.max(sq);
        }
        let dep = self.tol2 * self.rank_scale(k);
        let p = self.levels();
        let c = self.col0[k] + self.rank[k];
        let col = &mut self.w.as_mut_slice()[j * n..(j + 1) * n];
        Self::apply_reflections(self.hv.as_slice(), &self.hbeta, &self.hpair, n, self.nref, col);
        Self::rotate_forward(&self.givens, col);
        // e: the significant part of u ends there.
        let mut e = n;
        let mut tail = 0.0;
        while e > c && tail + col[e - 1] * col[e - 1] <= dep {
            tail += col[e - 1] * col[e - 1];
            e -= 1;
        }
        let next = if e > c { tail + col[e - 1] * col[e - 1] } else { f64::INFINITY };
        if negligible(tail, dep) != Some(true) || negligible(next, dep).is_none() {
            return false;
        }
        col[e..].fill(0.0);
        if e == c {
            // In the span of the rows pivoted so far: a dependent row of level k.
            return self.refresh_level(k);
        }
        for q in (c..e - 1).rev() {
            let r = givens(q, col[q], col[q + 1], true);
            rotate_row(col, r);
            col[q + 1] = 0.0;
            self.givens.push(r);
        }
        let total = self.row.len();
        self.rotate_columns(rotations, self.start[k + 1]..total);
        self.rank[k] += 1;
        let mut ok = self.refresh_level(k);
        // The level that held coordinate e - 1 (a is in its span) gives one up;
        // those between shift by one.
        let mut l = k + 1;
        while l < p && self.col0[l] + self.rank[l] < e {
            self.col0[l] += 1;
            ok &= self.rank[l] == 0 || self.refresh_level(l);
            l += 1;
        }
        if l < p {
            self.col0[l] += 1;
            self.rank[l] -= 1;
            ok &= self.refresh_level(l);
        } else {
            self.col0[p] += 1;
        }
        ok
    }

    /// Removes the loaded row `g` (Sec. 4.2 of Escande et al. 2014, see the
    /// module documentation). Returns `false`, the factorization left to be
    /// redone, when the update does not apply.
    pub fn remove_row(&mut self, g: usize) -> bool {
        let n = self.n;
        let p = self.levels();
        let Some(j) = self.row.iter().position(|&r| r == g) else {
            return true;
        };
        if !self.can_update(2 * n) {
            return false;
        }
        let k = (0..p).find(|&k| j < self.start[k + 1]).expect("a loaded column is in a level");
        self.updates += 1;
        let (s, r, c0) = (self.start[k], self.rank[k], self.col0[k]);
        let ma = self.start[k + 1] - s;
        // Does the row carry a direction the others lack? With v = Q_1^T e_i,
        // z = R^{-1} v is the null vector of the other rows when they lose
        // rank: they map it to the entries of Q_1 v but the i-th, whose norm
        // over |z| bounds their smallest singular value.
        let mut essential = false;
        let dep = self.tol2 * self.rank_scale(k);
        if !self.raw[k] && r > 0 {
            if self.tri[k] {
                self.level_qr(k);
                self.tri[k] = false;
            }
            let i = j - s;
            let qr = &self.qr[k][..ma * r];
            let v = &mut self.scratch[..ma];
            v.fill(0.0);
            v[i] = 1.0;
            for cc in 0..r {
                reflect(self.qbeta[k][cc], &qr[cc * ma + cc..(cc + 1) * ma], &mut v[cc..]);
            }
            let z = &mut self.z[..r];
            z.copy_from_slice(&v[..r]);
            v[r..].fill(0.0);
            for cc in (0..r).rev() {
                reflect(self.qbeta[k][cc], &qr[cc * ma + cc..(cc + 1) * ma], &mut v[cc..]);
            }
            v[i] = 0.0;
            let others = dot(v, v);
            for q in (0..r).rev() {
                let mut t = z[q];
                for jj in q + 1..r {
                    t -= Self::r_upper(qr, ma, q, jj) * z[jj];
                }
                z[q] = t / self.rdiag[k][q];
            }
            let zz = dot(z, z);
            // (z = 0: the row has no part in the block.)
            essential = ma == r || zz > 0.0 && match negligible(others, dep * zz) {
                Some(e) => e,
                None => return false,
            };
            if essential {
                let zn = zz.sqrt();
                z.iter_mut().for_each(|v| *v /= zn);
            }
        }
        self.shift_columns(k, j, false);
        self.row.remove(j);
        self.target.remove(j);
        if !essential {
            return self.raw[k] || self.refresh_level(k);
        }
        // z onto the last coordinate of level k: the other rows vanish there.
        let rotations = self.givens.len();
        self.rotate_onto_last(c0, r);
        let total = self.row.len();
        self.rotate_columns(rotations, s..total);
        let f = c0 + r - 1;
        self.clear_coordinate(s, self.start[k + 1], f);
        self.rank[k] -= 1;
        if !self.refresh_level(k) {
            return false;
        }
        // The freed coordinate f passes down.
        let mut f = f;
        for l in k + 1..p {
            if self.raw[l] {
                return false;
            }
            let (s, e, r) = (self.start[l], self.start[l + 1], self.rank[l]);
            let ma = e - s;
            if self.tri[l] && r > 0 {
                // The QR of the block as it is, before it takes coordinate f.
                self.level_qr(l);
                self.tri[l] = false;
            }
            self.col0[l] = f;
            if ma == 0 {
                continue;
            }
            // m_f (the rows' column at f) in the basis of their QR: its part
            // outside the range of M_l is the new direction, if any.
            let dep = self.tol2 * self.rank_scale(l);
            let mf = &mut self.scratch[..ma];
            for (a, v) in mf.iter_mut().enumerate() {
                *v = self.w.as_slice()[(s + a) * n + f];
            }
            let qr = &self.qr[l][..ma * r];
            for cc in 0..r {
                reflect(self.qbeta[l][cc], &qr[cc * ma + cc..(cc + 1) * ma], &mut mf[cc..]);
            }
            let Some(needless) = negligible(dot(&mf[r..], &mf[r..]), dep) else {
                return false;
            };
            if !needless {
                self.rank[l] += 1;
                return self.refresh_level(l);
            }
            if r == 0 {
                // No block: the coordinate is free of the level's rows already.
                self.clear_coordinate(s, e, f);
                continue;
            }
            // z = [1; -R^{-1} Q_1^T m_f] over f..f + r + 1, onto its last coordinate.
            for q in (0..r).rev() {
                let mut v = mf[q];
                for jj in q + 1..r {
                    v -= Self::r_upper(qr, ma, q, jj) * mf[jj];
                }
                mf[q] = v / self.rdiag[l][q];
            }
            let zn = (1.0 + dot(&mf[..r], &mf[..r])).sqrt();
            let z = &mut self.z[..r + 1];
            z[0] = 1.0 / zn;
            for q in 0..r {
                z[q + 1] = -self.scratch[q] / zn;
            }
            let rotations = self.givens.len();
            self.rotate_onto_last(f, r + 1);
            let total = self.row.len();
            self.rotate_columns(rotations, s..total);

            self.clear_coordinate(s, e, f + r);
            if !self.refresh_level(l) {
                return false;
            }
            f += r;
        }
        self.col0[p] = f;
        true
    }

    /// Pushes the rotations of the pairs `(q, q + 1)`, `q = from .. from + len - 1`,
    /// that carry the unit vector `z[..len]` (over coordinates `from..from + len`)
    /// onto its last coordinate.
    fn rotate_onto_last(&mut self, from: usize, len: usize) {
        let z = &mut self.z[..len];
        for q in 0..len.saturating_sub(1) {
            let (i, c, s) = givens(q, z[q], z[q + 1], false);
            rotate_row(z, (i, c, s));
            z[q] = 0.0;
            self.givens.push((from + q, c, s));
        }
    }

    /// Sets coordinate `f` of the loaded columns `s..e` to zero (round-off of a
    /// rotation that cleared it).
    fn clear_coordinate(&mut self, s: usize, e: usize, f: usize) {
        let n = self.n;
        for j in s..e {
            self.w.as_mut_slice()[j * n + f] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    //! The updated factorization against a fresh one of the same active set,
    //! after random sequences of additions and removals.

    use super::super::Hcod;
    use crate::problem::{Hierarchy, Level};
    use crate::solution::Activity;
    use nalgebra::{DMatrix, DVector};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Levels of random rows; about a quarter of them exact combinations of
    /// two rows before them (dependent rows), some with leading zeros.
    fn hierarchy(rng: &mut ChaCha8Rng) -> Hierarchy {
        let n = rng.random_range(5..14);
        let p = rng.random_range(2..6);
        let mut all: Vec<DVector<f64>> = Vec::new();
        let mut levels = Vec::new();
        for _ in 0..p {
            let m = rng.random_range(1..10);
            let mut a = DMatrix::zeros(m, n);
            for i in 0..m {
                let row = if all.len() >= 2 && rng.random_bool(0.25) {
                    let (u, v) = (rng.random_range(0..all.len()), rng.random_range(0..all.len()));
                    &all[u] * rng.random_range(-2.0..2.0) + &all[v] * rng.random_range(-2.0..2.0)
                } else {
                    let zeros = if rng.random_bool(0.3) { rng.random_range(0..n) } else { 0 };
                    DVector::from_fn(n, |c, _| if c < zeros { 0.0 } else { rng.random_range(-1.0..1.0) })
                };
                a.set_row(i, &row.transpose());
                all.push(row);
            }
            let lb = DVector::from_fn(m, |_, _| rng.random_range(-1.0..1.0));
            let ub = lb.add_scalar(1.0);
            levels.push(Level::new(a, lb, ub));
        }
        Hierarchy::new(n, levels).unwrap()
    }

    /// Per global row, its value in `v` (indexed by loaded column), NaN when not loaded.
    fn by_row(hcod: &Hcod, v: &[f64], m: usize) -> Vec<f64> {
        let mut out = vec![f64::NAN; m];
        for (&g, &x) in hcod.row.iter().zip(v) {
            out[g] = x;
        }
        out
    }

    /// The loaded columns are the active rows times `Y` (to 1e-12 relative to
    /// the row norm), supported on `0..col0[k] + rank[k]` for level k; the
    /// untransformed levels' columns are the rows themselves.
    fn invariant(hcod: &Hcod, h: &Hierarchy, offset: &[usize], level_of: &[usize], what: &str) {
        let n = h.n;
        let mut u = vec![0.0; n];
        for (j, &g) in hcod.row.iter().enumerate() {
            let k = level_of[g];
            assert!((hcod.start[k]..hcod.start[k + 1]).contains(&j), "{what}: row {g} out of its level");
            let a = h.levels[k].a.row(g - offset[k]);
            u.iter_mut().zip(a.iter()).for_each(|(x, y)| *x = *y);
            let norm = a.norm();
            if !hcod.raw[k] {
                Hcod::apply_reflections(hcod.hv.as_slice(), &hcod.hbeta, &hcod.hpair, n, hcod.nref, &mut u);
                Hcod::rotate_forward(&hcod.givens, &mut u);
                let end = hcod.col0[k] + hcod.rank[k];
                let tail = u[end..].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
                assert!(tail <= 1e-8 * norm, "{what}: row {g} of level {k} has {tail:e} past its level's coordinates (end {end}): {u:?} vs {:?}", &hcod.w.as_slice()[j * n..(j + 1) * n]);
                u[end..].fill(0.0);
            }
            let col = &hcod.w.as_slice()[j * n..(j + 1) * n];
            let off = u.iter().zip(col).fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()));
            assert!(off <= 1e-12 * (1.0 + norm), "{what}: column of row {g} (level {k}) off A Y by {off:e}");
        }
    }

    fn gap(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| if x.is_nan() && y.is_nan() { 0.0 } else { (x - y).abs() }).fold(0.0, f64::max)
    }

    /// After every update, the eHQP solution `x`, the residuals of the active
    /// rows and the multipliers of every level's problem (least-norm, so
    /// unique) equal those of a fresh factorization of the same active set:
    /// to 1e-9 relative to `1 + |value|`. At least half of the changes are updates
    /// (the others, not covered, refactorize, as the solver does).
    #[test]
    fn updates_equal_a_fresh_factorization() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let (mut updated, mut changes, mut rotated) = (0, 0, 0);
        let tol = 1e-9;
        for case in 0..300 {
            let h = hierarchy(&mut rng);
            let rows: Vec<usize> = h.rows().collect();
            let m: usize = rows.iter().sum();
            let offset: Vec<usize> = rows.iter().scan(0, |o, &r| Some(std::mem::replace(o, *o + r))).collect();
            let level_of: Vec<usize> = rows.iter().enumerate().flat_map(|(k, &r)| std::iter::repeat_n(k, r)).collect();
            let damping = move |k: usize| if case % 3 == 0 && k == 1 { 0.1 } else { 0.0 };
            let mut state: Vec<Activity> = (0..m).map(|_| if rng.random_bool(0.5) { Activity::Lower } else { Activity::Inactive }).collect();
            let mut hcod = Hcod::new(h.n, &rows);
            hcod.factorize_from(&h, &offset, &state, 0, tol);
            invariant(&hcod, &h, &offset, &level_of, &format!("case {case}, factorized"));
            for step in 0..40 {
                let g = rng.random_range(0..m);
                let (k, i) = (level_of[g], g - offset[level_of[g]]);
                let ok = if state[g] == Activity::Inactive {
                    state[g] = Activity::Lower;
                    hcod.add_row(&h.levels[k], k, i, g, h.levels[k].lb[i])
                } else {
                    state[g] = Activity::Inactive;
                    hcod.remove_row(g)
                };
                changes += 1;
                if !ok {
                    hcod.factorize_from(&h, &offset, &state, k, tol);
                } else {
                    updated += 1;
                    rotated += usize::from(!hcod.givens.is_empty());
                }
                let mut fresh = Hcod::new(h.n, &rows);
                fresh.factorize_from(&h, &offset, &state, 0, tol);
                invariant(&hcod, &h, &offset, &level_of, &format!("case {case} step {step}"));
                let (mut x, mut xf) = (vec![0.0; h.n], vec![0.0; h.n]);
                hcod.solve(damping, &mut x).unwrap();
                fresh.solve(damping, &mut xf).unwrap();
                let scale = 1.0 + xf.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
                let what = format!("case {case} step {step} ({} row {g} of level {k})", if state[g] == Activity::Inactive { "removed" } else { "added" });
                assert_eq!(hcod.col0[h.levels.len()], fresh.col0[h.levels.len()], "{what}: total rank");
                assert_eq!(hcod.rank, fresh.rank, "{what}: ranks");
                assert!(gap(&x, &xf) <= tol * scale, "{what}: x off by {:e}: {x:?} vs {xf:?}, ranks {:?} raw {:?} vs {:?} col0 {:?} givens {}", gap(&x, &xf), hcod.rank, hcod.raw, fresh.raw, hcod.col0, hcod.givens.len());
                let (rho, rhof) = (by_row(&hcod, &hcod.rho, m), by_row(&fresh, &fresh.rho, m));
                assert!(gap(&rho, &rhof) <= tol * scale, "{what}: residuals off by {:e}", gap(&rho, &rhof));
                for level in 0..=h.levels.len() {
                    hcod.multipliers(level);
                    fresh.multipliers(level);
                    let top = hcod.start[level.min(h.levels.len())];
                    let (l, lf) = (by_row(&hcod, &hcod.lambda[..top], m), by_row(&fresh, &fresh.lambda[..top], m));
                    let lscale = 1.0 + lf.iter().filter(|v| !v.is_nan()).fold(0.0, |a: f64, v| a.max(v.abs()));
                    assert!(gap(&l, &lf) <= tol * scale * lscale, "{what}: multipliers of level {level}'s problem off by {:e}", gap(&l, &lf));
                }
            }
        }
        println!("{updated} of {changes} changes were updates, {rotated} with rotations");
        assert!(2 * updated >= changes, "only {updated} of {changes} changes were updates");
        assert!(4 * rotated >= changes, "only {rotated} of {changes} updates rotated");
    }
}
