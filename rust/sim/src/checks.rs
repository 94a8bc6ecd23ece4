//! Input and output checks shared by the physics engines ([`crate::SimWorld`],
//! `mujoco::MjWorld`): what a world accepts (states, joint efforts, pushes) and when a
//! stepped state counts as diverged. Every engine applies the same rules, so a bad
//! input gives the same error whichever engine runs.

use contactgym_dynamics::Model;
use nalgebra::{DVector, Vector3};

use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::world::ExternalForce;

/// `(q, v)` of the right lengths, finite, with a non-degenerate base quaternion.
pub(crate) fn check_state(m: &Model, q: &[f64], v: &[f64]) -> Result<()> {
    if q.len() != m.nq {
        return Err(SimError::Shape { name: "q", expected: m.nq, got: q.len() });
    }
    if v.len() != m.nv {
        return Err(SimError::Shape { name: "v", expected: m.nv, got: v.len() });
    }
    if let Some((i, &x)) = q.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(SimError::NonFinite { name: "q", index: i, value: x });
    }
    if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(SimError::NonFinite { name: "v", index: i, value: x });
    }
    if m.floating_base {
        let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
        if !(n > 1e-9) {
            return Err(SimError::NonFinite { name: "q (base quaternion norm)", index: 3, value: n });
        }
    }
    Ok(())
}

/// Joint efforts `tau`: either of length `nv` (generalized forces; the 6 base rows of a
/// floating base are ignored) or of length `njoints` (joint order =
/// `model.joint_names()`), all finite. Returns the offset of joint 0 in `tau`.
pub(crate) fn joint_effort_offset(m: &Model, tau: &[f64]) -> Result<usize> {
    let off = if tau.len() == m.nv {
        m.joint_v_offset()
    } else if tau.len() == m.njoints() {
        0
    } else {
        return Err(SimError::Shape { name: "tau", expected: m.nv, got: tau.len() });
    };
    if let Some((i, &x)) = tau.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(SimError::NonFinite { name: "tau", index: i, value: x });
    }
    Ok(off)
}

/// The effort of the joint of `body` (> 0) in `tau` (offset from [`joint_effort_offset`]),
/// clamped to its URDF effort limit when `params.clamp_effort`.
pub(crate) fn joint_effort(m: &Model, params: &SimParams, tau: &[f64], off: usize, body: usize) -> f64 {
    let b = &m.bodies[body];
    let t = tau[off + body - 1];
    if params.clamp_effort && b.effort_limit.is_finite() && b.effort_limit > 0.0 {
        t.clamp(-b.effort_limit, b.effort_limit)
    } else {
        t
    }
}

impl ExternalForce {
    /// A push of `force` (world axes) at `point` (link frame) of `body` for `duration` s,
    /// rounded to whole steps of `dt` (at least one). Errors name the bad argument.
    pub(crate) fn new(m: &Model, body: usize, point: Vector3<f64>, force: Vector3<f64>, duration: f64, dt: f64) -> Result<ExternalForce> {
        let nb = m.nbodies();
        if body >= nb {
            return Err(SimError::Index { name: "body", index: body, len: nb });
        }
        for k in 0..3 {
            if !point[k].is_finite() {
                return Err(SimError::NonFinite { name: "point", index: k, value: point[k] });
            }
            if !force[k].is_finite() {
                return Err(SimError::NonFinite { name: "force", index: k, value: force[k] });
            }
        }
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(SimError::NonFinite { name: "duration", index: 0, value: duration });
        }
        let steps_left = ((duration / dt).round() as u64).max(1);
        Ok(ExternalForce { body, point, force, steps_left })
    }
}

/// The largest generalized speed of a stepped state, or what makes it diverged: the
/// first non-finite `q` or `v` entry, or a speed above `max_speed`.
pub(crate) fn scan_state(q: &DVector<f64>, v: &DVector<f64>, max_speed: f64) -> std::result::Result<f64, String> {
    if let Some((i, &x)) = q.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(format!("q[{i}] = {x}"));
    }
    let mut fastest: f64 = 0.0;
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(format!("v[{i}] = {x}"));
        }
        fastest = fastest.max(x.abs());
        if x.abs() > max_speed {
            return Err(format!("|v[{i}]| = {} > max_speed = {max_speed}", x.abs()));
        }
    }
    Ok(fastest)
}
