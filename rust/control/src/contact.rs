//! Rigid contacts: the point contact (eq. (21)-(29)) and the reduced planar
//! contact on a polygon (eq. (30)-(38)), with linearized friction cones
//! (Sec. V-D): the force at each vertex is `f_i = sum_k lambda_ik g_ik`,
//! `lambda >= 0`, with `K` generators `g_ik = n + mu (cos a_k t1 + sin a_k t2)`
//! on the boundary of the Coulomb cone (an inscribed pyramid, so a force the
//! controller asks for never slips). The normal force of vertex `i` is
//! `f_i^perp = sum_k lambda_ik` (each generator has unit normal component), the
//! `f^perp >= 0` of eq. (32)/(38), now implied by `lambda >= 0`.
//!
//! The contact frame's z axis is the direction of the normal reaction, i.e. it
//! points from the environment into the robot; vertices lie in its xy plane.
//!
//! Transitions. A new contact ramps its largest allowed total normal force
//! from 0 to `max_normal_force` over `ramp_time` (a smoothstep), and a released
//! one ramps it back to 0 before its non-motion constraint is dropped, so the
//! torques never jump. The non-motion constraint (22) damps the residual
//! velocity of a contact made while moving: `J_c qdd = -Jdot_c v - K_d J_c v`,
//! with `K_d` ramping in with the force (a step in `K_d J_c v` would step the
//! accelerations, hence the torques). Likewise, while the contact is being
//! established the constraint's right-hand side is blended with the contact
//! frame's acceleration at the tick of the touch, `(1 - s(t)) a_touch`, so the
//! hand's deceleration is continuous.

use nalgebra::{Vector3, Vector6};

use contactgym_dynamics::spatial::Se3;

/// Geometry and friction of one contact.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSpec {
    pub name: String,
    /// Model frame the contact is attached to.
    pub frame: usize,
    /// Frame -> contact frame (z = direction of the normal reaction).
    pub offset: Se3,
    /// Polygon vertices in the contact frame (z = 0). One vertex at the origin is a point contact.
    pub vertices: Vec<Vector3<f64>>,
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Generators per vertex of the linearized cone.
    pub generators: usize,
    /// Residual-velocity damping gain `K_d` of the non-motion constraint (1/s).
    pub kd: f64,
    /// Duration of the force ramp when the contact is added or released (s).
    pub ramp_time: f64,
    /// Largest total normal force once fully established (N).
    pub max_normal_force: f64,
}

impl ContactSpec {
    /// A planar contact on the rectangle `[-lx/2, lx/2] x [-ly/2, ly/2]` of the contact frame.
    pub fn rectangle(name: &str, frame: usize, offset: Se3, lx: f64, ly: f64, mu: f64) -> Self {
        let (hx, hy) = (lx / 2.0, ly / 2.0);
        let vertices = vec![
            Vector3::new(hx, hy, 0.0),
            Vector3::new(-hx, hy, 0.0),
            Vector3::new(-hx, -hy, 0.0),
            Vector3::new(hx, -hy, 0.0),
        ];
        ContactSpec {
            name: name.to_string(),
            frame,
            offset,
            vertices,
            mu,
            generators: 4,
            kd: 20.0,
            ramp_time: 0.05,
            max_normal_force: 2000.0,
        }
    }

    /// A point contact at the contact-frame origin.
    pub fn point(name: &str, frame: usize, offset: Se3, mu: f64) -> Self {
        ContactSpec { vertices: vec![Vector3::zeros()], ..ContactSpec::rectangle(name, frame, offset, 0.0, 0.0, mu) }
    }

    /// A planar contact has 3 or more vertices: its non-motion constraint is 6-D;
    /// a point contact's is 3-D.
    pub fn is_planar(&self) -> bool {
        self.vertices.len() >= 3
    }

    /// Rows of the non-motion constraint.
    pub fn motion_rows(&self) -> usize {
        if self.is_planar() { 6 } else { 3 }
    }

    /// Number of generator multipliers.
    pub fn n_lambda(&self) -> usize {
        self.vertices.len() * self.generators
    }

    /// Generator `k` of the cone in contact-frame axes (unit normal component).
    pub fn generator(&self, k: usize) -> Vector3<f64> {
        let a = std::f64::consts::TAU * k as f64 / self.generators as f64;
        Vector3::new(self.mu * a.cos(), self.mu * a.sin(), 1.0)
    }

    /// Wrench at the contact origin, in world axes, of generator `k` at vertex `i`
    /// for a contact frame with world rotation `rot`: `(g, r_i x g)`.
    pub fn generator_wrench(&self, rot: &nalgebra::Matrix3<f64>, i: usize, k: usize) -> Vector6<f64> {
        let g = rot * self.generator(k);
        let r = rot * self.vertices[i];
        let n = r.cross(&g);
        Vector6::new(g.x, g.y, g.z, n.x, n.y, n.z)
    }

    /// Checks every value; names the contact and the field.
    pub(crate) fn validate(&self) -> crate::error::Result<()> {
        let bad = |reason: &str| crate::error::ControlError::InvalidValue { name: format!("contact '{}'", self.name), reason: reason.into() };
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(bad("mu must be finite and >= 0"));
        }
        if self.generators < 3 && self.mu > 0.0 {
            return Err(bad("a friction cone needs at least 3 generators"));
        }
        if self.generators > MAX_GENERATORS_PER_VERTEX {
            return Err(bad(&format!("generators = {} exceeds {MAX_GENERATORS_PER_VERTEX} per vertex", self.generators)));
        }
        if self.vertices.is_empty() || self.vertices.iter().any(|v| !v.iter().all(|x| x.is_finite())) {
            return Err(bad("vertices must be finite and non-empty"));
        }
        if !(self.kd.is_finite() && self.kd >= 0.0 && self.ramp_time.is_finite() && self.ramp_time >= 0.0) {
            return Err(bad("kd and ramp_time must be finite and >= 0"));
        }
        if !(self.max_normal_force > 0.0) {
            return Err(bad("max_normal_force must be > 0"));
        }
        Ok(())
    }
}

/// The most friction-cone generators a contact vertex may have: the polyhedral cone
/// approaches the circular one long before (16 edges: within 2 % of it), and each one
/// is a variable of every tick's QP.
pub const MAX_GENERATORS_PER_VERTEX: usize = 64;

/// Phase of a contact's force ramp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactPhase {
    /// Ramping in since time `t0`.
    Establishing { t0: f64 },
    Established,
    /// Ramping out since time `t0`; removed when the ramp ends.
    Releasing { t0: f64 },
}

/// A contact in the stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub spec: ContactSpec,
    pub phase: ContactPhase,
    /// Acceleration of the contact frame (world-aligned, 6-D) at the tick the
    /// contact was made, faded out over the ramp (see [`Contact::blend`]).
    pub initial_acceleration: Option<nalgebra::Vector6<f64>>,
}

/// `3 s^2 - 2 s^3` on `[0, 1]`.
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

impl Contact {
    /// Fraction of `max_normal_force` allowed at time `t`.
    pub fn force_scale(&self, t: f64) -> f64 {
        let ramp = |t0: f64| if self.spec.ramp_time > 0.0 { smoothstep((t - t0) / self.spec.ramp_time) } else { 1.0 };
        match self.phase {
            ContactPhase::Established => 1.0,
            ContactPhase::Establishing { t0 } => ramp(t0),
            ContactPhase::Releasing { t0 } => 1.0 - ramp(t0),
        }
    }

    /// Residual-velocity damping at time `t`: it ramps in with the force, so a
    /// contact made while moving does not step the accelerations.
    pub fn damping_gain(&self, t: f64) -> f64 {
        match self.phase {
            ContactPhase::Establishing { .. } => self.spec.kd * self.force_scale(t),
            _ => self.spec.kd,
        }
    }

    /// Weight `1 - s(t)` of the initial acceleration in the non-motion
    /// constraint while the contact is being established: the contact frame's
    /// acceleration goes smoothly from what it was to the non-motion value.
    pub fn blend(&self, t: f64) -> f64 {
        match self.phase {
            ContactPhase::Establishing { .. } => 1.0 - self.force_scale(t),
            _ => 0.0,
        }
    }

    /// Whether a ramp is in progress (the force bound row is then needed).
    pub fn ramping(&self) -> bool {
        !matches!(self.phase, ContactPhase::Established)
    }

    /// Advances the phase at time `t`; returns `true` when a release has completed.
    pub fn advance(&mut self, t: f64) -> bool {
        match self.phase {
            ContactPhase::Establishing { t0 } if t - t0 >= self.spec.ramp_time => {
                self.phase = ContactPhase::Established;
                false
            }
            ContactPhase::Releasing { t0 } => t - t0 >= self.spec.ramp_time,
            _ => false,
        }
    }
}
