//! Forward kinematics (placements, velocities, accelerations), frame placements,
//! configuration integration and kinetic energy.

use nalgebra::{DVector, Matrix3, Vector3};

use crate::check;
use crate::data::Data;
use crate::error::{DynamicsError, Result};
use crate::model::{JointKind, Model};
use crate::spatial::{axis_angle, exp6, quat_to_rot, rot_to_quat, Motion, Se3};

/// Validates a configuration vector: length, finiteness, non-zero quaternion.
pub fn check_configuration(model: &Model, q: &[f64]) -> Result<()> {
    check::vector("q", q, model.nq)?;
    if model.floating_base {
        let n2: f64 = q[3..7].iter().map(|x| x * x).sum();
        if n2 < 1e-12 {
            return Err(DynamicsError::InvalidValue {
                name: "q[3..7]".into(),
                reason: "the base quaternion is zero".into(),
            });
        }
    }
    Ok(())
}

/// Placement of the base in the world from `q` (identity for a fixed base).
/// The quaternion `(x, y, z, w)` is normalised.
pub fn base_placement(model: &Model, q: &[f64]) -> Se3 {
    if model.floating_base {
        Se3::new(quat_to_rot(q[3], q[4], q[5], q[6]), Vector3::new(q[0], q[1], q[2]))
    } else {
        Se3::identity()
    }
}

/// Placement of body `i` in its parent for joint position `qi`.
#[inline]
pub(crate) fn joint_transform(model: &Model, i: usize, qi: f64) -> Se3 {
    let b = &model.bodies[i];
    match b.kind {
        JointKind::Revolute => b.placement.compose(&Se3::new(axis_angle(&b.axis, qi), Vector3::zeros())),
        JointKind::Prismatic => b.placement.compose(&Se3::new(Matrix3::identity(), b.axis * qi)),
        JointKind::Root => Se3::identity(),
    }
}

/// Motion subspace of body `i`'s joint, in the body frame.
#[inline]
pub(crate) fn joint_subspace(model: &Model, i: usize) -> Motion {
    let b = &model.bodies[i];
    match b.kind {
        JointKind::Revolute => Motion::new(Vector3::zeros(), b.axis),
        JointKind::Prismatic => Motion::new(b.axis, Vector3::zeros()),
        JointKind::Root => Motion::zero(),
    }
}

/// Placements, world inertias and world Jacobian columns (no validation).
pub(crate) fn placements(model: &Model, data: &mut Data, q: &[f64]) {
    let base = base_placement(model, q);
    data.omi[0] = base;
    if model.floating_base {
        for k in 0..3 {
            let mut e = Motion::zero();
            e.lin[k] = 1.0;
            data.jcol[k] = base.act_motion(&e);
            let mut e = Motion::zero();
            e.ang[k] = 1.0;
            data.jcol[3 + k] = base.act_motion(&e);
        }
    }
    data.oinertia[0] = model.bodies[0].inertia.transformed(&base);
    for i in 1..model.nbodies() {
        let b = &model.bodies[i];
        let parent = b.parent.expect("non-root body has a parent");
        let omi = data.omi[parent].compose(&joint_transform(model, i, q[b.idx_q]));
        data.omi[i] = omi;
        data.jcol[b.idx_v] = omi.act_motion(&joint_subspace(model, i));
        data.oinertia[i] = b.inertia.transformed(&omi);
    }
}

/// Velocities of every body from the placements already computed.
pub(crate) fn velocities(model: &Model, data: &mut Data, v: &[f64]) {
    let mut v0 = Motion::zero();
    if model.floating_base {
        for k in 0..6 {
            v0 = v0.add(&data.jcol[k].scale(v[k]));
        }
    }
    data.ov[0] = v0;
    for i in 1..model.nbodies() {
        let b = &model.bodies[i];
        let p = b.parent.expect("non-root body has a parent");
        data.ov[i] = data.ov[p].add(&data.jcol[b.idx_v].scale(v[b.idx_v]));
    }
}

/// Accelerations of every body, `a_i = a_parent + S_i a + v_i x S_i qdot_i`,
/// with the root given an extra acceleration `root_offset` (used for gravity).
pub(crate) fn accelerations(model: &Model, data: &mut Data, v: &[f64], a: &[f64], root_offset: &Motion) {
    let mut a0 = *root_offset;
    if model.floating_base {
        for k in 0..6 {
            a0 = a0.add(&data.jcol[k].scale(a[k]));
        }
    }
    data.oa[0] = a0;
    for i in 1..model.nbodies() {
        let b = &model.bodies[i];
        let p = b.parent.expect("non-root body has a parent");
        let s = data.jcol[b.idx_v];
        data.oa[i] = data.oa[p].add(&s.scale(a[b.idx_v])).add(&data.ov[i].cross(&s.scale(v[b.idx_v])));
    }
}

/// Forward kinematics: placements of every body and world Jacobian columns.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    check_configuration(model, q)?;
    placements(model, data, q);
    Ok(())
}

/// Forward kinematics to second order: placements, velocities and spatial accelerations.
pub fn forward_kinematics_acc(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<()> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    check::vector("a", a, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    accelerations(model, data, v, a, &Motion::zero());
    Ok(())
}

/// World placement of a frame (after `forward_kinematics`).
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> Se3 {
    let f = &model.frames[frame];
    data.omi[f.body].compose(&f.placement)
}

/// Kinetic energy `1/2 v^T M v`, summed body by body.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<f64> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    Ok((0..model.nbodies()).map(|i| data.oinertia[i].kinetic_energy(&data.ov[i])).sum())
}

/// `q (+) v`: the configuration reached from `q` by following the constant
/// tangent velocity `v` for unit time (Pinocchio's `integrate`). The base
/// moves by the SE(3) exponential of its body twist.
pub fn integrate(model: &Model, q: &[f64], v: &[f64]) -> Result<DVector<f64>> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    let mut out = DVector::from_column_slice(q);
    if model.floating_base {
        let m = base_placement(model, q).compose(&exp6(&Motion::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )));
        out.as_mut_slice()[0..3].copy_from_slice(m.trans.as_slice());
        let quat = rot_to_quat(&m.rot);
        // Keep the hemisphere of the input quaternion so trajectories stay continuous.
        let dot: f64 = (0..4).map(|k| quat[k] * q[3 + k]).sum();
        let s = if dot < 0.0 { -1.0 } else { 1.0 };
        for k in 0..4 {
            out[3 + k] = s * quat[k];
        }
    }
    for b in &model.bodies[1..] {
        out[b.idx_q] += v[b.idx_v];
    }
    Ok(out)
}

/// Placements, velocities and the bias accelerations (zero joint acceleration):
/// afterwards `jacobian::drift_from_data` and `com::com_drift_from_data` read
/// the `Jdot v` terms without recomputing the kinematics.
pub fn forward_kinematics_bias(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    crate::jacobian::zero_acceleration_kinematics(model, data, v);
    Ok(())
}
