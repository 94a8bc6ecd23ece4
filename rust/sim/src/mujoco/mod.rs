//! MuJoCo, the second physics backend (cargo feature `mujoco`, on by default), through
//! the `mujoco-rs` bindings linked against MuJoCo 3.17.0.
//!
//! * [`mjcf`]: the MJCF document written from the [`Model`], the [`Scene`] and the
//!   [`SimParams`] (with the parameter table rapier <-> MJCF).
//! * [`MjLayout`]: the model's bodies and joints in the compiled MuJoCo model, by name.
//! * [`state`]: conversions of states, accelerations and generalized forces between
//!   the project's tangent space and MuJoCo's.
//! * [`compile`]: all three, plus the self-collision pairs to drop, in one call.
//! * [`MjWorld`]: the [`crate::Physics`] engine on MuJoCo.

pub mod layout;
pub mod mjcf;
pub mod state;
mod world;

use contactgym_dynamics::Model;
pub use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};

pub use layout::MjLayout;
pub use mjcf::{write_mjcf, ContactSoftness, MjcfOptions};
pub use world::MjWorld;

use crate::error::{Result, SimError};
use crate::params::SimParams;
use crate::scene::Scene;

/// The loaded libmujoco is the version the bindings were written for. Version 0 is the
/// project's stand-in (`rust/mujoco-stub`), which the Python extension loads when the
/// real library is not installed.
pub fn check_library() -> Result<()> {
    let expected = mujoco_rs::mujoco_c::mjVERSION_HEADER;
    // SAFETY: `mj_version` only returns a constant of the loaded library.
    let linked = unsafe { mujoco_rs::mujoco_c::mj_version() } as u32;
    match linked {
        v if v == expected => Ok(()),
        0 => Err(SimError::Model(
            "MuJoCo is not installed: libmujoco.so.3.17.0 was not found. Install it with `pip install mujoco==3.17.0` \
             (the wheel ships it), then rebuild with `make build`; the rapier engine works without it"
                .into(),
        )),
        v => Err(SimError::Model(format!("libmujoco is version {v}, the bindings need {expected} (pip install mujoco==3.17.0)"))),
    }
}

/// Compiles an MJCF document; MuJoCo's message (which names the element) becomes
/// [`SimError::Model`]. A loaded libmujoco of another version than the bindings' is an
/// error too (mujoco-rs would panic on it).
///
/// The first call routes MuJoCo's log (its warnings, e.g. an unstable step) to the `log`
/// crate, so that MuJoCo writes no `MUJOCO_LOG.TXT` into the working directory; the
/// worlds report what matters as [`SimError`]s.
pub fn load(xml: &str) -> Result<MjModel> {
    check_library()?;
    static LOG_HOOK: std::sync::Once = std::sync::Once::new();
    // SAFETY: no MuJoCo model exists before the first `load`, so no other thread uses
    // MuJoCo while the hook is installed; `Once` makes the other callers wait.
    LOG_HOOK.call_once(|| unsafe { mujoco_rs::logging::install_logging_hook() });
    MjModel::from_xml_string(xml).map_err(|e| SimError::Model(format!("MuJoCo rejected the generated MJCF: {e}")))
}

/// A compiled MuJoCo world: the model, the layout, the MJCF it came from and the
/// options it was written with (self-collision exclusions included).
pub struct Compiled {
    pub mj: MjModel,
    pub layout: MjLayout,
    pub mjcf: String,
    pub options: MjcfOptions,
}

/// Writes and compiles `model` on `scene`. With [`SimParams::self_collisions`], the
/// pairs of links whose geoms already overlap with every joint at zero and the base at
/// the origin are excluded, as in the rapier world, on top of `options.exclude`.
pub fn compile(model: &Model, scene: &Scene, params: &SimParams, options: &MjcfOptions) -> Result<Compiled> {
    let mut options = options.clone();
    if params.self_collisions {
        let robot_only = write_mjcf(model, &Scene::empty(), params, &options)?;
        let mj = load(&robot_only)?;
        let layout = MjLayout::new(model, &mj)?;
        options.exclude.extend(overlapping_pairs(&mj, &layout)?);
    }
    compile_exact(model, scene, params, options)
}

/// Writes and compiles `model` on `scene` with `options` as given (no search for
/// overlapping pairs): a new scene for a world [`compile`] already built.
pub fn compile_exact(model: &Model, scene: &Scene, params: &SimParams, options: MjcfOptions) -> Result<Compiled> {
    let mjcf = write_mjcf(model, scene, params, &options)?;
    let mj = load(&mjcf)?;
    let layout = MjLayout::new(model, &mj)?;
    Ok(Compiled { mj, layout, mjcf, options })
}

/// Pairs of model bodies in penetrating contact at MuJoCo's `qpos0` (joints at zero).
fn overlapping_pairs(mj: &MjModel, layout: &MjLayout) -> Result<Vec<(usize, usize)>> {
    let mut data = mj.try_make_data().map_err(|e| SimError::Model(format!("MuJoCo could not allocate its data: {e}")))?;
    data.forward();
    let geom_body = mj.geom_bodyid();
    let mut pairs = Vec::new();
    for c in data.contact() {
        if c.dist > 0.0 {
            // Within the touch margin but apart.
            continue;
        }
        let body = |g: i32| layout.model_body_of(geom_body[g as usize] as usize);
        if let (Some(i), Some(j)) = (body(c.geom1), body(c.geom2)) {
            let pair = (i.min(j), i.max(j));
            if !pairs.contains(&pair) {
                pairs.push(pair);
            }
        }
    }
    Ok(pairs)
}
