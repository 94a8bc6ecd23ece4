//! The robot as a rapier reduced-coordinate multibody, built from the same
//! [`Model`] the controller uses.
//!
//! * One rigid body per model body, with the model's mass, CoM and inertia set
//!   explicitly ([`MassProperties`]); colliders have zero density, so they add no mass.
//! * **Body frames.** A child body's rapier frame *is* its URDF link frame (its CoM
//!   sits at `local_com`). The **root**'s rapier frame is the base link frame
//!   translated to the root's CoM (same axes, `local_com = 0`). The reason: rapier's
//!   free root joint takes the root's rigid-body velocity (the CoM velocity) as the
//!   rate of its translation coordinates, which are the root frame origin; the two
//!   agree only when the root frame origin is the root CoM. [`RobotLayout::frame_offset`]
//!   holds the offset (link frame -> rapier frame, link axes) for every body.
//! * Each non-root body hangs from its parent by a one-DoF multibody joint whose
//!   rapier axis is the local x of both joint frames: `frame1 = (t - o_parent, R B)`
//!   in the parent, `frame2 = (-o_child, B)` in the child, with `(R, t)` the URDF joint
//!   placement and `B` a rotation taking x onto the model's joint axis. Then
//!   `parent_M_child = frame1 · Rot_x(q) · frame2⁻¹ = (t, R · Rot_axis(q))`, the URDF
//!   joint exactly, and rapier's joint coordinate is the model's `q`.
//! * Joint damping is zero on every DoF (rapier's default is 0.1 per angular DoF),
//!   dry friction is zero, armature is `SimParams::armature` (zero by default).
//! * Contacts between parent and child are disabled on the joint; with
//!   `self_collisions`, pairs of links whose colliders overlap at the neutral
//!   configuration are filtered by a contact hook (see [`RobotLayout::excluded`]).

use std::sync::Arc;

use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::{JointKind, Model, Shape};
use ::nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::*;

use crate::convert::{rot_to_r, se3_to_r, vec_to_r};
use crate::error::{Result, SimError};
use crate::params::SimParams;

/// `user_data` tag of robot colliders (high bits); low bits hold the model body index.
pub(crate) const ROBOT_TAG: u128 = 1 << 64;
/// `user_data` tag of scene colliders; low bits hold the scene surface index.
pub(crate) const SCENE_TAG: u128 = 2 << 64;

/// Where the robot lives inside the rapier sets.
#[derive(Clone, Debug)]
pub struct RobotLayout {
    /// Rigid body of each model body.
    pub bodies: Vec<RigidBodyHandle>,
    /// Multibody link id of each model body (equal to the body index by construction).
    pub link_ids: Vec<usize>,
    /// The robot's multibody (`None` for a single-body model: a plain rigid body).
    pub multibody: Option<MultibodyIndex>,
    /// Colliders of the robot, and the model body each belongs to.
    pub colliders: Vec<ColliderHandle>,
    pub collider_body: Vec<usize>,
    /// Origin of each body's rapier frame in its link frame (link axes): the root CoM for
    /// the root, zero for the others.
    pub frame_offset: Vec<Vector3<f64>>,
    /// `excluded[i * nb + j]`: links `i` and `j` never generate contacts.
    pub excluded: Vec<bool>,
    /// Per model body: needs the contact-filter hook (has an excluded non-adjacent pair).
    pub hooked: Vec<bool>,
}

impl RobotLayout {
    pub fn nbodies(&self) -> usize {
        self.bodies.len()
    }
    pub fn is_excluded(&self, i: usize, j: usize) -> bool {
        self.excluded[i * self.bodies.len() + j]
    }
}

/// A rotation taking the x axis onto the unit vector `a`.
fn x_to(a: &Vector3<f64>) -> Matrix3<f64> {
    match Rotation3::rotation_between(&Vector3::x(), a) {
        Some(r) => *r.matrix(),
        // `a = -x`: half a turn about z.
        None => Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0),
    }
}

/// Mass properties in the rapier frame of body `b` (origin `o` in the link frame).
fn mass_properties(model: &Model, b: usize, o: &Vector3<f64>) -> Result<MassProperties> {
    let body = &model.bodies[b];
    let m = body.inertia.mass;
    if !(m > 0.0 && m.is_finite()) {
        return Err(SimError::Model(format!("body '{}' has mass {m}; rapier needs every moving body to have positive mass", body.name)));
    }
    let c = body.inertia.com() - o;
    let ic = body.inertia.i_com();
    let ic = 0.5 * (ic + ic.transpose());
    let mut eig = SymmetricEigen::new(ic);
    if eig.eigenvectors.determinant() < 0.0 {
        eig.eigenvectors.swap_columns(1, 2);
        eig.eigenvalues.swap_rows(1, 2);
    }
    let frame = rot_to_r(&eig.eigenvectors);
    let principal = Vector3::new(eig.eigenvalues[0].max(0.0), eig.eigenvalues[1].max(0.0), eig.eigenvalues[2].max(0.0));
    Ok(MassProperties::with_principal_inertia_frame(vec_to_r(&c), m, vec_to_r(&principal), frame))
}

/// Collider for one geometry, placed in the rapier frame of its body.
fn collider_builder(shape: &Shape, placement: &Se3, o: &Vector3<f64>, body_name: &str) -> Result<ColliderBuilder> {
    // URDF cylinders and capsules run along z, parry's along y: rotate y onto z.
    let y_to_z = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let (builder, fix) = match shape {
        Shape::Box { size } => (ColliderBuilder::cuboid(0.5 * size.x, 0.5 * size.y, 0.5 * size.z), Matrix3::identity()),
        Shape::Cylinder { radius, length } => (ColliderBuilder::cylinder(0.5 * length, *radius), y_to_z),
        Shape::Capsule { radius, length } => (ColliderBuilder::capsule_z(0.5 * length, *radius), Matrix3::identity()),
        Shape::Sphere { radius } => (ColliderBuilder::ball(*radius), Matrix3::identity()),
        Shape::Mesh { filename, scale } => {
            let points = crate::mesh::load_vertices(filename, scale).map_err(|e| {
                SimError::Model(format!("body '{body_name}': collision mesh '{filename}': {e}"))
            })?;
            let pts: Vec<_> = points.iter().map(vec_to_r).collect();
            let b = ColliderBuilder::convex_hull(&pts).ok_or_else(|| {
                SimError::Model(format!("body '{body_name}': collision mesh '{filename}' has no convex hull"))
            })?;
            (b, Matrix3::identity())
        }
    };
    let pose = Se3::new(placement.rot * fix, placement.trans - o);
    Ok(builder.position(se3_to_r(&pose)))
}

/// Builds the robot into the given sets at the neutral configuration (base at the origin).
pub(crate) fn build(
    model: &Arc<Model>,
    params: &SimParams,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    multibodies: &mut MultibodyJointSet,
) -> Result<RobotLayout> {
    let nb = model.nbodies();
    // Rapier frame offsets.
    let mut frame_offset = vec![Vector3::zeros(); nb];
    if model.floating_base {
        frame_offset[0] = model.bodies[0].inertia.com();
    }

    // World placements of the link frames at the neutral configuration.
    let mut link_world = vec![Se3::identity(); nb];
    for b in 1..nb {
        let p = model.bodies[b].parent.expect("non-root body has a parent");
        link_world[b] = link_world[p].compose(&model.bodies[b].placement);
    }

    let mut handles = Vec::with_capacity(nb);
    for b in 0..nb {
        let o = frame_offset[b];
        let pose = Se3::new(link_world[b].rot, link_world[b].act_point(&o));
        let rb_type = if b == 0 && !model.floating_base { RigidBodyType::Fixed } else { RigidBodyType::Dynamic };
        let mut builder = RigidBodyBuilder::new(rb_type)
            .pose(se3_to_r(&pose))
            .can_sleep(false)
            .ccd_enabled(false)
            .linear_damping(0.0)
            .angular_damping(0.0)
            .user_data(ROBOT_TAG | b as u128);
        if rb_type == RigidBodyType::Dynamic || b > 0 {
            builder = builder.additional_mass_properties(mass_properties(model, b, &o)?);
        }
        handles.push(bodies.insert(builder));
    }

    // Multibody joints, depth-first (parents first).
    let mut joint_handles = Vec::with_capacity(nb);
    for b in 1..nb {
        let body = &model.bodies[b];
        let p = body.parent.unwrap();
        let bframe = x_to(&body.axis);
        let frame1 = Se3::new(body.placement.rot * bframe, body.placement.trans - frame_offset[p]);
        let frame2 = Se3::new(bframe, -frame_offset[b]);
        let (mask, axis) = match body.kind {
            JointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
            JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
            JointKind::Root => unreachable!("only body 0 is a root"),
        };
        let mut joint = GenericJointBuilder::new(mask)
            .local_frame1(se3_to_r(&frame1))
            .local_frame2(se3_to_r(&frame2))
            .contacts_enabled(false)
            .build();
        if params.joint_limits && body.lower.is_finite() && body.upper.is_finite() && body.lower < body.upper && !body.continuous {
            joint.set_limits(axis, [body.lower, body.upper]);
        }
        let h = multibodies
            .insert(handles[p], handles[b], joint, true)
            .ok_or_else(|| SimError::Model(format!("rapier refused the multibody joint '{}'", body.joint_name)))?;
        joint_handles.push(h);
    }

    if nb == 1 && !model.floating_base {
        return Err(SimError::Model("a fixed-base model needs at least one joint".into()));
    }
    let mb_index = if nb > 1 { multibodies.rigid_body_link(handles[1]).map(|l| l.multibody) } else { None };
    let mut link_ids = vec![0usize; nb];
    for b in 0..nb {
        link_ids[b] = multibodies.rigid_body_link(handles[b]).map(|l| l.id).unwrap_or(0);
    }
    if let Some(mb_index) = mb_index {
        let mb = multibodies.get_multibody_mut(mb_index).expect("multibody exists");
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
        if !params.armature.is_empty() {
            if params.armature.len() != nb - 1 {
                return Err(SimError::Params { field: "armature", reason: format!("needs one entry per joint ({}), got {}", nb - 1, params.armature.len()) });
            }
            for b in 1..nb {
                let dof = mb.link(link_ids[b]).map(|l| l.assembly_id()).expect("link");
                mb.armature_mut()[dof] = params.armature[b - 1];
            }
        }
        mb.frictions_mut().fill(0.0);
        mb.set_self_contacts_enabled(params.self_collisions);
    }

    // Colliders.
    let mut collider_handles = Vec::with_capacity(model.collisions.len());
    let mut collider_body = Vec::with_capacity(model.collisions.len());
    let combine = CoefficientCombineRule::Multiply;
    for g in &model.collisions {
        let b = g.body;
        let builder = collider_builder(&g.shape, &g.placement, &frame_offset[b], &model.bodies[b].name)?
            .density(0.0)
            .friction(params.robot_friction)
            .friction_combine_rule(combine)
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .user_data(ROBOT_TAG | b as u128);
        let h = colliders.insert_with_parent(builder, handles[b], bodies);
        collider_handles.push(h);
        collider_body.push(b);
    }

    // Excluded pairs: parent/child, and pairs already overlapping at the neutral configuration.
    let mut excluded = vec![false; nb * nb];
    for b in 1..nb {
        let p = model.bodies[b].parent.unwrap();
        excluded[b * nb + p] = true;
        excluded[p * nb + b] = true;
    }
    let mut hooked = vec![false; nb];
    for (i, &ci) in collider_handles.iter().enumerate() {
        for (j, &cj) in collider_handles.iter().enumerate().skip(i + 1) {
            let (bi, bj) = (collider_body[i], collider_body[j]);
            if bi == bj || excluded[bi * nb + bj] {
                continue;
            }
            let (a, b2) = (&colliders[ci], &colliders[cj]);
            let pa = bodies[handles[bi]].position() * a.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
            let pb = bodies[handles[bj]].position() * b2.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
            let hit = rapier3d_f64::parry::query::intersection_test(&pa, a.shape(), &pb, b2.shape())
                .map(|r| r.intersecting)
                .unwrap_or(false);
            if hit {
                excluded[bi * nb + bj] = true;
                excluded[bj * nb + bi] = true;
                hooked[bi] = true;
                hooked[bj] = true;
            }
        }
    }
    for (i, &c) in collider_handles.iter().enumerate() {
        if hooked[collider_body[i]] {
            colliders[c].set_active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
        }
    }

    Ok(RobotLayout {
        bodies: handles,
        link_ids,
        multibody: mb_index,
        colliders: collider_handles,
        collider_body,
        frame_offset,
        excluded,
        hooked,
    })
}

/// The contact filter: drops contacts between excluded pairs of robot links.
pub(crate) struct RobotFilter<'a> {
    pub layout: &'a RobotLayout,
}

impl PhysicsHooks for RobotFilter<'_> {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        let u1 = ctx.colliders[ctx.collider1].user_data;
        let u2 = ctx.colliders[ctx.collider2].user_data;
        if u1 & ROBOT_TAG != 0 && u2 & ROBOT_TAG != 0 {
            let mask = (1u128 << 64) - 1;
            let (i, j) = ((u1 & mask) as usize, (u2 & mask) as usize);
            if self.layout.is_excluded(i, j) {
                return None;
            }
        }
        Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
    }
}
