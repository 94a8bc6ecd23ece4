//! Frame Jacobians and their time variation (acceleration drift `Jdot v`).
//!
//! The columns of the world (spatial) Jacobian are the joint motion subspaces
//! in world axes at the world origin, `data.jcol`. The other references follow
//! from rigid transport:
//! * `Local`: the frame's twist in its own axes, `fMo . J_world`;
//! * `WorldAligned` (Pinocchio's LOCAL_WORLD_ALIGNED): the velocity of the frame
//!   origin and the angular velocity, both in world axes,
//!   `(J_lin - p x J_ang, J_ang)`.

use std::str::FromStr;

use nalgebra::{DMatrix, Vector3};

use crate::check;
use crate::data::Data;
use crate::error::{DynamicsError, Result};
use crate::kinematics::{accelerations, check_configuration, frame_placement, placements, velocities};
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// Reference frame in which a Jacobian or a velocity is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    Local,
    World,
    WorldAligned,
}

impl FromStr for Reference {
    type Err = DynamicsError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "local" => Ok(Reference::Local),
            "world" => Ok(Reference::World),
            "world_aligned" | "local_world_aligned" => Ok(Reference::WorldAligned),
            other => Err(DynamicsError::InvalidValue {
                name: "reference".into(),
                reason: format!("'{other}' is not one of local, world, world_aligned"),
            }),
        }
    }
}

/// Expresses a world spatial motion (at the world origin) in `reference` for a frame placed at `ofm`.
#[inline]
pub fn express(m: &Motion, ofm: &Se3, reference: Reference) -> Motion {
    match reference {
        Reference::World => *m,
        Reference::Local => ofm.act_inv_motion(m),
        Reference::WorldAligned => Motion::new(m.point_velocity(&ofm.trans), m.ang),
    }
}

/// Writes the 6 x nv Jacobian of `frame` into `out`, from the kinematics in `data`.
pub fn frame_jacobian_into(model: &Model, data: &Data, frame: usize, reference: Reference, out: &mut DMatrix<f64>) {
    let ofm = frame_placement(model, data, frame);
    out.as_mut_slice().fill(0.0);
    for &d in &model.bodies[model.frames[frame].body].support {
        let c = express(&data.jcol[d], &ofm, reference);
        for r in 0..3 {
            out[(r, d)] = c.lin[r];
            out[(3 + r, d)] = c.ang[r];
        }
    }
}

/// Computes the Jacobian of `frame` at `q` into `data.frame_jacobian`.
pub fn frame_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    frame: usize,
    reference: Reference,
) -> Result<&'a DMatrix<f64>> {
    check_configuration(model, q)?;
    placements(model, data, q);
    let mut out = std::mem::replace(&mut data.frame_jacobian, DMatrix::zeros(0, 0));
    frame_jacobian_into(model, data, frame, reference, &mut out);
    data.frame_jacobian = out;
    Ok(&data.frame_jacobian)
}

/// Velocity of `frame` in `reference` (after kinematics to first order).
pub fn frame_velocity(model: &Model, data: &Data, frame: usize, reference: Reference) -> Motion {
    let ofm = frame_placement(model, data, frame);
    express(&data.ov[model.frames[frame].body], &ofm, reference)
}

/// The acceleration drift `Jdot(q, v) v` of `frame` in `reference`: the time
/// derivative of `J(q) v` along the motion at constant `v`.
///
/// For `WorldAligned` this is the classical acceleration of the frame origin
/// with zero joint acceleration; for `Local` and `World` it is the spatial one
/// (see [`frame_classical_acceleration`] for the classical one in local axes).
pub fn frame_jdot_v(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frame: usize, reference: Reference) -> Result<Motion> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    zero_acceleration_kinematics(model, data, v);
    Ok(drift_from_data(model, data, frame, reference))
}

/// Accelerations with `a = 0` (no allocation: the zero acceleration is implicit).
pub(crate) fn zero_acceleration_kinematics(model: &Model, data: &mut Data, v: &[f64]) {
    data.oa[0] = Motion::zero();
    for i in 1..model.nbodies() {
        let b = &model.bodies[i];
        let p = b.parent.expect("non-root body has a parent");
        let s = data.jcol[b.idx_v];
        data.oa[i] = data.oa[p].add(&data.ov[i].cross(&s.scale(v[b.idx_v])));
    }
}

/// `Jdot v` of `frame` from bias accelerations already in `data.oa` (zero `a`).
pub fn drift_from_data(model: &Model, data: &Data, frame: usize, reference: Reference) -> Motion {
    let body = model.frames[frame].body;
    let ofm = frame_placement(model, data, frame);
    let (a, v) = (data.oa[body], data.ov[body]);
    match reference {
        Reference::World => a,
        Reference::Local => ofm.act_inv_motion(&a),
        Reference::WorldAligned => {
            let p = ofm.trans;
            // d/dt (v_lin + w x p) = a_lin + a_ang x p + w x pdot, pdot = v_lin + w x p.
            Motion::new(a.point_velocity(&p) + v.ang.cross(&v.point_velocity(&p)), a.ang)
        }
    }
}

/// Classical acceleration of the frame origin (linear) and angular acceleration,
/// for the joint acceleration `a`, in `Local` or `WorldAligned` axes.
pub fn frame_classical_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    frame: usize,
    reference: Reference,
) -> Result<Motion> {
    check_configuration(model, q)?;
    check::vector("v", v, model.nv)?;
    check::vector("a", a, model.nv)?;
    placements(model, data, q);
    velocities(model, data, v);
    accelerations(model, data, v, a, &Motion::zero());
    let world_aligned = drift_from_data(model, data, frame, Reference::WorldAligned);
    Ok(match reference {
        Reference::WorldAligned => world_aligned,
        Reference::Local => {
            let r = frame_placement(model, data, frame).rot;
            Motion::new(r.tr_mul(&world_aligned.lin), r.tr_mul(&world_aligned.ang))
        }
        Reference::World => {
            return Err(DynamicsError::InvalidValue {
                name: "reference".into(),
                reason: "the classical acceleration is defined in local or world_aligned axes".into(),
            })
        }
    })
}

/// Translational Jacobian (3 x nv, world axes) of a point `p_body` fixed in body `body`.
pub fn point_jacobian_into(model: &Model, data: &Data, body: usize, p_body: &Vector3<f64>, out: &mut DMatrix<f64>) {
    let p = data.omi[body].act_point(p_body);
    out.as_mut_slice().fill(0.0);
    for &d in &model.bodies[body].support {
        let c = data.jcol[d].point_velocity(&p);
        for r in 0..3 {
            out[(r, d)] = c[r];
        }
    }
}
