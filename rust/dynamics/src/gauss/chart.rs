//! Charts of SO(3) for the base orientation `theta0` (Table I of Bouyarmane &
//! Kheddar): roll-pitch-yaw (d = 3), unit quaternion (d = 4, scalar first,
//! eq. (11)) and rotation matrix (d = 9, the columns of R stacked).
//!
//! Each chart gives `rho(theta) = R0`, the partial derivatives `dR0/dtheta_i`
//! (eq. (12) for the quaternion), their time derivatives, the angular-velocity
//! maps `J_omega` (eq. (10) and (13)) and the chart's equality constraint
//! `C(theta) = 0` (Table II) with its Jacobian and second-derivative bias.
//!
//! The roll-pitch-yaw chart is `R0 = Rz(yaw) Ry(pitch) Rx(roll)` with
//! `theta = (roll, pitch, yaw)`. It is singular at `pitch = +-pi/2` (gimbal
//! lock): there `J_omega` loses rank, the Gauss mass matrix becomes singular
//! and no chart rate represents a rotation about the lost axis.

use std::str::FromStr;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::error::DynamicsError;
use crate::spatial::skew;

/// Largest chart dimension (the rotation matrix).
pub const MAX_D: usize = 9;

/// A parameterization of the base orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chart {
    Rpy,
    Quaternion,
    Matrix,
}

impl FromStr for Chart {
    type Err = DynamicsError;
    fn from_str(s: &str) -> Result<Self, DynamicsError> {
        match s {
            "rpy" => Ok(Chart::Rpy),
            "quaternion" | "quat" => Ok(Chart::Quaternion),
            "matrix" | "rotation_matrix" => Ok(Chart::Matrix),
            other => Err(DynamicsError::InvalidValue {
                name: "parameterization".into(),
                reason: format!("'{other}' is not one of rpy, quaternion, matrix"),
            }),
        }
    }
}

/// Rotation about the unit axis with skew matrix `k` by `t`, and its first
/// and second derivatives in `t`.
fn axis_rotation(k: &Matrix3<f64>, t: f64) -> [Matrix3<f64>; 3] {
    let (s, c) = t.sin_cos();
    let k2 = k * k;
    [
        Matrix3::identity() + k * s + k2 * (1.0 - c),
        k * c + k2 * s,
        -k * s + k2 * c,
    ]
}

/// Unit matrix with a one at `(row, col)`.
fn unit(row: usize, col: usize) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    m[(row, col)] = 1.0;
    m
}

impl Chart {
    /// Chart dimension `d` (Table I).
    pub fn dim(self) -> usize {
        match self {
            Chart::Rpy => 3,
            Chart::Quaternion => 4,
            Chart::Matrix => 9,
        }
    }

    /// Number of equality constraints `d - 3` (Table II; the matrix chart keeps
    /// the 6 distinct entries of the symmetric `R^T R - 1`).
    pub fn n_constraints(self) -> usize {
        self.dim() - 3
    }

    pub fn name(self) -> &'static str {
        match self {
            Chart::Rpy => "rpy",
            Chart::Quaternion => "quaternion",
            Chart::Matrix => "matrix",
        }
    }

    /// `rho(theta) = R0` (eq. (11) for the quaternion).
    pub fn rho(self, th: &[f64]) -> Matrix3<f64> {
        match self {
            Chart::Rpy => {
                let rx = axis_rotation(&skew(&Vector3::x()), th[0])[0];
                let ry = axis_rotation(&skew(&Vector3::y()), th[1])[0];
                let rz = axis_rotation(&skew(&Vector3::z()), th[2])[0];
                rz * ry * rx
            }
            Chart::Quaternion => {
                let (a, b, c, d) = (th[0], th[1], th[2], th[3]);
                Matrix3::new(
                    2.0 * (a * a + b * b) - 1.0, 2.0 * (b * c - a * d), 2.0 * (b * d + a * c),
                    2.0 * (b * c + a * d), 2.0 * (a * a + c * c) - 1.0, 2.0 * (c * d - a * b),
                    2.0 * (b * d - a * c), 2.0 * (c * d + a * b), 2.0 * (a * a + d * d) - 1.0,
                )
            }
            Chart::Matrix => Matrix3::from_column_slice(&th[..9]),
        }
    }

    /// `dR0/dtheta_i` for `i < d` into `out[i]` (eq. (12) for the quaternion).
    pub fn d_rho(self, th: &[f64], out: &mut [Matrix3<f64>; MAX_D]) {
        match self {
            Chart::Rpy => {
                let rx = axis_rotation(&skew(&Vector3::x()), th[0]);
                let ry = axis_rotation(&skew(&Vector3::y()), th[1]);
                let rz = axis_rotation(&skew(&Vector3::z()), th[2]);
                out[0] = rz[0] * ry[0] * rx[1];
                out[1] = rz[0] * ry[1] * rx[0];
                out[2] = rz[1] * ry[0] * rx[0];
            }
            Chart::Quaternion => {
                // rho is quadratic in theta: dR/dtheta_i is linear, see `quat_partial`.
                for (i, o) in out.iter_mut().take(4).enumerate() {
                    *o = quat_partial(i, th);
                }
            }
            Chart::Matrix => {
                for (i, o) in out.iter_mut().take(9).enumerate() {
                    *o = unit(i % 3, i / 3);
                }
            }
        }
    }

    /// Time derivative of `dR0/dtheta_i` along `thetadot`, into `out[i]`.
    pub fn d_rho_dot(self, th: &[f64], thd: &[f64], out: &mut [Matrix3<f64>; MAX_D]) {
        match self {
            Chart::Rpy => {
                let rx = axis_rotation(&skew(&Vector3::x()), th[0]);
                let ry = axis_rotation(&skew(&Vector3::y()), th[1]);
                let rz = axis_rotation(&skew(&Vector3::z()), th[2]);
                // Product rule on Rz(yaw) Ry(pitch) Rx(roll) with one factor already differentiated.
                let dd = |iz: usize, iy: usize, ix: usize| -> Matrix3<f64> {
                    rz[iz + 1] * ry[iy] * rx[ix] * thd[2]
                        + rz[iz] * ry[iy + 1] * rx[ix] * thd[1]
                        + rz[iz] * ry[iy] * rx[ix + 1] * thd[0]
                };
                out[0] = dd(0, 0, 1);
                out[1] = dd(0, 1, 0);
                out[2] = dd(1, 0, 0);
            }
            Chart::Quaternion => {
                for (i, o) in out.iter_mut().take(4).enumerate() {
                    *o = quat_partial(i, thd);
                }
            }
            Chart::Matrix => {
                for o in out.iter_mut().take(9) {
                    *o = Matrix3::zeros();
                }
            }
        }
    }

    /// Chart coordinates of the rotation `r` (quaternion with a non-negative
    /// scalar part; roll-pitch-yaw in `(-pi, pi] x [-pi/2, pi/2] x (-pi, pi]`).
    pub fn from_rotation(self, r: &Matrix3<f64>, out: &mut [f64]) {
        match self {
            Chart::Rpy => {
                let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
                let roll = r[(2, 1)].atan2(r[(2, 2)]);
                let yaw = r[(1, 0)].atan2(r[(0, 0)]);
                out[..3].copy_from_slice(&[roll, pitch, yaw]);
            }
            Chart::Quaternion => {
                let [x, y, z, w] = crate::spatial::rot_to_quat(r);
                out[..4].copy_from_slice(&[w, x, y, z]);
            }
            Chart::Matrix => out[..9].copy_from_slice(r.as_slice()),
        }
    }

    /// Constraint value `C(theta)` (Table II). The quaternion uses
    /// `C = theta^T theta - 1`; the matrix chart the entries `(i <= j)` of
    /// `R^T R - 1`, diagonal ones halved so that the multipliers keep the
    /// scaling of eq. (32).
    pub fn constraint(self, th: &[f64], out: &mut [f64]) {
        match self {
            Chart::Rpy => {}
            Chart::Quaternion => out[0] = th[..4].iter().map(|v| v * v).sum::<f64>() - 1.0,
            Chart::Matrix => {
                let col = |i: usize| Vector3::new(th[3 * i], th[3 * i + 1], th[3 * i + 2]);
                for (k, (i, j)) in MATRIX_PAIRS.iter().enumerate() {
                    let v = col(*i).dot(&col(*j));
                    out[k] = if i == j { 0.5 * (v - 1.0) } else { v };
                }
            }
        }
    }

    /// Constraint Jacobian `G = dC'/dtheta` (rows, `d` columns) and the bias
    /// `gamma = Gdot thetadot`, so that the twice-differentiated constraint
    /// reads `G thetaddot + gamma = 0` (eq. (30) for the quaternion, where
    /// `G = theta^T` and `gamma = thetadot^T thetadot`, i.e. `C/2`).
    pub fn constraint_jacobian(self, th: &[f64], thd: &[f64], g: &mut DMatrix<f64>, gamma: &mut DVector<f64>) {
        match self {
            Chart::Rpy => {}
            Chart::Quaternion => {
                for k in 0..4 {
                    g[(0, k)] = th[k];
                }
                gamma[0] = thd[..4].iter().map(|v| v * v).sum();
            }
            Chart::Matrix => {
                g.fill(0.0);
                let col = |x: &[f64], i: usize| Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
                for (k, &(i, j)) in MATRIX_PAIRS.iter().enumerate() {
                    let (ri, rj) = (col(th, i), col(th, j));
                    let (di, dj) = (col(thd, i), col(thd, j));
                    if i == j {
                        for r in 0..3 {
                            g[(k, 3 * i + r)] = ri[r];
                        }
                        gamma[k] = di.dot(&di);
                    } else {
                        for r in 0..3 {
                            g[(k, 3 * i + r)] = rj[r];
                            g[(k, 3 * j + r)] = ri[r];
                        }
                        gamma[k] = 2.0 * di.dot(&dj);
                    }
                }
            }
        }
    }
}

/// Column pairs `(i, j)` of the matrix-chart constraints `R_i . R_j = delta_ij`.
const MATRIX_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// `dR/dtheta_i` of eq. (12) evaluated at `p` (linear in `p`; at `p = theta`
/// it is the partial derivative, at `p = thetadot` its time derivative).
/// Column `j` of the result is `dR_j/dtheta_i` of the paper.
fn quat_partial(i: usize, p: &[f64]) -> Matrix3<f64> {
    let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
    // Rows of eq. (12): dR_1/dtheta, dR_2/dtheta, dR_3/dtheta, each 3 x 4.
    let dr1 = [[4.0 * a, 4.0 * b, 0.0, 0.0], [2.0 * d, 2.0 * c, 2.0 * b, 2.0 * a], [-2.0 * c, 2.0 * d, -2.0 * a, 2.0 * b]];
    let dr2 = [[-2.0 * d, 2.0 * c, 2.0 * b, -2.0 * a], [4.0 * a, 0.0, 4.0 * c, 0.0], [2.0 * b, 2.0 * a, 2.0 * d, 2.0 * c]];
    let dr3 = [[2.0 * c, 2.0 * d, 2.0 * a, 2.0 * b], [-2.0 * b, -2.0 * a, 2.0 * d, 2.0 * c], [4.0 * a, 0.0, 0.0, 4.0 * d]];
    Matrix3::new(
        dr1[0][i], dr2[0][i], dr3[0][i],
        dr1[1][i], dr2[1][i], dr3[1][i],
        dr1[2][i], dr2[2][i], dr3[2][i],
    )
}

/// Column `i` of `J_omega^global`, eq. (10):
/// `R3 R2^T dR1/dth_i + R2 R1^T dR3/dth_i + R1 R3^T dR2/dth_i`.
#[inline]
pub fn j_omega_column(r: &Matrix3<f64>, dr: &Matrix3<f64>) -> Vector3<f64> {
    let (r1, r2, r3) = (r.column(0), r.column(1), r.column(2));
    let (d1, d2, d3) = (dr.column(0), dr.column(1), dr.column(2));
    r3 * r2.dot(&d1) + r2 * r1.dot(&d3) + r1 * r3.dot(&d2)
}

/// Time derivative of [`j_omega_column`] given `Rdot` and `d/dt (dR/dth_i)`.
#[inline]
pub fn j_omega_column_dot(r: &Matrix3<f64>, rd: &Matrix3<f64>, dr: &Matrix3<f64>, drd: &Matrix3<f64>) -> Vector3<f64> {
    let (r1, r2, r3) = (r.column(0), r.column(1), r.column(2));
    let (v1, v2, v3) = (rd.column(0), rd.column(1), rd.column(2));
    let (d1, d2, d3) = (dr.column(0), dr.column(1), dr.column(2));
    let (e1, e2, e3) = (drd.column(0), drd.column(1), drd.column(2));
    v3 * r2.dot(&d1) + r3 * (v2.dot(&d1) + r2.dot(&e1))
        + v2 * r1.dot(&d3) + r2 * (v1.dot(&d3) + r1.dot(&e3))
        + v1 * r3.dot(&d2) + r1 * (v3.dot(&d2) + r3.dot(&e2))
}
