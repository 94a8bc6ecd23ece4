//! Explicit conversions between the paper's coordinates `(x, xdot, xddot)` and
//! Pinocchio's tangent space `(q, v, a)`.
//!
//! Positions: `q = (x0, quat_xyzw(rho(theta)), qhat)`. Velocities:
//! `v_lin = R0^T x0dot`, `omega = J_omega^base thetadot` (eq. (2), (13)),
//! joint rates unchanged. Backwards, `thetadot` solves the square system
//! `[J_omega^base; G] thetadot = [omega; 0]`: the rate that produces `omega`
//! while staying tangent to the chart's constraint manifold (for roll-pitch-yaw,
//! `G` is empty and the system is singular at gimbal lock). Accelerations follow
//! by differentiating: `a_lin = Rdot0^T x0dot + R0^T x0ddot`,
//! `omegadot = Jdot_omega^base thetadot + J_omega^base thetaddot`, with
//! `thetaddot` from `[J_omega^base; G] thetaddot = [omegadot - Jdot thetadot; -gamma]`.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::chart::{j_omega_column, j_omega_column_dot, MAX_D};
use super::GaussModel;
use crate::check;
use crate::error::{DynamicsError, Result};
use crate::kinematics::{base_placement, check_configuration};

/// Base orientation terms of one chart at `(theta, thetadot)`; a buffer of
/// [`super::GaussData`], rewritten by [`GaussModel::base_terms_into`].
#[derive(Clone, Debug)]
pub(super) struct BaseTerms {
    r0: Matrix3<f64>,
    r0_dot: Matrix3<f64>,
    /// `J_omega^base` and its time derivative (3 x d).
    jb: DMatrix<f64>,
    jb_dot: DMatrix<f64>,
    pub(super) g: DMatrix<f64>,
    pub(super) gamma: DVector<f64>,
    /// The square system `[J_omega^base; G]` of the chart rates and its right-hand side.
    rates: DMatrix<f64>,
    rates_rhs: DVector<f64>,
}

impl BaseTerms {
    pub(super) fn new(d: usize, c: usize) -> Self {
        BaseTerms {
            r0: Matrix3::identity(),
            r0_dot: Matrix3::zeros(),
            jb: DMatrix::zeros(3, d),
            jb_dot: DMatrix::zeros(3, d),
            g: DMatrix::zeros(c, d),
            gamma: DVector::zeros(c),
            rates: DMatrix::zeros(d, d),
            rates_rhs: DVector::zeros(d),
        }
    }

    /// `J_omega^base` (3 x d) of the last [`GaussModel::base_terms_into`].
    pub(super) fn j_omega_base(&self) -> &DMatrix<f64> {
        &self.jb
    }
}

impl GaussModel {
    fn base_terms(&self, th: &[f64], thd: &[f64]) -> BaseTerms {
        let mut t = BaseTerms::new(self.dim(), self.n_constraints());
        self.base_terms_into(th, thd, &mut t);
        t
    }

    /// The base terms at `(theta, thetadot)` into `t` (no allocation).
    pub(super) fn base_terms_into(&self, th: &[f64], thd: &[f64], t: &mut BaseTerms) {
        let d = self.dim();
        t.r0 = self.chart.rho(th);
        let (mut dr, mut drd) = ([Matrix3::zeros(); MAX_D], [Matrix3::zeros(); MAX_D]);
        self.chart.d_rho(th, &mut dr);
        self.chart.d_rho_dot(th, thd, &mut drd);
        t.r0_dot = (0..d).fold(Matrix3::zeros(), |acc, i| acc + dr[i] * thd[i]);
        let (r0, r0_dot) = (t.r0, t.r0_dot);
        for i in 0..d {
            let jg = j_omega_column(&r0, &dr[i]);
            let jg_dot = j_omega_column_dot(&r0, &r0_dot, &dr[i], &drd[i]);
            t.jb.column_mut(i).copy_from(&r0.tr_mul(&jg));
            t.jb_dot.column_mut(i).copy_from(&(r0_dot.tr_mul(&jg) + r0.tr_mul(&jg_dot)));
        }
        self.chart.constraint_jacobian(th, thd, &mut t.g, &mut t.gamma);
    }

    /// Solves `[J_omega^base; G] y = [top; bottom]` for the chart rates.
    fn solve_rates(&self, t: &BaseTerms, top: &Vector3<f64>, bottom: &DVector<f64>) -> Result<DVector<f64>> {
        let mut t = t.clone();
        self.solve_rates_in_place(&mut t, top, bottom.as_slice())?;
        Ok(t.rates_rhs)
    }

    /// [`Self::solve_rates`] into `t.rates_rhs`, on `t`'s own buffers (no allocation).
    fn solve_rates_in_place(&self, t: &mut BaseTerms, top: &Vector3<f64>, bottom: &[f64]) -> Result<()> {
        let (d, c) = (self.dim(), self.n_constraints());
        t.rates.view_mut((0, 0), (3, d)).copy_from(&t.jb);
        t.rates.view_mut((3, 0), (c, d)).copy_from(&t.g);
        t.rates_rhs.rows_mut(0, 3).copy_from(top);
        t.rates_rhs.as_mut_slice()[3..].copy_from_slice(bottom);
        super::solve::lu_solve_in_place(&mut t.rates, &mut t.rates_rhs).map_err(|_| {
            DynamicsError::Numerical(format!(
                "the {} chart cannot represent this angular velocity (singular J_omega{})",
                self.chart.name(),
                if self.chart == super::Chart::Rpy { ": gimbal lock at pitch = +-pi/2" } else { "" }
            ))
        })
    }

    /// `(x, xdot) -> (q, v)`.
    pub fn to_tangent(&self, x: &[f64], xdot: &[f64]) -> Result<(DVector<f64>, DVector<f64>)> {
        self.check_x("x", x)?;
        self.check_x("xdot", xdot)?;
        let d = self.dim();
        let t = self.base_terms(&x[3..3 + d], &xdot[3..3 + d]);
        let (nq, nv) = (self.model.nq, self.model.nv);
        let mut q = DVector::zeros(nq);
        let mut v = DVector::zeros(nv);
        q.rows_mut(0, 3).copy_from_slice(&x[0..3]);
        let quat = crate::spatial::rot_to_quat(&t.r0);
        q.rows_mut(3, 4).copy_from_slice(&quat);
        q.rows_mut(7, nq - 7).copy_from_slice(&x[3 + d..]);
        let vlin = t.r0.tr_mul(&Vector3::new(xdot[0], xdot[1], xdot[2]));
        let omega = &t.jb * DVector::from_column_slice(&xdot[3..3 + d]);
        v.rows_mut(0, 3).copy_from(&vlin);
        v.rows_mut(3, 3).copy_from(&omega);
        v.rows_mut(6, nv - 6).copy_from_slice(&xdot[3 + d..]);
        Ok((q, v))
    }

    /// `(q, v) -> (x, xdot)`. The quaternion chart takes the scalar-first unit
    /// quaternion with a non-negative scalar part.
    pub fn from_tangent(&self, q: &[f64], v: &[f64]) -> Result<(DVector<f64>, DVector<f64>)> {
        let (mut x, mut xd) = (DVector::zeros(self.nx), DVector::zeros(self.nx));
        let mut t = BaseTerms::new(self.dim(), self.n_constraints());
        self.chart_coordinates_of(&mut t, q, v, x.as_mut_slice(), xd.as_mut_slice())?;
        Ok((x, xd))
    }

    /// [`Self::from_tangent`] into `x`, `xdot` (length nx each), on the buffers of
    /// `data` (no allocation). `data`'s base terms are then those at `(theta, 0)`:
    /// [`super::GaussData::j_omega_base`] is `J_omega^base(theta)`.
    pub fn from_tangent_into(&self, data: &mut super::GaussData, q: &[f64], v: &[f64], x: &mut [f64], xdot: &mut [f64]) -> Result<()> {
        check::vector("x", x, self.nx)?;
        check::vector("xdot", xdot, self.nx)?;
        self.chart_coordinates_of(&mut data.base, q, v, x, xdot)
    }

    fn chart_coordinates_of(&self, t: &mut BaseTerms, q: &[f64], v: &[f64], x: &mut [f64], xd: &mut [f64]) -> Result<()> {
        check_configuration(&self.model, q)?;
        check::vector("v", v, self.model.nv)?;
        let d = self.dim();
        let r0 = base_placement(&self.model, q).rot;
        x[0..3].copy_from_slice(&q[0..3]);
        self.chart.from_rotation(&r0, &mut x[3..3 + d]);
        x[3 + d..].copy_from_slice(&q[7..]);
        let zeros = [0.0; MAX_D];
        self.base_terms_into(&x[3..3 + d], &zeros[..d], t);
        let zeros_c = [0.0; MAX_D];
        self.solve_rates_in_place(t, &Vector3::new(v[3], v[4], v[5]), &zeros_c[..self.n_constraints()])?;
        let lin = r0 * Vector3::new(v[0], v[1], v[2]);
        xd[0..3].copy_from_slice(lin.as_slice());
        xd[3..3 + d].copy_from_slice(t.rates_rhs.as_slice());
        xd[3 + d..].copy_from_slice(&v[6..]);
        Ok(())
    }

    /// `xddot -> a` at `(x, xdot)`.
    pub fn acceleration_to_tangent(&self, x: &[f64], xdot: &[f64], xddot: &[f64]) -> Result<DVector<f64>> {
        let mut a = DVector::zeros(self.model.nv);
        let mut t = BaseTerms::new(self.dim(), self.n_constraints());
        self.acceleration_to_tangent_with(&mut t, x, xdot, xddot, a.as_mut_slice())?;
        Ok(a)
    }

    /// [`Self::acceleration_to_tangent`] into `a` (length nv), on the buffers of
    /// `data` (no allocation).
    pub fn acceleration_to_tangent_into(&self, data: &mut super::GaussData, x: &[f64], xdot: &[f64], xddot: &[f64], a: &mut [f64]) -> Result<()> {
        check::vector("a", a, self.model.nv)?;
        self.acceleration_to_tangent_with(&mut data.base, x, xdot, xddot, a)
    }

    fn acceleration_to_tangent_with(&self, t: &mut BaseTerms, x: &[f64], xdot: &[f64], xddot: &[f64], a: &mut [f64]) -> Result<()> {
        self.check_x("x", x)?;
        self.check_x("xdot", xdot)?;
        self.check_x("xddot", xddot)?;
        let d = self.dim();
        self.base_terms_into(&x[3..3 + d], &xdot[3..3 + d], t);
        let x0d = Vector3::new(xdot[0], xdot[1], xdot[2]);
        let x0dd = Vector3::new(xddot[0], xddot[1], xddot[2]);
        let lin = t.r0_dot.tr_mul(&x0d) + t.r0.tr_mul(&x0dd);
        let mut ang = Vector3::zeros();
        for i in 0..d {
            for r in 0..3 {
                ang[r] += t.jb_dot[(r, i)] * xdot[3 + i] + t.jb[(r, i)] * xddot[3 + i];
            }
        }
        a[0..3].copy_from_slice(lin.as_slice());
        a[3..6].copy_from_slice(ang.as_slice());
        a[6..].copy_from_slice(&xddot[3 + d..]);
        Ok(())
    }

    /// `a -> xddot` at `(x, xdot)`; `xdot` must be tangent to the chart constraint.
    pub fn acceleration_from_tangent(&self, x: &[f64], xdot: &[f64], a: &[f64]) -> Result<DVector<f64>> {
        self.check_x("x", x)?;
        self.check_x("xdot", xdot)?;
        check::vector("a", a, self.model.nv)?;
        let d = self.dim();
        let t = self.base_terms(&x[3..3 + d], &xdot[3..3 + d]);
        let x0d = Vector3::new(xdot[0], xdot[1], xdot[2]);
        let thd = DVector::from_column_slice(&xdot[3..3 + d]);
        let alin = Vector3::new(a[0], a[1], a[2]);
        let wdot = Vector3::new(a[3], a[4], a[5]);
        let top: Vector3<f64> = wdot - &t.jb_dot * &thd;
        let thdd = self.solve_rates(&t, &top, &(-&t.gamma))?;
        let mut xdd = DVector::zeros(self.nx);
        xdd.rows_mut(0, 3).copy_from(&(t.r0 * (alin - t.r0_dot.tr_mul(&x0d))));
        xdd.rows_mut(3, d).copy_from(&thdd);
        xdd.rows_mut(3 + d, self.nx - 3 - d).copy_from_slice(&a[6..]);
        Ok(xdd)
    }
}
