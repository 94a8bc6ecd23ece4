//! The free-floating dynamics of Bouyarmane & Kheddar by Gauss' principle of
//! least constraint, on the paper's own coordinates `x = (x0, theta0, qhat)`
//! (eq. (1)), for any SO(3) chart of the base orientation ([`Chart`]).
//!
//! Algorithm IV of the paper: `J_omega` (eq. (10), (13)); the hatted (base
//! relative) Jacobians of each body from standard kinematics; the free-floating
//! Jacobians (14), (16), (17); the CoM inertias (21); `M` (25) and `N` (26);
//! then the equation of motion with the chart constraint and its multiplier
//! (27)-(35).
//!
//! Generalization of the multiplier. The paper writes the quaternion case with
//! one multiplier. Here the chart's constraints are `C(theta) = 0` with `c = d - 3`
//! rows, twice differentiated to `G thetaddot + gamma = 0` ([`Chart::constraint_jacobian`]).
//! Gauss' principle with these constraints gives
//! `M xddot + N xdot = M (g; 0; 0) + (0; 0; u) + sum J_t(a)^T f + G_full^T lambda`
//! with `lambda` in R^c and `G_full = [0 G 0]`. For the quaternion `G = theta^T`
//! and this is eq. (32). Premultiplying by `(G G^T)^-1 G_full` gives
//! `lambda = (G G^T)^-1 G_full [M xddot + N xdot - M (g;0;0) - (0;0;u) - sum J^T f]`,
//! eq. (33), and `A = 1 - G_full^T (G G^T)^-1 G_full` (the orthogonal projector
//! onto the constraint's tangent space; eq. (34) when `|theta| = 1`) turns it into
//! eq. (35). For the rotation matrix, `c = 6` and `lambda` is a 6-vector, one entry
//! per distinct entry of the symmetric `R^T R - 1`.
//!
//! What `lambda` turns out to be. `M` of eq. (25) is singular: every body
//! Jacobian annihilates the kernel `n` of `J_omega` (a chart direction that does
//! not rotate the base), so `M n = 0`, `N^T n = 0` and `J^T f . n = 0`.
//! Projecting eq. (32) on `n` then gives `(G n) lambda = 0`, and `G n != 0`
//! because `J_omega` is injective on the constraint's tangent space. So the
//! multiplier is zero for every state and force, and the constraint only
//! selects the component of `thetaddot` along `n`. The saddle-point solve still
//! computes `lambda`, and the tests check that the closed form (33) agrees.
//!
//! Note on the paper's typesetting: eq. (33) premultiplies by `q^T`, meaning
//! `(S^T S q)^T`, and its sign of the `u` term is a misprint; (34) likewise
//! means `S^T S q (S^T S q)^T`. The code follows the derivation, not the typo.

pub mod chart;
mod solve;
mod tangent;

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

pub use chart::Chart;
use chart::{j_omega_column, j_omega_column_dot, MAX_D};

use crate::check;
use crate::error::{DynamicsError, Result};
use crate::kinematics::joint_transform;
use crate::model::{JointKind, Model};

/// A force applied at a point of a body: `point` in body axes, `force` in world axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointForce {
    pub body: usize,
    pub point: Vector3<f64>,
    pub force: Vector3<f64>,
}

/// Whether `J_omega` maps chart rates to the world-frame or base-frame angular velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OmegaFrame {
    Global,
    Base,
}

/// The Gauss-principle model of a floating-base [`Model`] on one chart.
#[derive(Clone, Debug)]
pub struct GaussModel {
    pub model: Arc<Model>,
    pub chart: Chart,
    /// `3 + d + m`, the size of `x`.
    pub nx: usize,
    /// Columns of `x` that move each body: `x0`, `theta0`, then the supporting joints.
    columns: Vec<Vec<usize>>,
}

/// Workspace of [`GaussModel`]: per-body kinematics and the dynamics terms.
#[derive(Clone, Debug)]
pub struct GaussData {
    /// `R0 = rho(theta)` and its time derivative.
    pub r0: Matrix3<f64>,
    pub r0_dot: Matrix3<f64>,
    /// Columns of `J_omega^global` (first d entries), eq. (10), and their time derivatives.
    pub j_omega: [Vector3<f64>; MAX_D],
    pub j_omega_dot: [Vector3<f64>; MAX_D],
    /// Mass matrix `M` (eq. (25)) and `N` (eq. (26)), nx x nx.
    pub mass_matrix: DMatrix<f64>,
    pub n_matrix: DMatrix<f64>,
    /// Constraint Jacobian `G` (c x d) and bias `gamma` (c).
    pub g: DMatrix<f64>,
    pub gamma: DVector<f64>,
    /// Generalized force of gravity `M (g; 0; 0)` and of the contacts `sum J_t(a)^T f`.
    pub gravity_force: DVector<f64>,
    pub contact_force: DVector<f64>,
    /// Forward-dynamics outputs.
    pub xddot: DVector<f64>,
    pub lambda: DVector<f64>,
    dr: [Matrix3<f64>; MAX_D],
    dr_dot: [Matrix3<f64>; MAX_D],
    rel_rot: Vec<Matrix3<f64>>,
    rel_pos: Vec<Vector3<f64>>,
    rel_omega: Vec<Vector3<f64>>,
    rel_vel: Vec<Vector3<f64>>,
    axis: Vec<Vector3<f64>>,
    /// Compact per-body Jacobians at the CoM (3 x columns) and derivatives.
    jt: Vec<DMatrix<f64>>,
    jr: Vec<DMatrix<f64>>,
    jt_dot: Vec<DMatrix<f64>>,
    jr_dot: Vec<DMatrix<f64>>,
    /// Scratch: a 3 x w buffer and the stacked 6 x w factors of `M` and `N` per body.
    scratch: Vec<DMatrix<f64>>,
    stack_a: Vec<Vec<Vector6<f64>>>,
    stack_b: Vec<Vec<Vector6<f64>>>,
    kkt: DMatrix<f64>,
    kkt_rhs: DVector<f64>,
    /// The base terms of the tangent-space conversions ([`tangent`]).
    base: tangent::BaseTerms,
    /// Zero rates (nx): the kinematics of the point Jacobians, at rest.
    zeros: Vec<f64>,
    /// `G G^T` (c x c), its LU scratch and a column of `(G G^T)^-1 G`: the projector.
    ggt: DMatrix<f64>,
    ggt_lu: DMatrix<f64>,
    ggt_col: DVector<f64>,
}

impl GaussData {
    /// `J_omega^base(theta)` (3 x d) at the `theta` of the last
    /// [`GaussModel::from_tangent_into`].
    pub fn j_omega_base(&self) -> &DMatrix<f64> {
        self.base.j_omega_base()
    }
}

impl GaussModel {
    /// Builds the Gauss model of a floating-base model on `chart`.
    pub fn new(model: Arc<Model>, chart: Chart) -> Result<Self> {
        if !model.floating_base {
            return Err(DynamicsError::InvalidValue {
                name: "model".into(),
                reason: "the Gauss formulation needs a floating base (load with floating_base=True)".into(),
            });
        }
        let d = chart.dim();
        let nx = 3 + d + model.njoints();
        let columns = model
            .bodies
            .iter()
            .map(|b| {
                let mut c: Vec<usize> = (0..3 + d).collect();
                c.extend(b.support.iter().filter(|&&s| s >= 6).map(|&s| s - 6 + 3 + d));
                c
            })
            .collect();
        Ok(GaussModel { model, chart, nx, columns })
    }

    /// Chart dimension `d`.
    pub fn dim(&self) -> usize {
        self.chart.dim()
    }

    /// Number of chart constraints `c = d - 3`.
    pub fn n_constraints(&self) -> usize {
        self.chart.n_constraints()
    }

    /// Number of actuated joints `m`.
    pub fn n_joints(&self) -> usize {
        self.model.njoints()
    }

    /// Allocates a workspace.
    pub fn data(&self) -> GaussData {
        let (nx, d, c, nb) = (self.nx, self.dim(), self.n_constraints(), self.model.nbodies());
        let width = |k: usize| self.columns[k].len();
        let per_body = |rows: fn(usize) -> usize| (0..nb).map(|k| DMatrix::zeros(rows(width(k)), width(k))).collect::<Vec<_>>();
        GaussData {
            r0: Matrix3::identity(),
            r0_dot: Matrix3::zeros(),
            j_omega: [Vector3::zeros(); MAX_D],
            j_omega_dot: [Vector3::zeros(); MAX_D],
            mass_matrix: DMatrix::zeros(nx, nx),
            n_matrix: DMatrix::zeros(nx, nx),
            g: DMatrix::zeros(c, d),
            gamma: DVector::zeros(c),
            gravity_force: DVector::zeros(nx),
            contact_force: DVector::zeros(nx),
            xddot: DVector::zeros(nx),
            lambda: DVector::zeros(c),
            dr: [Matrix3::zeros(); MAX_D],
            dr_dot: [Matrix3::zeros(); MAX_D],
            rel_rot: vec![Matrix3::identity(); nb],
            rel_pos: vec![Vector3::zeros(); nb],
            rel_omega: vec![Vector3::zeros(); nb],
            rel_vel: vec![Vector3::zeros(); nb],
            axis: vec![Vector3::zeros(); nb],
            jt: per_body(|_| 3),
            jr: per_body(|_| 3),
            jt_dot: per_body(|_| 3),
            jr_dot: per_body(|_| 3),
            scratch: per_body(|_| 3),
            stack_a: (0..nb).map(|k| vec![Vector6::zeros(); width(k)]).collect(),
            stack_b: (0..nb).map(|k| vec![Vector6::zeros(); width(k)]).collect(),
            kkt: DMatrix::zeros(nx + c, nx + c),
            kkt_rhs: DVector::zeros(nx + c),
            base: tangent::BaseTerms::new(d, c),
            zeros: vec![0.0; nx],
            ggt: DMatrix::zeros(c, c),
            ggt_lu: DMatrix::zeros(c, c),
            ggt_col: DVector::zeros(c),
        }
    }

    fn check_x(&self, name: &str, x: &[f64]) -> Result<()> {
        check::vector(name, x, self.nx)
    }

    /// `J_omega` at `theta` (3 x d): eq. (10) for `Global`, eq. (13) for `Base`.
    pub fn j_omega(&self, theta: &[f64], frame: OmegaFrame) -> Result<DMatrix<f64>> {
        check::vector("theta", theta, self.dim())?;
        let r = self.chart.rho(theta);
        let mut dr = [Matrix3::zeros(); MAX_D];
        self.chart.d_rho(theta, &mut dr);
        let mut out = DMatrix::zeros(3, self.dim());
        for i in 0..self.dim() {
            let col = j_omega_column(&r, &dr[i]);
            let col = if frame == OmegaFrame::Base { r.tr_mul(&col) } else { col };
            out.column_mut(i).copy_from(&col);
        }
        Ok(out)
    }

    /// Chart constraint `C(theta(x))` (Table II).
    pub fn constraint(&self, x: &[f64]) -> Result<DVector<f64>> {
        self.check_x("x", x)?;
        let mut out = DVector::zeros(self.n_constraints());
        self.chart.constraint(&x[3..3 + self.dim()], out.as_mut_slice());
        Ok(out)
    }

    /// Base and per-body kinematics at `(x, xdot)`: steps 1-3 of the paper's algorithm.
    fn kinematics(&self, data: &mut GaussData, x: &[f64], xd: &[f64]) {
        let d = self.dim();
        let (th, thd) = (&x[3..3 + d], &xd[3..3 + d]);
        let chart = self.chart;
        data.r0 = chart.rho(th);
        chart.d_rho(th, &mut data.dr);
        chart.d_rho_dot(th, thd, &mut data.dr_dot);
        data.r0_dot = Matrix3::zeros();
        for i in 0..d {
            data.r0_dot += data.dr[i] * thd[i];
        }
        for i in 0..d {
            data.j_omega[i] = j_omega_column(&data.r0, &data.dr[i]);
            data.j_omega_dot[i] = j_omega_column_dot(&data.r0, &data.r0_dot, &data.dr[i], &data.dr_dot[i]);
        }
        // Kinematics relative to the base, in base axes (the "hatted" quantities).
        let qo = 3 + d;
        let model = &self.model;
        for k in 1..model.nbodies() {
            let b = &model.bodies[k];
            let p = b.parent.expect("non-root body has a parent");
            let j = k - 1;
            let local = joint_transform(model, k, x[qo + j]);
            let (pr, pp, pw, pv) = (data.rel_rot[p], data.rel_pos[p], data.rel_omega[p], data.rel_vel[p]);
            let rot = pr * local.rot;
            let pos = pr * local.trans + pp;
            let axis = rot * b.axis;
            let rate = xd[qo + j];
            let mut vel = pv + pw.cross(&(pos - pp));
            let mut omega = pw;
            match b.kind {
                JointKind::Revolute => omega += axis * rate,
                JointKind::Prismatic => vel += axis * rate,
                JointKind::Root => {}
            }
            data.rel_rot[k] = rot;
            data.rel_pos[k] = pos;
            data.rel_omega[k] = omega;
            data.rel_vel[k] = vel;
            data.axis[k] = axis;
        }
    }

    /// Compact free-floating Jacobians of body `k` at body point `p` (eq. (14), (16))
    /// into `jt`, `jr` (3 x columns), and optionally their time derivatives.
    fn body_jacobians(
        &self,
        data: &GaussData,
        k: usize,
        p: &Vector3<f64>,
        jt: &mut DMatrix<f64>,
        jr: &mut DMatrix<f64>,
        dots: Option<(&mut DMatrix<f64>, &mut DMatrix<f64>)>,
    ) {
        let d = self.dim();
        let model = &self.model;
        let (r0, r0d) = (data.r0, data.r0_dot);
        let (rel_r, rel_w) = (data.rel_rot[k], data.rel_omega[k]);
        let p0 = rel_r * p + data.rel_pos[k];
        let p0_dot = data.rel_vel[k] + rel_w.cross(&(rel_r * p));
        // r = x_k + R_k p - x0 = R0 p^0 and its rate.
        let r = r0 * p0;
        let r_dot = r0d * p0 + r0 * p0_dot;
        let rk = r0 * rel_r;
        let rk_dot = r0d * rel_r + r0 * (crate::spatial::skew(&rel_w) * rel_r);
        jt.fill(0.0);
        jr.fill(0.0);
        for a in 0..3 {
            jt[(a, a)] = 1.0;
        }
        for i in 0..d {
            let jw = data.j_omega[i];
            jt.fixed_view_mut::<3, 1>(0, 3 + i).copy_from(&(-r.cross(&jw)));
            jr.fixed_view_mut::<3, 1>(0, 3 + i).copy_from(&rk.tr_mul(&jw));
        }
        let support = &model.bodies[k].support;
        let joints = support.iter().filter(|&&s| s >= 6).map(|&s| s - 5);
        for (c, body) in joints.clone().enumerate() {
            let col = 3 + d + c;
            let (axis, origin) = (data.axis[body], data.rel_pos[body]);
            let (lin, ang) = match model.bodies[body].kind {
                JointKind::Revolute => (axis.cross(&(p0 - origin)), rel_r.tr_mul(&axis)),
                _ => (axis, Vector3::zeros()),
            };
            jt.fixed_view_mut::<3, 1>(0, col).copy_from(&(r0 * lin));
            jr.fixed_view_mut::<3, 1>(0, col).copy_from(&ang);
        }
        let Some((jtd, jrd)) = dots else { return };
        jtd.fill(0.0);
        jrd.fill(0.0);
        for i in 0..d {
            let jw = data.j_omega[i];
            let jwd = data.j_omega_dot[i];
            jtd.fixed_view_mut::<3, 1>(0, 3 + i).copy_from(&(-r_dot.cross(&jw) - r.cross(&jwd)));
            jrd.fixed_view_mut::<3, 1>(0, 3 + i).copy_from(&(rk_dot.tr_mul(&jw) + rk.tr_mul(&jwd)));
        }
        for (c, body) in joints.enumerate() {
            let col = 3 + d + c;
            let (axis, origin) = (data.axis[body], data.rel_pos[body]);
            let axis_dot = data.rel_omega[body].cross(&axis);
            let (lin, lin_dot, ang_dot) = match model.bodies[body].kind {
                JointKind::Revolute => (
                    axis.cross(&(p0 - origin)),
                    axis_dot.cross(&(p0 - origin)) + axis.cross(&(p0_dot - data.rel_vel[body])),
                    rel_r.tr_mul(&(axis_dot - rel_w.cross(&axis))),
                ),
                _ => (axis, axis_dot, Vector3::zeros()),
            };
            jtd.fixed_view_mut::<3, 1>(0, col).copy_from(&(r0d * lin + r0 * lin_dot));
            jrd.fixed_view_mut::<3, 1>(0, col).copy_from(&ang_dot);
        }
    }

    /// Full free-floating Jacobians of a body point (3 x nx each):
    /// `J_t(p)` (eq. (14)), `J_r^local` (eq. (16)) and `J_r^global = R_k J_r^local` (eq. (17)).
    pub fn point_jacobians(
        &self,
        data: &mut GaussData,
        x: &[f64],
        body: usize,
        point: &Vector3<f64>,
    ) -> Result<[DMatrix<f64>; 3]> {
        let mut out = [DMatrix::zeros(3, self.nx), DMatrix::zeros(3, self.nx), DMatrix::zeros(3, self.nx)];
        self.point_jacobians_into(data, x, body, point, &mut out)?;
        Ok(out)
    }

    /// [`Self::point_jacobians`] into `out` (three 3 x nx matrices), on the buffers
    /// of `data` (no allocation).
    pub fn point_jacobians_into(&self, data: &mut GaussData, x: &[f64], body: usize, point: &Vector3<f64>, out: &mut [DMatrix<f64>; 3]) -> Result<()> {
        self.check_x("x", x)?;
        self.check_body(body)?;
        self.check_outputs(out)?;
        let zeros = std::mem::take(&mut data.zeros);
        self.kinematics(data, x, &zeros);
        data.zeros = zeros;
        let (mut jt, mut jr) = (std::mem::take(&mut data.scratch[body]), std::mem::take(&mut data.jr[body]));
        self.body_jacobians(data, body, point, &mut jt, &mut jr, None);
        let rk = data.r0 * data.rel_rot[body];
        for o in out.iter_mut() {
            o.fill(0.0);
        }
        for (c, &col) in self.columns[body].iter().enumerate() {
            let jrg = rk * Vector3::new(jr[(0, c)], jr[(1, c)], jr[(2, c)]);
            for a in 0..3 {
                out[0][(a, col)] = jt[(a, c)];
                out[1][(a, col)] = jr[(a, c)];
                out[2][(a, col)] = jrg[a];
            }
        }
        data.scratch[body] = jt;
        data.jr[body] = jr;
        Ok(())
    }

    /// Time derivatives of `J_t(p)` and `J_r^local` along `xdot` (3 x nx each).
    pub fn point_jacobians_dot(
        &self,
        data: &mut GaussData,
        x: &[f64],
        xdot: &[f64],
        body: usize,
        point: &Vector3<f64>,
    ) -> Result<[DMatrix<f64>; 2]> {
        let mut out = [DMatrix::zeros(3, self.nx), DMatrix::zeros(3, self.nx)];
        self.point_jacobians_dot_into(data, x, xdot, body, point, &mut out)?;
        Ok(out)
    }

    /// [`Self::point_jacobians_dot`] into `out` (two 3 x nx matrices), on the
    /// buffers of `data` (no allocation).
    pub fn point_jacobians_dot_into(
        &self,
        data: &mut GaussData,
        x: &[f64],
        xdot: &[f64],
        body: usize,
        point: &Vector3<f64>,
        out: &mut [DMatrix<f64>; 2],
    ) -> Result<()> {
        self.check_x("x", x)?;
        self.check_x("xdot", xdot)?;
        self.check_body(body)?;
        self.check_outputs(out)?;
        self.kinematics(data, x, xdot);
        let (mut jt, mut jr) = (std::mem::take(&mut data.scratch[body]), std::mem::take(&mut data.jr[body]));
        let (mut jtd, mut jrd) = (std::mem::take(&mut data.jt_dot[body]), std::mem::take(&mut data.jr_dot[body]));
        self.body_jacobians(data, body, point, &mut jt, &mut jr, Some((&mut jtd, &mut jrd)));
        for o in out.iter_mut() {
            o.fill(0.0);
        }
        for (c, &col) in self.columns[body].iter().enumerate() {
            for a in 0..3 {
                out[0][(a, col)] = jtd[(a, c)];
                out[1][(a, col)] = jrd[(a, c)];
            }
        }
        data.scratch[body] = jt;
        data.jr[body] = jr;
        data.jt_dot[body] = jtd;
        data.jr_dot[body] = jrd;
        Ok(())
    }

    fn check_outputs(&self, out: &[DMatrix<f64>]) -> Result<()> {
        if out.iter().any(|o| o.shape() != (3, self.nx)) {
            return Err(DynamicsError::InvalidValue { name: "out".into(), reason: format!("every output must be 3 x {}", self.nx) });
        }
        Ok(())
    }

    fn check_body(&self, body: usize) -> Result<()> {
        if body >= self.model.nbodies() {
            return Err(DynamicsError::InvalidValue {
                name: "body".into(),
                reason: format!("index {body} out of range (the model has {} bodies)", self.model.nbodies()),
            });
        }
        Ok(())
    }

    /// `M` (eq. (25)), `N` (eq. (26)), `G`, `gamma` and the gravity force into `data`.
    pub fn compute_terms(&self, data: &mut GaussData, x: &[f64], xdot: &[f64]) -> Result<()> {
        self.check_x("x", x)?;
        self.check_x("xdot", xdot)?;
        if self.chart == Chart::Quaternion && x[3..7].iter().all(|v| *v == 0.0) {
            return Err(DynamicsError::InvalidValue { name: "x[3..7]".into(), reason: "the quaternion is zero".into() });
        }
        self.kinematics(data, x, xdot);
        data.mass_matrix.fill(0.0);
        data.n_matrix.fill(0.0);
        for k in 0..self.model.nbodies() {
            let inertia = &self.model.bodies[k].inertia;
            if inertia.mass == 0.0 {
                continue;
            }
            let (com, i_com, m) = (inertia.com(), inertia.i_com(), inertia.mass);
            let (mut jt, mut jr) = (std::mem::take(&mut data.jt[k]), std::mem::take(&mut data.jr[k]));
            let (mut jtd, mut jrd) = (std::mem::take(&mut data.jt_dot[k]), std::mem::take(&mut data.jr_dot[k]));
            self.body_jacobians(data, k, &com, &mut jt, &mut jr, Some((&mut jtd, &mut jrd)));
            let cols = &self.columns[k];
            let (a6, b6) = (&mut data.stack_a[k], &mut data.stack_b[k]);
            // omega_k (body axes) = J_r xdot, and I_c omega.
            let mut omega = Vector3::zeros();
            for (c, &col) in cols.iter().enumerate() {
                omega += Vector3::new(jr[(0, c)], jr[(1, c)], jr[(2, c)]) * xdot[col];
            }
            let iwx = crate::spatial::skew(&(i_com * omega));
            // A = [J_t; J_r]. M += A^T [m J_t; I_c J_r] (eq. (25)) and
            // N += A^T [m Jdot_t; I_c Jdot_r - [(I_c w) x] J_r] (eq. (26)), column by column.
            let w = cols.len();
            for c in 0..w {
                let t = Vector3::new(jt[(0, c)], jt[(1, c)], jt[(2, c)]);
                let r = Vector3::new(jr[(0, c)], jr[(1, c)], jr[(2, c)]);
                let ir = i_com * r;
                a6[c] = Vector6::new(t.x, t.y, t.z, r.x, r.y, r.z);
                b6[c] = Vector6::new(m * t.x, m * t.y, m * t.z, ir.x, ir.y, ir.z);
            }
            let nx = self.nx;
            {
                // M is symmetric: the upper triangle of A^T B, mirrored.
                let mm = data.mass_matrix.as_mut_slice();
                for j in 0..w {
                    for i in 0..=j {
                        let v = a6[i].dot(&b6[j]);
                        mm[cols[i] + cols[j] * nx] += v;
                        if i != j {
                            mm[cols[j] + cols[i] * nx] += v;
                        }
                    }
                }
            }
            for c in 0..w {
                let td = Vector3::new(jtd[(0, c)], jtd[(1, c)], jtd[(2, c)]);
                let r = Vector3::new(jr[(0, c)], jr[(1, c)], jr[(2, c)]);
                let rd = Vector3::new(jrd[(0, c)], jrd[(1, c)], jrd[(2, c)]);
                let n_ang = i_com * rd - iwx * r;
                b6[c] = Vector6::new(m * td.x, m * td.y, m * td.z, n_ang.x, n_ang.y, n_ang.z);
            }
            let nm = data.n_matrix.as_mut_slice();
            // The x0 columns of Jdot_t and J_r are zero, so B's first 3 columns are: skip them.
            for j in 3..w {
                for i in 0..w {
                    nm[cols[i] + cols[j] * nx] += a6[i].dot(&b6[j]);
                }
            }
            data.jt[k] = jt;
            data.jr[k] = jr;
            data.jt_dot[k] = jtd;
            data.jr_dot[k] = jrd;
        }
        let d = self.dim();
        self.chart.constraint_jacobian(&x[3..3 + d], &xdot[3..3 + d], &mut data.g, &mut data.gamma);
        // M (g; 0; 0): the x0 columns of M times gravity.
        let gvec = self.model.gravity;
        for r in 0..self.nx {
            data.gravity_force[r] = (0..3).map(|a| data.mass_matrix[(r, a)] * gvec[a]).sum();
        }
        Ok(())
    }

    /// `sum_k sum_i J_tk(a_ki)^T f_ki` into `data.contact_force` (after `kinematics`).
    fn contact_forces(&self, data: &mut GaussData, contacts: &[PointForce]) -> Result<()> {
        data.contact_force.fill(0.0);
        for (n, c) in contacts.iter().enumerate() {
            self.check_body(c.body)?;
            let finite = c.point.iter().chain(c.force.iter()).all(|v| v.is_finite());
            if !finite {
                return Err(DynamicsError::NonFinite { name: format!("contacts[{n}]"), index: 0, value: f64::NAN });
            }
            let mut jt = std::mem::take(&mut data.scratch[c.body]);
            let mut jr = std::mem::take(&mut data.jt_dot[c.body]);
            self.body_jacobians(data, c.body, &c.point, &mut jt, &mut jr, None);
            for (col_idx, &col) in self.columns[c.body].iter().enumerate() {
                data.contact_force[col] += (0..3).map(|a| jt[(a, col_idx)] * c.force[a]).sum::<f64>();
            }
            data.scratch[c.body] = jt;
            data.jt_dot[c.body] = jr;
        }
        Ok(())
    }

    /// Forward dynamics: `xddot` and the multiplier `lambda` from the joint
    /// torques `u` and point forces, solving eq. (32) with eq. (30) (generalized
    /// to any chart, see the module doc) as one saddle-point system.
    pub fn forward<'a>(
        &self,
        data: &'a mut GaussData,
        x: &[f64],
        xdot: &[f64],
        u: &[f64],
        contacts: &[PointForce],
    ) -> Result<(&'a DVector<f64>, &'a DVector<f64>)> {
        check::vector("u", u, self.n_joints())?;
        self.compute_terms(data, x, xdot)?;
        self.contact_forces(data, contacts)?;
        let (nx, d, c) = (self.nx, self.dim(), self.n_constraints());
        data.kkt.fill(0.0);
        data.kkt.view_mut((0, 0), (nx, nx)).copy_from(&data.mass_matrix);
        for i in 0..c {
            for j in 0..d {
                data.kkt[(nx + i, 3 + j)] = data.g[(i, j)];
                data.kkt[(3 + j, nx + i)] = -data.g[(i, j)];
            }
        }
        for r in 0..nx {
            let nxd: f64 = (0..nx).map(|k| data.n_matrix[(r, k)] * xdot[k]).sum();
            let ur = if r >= 3 + d { u[r - 3 - d] } else { 0.0 };
            data.kkt_rhs[r] = data.gravity_force[r] + ur + data.contact_force[r] - nxd;
        }
        for i in 0..c {
            data.kkt_rhs[nx + i] = -data.gamma[i];
        }
        solve::lu_solve_in_place(&mut data.kkt, &mut data.kkt_rhs).map_err(|_| {
            DynamicsError::Numerical(format!(
                "Gauss forward dynamics on the {} chart: singular system{}",
                self.chart.name(),
                if self.chart == Chart::Rpy { " (roll-pitch-yaw gimbal lock at pitch = +-pi/2)" } else { "" }
            ))
        })?;
        data.xddot.copy_from(&data.kkt_rhs.rows(0, nx));
        data.lambda.copy_from(&data.kkt_rhs.rows(nx, c));
        Ok((&data.xddot, &data.lambda))
    }

    /// Inverse dynamics: the generalized force `tau_x = M xddot + N xdot -
    /// M (g;0;0) - sum J^T f` split as eq. (32): joint torques `u` (its joint
    /// rows), the multiplier `lambda` (eq. (33), generalized), and the residual
    /// base force `A tau_x` on the `3 + d` base rows, which is zero when `xddot`
    /// is a motion the unactuated base can have.
    pub fn inverse(
        &self,
        data: &mut GaussData,
        x: &[f64],
        xdot: &[f64],
        xddot: &[f64],
        contacts: &[PointForce],
    ) -> Result<InverseDynamics> {
        self.check_x("xddot", xddot)?;
        self.compute_terms(data, x, xdot)?;
        self.contact_forces(data, contacts)?;
        let (nx, d, c) = (self.nx, self.dim(), self.n_constraints());
        let xd = DVector::from_column_slice(xdot);
        let xdd = DVector::from_column_slice(xddot);
        let tau = &data.mass_matrix * xdd + &data.n_matrix * xd - &data.gravity_force - &data.contact_force;
        let tau_theta = tau.rows(3, d).into_owned();
        let lambda = if c > 0 {
            let ggt = &data.g * data.g.transpose();
            ggt.cholesky()
                .ok_or_else(|| DynamicsError::Numerical("constraint Jacobian G G^T is singular".into()))?
                .solve(&(&data.g * &tau_theta))
        } else {
            DVector::zeros(0)
        };
        let mut base = DVector::zeros(3 + d);
        base.rows_mut(0, 3).copy_from(&tau.rows(0, 3));
        let theta_res = tau_theta - data.g.transpose() * &lambda;
        base.rows_mut(3, d).copy_from(&theta_res);
        Ok(InverseDynamics { u: tau.rows(3 + d, nx - 3 - d).into_owned(), lambda, base_residual: base })
    }

    /// The projector `A = 1 - G_full^T (G G^T)^-1 G_full` of eq. (34), nx x nx.
    pub fn projector(&self, x: &[f64]) -> Result<DMatrix<f64>> {
        let mut a = DMatrix::zeros(self.nx, self.nx);
        self.projector_into(&mut self.data(), x, &mut a)?;
        Ok(a)
    }

    /// [`Self::projector`] into `a` (nx x nx), on the buffers of `data` (no allocation).
    pub fn projector_into(&self, data: &mut GaussData, x: &[f64], a: &mut DMatrix<f64>) -> Result<()> {
        self.check_x("x", x)?;
        if a.shape() != (self.nx, self.nx) {
            return Err(DynamicsError::InvalidValue { name: "a".into(), reason: format!("must be {0} x {0}", self.nx) });
        }
        let (d, c) = (self.dim(), self.n_constraints());
        a.fill_with_identity();
        if c == 0 {
            return Ok(());
        }
        let zeros = [0.0; MAX_D];
        let t = &mut data.base;
        self.chart.constraint_jacobian(&x[3..3 + d], &zeros[..d], &mut t.g, &mut t.gamma);
        let g = &t.g;
        for r in 0..c {
            for q in 0..c {
                data.ggt[(r, q)] = (0..d).map(|i| g[(r, i)] * g[(q, i)]).sum();
            }
        }
        // Column j of Z = (G G^T)^-1 G, then A[3.., 3 + j] -= G^T Z_j.
        for j in 0..d {
            data.ggt_lu.copy_from(&data.ggt);
            data.ggt_col.copy_from(&g.column(j));
            solve::lu_solve_in_place(&mut data.ggt_lu, &mut data.ggt_col)
                .map_err(|_| DynamicsError::Numerical("constraint Jacobian G G^T is singular".into()))?;
            for i in 0..d {
                let p: f64 = (0..c).map(|r| g[(r, i)] * data.ggt_col[r]).sum();
                a[(3 + i, 3 + j)] -= p;
            }
        }
        Ok(())
    }
}

/// Result of [`GaussModel::inverse`].
#[derive(Clone, Debug, PartialEq)]
pub struct InverseDynamics {
    pub u: DVector<f64>,
    pub lambda: DVector<f64>,
    pub base_residual: DVector<f64>,
}

