//! MJCF written from the [`Model`], a [`Scene`] and the [`SimParams`]: the MuJoCo
//! world is generated from the same data as the rapier one, never written by hand.
//!
//! # What the document holds
//!
//! * One `<body>` per model body, nested as the model's tree, children in body-index
//!   order, so MuJoCo's depth-first body and joint order is the model's (the
//!   [`crate::mujoco::MjLayout`] still maps every joint and body by name). The body
//!   frame is the URDF link frame: `pos`/`quat` are the joint placement at `q = 0`,
//!   and the `<inertial>` gives the mass, the CoM and the full rotational inertia
//!   about the CoM in link axes (`fullinertia`), fixed children merged, as the model has it
//!   (a fixed root, part of the world, has none).
//! * A floating base is a `<freejoint>` on the root body; a fixed base has none (welded).
//!   Every other body hangs by a `hinge` (revolute) or `slide` (prismatic) joint at
//!   the body origin along the model's axis, with `armature`, `damping="0"` and
//!   `frictionloss="0"`, and `range` when [`SimParams::joint_limits`] holds and the
//!   URDF limits are finite (continuous joints stay unlimited).
//! * Collision geoms from `model.collisions` (boxes, cylinders, capsules, spheres;
//!   meshes as `<mesh>` assets, which MuJoCo collides as their convex hulls). The
//!   robot's geoms carry no mass (`<compiler inertiafromgeom="false">`): the inertia
//!   is the model's only.
//! * The scene's surfaces ([`Scene::surfaces`]) as geoms of the world body.
//! * No actuators: joint efforts go to `qfrc_applied`, one to one with the model's
//!   generalized forces (see [`crate::mujoco::state`]).
//!
//! # Choices
//!
//! * **Integrator `implicitfast`.** With zero damping and no actuators the velocity
//!   derivative it treats implicitly is zero, so it takes the same step as `Euler`:
//!   semi-implicit Euler, `v+ = v + h a`, `q+ = q ⊕ h v+`, which is also rapier's
//!   scheme. It stays stable, at no extra cost, if joint damping or velocity-dependent
//!   actuators are added later (MuJoCo's documentation recommends it for new models).
//! * **`cone="elliptic"`.** One isotropic Coulomb cone `|f_t| <= mu f_n` per contact,
//!   the cone rapier's `FrictionModel::Coulomb` projects each point's friction
//!   impulse onto; MuJoCo's pyramidal cone is a different (polyhedral) set for the same
//!   `mu`. `condim="3"`: sliding friction only, no torsional or rolling friction, as in rapier.
//! * **Friction.** MuJoCo takes the larger friction of the two geoms unless their
//!   `priority` differs, rapier multiplies them. Surfaces get `priority="1"` and
//!   friction `robot_friction * surface.friction`, which is then the robot-surface
//!   coefficient exactly; robot geoms get `robot_friction^2`, the product rule for
//!   robot-robot pairs.
//! * **Self-collisions.** MuJoCo drops parent-child pairs (`filterparent`), as the
//!   rapier multibody joints do; further pairs to drop (rapier's pairs overlapping at
//!   the neutral configuration) are [`MjcfOptions::exclude`]. Without
//!   [`SimParams::self_collisions`] the robot's geoms have `conaffinity="0"`: they
//!   touch the surfaces only.
//! * **Contact softness** ([`ContactSoftness`]). rapier's contacts against a fixed body
//!   are an implicit spring-damper on the contact's projected mass, 60 Hz and damping
//!   ratio 10 (`IntegrationParameters::static_contact_softness`, not in `SimParams`).
//!   The same spring in MuJoCo's reference acceleration `a_ref = -b v - k r` would be
//!   `solref = (1 / (zeta omega), zeta) = (0.27 ms, 10)`, but MuJoCo evaluates
//!   `a_ref` explicitly and needs `timeconst >= 2 timestep` to be stable (it clamps to
//!   that, `refsafe`). So the default is the stiffest stable contact, critically damped:
//!   `solref = (2 dt, 1)`, and a constant impedance `solimp = (0.99, 0.99, 1 mm, 0.5, 2)`
//!   (99 % of the reference acceleration). Both then hold a resting load with a
//!   sub-millimetre sink, by estimate: rapier `g / omega^2` = 0.07 mm; MuJoCo
//!   `(1 - d) g / (d k)` with `k = d / (dmax^2 timeconst^2 dampratio^2)`, 0.4 µm at 1 ms.
//!
//! # Parameters, rapier ([`SimParams`]) against MJCF
//!
//! | physical parameter | rapier (`SimParams` / rapier) | MJCF |
//! |---|---|---|
//! | time step | `dt` (one rapier step) | `<option timestep="dt">` |
//! | gravity | `gravity`, else the model's | `<option gravity>` (same rule) |
//! | integrator | semi-implicit Euler (rapier's only) | `integrator="implicitfast"` (= Euler at zero damping) |
//! | solver effort | `substeps`, `pgs_iterations` (TGS-soft) | MuJoCo's Newton solver, `iterations="100"`, `tolerance="1e-8"` (MuJoCo's defaults); no counterpart of substeps |
//! | friction, robot-surface | `robot_friction * surface.friction` (product) | surface geom `friction="robot_friction * surface.friction 0 0"`, `priority="1"` |
//! | friction, robot-robot | `robot_friction^2` (product) | robot geom `friction="robot_friction^2 0 0"` |
//! | friction model | `Coulomb`: one circular cone per point | `cone="elliptic"`, `condim="3"` |
//! | restitution | 0 (combined by min) | none (MuJoCo contacts are inelastic up to `solref`) |
//! | armature | `armature[j]` on the multibody's mass-matrix diagonal | joint `armature="armature[j]"` (same diagonal) |
//! | joint damping | 0 on every DoF (rapier's default 0.1 overridden) | joint `damping="0"` |
//! | joint dry friction | 0 | joint `frictionloss="0"` |
//! | joint limits | `joint_limits`: URDF limits as multibody limit constraints | `range="lower upper"` (MuJoCo limit constraints, default `solreflimit`) |
//! | contact softness | `static_contact_softness` 60 Hz, damping ratio 10 (implicit spring) | `solref="2 dt 1"`, `solimp="0.99 0.99 0.001 0.5 2"` (see above; not one to one) |
//! | self-collisions | `self_collisions`; parent/child and neutral overlaps filtered | `filterparent` + `<exclude>` pairs; `conaffinity="0"` when off |
//! | touch distance | `touch_distance`: a point counts as touching below this gap | no margin (MuJoCo's default 0): a contact exists, and touches, once the geoms penetrate. A geom `margin` would also move the contact's rest position out by the margin (MuJoCo 3.17 includes a contact below `margin` and ignores `gap` there), so the robot would stand on air |
//! | effort clamp, divergence bound | `clamp_effort`, `max_speed` | not physics: applied by the world around MuJoCo (`MjWorld`), as around rapier |

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use contactgym_dynamics::spatial::{rot_to_quat, Se3};
use contactgym_dynamics::{JointKind, Model, Shape};
use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::scene::{Scene, SurfaceShape};

/// MuJoCo's contact softness, `solref = (timeconst, dampratio)` and
/// `solimp = (dmin, dmax, width, midpoint, power)` (MuJoCo's documentation,
/// "Solver parameters"). See the module docs for the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSoftness {
    /// Time constant of the contact's reference spring-damper, s; `None` = `2 dt`,
    /// the smallest MuJoCo integrates stably.
    pub timeconst: Option<f64>,
    /// Damping ratio of the reference spring-damper (1 = critical).
    pub dampratio: f64,
    /// Impedance at zero and at `width` penetration, in `(0, 1)`.
    pub dmin: f64,
    pub dmax: f64,
    /// Penetration over which the impedance goes from `dmin` to `dmax`, m.
    pub width: f64,
    pub midpoint: f64,
    pub power: f64,
}

impl Default for ContactSoftness {
    fn default() -> Self {
        ContactSoftness { timeconst: None, dampratio: 1.0, dmin: 0.99, dmax: 0.99, width: 1e-3, midpoint: 0.5, power: 2.0 }
    }
}

impl ContactSoftness {
    /// `solref` at the step `dt`.
    pub fn solref(&self, dt: f64) -> [f64; 2] {
        [self.timeconst.unwrap_or(2.0 * dt), self.dampratio]
    }

    pub fn solimp(&self) -> [f64; 5] {
        [self.dmin, self.dmax, self.width, self.midpoint, self.power]
    }

    fn validate(&self) -> Result<()> {
        let bad = |reason: &str| Err(SimError::Params { field: "mujoco.contact", reason: reason.to_string() });
        if let Some(t) = self.timeconst {
            if !(t.is_finite() && t > 0.0) {
                return bad("timeconst must be finite and > 0");
            }
        }
        if !(self.dampratio.is_finite() && self.dampratio > 0.0) {
            return bad("dampratio must be finite and > 0");
        }
        if !(self.dmin > 0.0 && self.dmin < 1.0 && self.dmax > 0.0 && self.dmax < 1.0) {
            return bad("dmin and dmax must be in (0, 1)");
        }
        if !(self.width.is_finite() && self.width > 0.0 && self.midpoint > 0.0 && self.midpoint < 1.0 && self.power >= 1.0) {
            return bad("width must be > 0, midpoint in (0, 1), power >= 1");
        }
        Ok(())
    }
}

/// What the MJCF needs beyond the model, the scene and the [`SimParams`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MjcfOptions {
    /// Directories in which `package://NAME/rest` resolves to `DIR/NAME/rest`
    /// (Pinocchio's `package_dirs`), tried in order.
    pub package_dirs: Vec<PathBuf>,
    pub contact: ContactSoftness,
    /// Pairs of model bodies that never collide (besides parent/child).
    pub exclude: Vec<(usize, usize)>,
}

/// The MJCF document of `model` on `scene` (ranges at their mid-points) with `params`.
///
/// Errors: invalid `params` or options ([`SimError::Params`]), an `armature` of the
/// wrong length, a mesh that does not resolve or a pair index out of range
/// ([`SimError::Model`], naming the body and the file).
pub fn write_mjcf(model: &Model, scene: &Scene, params: &SimParams, options: &MjcfOptions) -> Result<String> {
    params.validate()?;
    scene.validate()?;
    options.contact.validate()?;
    let nb = model.nbodies();
    let nj = model.njoints();
    if !params.armature.is_empty() && params.armature.len() != nj {
        return Err(SimError::Params { field: "armature", reason: format!("needs one entry per joint ({nj}), got {}", params.armature.len()) });
    }
    for &(i, j) in &options.exclude {
        if i >= nb || j >= nb {
            return Err(SimError::Index { name: "mujoco.exclude body", index: i.max(j), len: nb });
        }
    }
    let g = params.gravity.map(|g| Vector3::new(g[0], g[1], g[2])).unwrap_or(model.gravity);
    let solref = options.contact.solref(params.dt);
    let solimp = options.contact.solimp();
    let mu_robot = params.robot_friction;

    let mut meshes = Vec::new();
    let mut geoms_of = vec![Vec::new(); nb];
    for (k, geom) in model.collisions.iter().enumerate() {
        if let Shape::Mesh { filename, scale } = &geom.shape {
            let path = resolve_mesh(filename, &options.package_dirs)
                .map_err(|e| SimError::Model(format!("body '{}': collision mesh '{filename}': {e}", model.bodies[geom.body].name)))?;
            meshes.push((k, path, *scale));
        }
        geoms_of[geom.body].push(k);
    }
    let mut children = vec![Vec::new(); nb];
    for b in 1..nb {
        children[model.bodies[b].parent.expect("non-root body has a parent")].push(b);
    }

    let mut x = String::with_capacity(256 * (nb + model.collisions.len()));
    let w = &mut x;
    // Writing into a String cannot fail: the `fmt::Result`s are dropped with `.ok()`.
    writeln!(w, "<mujoco model=\"{}\">", escape(&model.name)).ok();
    writeln!(w, "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\" balanceinertia=\"false\" boundmass=\"0\" boundinertia=\"0\"/>").ok();
    writeln!(
        w,
        "  <option timestep=\"{:?}\" gravity=\"{:?} {:?} {:?}\" integrator=\"implicitfast\" cone=\"elliptic\" solver=\"Newton\" iterations=\"100\" tolerance=\"1e-8\"/>",
        params.dt, g.x, g.y, g.z
    )
    .ok();
    writeln!(w, "  <default>").ok();
    writeln!(
        w,
        "    <geom condim=\"3\" solref=\"{:?} {:?}\" solimp=\"{:?} {:?} {:?} {:?} {:?}\"/>",
        solref[0], solref[1], solimp[0], solimp[1], solimp[2], solimp[3], solimp[4]
    )
    .ok();
    writeln!(w, "    <joint damping=\"0\" frictionloss=\"0\" stiffness=\"0\"/>").ok();
    writeln!(w, "  </default>").ok();
    if !meshes.is_empty() {
        writeln!(w, "  <asset>").ok();
        for (k, path, s) in &meshes {
            writeln!(
                w,
                "    <mesh name=\"collision{k}\" file=\"{}\" scale=\"{:?} {:?} {:?}\" inertia=\"convex\"/>",
                escape(&path.display().to_string()),
                s.x,
                s.y,
                s.z
            )
            .ok();
        }
        writeln!(w, "  </asset>").ok();
    }

    writeln!(w, "  <worldbody>").ok();
    for s in scene.surfaces() {
        let (kind, size, pose) = match s.shape {
            SurfaceShape::Box { half_extents: h } => ("box", format!("{:?} {:?} {:?}", h.x, h.y, h.z), s.pose),
            // Scene cylinders run along their local y, MuJoCo's along z: z onto y is Rot_x(-pi/2).
            SurfaceShape::Cylinder { radius, half_length } => {
                let z_to_y = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
                ("cylinder", format!("{radius:?} {half_length:?}"), Se3::new(s.pose.rot * z_to_y, s.pose.trans))
            }
        };
        writeln!(
            w,
            "    <geom name=\"{}\" type=\"{kind}\" size=\"{size}\" {} friction=\"{:?} 0 0\" priority=\"1\" contype=\"0\" conaffinity=\"1\"/>",
            escape(&s.name),
            placement_attrs(&pose),
            mu_robot * s.friction
        )
        .ok();
    }
    let robot = RobotWriter { model, params, geoms_of: &geoms_of, children: &children };
    robot.body(w, 0, 2);
    writeln!(w, "  </worldbody>").ok();

    let pairs: Vec<_> = options.exclude.iter().filter(|(i, j)| i != j).collect();
    if !pairs.is_empty() {
        writeln!(w, "  <contact>").ok();
        for &&(i, j) in &pairs {
            writeln!(w, "    <exclude body1=\"{}\" body2=\"{}\"/>", escape(&model.bodies[i].name), escape(&model.bodies[j].name)).ok();
        }
        writeln!(w, "  </contact>").ok();
    }
    writeln!(w, "</mujoco>").ok();
    Ok(x)
}

/// Writes the robot's bodies, depth-first.
struct RobotWriter<'a> {
    model: &'a Model,
    params: &'a SimParams,
    geoms_of: &'a [Vec<usize>],
    children: &'a [Vec<usize>],
}

impl RobotWriter<'_> {
    fn body(&self, w: &mut String, b: usize, depth: usize) {
        let (model, params) = (self.model, self.params);
        let pad = "  ".repeat(depth);
        let body = &model.bodies[b];
        let placement = if b == 0 { Se3::identity() } else { body.placement };
        writeln!(w, "{pad}<body name=\"{}\" {}>", escape(&body.name), placement_attrs(&placement)).ok();
        // A fixed root is part of the world (the model zeroes its inertia, as Pinocchio's
        // `universe`): a static MuJoCo body needs no mass.
        if b > 0 || model.floating_base {
            let c = body.inertia.com();
            let i = body.inertia.i_com();
            writeln!(
                w,
                "{pad}  <inertial pos=\"{:?} {:?} {:?}\" mass=\"{:?}\" fullinertia=\"{:?} {:?} {:?} {:?} {:?} {:?}\"/>",
                c.x,
                c.y,
                c.z,
                body.inertia.mass,
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                0.5 * (i[(0, 1)] + i[(1, 0)]),
                0.5 * (i[(0, 2)] + i[(2, 0)]),
                0.5 * (i[(1, 2)] + i[(2, 1)])
            )
            .ok();
        }
        match body.kind {
            JointKind::Root => {
                if model.floating_base {
                    writeln!(w, "{pad}  <freejoint name=\"{}\"/>", escape(&body.joint_name)).ok();
                }
            }
            JointKind::Revolute | JointKind::Prismatic => {
                let kind = if body.kind == JointKind::Revolute { "hinge" } else { "slide" };
                let a = body.axis;
                let armature = params.armature.get(b - 1).copied().unwrap_or(0.0);
                let limited = params.joint_limits && !body.continuous && body.lower.is_finite() && body.upper.is_finite() && body.lower < body.upper;
                let range = if limited { format!(" range=\"{:?} {:?}\"", body.lower, body.upper) } else { String::new() };
                writeln!(
                    w,
                    "{pad}  <joint name=\"{}\" type=\"{kind}\" axis=\"{:?} {:?} {:?}\" armature=\"{armature:?}\" limited=\"{limited}\"{range}/>",
                    escape(&body.joint_name),
                    a.x,
                    a.y,
                    a.z
                )
                .ok();
            }
        }
        let mu = params.robot_friction * params.robot_friction;
        let conaffinity = if params.self_collisions { 1 } else { 0 };
        for &k in &self.geoms_of[b] {
            let geom = &model.collisions[k];
            let shape = match &geom.shape {
                Shape::Box { size } => format!("type=\"box\" size=\"{:?} {:?} {:?}\"", 0.5 * size.x, 0.5 * size.y, 0.5 * size.z),
                Shape::Cylinder { radius, length } => format!("type=\"cylinder\" size=\"{radius:?} {:?}\"", 0.5 * length),
                Shape::Capsule { radius, length } => format!("type=\"capsule\" size=\"{radius:?} {:?}\"", 0.5 * length),
                Shape::Sphere { radius } => format!("type=\"sphere\" size=\"{radius:?}\""),
                Shape::Mesh { .. } => format!("type=\"mesh\" mesh=\"collision{k}\""),
            };
            writeln!(
                w,
                "{pad}  <geom name=\"collision{k}\" {shape} {} friction=\"{mu:?} 0 0\" contype=\"1\" conaffinity=\"{conaffinity}\"/>",
                placement_attrs(&geom.placement)
            )
            .ok();
        }
        for &child in &self.children[b] {
            self.body(w, child, depth + 1);
        }
        writeln!(w, "{pad}</body>").ok();
    }
}

/// `pos="x y z" quat="w x y z"` of a placement (MuJoCo's quaternions are scalar first).
fn placement_attrs(m: &Se3) -> String {
    let [qx, qy, qz, qw] = rot_to_quat(&m.rot);
    let t = m.trans;
    format!("pos=\"{:?} {:?} {:?}\" quat=\"{qw:?} {qx:?} {qy:?} {qz:?}\"", t.x, t.y, t.z)
}

/// A mesh file name as an existing path: `file://` stripped, `package://NAME/rest`
/// looked up as `DIR/NAME/rest` in `package_dirs`.
pub fn resolve_mesh(filename: &str, package_dirs: &[PathBuf]) -> std::result::Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        return package_dirs
            .iter()
            .map(|d| d.join(rest))
            .find(|p| p.is_file())
            .ok_or_else(|| format!("not found under any package directory {package_dirs:?}"));
    }
    let path = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
    if path.is_file() {
        Ok(path.to_path_buf())
    } else {
        Err("no such file".into())
    }
}

/// XML attribute escaping.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}
