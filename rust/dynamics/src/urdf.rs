//! URDF -> [`Model`]: parsing (urdf-rs), validation, and the merge of fixed joints.
//!
//! A light pre-pass over the raw XML (roxmltree) recovers what urdf-rs defaults
//! away: whether a link declares an `<inertial>` at all, and the literal joint
//! type, so that errors can name the culprit.

use std::collections::{HashMap, HashSet};

use nalgebra::{Matrix3, Vector3};

use crate::error::{DynamicsError, Result};
use crate::model::{Body, Frame, FrameKind, Geometry, JointKind, Model, Shape};
use crate::spatial::{rpy_to_rot, Inertia, Se3};

const KNOWN_TYPES: [&str; 7] = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"];

/// What the raw XML says that urdf-rs does not keep.
struct RawFacts {
    links_with_inertial: HashSet<String>,
}

fn prepass(xml: &str) -> Result<RawFacts> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| DynamicsError::MalformedUrdf(e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(DynamicsError::MalformedUrdf(format!(
            "root element is <{}>, expected <robot>",
            root.tag_name().name()
        )));
    }
    let mut links_with_inertial = HashSet::new();
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => {
                let name = node
                    .attribute("name")
                    .ok_or_else(|| DynamicsError::MalformedUrdf("a <link> has no name".into()))?;
                if node.children().any(|c| c.has_tag_name("inertial")) {
                    links_with_inertial.insert(name.to_string());
                }
            }
            "joint" => {
                let name = node
                    .attribute("name")
                    .ok_or_else(|| DynamicsError::MalformedUrdf("a <joint> has no name".into()))?;
                let kind = node.attribute("type").ok_or_else(|| {
                    DynamicsError::MalformedUrdf(format!("joint '{name}' has no type attribute"))
                })?;
                if !KNOWN_TYPES.contains(&kind) {
                    return Err(DynamicsError::UnknownJointType { joint: name.into(), kind: kind.into() });
                }
            }
            _ => {}
        }
    }
    Ok(RawFacts { links_with_inertial })
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::new(rpy_to_rot(p.rpy[0], p.rpy[1], p.rpy[2]), Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]))
}

fn pose_is_finite(p: &urdf_rs::Pose) -> bool {
    p.xyz.iter().chain(p.rpy.iter()).all(|v| v.is_finite())
}

/// Link inertia about the link origin, in link axes.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia> {
    let inertial = &link.inertial;
    let bad = |reason: String| DynamicsError::InvalidInertia { link: link.name.clone(), reason };
    let m = inertial.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(bad(format!("mass {m} must be finite and non-negative")));
    }
    let i = &inertial.inertia;
    let vals = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(bad("inertia has non-finite entries".into()));
    }
    if !pose_is_finite(&inertial.origin) {
        return Err(bad("inertial origin is not finite".into()));
    }
    if i.ixx < 0.0 || i.iyy < 0.0 || i.izz < 0.0 {
        return Err(bad(format!("negative principal moment (ixx={}, iyy={}, izz={})", i.ixx, i.iyy, i.izz)));
    }
    let i_frame = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let origin = pose(&inertial.origin);
    let i_com = origin.rot * i_frame * origin.rot.transpose();
    Ok(Inertia::from_com(m, &origin.trans, &i_com))
}

fn shape(g: &urdf_rs::Geometry) -> Shape {
    match g {
        urdf_rs::Geometry::Box { size } => Shape::Box { size: Vector3::new(size[0], size[1], size[2]) },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder { radius: *radius, length: *length },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule { radius: *radius, length: *length },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
            filename: filename.clone(),
            scale: scale.map(|s| Vector3::new(s[0], s[1], s[2])).unwrap_or_else(|| Vector3::new(1.0, 1.0, 1.0)),
        },
    }
}

/// Builds the model from URDF text.
pub(crate) fn build(xml: &str, floating_base: bool) -> Result<Model> {
    let facts = prepass(xml)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| DynamicsError::MalformedUrdf(e.to_string()))?;
    if robot.links.is_empty() {
        return Err(DynamicsError::MalformedUrdf("the robot has no <link>".into()));
    }

    let mut link_index = HashMap::new();
    for (k, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), k).is_some() {
            return Err(DynamicsError::DuplicateName { what: "link", name: l.name.clone() });
        }
    }
    let mut joint_names = HashSet::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        if !joint_names.insert(joint.name.as_str()) {
            return Err(DynamicsError::DuplicateName { what: "joint", name: joint.name.clone() });
        }
        let find = |name: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| DynamicsError::UnknownLink { joint: joint.name.clone(), link: name.to_string() })
        };
        let parent = find(&joint.parent.link)?;
        let child = find(&joint.child.link)?;
        if parent == child {
            return Err(DynamicsError::KinematicLoop {
                link: joint.child.link.clone(),
                reason: format!("is its own parent through joint '{}'", joint.name),
            });
        }
        if let Some(other) = parent_joint[child] {
            return Err(DynamicsError::KinematicLoop {
                link: joint.child.link.clone(),
                reason: format!("is the child of two joints, '{}' and '{}'", robot.joints[other].name, joint.name),
            });
        }
        parent_joint[child] = Some(j);
        children[parent].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&k| parent_joint[k].is_none()).collect();
    if roots.len() != 1 {
        if roots.is_empty() {
            return Err(DynamicsError::KinematicLoop {
                link: robot.links[0].name.clone(),
                reason: "lies on a cycle (every link has a parent)".into(),
            });
        }
        return Err(DynamicsError::Root { found: roots.iter().map(|&k| robot.links[k].name.clone()).collect() });
    }

    let mut b = Builder {
        robot: &robot,
        facts: &facts,
        children: &children,
        link_index: &link_index,
        bodies: Vec::new(),
        frames: Vec::new(),
        collisions: Vec::new(),
        visuals: Vec::new(),
        has_inertial: Vec::new(),
        visited: vec![false; robot.links.len()],
        floating_base,
    };
    b.add_root(roots[0])?;
    if let Some(k) = b.visited.iter().position(|v| !v) {
        return Err(DynamicsError::KinematicLoop {
            link: robot.links[k].name.clone(),
            reason: "is not reachable from the root (it lies on a cycle)".into(),
        });
    }
    for (body, has) in b.bodies.iter().zip(&b.has_inertial) {
        let needs_mass = body.parent.is_some() || floating_base;
        if needs_mass && !has {
            return Err(DynamicsError::MissingInertial { link: body.name.clone() });
        }
    }

    let (mut bodies, frames, collisions, visuals) = (b.bodies, b.frames, b.collisions, b.visuals);
    if !floating_base {
        // With a fixed base, body 0 (the root link and everything welded to it)
        // is part of the world, as Pinocchio's `universe`: its inertia never
        // moves and is excluded from the mass, the CoM and the centroidal
        // momentum, so that these compare one to one with Pinocchio.
        bodies[0].inertia = Inertia::zero();
    }
    let nj = bodies.len() - 1;
    let (qo, vo) = if floating_base { (7, 6) } else { (0, 0) };
    for k in 0..bodies.len() {
        let mut support = match bodies[k].parent {
            Some(p) => bodies[p].support.clone(),
            None if floating_base => (0..6).collect(),
            None => Vec::new(),
        };
        if k > 0 {
            bodies[k].idx_q = qo + k - 1;
            bodies[k].idx_v = vo + k - 1;
            support.push(bodies[k].idx_v);
        }
        bodies[k].support = support;
    }
    Ok(Model {
        name: robot.name.clone(),
        floating_base,
        bodies,
        frames,
        collisions,
        visuals,
        nq: qo + nj,
        nv: vo + nj,
        gravity: Vector3::new(0.0, 0.0, -crate::STANDARD_GRAVITY),
    })
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    facts: &'a RawFacts,
    children: &'a [Vec<usize>],
    link_index: &'a HashMap<&'a str, usize>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    collisions: Vec<Geometry>,
    visuals: Vec<Geometry>,
    has_inertial: Vec<bool>,
    visited: Vec<bool>,
    floating_base: bool,
}

impl Builder<'_> {
    fn add_root(&mut self, link: usize) -> Result<()> {
        let l = &self.robot.links[link];
        self.bodies.push(Body {
            name: l.name.clone(),
            joint_name: if self.floating_base { "root_joint".into() } else { "universe".into() },
            parent: None,
            kind: JointKind::Root,
            axis: Vector3::zeros(),
            placement: Se3::identity(),
            inertia: Inertia::zero(),
            idx_q: 0,
            idx_v: 0,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity_limit: f64::INFINITY,
            effort_limit: f64::INFINITY,
            continuous: false,
            support: Vec::new(),
        });
        self.has_inertial.push(false);
        self.attach_link(link, 0, Se3::identity())
    }

    /// Attaches `link` to body `body` at `placement` (body frame -> link frame),
    /// then recurses into its child joints in file order (depth first).
    fn attach_link(&mut self, link: usize, body: usize, placement: Se3) -> Result<()> {
        self.visited[link] = true;
        let l = &self.robot.links[link];
        self.frames.push(Frame { name: l.name.clone(), body, placement, kind: FrameKind::Link });
        if self.facts.links_with_inertial.contains(&l.name) {
            let inertia = link_inertia(l)?.transformed(&placement);
            self.bodies[body].inertia = self.bodies[body].inertia.add(&inertia);
            self.has_inertial[body] = true;
        }
        for c in &l.collision {
            self.check_origin(&l.name, &c.origin)?;
            let pl = placement.compose(&pose(&c.origin));
            self.collisions.push(Geometry { link: l.name.clone(), body, placement: pl, shape: shape(&c.geometry) });
        }
        for v in &l.visual {
            self.check_origin(&l.name, &v.origin)?;
            let pl = placement.compose(&pose(&v.origin));
            self.visuals.push(Geometry { link: l.name.clone(), body, placement: pl, shape: shape(&v.geometry) });
        }
        for &j in &self.children[link] {
            self.add_joint(j, body, &placement)?;
        }
        Ok(())
    }

    fn check_origin(&self, link: &str, p: &urdf_rs::Pose) -> Result<()> {
        if pose_is_finite(p) {
            Ok(())
        } else {
            Err(DynamicsError::MalformedUrdf(format!("link '{link}' has a non-finite geometry origin")))
        }
    }

    fn add_joint(&mut self, j: usize, parent_body: usize, parent_placement: &Se3) -> Result<()> {
        let joint = &self.robot.joints[j];
        let bad = |reason: &str| DynamicsError::InvalidJoint { joint: joint.name.clone(), reason: reason.into() };
        if !pose_is_finite(&joint.origin) {
            return Err(bad("origin is not finite"));
        }
        let origin = parent_placement.compose(&pose(&joint.origin));
        let child = self.link_index[joint.child.link.as_str()];
        let kind = match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                self.frames.push(Frame {
                    name: joint.name.clone(),
                    body: parent_body,
                    placement: origin,
                    kind: FrameKind::Joint,
                });
                return self.attach_link(child, parent_body, origin);
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(DynamicsError::UnsupportedJointType {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        let axis = Vector3::new(joint.axis.xyz[0], joint.axis.xyz[1], joint.axis.xyz[2]);
        let norm = axis.norm();
        if !norm.is_finite() || norm < 1e-12 {
            return Err(bad("axis is zero or not finite"));
        }
        let continuous = matches!(joint.joint_type, urdf_rs::JointType::Continuous);
        let lim = &joint.limit;
        let (lower, upper) = if continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (lim.lower, lim.upper) };
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(bad(&format!("position limits [{lower}, {upper}] are not an interval")));
        }
        let positive_or_inf = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
        let index = self.bodies.len();
        self.bodies.push(Body {
            name: joint.child.link.clone(),
            joint_name: joint.name.clone(),
            parent: Some(parent_body),
            kind,
            axis: axis / norm,
            placement: origin,
            inertia: Inertia::zero(),
            idx_q: 0,
            idx_v: 0,
            lower,
            upper,
            velocity_limit: positive_or_inf(lim.velocity),
            effort_limit: positive_or_inf(lim.effort),
            continuous,
            support: Vec::new(),
        });
        self.has_inertial.push(false);
        self.frames.push(Frame { name: joint.name.clone(), body: index, placement: Se3::identity(), kind: FrameKind::Joint });
        self.attach_link(child, index, Se3::identity())
    }
}
