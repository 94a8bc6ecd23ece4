//! The native backend: hierarchical active search (Alg. 1, Appendix B of Saab
//! et al.) over the eHQP of [`crate::hcod`], warm-started from the previous
//! solve's active set.
//!
//! Each iteration solves the eHQP of the current active set. A *primal* step
//! moves toward its solution and stops at the first inactive row it would
//! violate, which joins the active set (Alg. 1, line 7). At a full step the
//! *dual* test runs level by level: at level k, an active inequality of level k
//! whose residual has the wrong sign, or an active inequality of a level above
//! that is still free (zero slack) and whose Lagrange multiplier for level k has
//! the wrong sign, leaves the active set (Alg. 1, line 11). A row whose
//! residual or multiplier is nonzero with the right sign is locked: every lower
//! level must keep it, as in the cascade (10). The final least-norm
//! regularization is a last level `min |x|^2`. When the anti-cycling rule kept
//! rows at a bound during a solve, that level is solved again on its own, over
//! the optimal set of the hierarchy ([`crate::least_norm`]): with dependent
//! active rows the dual test's multipliers are not unique, and a kept row can
//! leave the least-norm point (the split of the contact forces) off the optimum.
//!
//! Cost of an iteration. The HCOD being computed level by level (Escande et
//! al. 2014), a change in the active set of level k leaves the factors
//! of levels `0..k` valid: only levels `k..` are refactorized
//! ([`Hcod::factorize_from`]), and the levels that cannot add a direction
//! are not transformed at all: those entered with the rank already exhausted
//! (a robot tipping over with its joint-limit level (52) of Saab et al.
//! infeasible: every direction is taken by level 4), and those whose sparsity
//! shows their rows in the span of the rows above (the damping (40) of a
//! controller whose tasks fix every acceleration). When the only wrong-sign rows at a level are that level's own
//! active inequalities (residuals of the wrong sign, no multiplier of a level
//! above), all of them not yet released in this solve leave at once; the
//! primal steps that follow block those that overshoot.

use nalgebra::DVector;

use crate::hcod::Hcod;
use crate::least_norm::LeastNorm;
use crate::problem::Hierarchy;
use crate::solution::{Activity, Options, Solution, Status};
use crate::HqpError;

/// The native hierarchical solver. It keeps a workspace for the shape of the
/// last hierarchy it solved (reallocated only when the shape changes) and that
/// solve's active set as the next warm start.
pub struct ActiveSetSolver {
    options: Options,
    ws: Option<Workspace>,
}

struct Workspace {
    rows: Vec<usize>,
    offset: Vec<usize>,
    /// Level of each global row.
    level_of: Vec<usize>,
    state: Vec<Activity>,
    /// Highest level whose active set changed since the last factorization
    /// (`rows.len()` when none): the HCOD is redone from there only.
    dirty: usize,
    /// The hierarchy changed: the next eHQP factorizes it afresh.
    fresh: bool,
    /// Rows whose activity changed since the last eHQP, each once
    /// (`pending_row`), applied as updates of the factorization.
    pending: Vec<usize>,
    pending_row: Vec<bool>,
    /// eHQP factorizations in the last solve.
    factorizations: usize,
    /// Factorization updates (one per row added or removed) in the last solve.
    updates: usize,
    locked: Vec<bool>,
    /// How many times the dual test released each row in this solve, and the
    /// rows it may no longer release (anti-cycling, see [`MAX_RELEASES`]).
    released: Vec<u32>,
    kept: Vec<bool>,
    warm: bool,
    hcod: Hcod,
    least_norm: LeastNorm,
    entries: SingleEntries,
    x: DVector<f64>,
    xs: DVector<f64>,
    d: DVector<f64>,
    ax: DVector<f64>,
    ad: DVector<f64>,
    solution: Solution,
}

impl ActiveSetSolver {
    pub fn new(options: Options) -> Self {
        Self { options, ws: None }
    }

    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The last solution, if any (its active set is the next warm start).
    pub fn last(&self) -> Option<&Solution> {
        self.ws.as_ref().map(|ws| &ws.solution)
    }

    /// Number of eHQP factorizations (full or from a level) the last solve made.
    pub fn factorizations(&self) -> usize {
        self.ws.as_ref().map_or(0, |ws| ws.factorizations)
    }

    /// Number of factorization updates (rows added or removed) the last solve made.
    pub fn updates(&self) -> usize {
        self.ws.as_ref().map_or(0, |ws| ws.updates)
    }

    /// Forgets the warm start: the next solve starts from the equalities only.
    pub fn reset(&mut self) {
        if let Some(ws) = &mut self.ws {
            ws.warm = false;
        }
    }

    /// Solves `h`, warm-started from the previous solve if it had the same
    /// shape and ended optimal. Allocates only when the shape is new.
    pub fn solve(&mut self, h: &Hierarchy) -> Result<&Solution, HqpError> {
        h.validate()?;
        self.options.validate(h.levels.len())?;
        let fits = self.ws.as_ref().is_some_and(|ws| h.same_shape(ws.x.len(), &ws.rows));
        if !fits {
            self.ws = Some(Workspace::new(h));
        }
        let ws = self.ws.as_mut().expect("workspace was just set");
        ws.run(h, &self.options);
        Ok(&ws.solution)
    }
}

/// How many times the dual test may release one row in one solve before the
/// row is kept (anti-cycling).
const MAX_RELEASES: u32 = 10;

/// Largest violation of a fixed row or a bound (rows of unit norm), relative
/// to `1 + |value|`, that a point of the least-norm level may have to replace
/// the active search's. Measured up to 8e-8 on the eq. (37) stacks of the
/// report's section D, whose rows span four orders of magnitude.
const LEAST_NORM_TOLERANCE: f64 = 1e-7;

/// The levels whose rows have at most one nonzero each (bounds on single
/// variables: the contact-force signs (38), the joint limits (52), the posture
/// and damping (40) levels, most rows of the controller's stacks): their
/// products cost one multiplication a row.
struct SingleEntries {
    /// Per level, whether its rows are single-entry.
    level: Vec<bool>,
    /// Per global row of such a level, the column of its nonzero ([`NO_ENTRY`]: none).
    col: Vec<usize>,
}

/// A row without a nonzero ([`SingleEntries::col`]).
const NO_ENTRY: usize = usize::MAX;

/// Activation rounds per level in a cold start.
const COLD_ROUNDS: usize = 4;

/// More changes than this at once (a cold start's activation round) are
/// cheaper as a refactorization than as updates.
const MAX_PENDING: usize = 8;

/// Sign test of a multiplier or residual `v` of a row held at `side`:
/// `Some(true)` wrong sign (by more than `tol`), `Some(false)` right sign and
/// nonzero, `None` zero within `tol`.
fn sign_test(side: Activity, v: f64, tol: f64) -> Option<bool> {
    let v = if side == Activity::Lower { -v } else { v };
    if v < -tol {
        Some(true)
    } else if v > tol {
        Some(false)
    } else {
        None
    }
}

impl Workspace {
    fn new(h: &Hierarchy) -> Self {
        let rows: Vec<usize> = h.rows().collect();
        let m: usize = rows.iter().sum();
        let mut offset = Vec::with_capacity(rows.len());
        let mut o = 0;
        for &r in &rows {
            offset.push(o);
            o += r;
        }
        let level_of = rows.iter().enumerate().flat_map(|(k, &r)| std::iter::repeat_n(k, r)).collect();
        Self {
            hcod: Hcod::new(h.n, &rows),
            least_norm: LeastNorm::new(h.n, m),
            dirty: 0,
            fresh: true,
            pending: Vec::with_capacity(m),
            pending_row: vec![false; m],
            factorizations: 0,
            updates: 0,
            level_of,
            rows,
            offset,
            state: vec![Activity::Inactive; m],
            locked: vec![false; m],
            released: vec![0; m],
            kept: vec![false; m],
            warm: false,
            entries: SingleEntries { level: vec![false; h.levels.len()], col: vec![NO_ENTRY; m] },
            x: DVector::zeros(h.n),
            xs: DVector::zeros(h.n),
            d: DVector::zeros(h.n),
            ax: DVector::zeros(m),
            ad: DVector::zeros(m),
            solution: Solution::zeros(h),
        }
    }

    /// Finds the single-entry levels of `h` ([`SingleEntries`]).
    fn find_single_entries(&mut self, h: &Hierarchy) {
        for (k, l) in h.levels.iter().enumerate() {
            let (m, a) = (l.rows(), l.a.as_slice());
            let cols = &mut self.entries.col[self.offset[k]..self.offset[k] + m];
            cols.fill(NO_ENTRY);
            let mut single = true;
            'columns: for c in 0..h.n {
                for (i, col) in cols.iter_mut().enumerate() {
                    if a[c * m + i] != 0.0 {
                        if *col != NO_ENTRY {
                            single = false;
                            break 'columns;
                        }
                        *col = c;
                    }
                }
            }
            self.entries.level[k] = single;
        }
    }

    /// `out = A v` for all rows of all levels, a single-entry level row by row
    /// (the dense product's value: its other terms are exact zeros).
    fn product(h: &Hierarchy, offset: &[usize], entries: &SingleEntries, v: &DVector<f64>, out: &mut DVector<f64>) {
        for (k, l) in h.levels.iter().enumerate() {
            let (o, m) = (offset[k], l.rows());
            if entries.level[k] {
                let a = l.a.as_slice();
                for (i, &c) in entries.col[o..o + m].iter().enumerate() {
                    out[o + i] = if c == NO_ENTRY { 0.0 } else { a[c * m + i] * v[c] };
                }
            } else {
                out.rows_mut(o, m).gemv(1.0, &l.a, v, 0.0);
            }
        }
    }

    /// Makes the stored active set valid for `h`: equalities active, a row
    /// never held at an infinite bound; everything else inactive when cold.
    fn sanitize(&mut self, h: &Hierarchy) {
        for (k, l) in h.levels.iter().enumerate() {
            for i in 0..l.rows() {
                let s = &mut self.state[self.offset[k] + i];
                *s = if l.is_equality(i) {
                    Activity::Equal
                } else if !self.warm {
                    Activity::Inactive
                } else {
                    match *s {
                        Activity::Lower if l.lb[i].is_finite() => Activity::Lower,
                        Activity::Upper if l.ub[i].is_finite() => Activity::Upper,
                        _ => Activity::Inactive,
                    }
                };
            }
        }
    }

    /// Sets the activity of global row `g`, marking its level for
    /// refactorization and the row for an update.
    fn set_state(&mut self, g: usize, a: Activity) {
        self.state[g] = a;
        self.dirty = self.dirty.min(self.level_of[g]);
        if !self.pending_row[g] {
            self.pending_row[g] = true;
            self.pending.push(g);
        }
    }

    /// Brings the factorization to the current active set, by updates when
    /// they apply ([`Hcod::add_row`], [`Hcod::remove_row`]), else by
    /// refactorizing (from the highest changed level on), and solves the eHQP
    /// into `xs`.
    fn ehqp(&mut self, h: &Hierarchy, options: &Options) -> Result<(), usize> {
        let updated = !self.fresh && options.factorization_updates && self.pending.len() <= MAX_PENDING && self.update(h);
        if !updated {
            self.hcod.factorize_from(h, &self.offset, &self.state, self.dirty, options.rank_tolerance);
            self.factorizations += 1;
        }
        self.fresh = false;
        for &g in &self.pending {
            self.pending_row[g] = false;
        }
        self.pending.clear();
        self.dirty = self.rows.len();
        self.hcod.solve(|k| options.damping_of(k), self.xs.as_mut_slice())
    }

    /// The pending changes as updates of the factorization: a row that became
    /// active is added, one that left is removed, one held at its other bound
    /// gets its new target. `false` when an update did not apply (the
    /// factorization is then to be redone).
    fn update(&mut self, h: &Hierarchy) -> bool {
        for &g in &self.pending {
            let k = self.level_of[g];
            let i = g - self.offset[k];
            let level = &h.levels[k];
            let target = match self.state[g] {
                Activity::Inactive => None,
                Activity::Lower | Activity::Equal => Some(level.lb[i]),
                Activity::Upper => Some(level.ub[i]),
            };
            let ok = match (target, self.hcod.is_loaded(g)) {
                (Some(b), false) => self.hcod.add_row(level, k, i, g, b),
                (None, true) => self.hcod.remove_row(g),
                (Some(b), true) => {
                    self.hcod.set_target(g, b);
                    continue;
                }
                (None, false) => continue,
            };
            if !ok {
                return false;
            }
            self.updates += 1;
        }
        true
    }

    /// Bounds of global row `g`.
    fn bounds(h: &Hierarchy, offset: &[usize], g: usize) -> (f64, f64) {
        let k = offset.partition_point(|&o| o <= g) - 1;
        let i = g - offset[k];
        (h.levels[k].lb[i], h.levels[k].ub[i])
    }

    /// Activates the inactive rows of the first `rows` (global count) violated
    /// by more than `tol` at `x` (held at the bound they violate), at most
    /// `budget` of them; returns how many.
    fn activate_violated(&mut self, h: &Hierarchy, tol: f64, rows: usize, budget: usize) -> usize {
        let mut added = 0;
        for g in 0..rows {
            if added == budget {
                break;
            }
            if self.state[g] != Activity::Inactive {
                continue;
            }
            let (lb, ub) = Self::bounds(h, &self.offset, g);
            if self.ax[g] > ub + tol {
                self.set_state(g, Activity::Upper);
                added += 1;
            } else if self.ax[g] < lb - tol {
                self.set_state(g, Activity::Lower);
                added += 1;
            }
        }
        added
    }

    /// Primal step from `x` toward `xs`: returns the first inactive row the
    /// segment would push past a bound, with that bound and the step length,
    /// after moving `x` up to it.
    fn step(&mut self, h: &Hierarchy) -> Option<(usize, Activity, f64)> {
        self.d.copy_from(&self.xs);
        self.d -= &self.x;
        if self.d.iter().all(|&v| v == 0.0) {
            return None;
        }
        Self::product(h, &self.offset, &self.entries, &self.d, &mut self.ad);
        // Rows are compared with the size of the whole move: a component of
        // `a_i d` below round-off of `a_i x` cannot block.
        let dnorm = self.d.norm() + 1e-3 * self.x.norm();
        let mut alpha = 1.0;
        let mut block = None;
        for (k, l) in h.levels.iter().enumerate() {
            for i in 0..l.rows() {
                let g = self.offset[k] + i;
                if self.state[g] != Activity::Inactive {
                    continue;
                }
                let ad = self.ad[g];
                let (room, side) = if ad > 0.0 && l.ub[i].is_finite() {
                    (l.ub[i] - self.ax[g], Activity::Upper)
                } else if ad < 0.0 && l.lb[i].is_finite() {
                    (l.lb[i] - self.ax[g], Activity::Lower)
                } else {
                    continue;
                };
                let a = (room / ad).max(0.0);
                if a < alpha && ad.abs() > 1e-12 * l.a.row(i).norm() * dnorm {
                    alpha = a;
                    block = Some((g, side, a));
                }
            }
        }
        if block.is_some() {
            self.x.axpy(alpha, &self.d, 1.0);
        } else {
            self.x.copy_from(&self.xs);
        }
        // `A x` afresh, not `A x + alpha A d`: the updates would accumulate the
        // round-off of every step (relative to |d|, which an ill-conditioned
        // eHQP makes huge) into the residuals the tests and slacks are read from.
        Self::product(h, &self.offset, &self.entries, &self.x, &mut self.ax);
        block
    }

    /// The dual test at the eHQP solution; returns the row to change and its
    /// new activity: inactive, or held at its other bound when the level's
    /// least squares pushed it past that one.
    fn dual(&mut self, h: &Hierarchy, tol: f64) -> usize {
        let p = self.hcod.levels();
        for (g, s) in self.state.iter().enumerate() {
            self.locked[g] = *s == Activity::Equal || self.kept[g];
        }
        let mut free_above = 0;
        for k in 0..=p {
            let mut worst: Option<(usize, f64)> = None;
            // Wrong-sign rows of level k itself, and whether a row above has
            // a wrong-sign multiplier.
            let mut own = 0;
            let mut above = false;
            if free_above > 0 {
                self.hcod.multipliers(k);
                for j in 0..self.hcod.start[k] {
                    let g = self.hcod.row[j];
                    if self.locked[g] {
                        continue;
                    }
                    let l = self.hcod.lambda[j];
                    match sign_test(self.state[g], l, tol) {
                        Some(true) => {
                            above = true;
                            if worst.is_none_or(|(_, w)| l.abs() > w) {
                                worst = Some((g, l.abs()));
                            }
                        }
                        Some(false) => {
                            self.locked[g] = true;
                            free_above -= 1;
                        }
                        None => {}
                    }
                }
            }
            if k < p {
                for j in self.hcod.start[k]..self.hcod.start[k + 1] {
                    let g = self.hcod.row[j];
                    if self.locked[g] {
                        continue;
                    }
                    let r = self.hcod.rho[j];
                    match sign_test(self.state[g], r, tol) {
                        Some(true) => {
                            own += 1;
                            if worst.is_none_or(|(_, w)| r.abs() > w) {
                                worst = Some((g, r.abs()));
                            }
                        }
                        Some(false) => self.locked[g] = true,
                        None => free_above += 1,
                    }
                }
            }
            if let Some((g, _)) = worst {
                if above || own == 1 || self.released[g] > 0 {
                    self.release(h, g, tol);
                    return 1;
                }
                // Only rows of level k itself have the wrong sign: release
                // every one not released before in this solve at once (the
                // primal steps that follow block those that overshoot),
                // rather than one per factorization.
                let mut changed = 0;
                for j in self.hcod.start[k]..self.hcod.start[k + 1] {
                    let g = self.hcod.row[j];
                    if !self.locked[g] && self.released[g] == 0 && sign_test(self.state[g], self.hcod.rho[j], tol) == Some(true) {
                        self.release(h, g, tol);
                        changed += 1;
                    }
                }
                return changed;
            }
        }
        0
    }

    /// Releases active row `g` (the dual test): inactive, or held at its
    /// other bound when `x` is already past that one.
    fn release(&mut self, h: &Hierarchy, g: usize, tol: f64) {
        let (lb, ub) = Self::bounds(h, &self.offset, g);
        let new = match self.state[g] {
            Activity::Upper if self.ax[g] < lb - tol => Activity::Lower,
            Activity::Lower if self.ax[g] > ub + tol => Activity::Upper,
            _ => Activity::Inactive,
        };
        self.released[g] += 1;
        self.set_state(g, new);
    }

    /// The anti-cycling rule kept rows at a bound in this solve, so the point
    /// may be above the optimum of the least-norm level: that level is solved
    /// on its own ([`crate::least_norm`]). Its point replaces `x` when it is
    /// shorter and keeps every fixed row and bound, and its active bounds
    /// become the active set of the rows with zero slack (the next warm start).
    fn least_norm_level(&mut self, h: &Hierarchy, tol: f64, rank_tol: f64) {
        if self.least_norm.solve(h, self.ax.as_slice(), tol, rank_tol).is_err() {
            return;
        }
        let (fixed, bounds) = self.least_norm.violations();
        let shorter = self.least_norm.x().iter().map(|v| v * v).sum::<f64>() < self.x.norm_squared();
        if !(shorter && fixed <= LEAST_NORM_TOLERANCE && bounds <= LEAST_NORM_TOLERANCE) {
            return;
        }
        self.x.as_mut_slice().copy_from_slice(self.least_norm.x());
        Self::product(h, &self.offset, &self.entries, &self.x, &mut self.ax);
        for g in 0..self.state.len() {
            if self.least_norm.is_bounded(g) {
                self.state[g] = Activity::Inactive;
            }
        }
        for (g, lower) in self.least_norm.active_bounds() {
            self.state[g] = if lower { Activity::Lower } else { Activity::Upper };
        }
    }

    fn run(&mut self, h: &Hierarchy, options: &Options) {
        self.sanitize(h);
        self.find_single_entries(h);
        // A new problem: every level is refactorized.
        self.dirty = 0;
        self.fresh = true;
        for &g in &self.pending {
            self.pending_row[g] = false;
        }
        self.pending.clear();
        self.factorizations = 0;
        self.updates = 0;
        self.released.fill(0);
        self.kept.fill(false);
        let m = self.state.len();
        // The scale of the tolerances: max(1, |finite bound|, |active row|).
        let mut scale: f64 = 1.0;
        for l in &h.levels {
            for b in l.lb.iter().chain(l.ub.iter()) {
                if b.is_finite() {
                    scale = scale.max(b.abs());
                }
            }
        }
        let max_iterations = options.max_iterations.unwrap_or(10 * (h.n + m) + 10);
        let mut iterations = 0;
        let mut status = self.ehqp(h, options).err().map(|level| Status::NumericalError { level });
        let tol = options.tolerance * scale.max(self.hcod.max_row_norm());
        if status.is_none() && !self.warm {
            // Cold start, level by level: the solution of the hierarchy
            // truncated to levels 0..=k (from the same factorization) tells
            // which rows of those levels to activate, all at once, until it
            // violates none. The full eHQP of the equalities alone can be
            // ill-conditioned (a task level nearly dependent on the contacts)
            // and land far from the solution, so that the active search would
            // then walk back one bound at a time.
            let p = h.levels.len();
            'levels: for k in 0..p {
                let rows = self.offset[k] + self.rows[k];
                if (0..=k).all(|j| (0..self.rows[j]).all(|i| h.levels[j].is_equality(i))) {
                    continue;
                }
                for _ in 0..COLD_ROUNDS {
                    if let Err(level) = self.hcod.solve_levels(|k| options.damping_of(k), k + 1, self.x.as_mut_slice()) {
                        status = Some(Status::NumericalError { level });
                        break 'levels;
                    }
                    Self::product(h, &self.offset, &self.entries, &self.x, &mut self.ax);
                    let added = self.activate_violated(h, tol, rows, max_iterations - iterations);
                    iterations += added;
                    if added == 0 {
                        break;
                    }
                    if let Err(level) = self.ehqp(h, options) {
                        status = Some(Status::NumericalError { level });
                        break 'levels;
                    }
                }
            }
            if status.is_none() {
                // The truncated solves overwrote the eHQP of the full active set.
                status = self.hcod.solve(|k| options.damping_of(k), self.xs.as_mut_slice()).err().map(|level| Status::NumericalError { level });
            }
        }
        if status.is_none() {
            // Warm, the primal search starts from the previous solution: the rows
            // its path to the eHQP point crosses join one at a time (Alg. 1,
            // line 7). Started at that point instead, every row it violates joined
            // at once (after a push, a dozen torque limits (51), released again one
            // per iteration), and on report D's bars stance the search stopped
            // above the cascade's optimum of a task level.
            if !self.warm {
                self.x.copy_from(&self.xs);
            }
            Self::product(h, &self.offset, &self.entries, &self.x, &mut self.ax);
            let added = self.activate_violated(h, tol, m, max_iterations - iterations);
            iterations += added;
            if added > 0 {
                status = self.ehqp(h, options).err().map(|level| Status::NumericalError { level });
            }
        }
        while status.is_none() {
            if iterations >= max_iterations {
                status = Some(Status::MaxIterations);
                break;
            }
            if let Some((g, side, alpha)) = self.step(h) {
                // Anti-cycling: in a degenerate hierarchy (a tight row whose
                // release frees directions of its own level) a released row can
                // block the next moves again and again. A released row that
                // blocks a move at once (`alpha` at round-off), or that was
                // released `MAX_RELEASES` times, is kept for this solve.
                if self.released[g] > 0 && (alpha < 1e-12 || self.released[g] >= MAX_RELEASES) {
                    self.kept[g] = true;
                }
                self.set_state(g, side);
                iterations += 1;
            } else {
                let changed = self.dual(h, tol);
                if changed == 0 && self.hcod.updated() {
                    // Optimality is confirmed on a fresh factorization: the
                    // updates' round-off and rank decisions can differ from it
                    // at a degenerate point.
                    self.fresh = true;
                    status = self.ehqp(h, options).err().map(|level| Status::NumericalError { level });
                    continue;
                }
                if changed == 0 {
                    status = Some(Status::Optimal);
                    break;
                }
                iterations += changed;
            }
            status = self.ehqp(h, options).err().map(|level| Status::NumericalError { level });
        }
        let status = status.expect("the loop ends with a status");
        if status == Status::Optimal && self.kept.iter().any(|&k| k) && options.damping.iter().all(|&d| d == 0.0) {
            self.least_norm_level(h, tol, options.rank_tolerance);
        }
        self.warm = status == Status::Optimal;
        let sol = &mut self.solution;
        sol.x.copy_from(&self.x);
        for (k, l) in h.levels.iter().enumerate() {
            let off = self.offset[k];
            let ax = &self.ax.as_slice()[off..off + l.rows()];
            l.slack_from_product(ax, sol.slacks[k].as_mut_slice());
            sol.active_set.levels[k].copy_from_slice(&self.state[off..off + l.rows()]);
        }
        sol.iterations = iterations;
        sol.status = status;
    }
}

#[cfg(test)]
mod tests {
    use super::Workspace;
    use crate::problem::{Hierarchy, Level};
    use nalgebra::{DMatrix, DVector};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The product of levels of single-entry rows (one nonzero a row, or
    /// none) equals the dense product; a level with one denser row is
    /// taken as dense.
    #[test]
    fn single_entry_product_equals_the_dense_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 9;
        let mut bounds = DMatrix::zeros(6, n);
        for i in 0..5 {
            bounds[(i, rng.random_range(0..n))] = rng.random_range(-2.0..2.0);
        }
        let mut almost = bounds.clone();
        almost[(5, 0)] = 1.0;
        almost[(5, 3)] = -0.5;
        let dense = DMatrix::from_fn(4, n, |_, _| rng.random_range(-1.0..1.0));
        let level = |a: DMatrix<f64>| {
            let r = a.nrows();
            Level::new(a, DVector::from_element(r, -1.0), DVector::from_element(r, 1.0))
        };
        let h = Hierarchy::new(n, vec![level(dense.clone()), level(bounds.clone()), level(almost.clone())]).unwrap();
        let mut ws = Workspace::new(&h);
        ws.find_single_entries(&h);
        assert_eq!(ws.entries.level, vec![false, true, false]);
        let v = DVector::from_fn(n, |_, _| rng.random_range(-3.0..3.0));
        let mut out = DVector::zeros(16);
        Workspace::product(&h, &ws.offset, &ws.entries, &v, &mut out);
        let expected: Vec<f64> = [&dense * &v, &bounds * &v, &almost * &v].iter().flat_map(|p| p.iter().copied().collect::<Vec<_>>()).collect();
        assert_eq!(out.as_slice(), expected.as_slice());
    }
}
