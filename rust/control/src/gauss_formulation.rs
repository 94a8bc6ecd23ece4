//! The same stack written on the paper coordinates of Bouyarmane & Kheddar,
//! eq. (37): variables `(xddot, lambda)` with `x = (x0, theta0, qhat)`, the
//! equation of motion (35) and the chart constraint (30) as the first level.
//!
//! What is computed on the paper coordinates, from [`GaussModel`]: the
//! dynamics rows `A [M xddot + N xdot - M (g;0;0) - sum J_t(a)^T f] = A (0;0;u)`
//! (base rows), `G thetaddot = -gamma`, the torques (joint rows of (32)), the
//! contact non-motion rows with `J_t` (14), `J_r^global` (17) and their
//! derivatives, and the friction generators at the vertices through `J_t(a_i)`.
//! The task, joint-limit and damping rows are the tangent ones composed with
//! the chart map `a = T xddot + Tdot xdot`, `T = diag(R0^T, J_omega^base, 1)`.
//! The hierarchy is otherwise level for level the tangent controller's, so the
//! two formulations must give the same torques and (mapped) accelerations.
//!
//! [`GaussFormulation::tick`] runs a whole control tick this way (what
//! `contactgym_sim::Episode` does with `Formulation::Gauss`) through the
//! controller's public assembly API: [`Controller::prepare`] writes the tangent
//! hierarchy, this module writes and solves its eq. (37) counterpart, and
//! [`Controller::read_solution`] / [`Controller::finish_tick`] advance the
//! controller's contact ramps, time and output as [`Controller::compute`] does,
//! the torques being those of eq. (37). Like the tangent controller, it
//! allocates only when the stack's shape changes: every matrix of a tick lives
//! in [`GaussFormulation`]'s workspace.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, Vector3};

use contactgym_dynamics::gauss::{Chart, GaussData, GaussModel};
use contactgym_dynamics::Model;
use contactgym_hqp::{ActiveSetSolver, Hierarchy, Level, Options, Status};

use crate::controller::{ControlOutput, Controller, LevelKind};
use crate::error::Result;

/// Result of one tick on the paper coordinates.
#[derive(Clone, Debug)]
pub struct PaperTick {
    pub xddot: DVector<f64>,
    /// `xddot` mapped to the tangent space.
    pub ddq: DVector<f64>,
    pub tau: DVector<f64>,
    pub lambda: DVector<f64>,
    /// The slack of every level.
    pub slacks: Vec<DVector<f64>>,
    pub status: Status,
    pub iterations: usize,
}

/// The controller's stack on the paper coordinates (eq. (37)).
pub struct GaussFormulation {
    pub gauss: GaussModel,
    data: GaussData,
    solver: ActiveSetSolver,
    /// Solves the tangent hierarchy for the comparison of [`GaussFormulation::tick`].
    reference: ActiveSetSolver,
    work: Work,
    out: PaperTick,
}

/// The buffers of one tick (sized for the stack's shape, see [`Work::fit`]).
struct Work {
    x: Vec<f64>,
    xd: Vec<f64>,
    xdv: DVector<f64>,
    zeros: Vec<f64>,
    /// Chart map `a = T xddot + Tdot xdot` (nv x nx) and `Tdot xdot`.
    t: DMatrix<f64>,
    tdot_xd: DVector<f64>,
    proj: DMatrix<f64>,
    /// `N xdot - M (g; 0; 0)`.
    h: DVector<f64>,
    /// `J_t(a_i)^T g_ik` per generator (nx x nl).
    jtg: DMatrix<f64>,
    /// Point Jacobians `[J_t, J_r^local, J_r^global]` and the derivatives of the first two.
    jac: [DMatrix<f64>; 3],
    jac_dot: [DMatrix<f64>; 2],
    /// The contact non-motion rows (all contacts stacked) and their right-hand side.
    motion: DMatrix<f64>,
    motion_rhs: DVector<f64>,
    /// `A_q Tdot xdot` of a mapped level.
    shift: DVector<f64>,
    hierarchy: Hierarchy,
    rows: Vec<usize>,
    /// The solution `(qdd, lambda)` in the tangent variables.
    tangent_x: DVector<f64>,
}

impl Work {
    fn new(nv: usize, nx: usize) -> Self {
        let z = |r, c| DMatrix::zeros(r, c);
        Work {
            x: vec![0.0; nx],
            xd: vec![0.0; nx],
            xdv: DVector::zeros(nx),
            zeros: vec![0.0; nx],
            t: z(nv, nx),
            tdot_xd: DVector::zeros(nv),
            proj: z(nx, nx),
            h: DVector::zeros(nx),
            jtg: z(nx, 0),
            jac: [z(3, nx), z(3, nx), z(3, nx)],
            jac_dot: [z(3, nx), z(3, nx)],
            motion: z(0, nx),
            motion_rhs: DVector::zeros(0),
            shift: DVector::zeros(0),
            hierarchy: Hierarchy { n: 0, levels: Vec::new() },
            rows: Vec::new(),
            tangent_x: DVector::zeros(0),
        }
    }

    /// Resizes the buffers that depend on the stack (contact forces `nl`,
    /// non-motion rows, the level shapes of `tangent`): allocates only when
    /// the shape changed.
    fn fit(&mut self, nv: usize, nx: usize, nl: usize, motion_rows: usize, rows: &[usize], tangent: &Hierarchy) {
        let n = nx + nl;
        if self.jtg.ncols() != nl {
            self.jtg = DMatrix::zeros(nx, nl);
        }
        if self.motion.nrows() != motion_rows {
            self.motion = DMatrix::zeros(motion_rows, nx);
            self.motion_rhs = DVector::zeros(motion_rows);
        }
        let most = tangent.levels.iter().map(|l| l.rows()).max().unwrap_or(0);
        if self.shift.len() < most {
            self.shift = DVector::zeros(most);
        }
        if self.tangent_x.len() != nv + nl {
            self.tangent_x = DVector::zeros(nv + nl);
        }
        if !self.hierarchy.same_shape(n, rows) {
            let levels = rows.iter().map(|&r| Level::new(DMatrix::zeros(r, n), DVector::zeros(r), DVector::zeros(r))).collect();
            self.hierarchy = Hierarchy { n, levels };
        }
    }
}

impl GaussFormulation {
    pub fn new(model: Arc<Model>, chart: Chart, options: Options) -> Result<Self> {
        let gauss = GaussModel::new(model, chart)?;
        let data = gauss.data();
        let (nv, nx) = (gauss.model.nv, gauss.nx);
        let out = PaperTick {
            xddot: DVector::zeros(nx),
            ddq: DVector::zeros(nv),
            tau: DVector::zeros(gauss.model.njoints()),
            lambda: DVector::zeros(0),
            slacks: Vec::new(),
            status: Status::Optimal,
            iterations: 0,
        };
        Ok(GaussFormulation {
            gauss,
            data,
            solver: ActiveSetSolver::new(options.clone()),
            reference: ActiveSetSolver::new(options),
            work: Work::new(nv, nx),
            out,
        })
    }

    /// One control tick of `ctrl` at `(q, v)` solved on the paper coordinates (eq. (37)):
    /// as [`Controller::compute`] (state checked, ramps and time advanced, the
    /// output's forces and indicators read from `(qdd, lambda)`, `qdd = T xddot + Tdot xdot`),
    /// with the torques of eq. (37) (the joint rows of (32)). With `tangent`, the tangent
    /// controller's torques and accelerations `(tau, qdd)` on the same hierarchy and state
    /// are written there (its own warm-started solver), for comparison; that solve is not
    /// in `tick_time_us`.
    pub fn tick<'c>(
        &mut self,
        ctrl: &'c mut Controller,
        q: &[f64],
        v: &[f64],
        tangent: Option<(&mut DVector<f64>, &mut DVector<f64>)>,
    ) -> Result<&'c ControlOutput> {
        let start = Instant::now();
        ctrl.check_state(q, v)?;
        self.compute(ctrl, q, v)?;
        let paper_us = start.elapsed();
        if let Some((tau, ddq)) = tangent {
            let sol = self.reference.solve(ctrl.hierarchy())?;
            // Only its torques and accelerations are kept: the robustness criterion
            // (milliseconds with four contacts) is left to the tick's own extraction.
            let robustness = ctrl.robustness_on();
            ctrl.set_robustness(false);
            ctrl.read_solution(&sol.x, &sol.slacks, sol.iterations, &sol.status);
            ctrl.set_robustness(robustness);
            tau.copy_from(&ctrl.output().tau);
            ddq.copy_from(&ctrl.output().ddq);
        }
        let resumed = Instant::now();
        let (p, x) = (&self.out, &mut self.work.tangent_x);
        let nv = p.ddq.len();
        x.rows_mut(0, nv).copy_from(&p.ddq);
        x.rows_mut(nv, p.lambda.len()).copy_from(&p.lambda);
        ctrl.read_solution(x, &p.slacks, p.iterations, &p.status);
        ctrl.set_output_torques(&p.tau);
        ctrl.finish_tick((paper_us + resumed.elapsed()).as_secs_f64() * 1e6);
        Ok(ctrl.output())
    }

    /// Builds and solves the stack of `ctrl` at `(q, v)` on the paper coordinates.
    /// `ctrl` is only prepared (its hierarchy written), not advanced in time.
    pub fn compute(&mut self, ctrl: &mut Controller, q: &[f64], v: &[f64]) -> Result<&PaperTick> {
        ctrl.prepare(q, v)?;
        let g = &self.gauss;
        let data = &mut self.data;
        let w = &mut self.work;
        let model = &g.model;
        let (nv, nx, d, c) = (model.nv, g.nx, g.dim(), g.n_constraints());
        let nb = 3 + d;
        let nl: usize = ctrl.contacts().iter().map(|c| c.spec.n_lambda()).sum();
        let motion_rows: usize = ctrl.contacts().iter().map(|c| c.spec.motion_rows()).sum();
        let tan_h = ctrl.hierarchy();
        // Rows per level of the eq. (37) hierarchy (reused: allocates only when the stack grows).
        let kinds = ctrl.level_kinds();
        let mut rows = std::mem::take(&mut w.rows);
        rows.clear();
        rows.extend(kinds.iter().enumerate().map(|(k, kind)| match kind {
            LevelKind::Dynamics => nb + c,
            _ => tan_h.levels[k].rows(),
        }));
        w.fit(nv, nx, nl, motion_rows, &rows, tan_h);
        w.rows = rows;
        let n = nx + nl;
        g.from_tangent_into(data, q, v, &mut w.x, &mut w.xd)?;
        // Chart map a = T xddot + Tdot xdot.
        w.t.fill(0.0);
        w.t.fixed_view_mut::<3, 3>(0, 0).copy_from(&g.chart.rho(&w.x[3..nb]).transpose());
        w.t.view_mut((3, 3), (3, d)).copy_from(data.j_omega_base());
        for j in 0..model.njoints() {
            w.t[(6 + j, nb + j)] = 1.0;
        }
        g.acceleration_to_tangent_into(data, &w.x, &w.xd, &w.zeros, w.tdot_xd.as_mut_slice())?;
        g.compute_terms(data, &w.x, &w.xd)?;
        // The rotor inertias of the joints (the tangent controller's armature): the
        // chart is the identity on the joint coordinates.
        for (j, a) in ctrl.params.armature.iter().enumerate() {
            data.mass_matrix[(nb + j, nb + j)] += a;
        }
        g.projector_into(data, &w.x, &mut w.proj)?;
        w.xdv.as_mut_slice().copy_from_slice(&w.xd);
        // Velocity-product and gravity forces: N xdot - M (g; 0; 0).
        w.h.copy_from(&data.gravity_force);
        w.h.gemv(1.0, &data.n_matrix, &w.xdv, -1.0);
        // Generalized force of each generator: J_t(a_i)^T g_ik (nx x nl), and contact motion rows.
        let mut r0 = 0;
        for (ci, contact) in ctrl.contacts().iter().enumerate() {
            let (placement, col0) = (ctrl.contact_placement(ci), ctrl.lambda_offset(ci));
            let spec = &contact.spec;
            let frame = &model.frames[spec.frame];
            let in_body = frame.placement.compose(&spec.offset);
            for i in 0..spec.vertices.len() {
                let p = in_body.act_point(&spec.vertices[i]);
                g.point_jacobians_into(data, &w.x, frame.body, &p, &mut w.jac)?;
                for k in 0..spec.generators {
                    let gk: Vector3<f64> = placement.rot * spec.generator(k);
                    let col = col0 - nv + i * spec.generators + k;
                    w.jtg.column_mut(col).gemv_tr(1.0, &w.jac[0], &gk, 0.0);
                }
            }
            let o = in_body.trans;
            g.point_jacobians_into(data, &w.x, frame.body, &o, &mut w.jac)?;
            g.point_jacobians_dot_into(data, &w.x, &w.xd, frame.body, &o, &mut w.jac_dot)?;
            let [jt, _, jr_global] = &w.jac;
            let [jtd, jrd] = &w.jac_dot;
            // Body rotation R_k: Jdot_r^global xdot = R_k Jdot_r^local xdot (the R_k-dot term is w x w = 0).
            let rot = placement.rot * spec.offset.rot.transpose() * frame.placement.rot.transpose();
            let a0 = contact.initial_acceleration.unwrap_or_else(nalgebra::Vector6::zeros) * contact.blend(ctrl.time());
            let gain = contact.damping_gain(ctrl.time());
            let times_xd = |m: &DMatrix<f64>| Vector3::from_fn(|r, _| m.row(r).iter().zip(w.xdv.iter()).map(|(a, b)| a * b).sum());
            let (lin_v, ang_v, lin_d) = (times_xd(jt), times_xd(jr_global), times_xd(jtd));
            let ang_d: Vector3<f64> = rot * times_xd(jrd);
            for r in 0..spec.motion_rows() {
                let (row, vel, drift) = if r < 3 { (jt.row(r), lin_v[r], lin_d[r]) } else { (jr_global.row(r - 3), ang_v[r - 3], ang_d[r - 3]) };
                w.motion.row_mut(r0 + r).copy_from(&row);
                w.motion_rhs[r0 + r] = -drift - gain * vel + a0[r];
            }
            r0 += spec.motion_rows();
        }
        for (k, kind) in kinds.iter().enumerate() {
            let tan = &tan_h.levels[k];
            let level = &mut w.hierarchy.levels[k];
            match kind {
                LevelKind::Dynamics => {
                    // Base rows of A [M xddot - J^T g lambda] = -A h, then G thetaddot = -gamma.
                    // A is the identity but on its chart block (rows and columns 3..nb).
                    level.a.fill(0.0);
                    for r in 0..nb {
                        let mut rhs = 0.0;
                        for s in 0..nb {
                            let p = w.proj[(r, s)];
                            if p == 0.0 {
                                continue;
                            }
                            for j in 0..nx {
                                level.a[(r, j)] += p * data.mass_matrix[(s, j)];
                            }
                            for j in 0..nl {
                                level.a[(r, nx + j)] -= p * w.jtg[(s, j)];
                            }
                            rhs -= p * w.h[s];
                        }
                        level.lb[r] = rhs;
                    }
                    for r in 0..c {
                        for j in 0..d {
                            level.a[(nb + r, 3 + j)] = data.g[(r, j)];
                        }
                        level.lb[nb + r] = -data.gamma[r];
                    }
                    level.ub.copy_from(&level.lb);
                }
                LevelKind::ContactMotion => {
                    level.a.fill(0.0);
                    level.a.view_mut((0, 0), (motion_rows, nx)).copy_from(&w.motion);
                    level.lb.copy_from(&w.motion_rhs);
                    level.ub.copy_from(&w.motion_rhs);
                }
                LevelKind::TorqueLimits => {
                    map_level(tan, &w.t, &w.tdot_xd, nv, nx, level, &mut w.shift);
                    for j in 0..model.njoints() {
                        let r = nb + j;
                        level.a.row_mut(j).fill(0.0);
                        level.a.view_mut((j, 0), (1, nx)).copy_from(&data.mass_matrix.row(r));
                        for i in 0..nl {
                            level.a[(j, nx + i)] = -w.jtg[(r, i)];
                        }
                        let e = model.bodies[j + 1].effort_limit;
                        level.lb[j] = -e - w.h[r];
                        level.ub[j] = e - w.h[r];
                    }
                }
                _ => map_level(tan, &w.t, &w.tdot_xd, nv, nx, level, &mut w.shift),
            }
        }
        debug_assert_eq!(w.hierarchy.n, n);
        let sol = self.solver.solve(&w.hierarchy)?;
        let out = &mut self.out;
        if out.lambda.len() != nl {
            out.lambda = DVector::zeros(nl);
        }
        if out.slacks.len() != sol.slacks.len() || out.slacks.iter().zip(&sol.slacks).any(|(a, b)| a.len() != b.len()) {
            out.slacks = sol.slacks.clone();
        }
        out.xddot.copy_from(&sol.x.rows(0, nx));
        out.lambda.copy_from(&sol.x.rows(nx, nl));
        // qdd = T xddot + Tdot xdot; tau = the joint rows of M xddot + h - J^T g lambda.
        out.ddq.copy_from(&w.tdot_xd);
        out.ddq.gemv(1.0, &w.t, &out.xddot, 1.0);
        for (o, s) in out.slacks.iter_mut().zip(&sol.slacks) {
            o.copy_from(s);
        }
        for j in 0..model.njoints() {
            let r = nb + j;
            let m: f64 = (0..nx).map(|i| data.mass_matrix[(r, i)] * out.xddot[i]).sum();
            let f: f64 = (0..nl).map(|i| w.jtg[(r, i)] * out.lambda[i]).sum();
            out.tau[j] = m + w.h[r] - f;
        }
        out.status = sol.status;
        out.iterations = sol.iterations;
        Ok(&self.out)
    }
}

/// A tangent level `lb <= [A_q A_l] (qdd, lambda) <= ub` on the paper variables
/// into `out`: `A_q (T xddot + Tdot xdot)`, i.e. rows `[A_q T, A_l]` and bounds
/// shifted by `A_q Tdot xdot` (`shift`: scratch of at least the level's rows).
/// `T = diag(R0^T, J_omega^base, 1)` is block diagonal: rows 0..3 map columns
/// 0..3, rows 3..6 columns 3..nb, and the joint rows are the identity.
fn map_level(tan: &Level, t: &DMatrix<f64>, tdot_xd: &DVector<f64>, nv: usize, nx: usize, out: &mut Level, shift: &mut DVector<f64>) {
    let rows = tan.rows();
    let nl = out.a.ncols() - nx;
    let nb = nx - (nv - 6);
    for i in 0..rows {
        for j in 0..nb {
            let (k0, k1) = if j < 3 { (0, 3) } else { (3, 6) };
            out.a[(i, j)] = (k0..k1).map(|k| tan.a[(i, k)] * t[(k, j)]).sum();
        }
        for j in nb..nx {
            out.a[(i, j)] = tan.a[(i, j - nb + 6)];
        }
        for j in 0..nl {
            out.a[(i, nx + j)] = tan.a[(i, nv + j)];
        }
    }
    let aq = tan.a.view((0, 0), (rows, nv));
    let mut shift = shift.rows_mut(0, rows);
    shift.gemv(1.0, &aq, tdot_xd, 0.0);
    for i in 0..rows {
        out.lb[i] = tan.lb[i] - shift[i];
        out.ub[i] = tan.ub[i] - shift[i];
    }
}
