//! Tasks of the stack and their rows `J qdd = edd* - Jdot v` (eq. (14)).
//!
//! * [`TaskKind::Pose`]: operational point, error (47) `e = [p - p*; log(R R*^T)]`
//!   in world axes, with a selection of axes;
//! * [`TaskKind::Com`]: centre of mass;
//! * [`TaskKind::Posture`]: joint positions;
//! * [`TaskKind::Gaze`]: eq. (50), the projection `s = (X/Z, Y/Z)` of a world
//!   point on the normalized image plane of a camera frame (optical axis z).
//!
//! The reference acceleration is the PD law (48), `edd* = a* - kp e - kd (ed - v*)`,
//! with a constant gain or the adaptive gain (49),
//! `kp(|e|) = (l0 - linf) exp(-beta |e|) + linf` (the paper prints `exp(+beta|e|)`;
//! with `l0 > linf` the gain must decrease away from the target, hence the sign),
//! and `kd = 2 sqrt(kp)` unless given.

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3, Vector6};

use contactgym_dynamics::jacobian::{drift_from_data, frame_jacobian_into};
use contactgym_dynamics::kinematics::frame_placement;
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{Data, Model, Reference};

/// Proportional-derivative gains of a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gain {
    /// `kp`, and `kd` (`None`: critically damped `2 sqrt(kp)`).
    Constant { kp: f64, kd: Option<f64> },
    /// Eq. (49): `(l0, linf, beta)`.
    Adaptive { l0: f64, linf: f64, beta: f64 },
}

impl Gain {
    /// `(kp, kd)` for an error of norm `e`.
    pub fn gains(&self, e: f64) -> (f64, f64) {
        match *self {
            Gain::Constant { kp, kd } => (kp, kd.unwrap_or(2.0 * kp.sqrt())),
            Gain::Adaptive { l0, linf, beta } => {
                let kp = (l0 - linf) * (-beta * e).exp() + linf;
                (kp, 2.0 * kp.sqrt())
            }
        }
    }
}

/// What a task controls, with its reference.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskKind {
    /// Pose of `frame`: `mask` selects `[x, y, z, rx, ry, rz]` (world axes);
    /// `velocity`/`acceleration` are feed-forward terms `[lin; ang]`.
    Pose { frame: usize, mask: [bool; 6], target: Se3, velocity: Vector6<f64>, acceleration: Vector6<f64> },
    /// Centre of mass; `mask` selects world axes.
    Com { mask: [bool; 3], target: Vector3<f64>, velocity: Vector3<f64>, acceleration: Vector3<f64> },
    /// Joint positions (`mask` per joint).
    Posture { target: DVector<f64>, mask: Vec<bool> },
    /// Bring the image of world point `point` seen from camera `frame` to `image_target`.
    Gaze { frame: usize, point: Vector3<f64>, image_target: Vector2<f64> },
}

/// A task of the stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    pub name: String,
    /// Priority: tasks with a smaller number come first; equal numbers share a level.
    pub priority: i32,
    /// Weight within its level (rows are scaled by `sqrt(weight)`).
    pub weight: f64,
    pub gain: Gain,
    pub kind: TaskKind,
}

/// Scratch buffers for the rows of a task.
pub(crate) struct TaskScratch {
    pub jac: DMatrix<f64>,
}

impl Task {
    /// A CoM task on all three axes towards the fixed point `target`, weight 1,
    /// constant gain `kp` (critically damped).
    pub fn com(name: &str, priority: i32, kp: f64, target: Vector3<f64>) -> Task {
        Task {
            name: name.into(),
            priority,
            weight: 1.0,
            gain: Gain::Constant { kp, kd: None },
            kind: TaskKind::Com { mask: [true; 3], target, velocity: Vector3::zeros(), acceleration: Vector3::zeros() },
        }
    }

    /// A posture task on every joint towards `target` (one entry per joint), weight 1,
    /// constant gain `kp` (critically damped).
    pub fn posture(name: &str, priority: i32, kp: f64, target: DVector<f64>) -> Task {
        let mask = vec![true; target.len()];
        Task { name: name.into(), priority, weight: 1.0, gain: Gain::Constant { kp, kd: None }, kind: TaskKind::Posture { target, mask } }
    }

    /// Number of rows this task contributes.
    pub fn rows(&self) -> usize {
        match &self.kind {
            TaskKind::Pose { mask, .. } => mask.iter().filter(|m| **m).count(),
            TaskKind::Com { mask, .. } => mask.iter().filter(|m| **m).count(),
            TaskKind::Posture { mask, .. } => mask.iter().filter(|m| **m).count(),
            TaskKind::Gaze { .. } => 2,
        }
    }

    /// Current task error (full, unmasked) — used for convergence tests.
    pub fn error(&self, model: &Model, data: &Data, q: &[f64]) -> DVector<f64> {
        match &self.kind {
            TaskKind::Pose { frame, target, .. } => {
                let e = pose_error(&frame_placement(model, data, *frame), target);
                DVector::from_column_slice(e.as_slice())
            }
            TaskKind::Com { target, .. } => DVector::from_column_slice((data.com - target).as_slice()),
            TaskKind::Posture { target, .. } => {
                let off = model.joint_q_offset();
                DVector::from_fn(target.len(), |j, _| q[off + j] - target[j])
            }
            TaskKind::Gaze { frame, point, image_target } => {
                let (s, _) = project(&frame_placement(model, data, *frame), point);
                DVector::from_column_slice((s - image_target).as_slice())
            }
        }
    }

    /// Writes `rows()` rows `J qdd = r` into `a[row0.., 0..nv]` and `r[row0..]`,
    /// each scaled by `sqrt(weight)`. Needs in `data`: placements, velocities,
    /// bias accelerations, and the CoM Jacobian/position for CoM tasks.
    pub(crate) fn write_rows(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        com_drift: &Vector3<f64>,
        scratch: &mut TaskScratch,
        a: &mut DMatrix<f64>,
        r: &mut DVector<f64>,
        row0: usize,
    ) {
        let w = self.weight.sqrt();
        let nv = model.nv;
        let mut row = row0;
        let mut emit = |a: &mut DMatrix<f64>, r: &mut DVector<f64>, jrow: &mut dyn FnMut(usize) -> f64, rhs: f64| {
            for c in 0..nv {
                a[(row, c)] = w * jrow(c);
            }
            r[row] = w * rhs;
            row += 1;
        };
        match &self.kind {
            TaskKind::Pose { frame, mask, target, velocity, acceleration } => {
                let ofm = frame_placement(model, data, *frame);
                let e = pose_error(&ofm, target);
                frame_jacobian_into(model, data, *frame, Reference::WorldAligned, &mut scratch.jac);
                let drift = drift_from_data(model, data, *frame, Reference::WorldAligned).to_vector6();
                let ed = times(&scratch.jac, v);
                let (kp, kd) = self.gain.gains(e.norm());
                for k in (0..6).filter(|k| mask[*k]) {
                    let edd = acceleration[k] - kp * e[k] - kd * (ed[k] - velocity[k]);
                    emit(a, r, &mut |c| scratch.jac[(k, c)], edd - drift[k]);
                }
            }
            TaskKind::Com { mask, target, velocity, acceleration } => {
                let e = data.com - target;
                let cd = times3(&data.com_jacobian, v);
                let (kp, kd) = self.gain.gains(e.norm());
                for k in (0..3).filter(|k| mask[*k]) {
                    let edd = acceleration[k] - kp * e[k] - kd * (cd[k] - velocity[k]);
                    emit(a, r, &mut |c| data.com_jacobian[(k, c)], edd - com_drift[k]);
                }
            }
            TaskKind::Posture { target, mask } => {
                let (qo, vo) = (model.joint_q_offset(), model.joint_v_offset());
                let e: f64 = (0..target.len()).map(|j| (q[qo + j] - target[j]).powi(2)).sum::<f64>().sqrt();
                let (kp, kd) = self.gain.gains(e);
                for j in (0..target.len()).filter(|j| mask[*j]) {
                    let edd = -kp * (q[qo + j] - target[j]) - kd * v[vo + j];
                    emit(a, r, &mut |c| if c == vo + j { 1.0 } else { 0.0 }, edd);
                }
            }
            TaskKind::Gaze { frame, point, image_target } => {
                let ofm = frame_placement(model, data, *frame);
                frame_jacobian_into(model, data, *frame, Reference::Local, &mut scratch.jac);
                let drift = drift_from_data(model, data, *frame, Reference::Local);
                let nu = times(&scratch.jac, v);
                let (u, w_c) = (Vector3::new(nu[0], nu[1], nu[2]), Vector3::new(nu[3], nu[4], nu[5]));
                let (s, pc) = project(&ofm, point);
                let z = pc.z;
                // P_c = R^T (P - p): Pdot_c = -w x P_c - u, Pddot_c = M_P nudot - w x Pdot_c,
                // with M_P = [-1, [P_c x]] and nudot = J qdd + Jdot v (local spatial acceleration).
                let pcd = -w_c.cross(&pc) - u;
                let bias_p = -w_c.cross(&pcd) + (-drift.lin + pc.cross(&drift.ang));
                let zd = pcd.z;
                let sd = Vector2::new((pcd.x - s.x * zd) / z, (pcd.y - s.y * zd) / z);
                let e = s - image_target;
                let (kp, kd) = self.gain.gains(e.norm());
                let pcx = contactgym_dynamics::spatial::skew(&pc);
                for k in 0..2 {
                    // sdd_k = (Pddot_k - s_k Pddot_z) / z - 2 sdot_k zdot / z.
                    let sel = |m: &Vector3<f64>| (m[k] - s[k] * m.z) / z;
                    let edd = -kp * e[k] - kd * sd[k];
                    let rhs = edd - sel(&bias_p) + 2.0 * sd[k] * zd / z;
                    emit(
                        a,
                        r,
                        &mut |c| {
                            let lin = Vector3::new(scratch.jac[(0, c)], scratch.jac[(1, c)], scratch.jac[(2, c)]);
                            let ang = Vector3::new(scratch.jac[(3, c)], scratch.jac[(4, c)], scratch.jac[(5, c)]);
                            sel(&(-lin + pcx * ang))
                        },
                        rhs,
                    );
                }
            }
        }
    }
}

/// `J v` for a 6-row Jacobian, without allocating.
fn times(j: &DMatrix<f64>, v: &[f64]) -> Vector6<f64> {
    v.iter().enumerate().fold(Vector6::zeros(), |acc, (c, x)| acc + j.fixed_view::<6, 1>(0, c) * *x)
}

/// `J v` for a 3-row Jacobian, without allocating.
fn times3(j: &DMatrix<f64>, v: &[f64]) -> Vector3<f64> {
    v.iter().enumerate().fold(Vector3::zeros(), |acc, (c, x)| acc + j.fixed_view::<3, 1>(0, c) * *x)
}

/// Eq. (47): `[p - p*; log(R R*^T)]` in world axes.
pub fn pose_error(m: &Se3, target: &Se3) -> Vector6<f64> {
    let ep = m.trans - target.trans;
    let er = log3(&(m.rot * target.rot.transpose()));
    Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
}

/// Rotation vector of `r` (accurate for small and large angles below pi).
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let s = w.norm();
    let c = (r.trace() - 1.0) * 0.5;
    let theta = s.atan2(c);
    if s < 1e-12 {
        if c > 0.0 {
            w
        } else {
            // Rotation by pi: axis from the symmetric part.
            let b = (r + Matrix3::identity()) * 0.5;
            let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
            let axis = b.column(k) / b[(k, k)].max(1e-300).sqrt();
            axis.normalize() * std::f64::consts::PI
        }
    } else {
        w * (theta / s)
    }
}

/// Normalized image coordinates of a world point seen from a camera frame
/// (optical axis z), and the point in camera axes.
pub fn project(camera: &Se3, point: &Vector3<f64>) -> (Vector2<f64>, Vector3<f64>) {
    let pc = camera.rot.tr_mul(&(point - camera.trans));
    (Vector2::new(pc.x / pc.z, pc.y / pc.z), pc)
}
