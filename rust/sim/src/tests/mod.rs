//! Tests of the simulator against the dynamics crate (an independent truth).

mod contact;
mod physics;
mod robustness;
mod scene;
mod state;

use std::sync::{Arc, OnceLock};

use contactgym_dynamics::Model;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Scene, SimParams, SimWorld};

pub(crate) fn humanoid() -> Arc<Model> {
    static M: OnceLock<Arc<Model>> = OnceLock::new();
    M.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
        Arc::new(Model::from_urdf_file(path, true).expect("humanoid loads"))
    })
    .clone()
}

pub(crate) fn scenes_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/scenes"))
}

/// The humanoid with gravity switched off (the truth for zero-gravity worlds).
pub(crate) fn humanoid_zero_g() -> Arc<Model> {
    let mut m = (*humanoid()).clone();
    m.gravity = nalgebra::Vector3::zeros();
    Arc::new(m)
}

/// Free-floating params: no joint limits, no self-collisions (nothing but the torques acts).
pub(crate) fn free_params(gravity: bool) -> SimParams {
    SimParams {
        joint_limits: false,
        self_collisions: false,
        gravity: if gravity { None } else { Some([0.0; 3]) },
        ..SimParams::default()
    }
}

pub(crate) fn free_world(gravity: bool) -> SimWorld {
    SimWorld::new(humanoid(), &Scene::empty(), free_params(gravity)).unwrap()
}

pub(crate) fn random_v(model: &Model, rng: &mut ChaCha8Rng, scale: f64) -> DVector<f64> {
    DVector::from_fn(model.nv, |_, _| scale * rng.random_range(-1.0..1.0))
}

pub(crate) fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// q for standing on a floor at z = 0 (base 0.815 m above the soles), plus `dz`.
pub(crate) fn standing_q(model: &Model, dz: f64) -> DVector<f64> {
    let mut q = model.neutral();
    q[2] = 0.815 + dz;
    q
}
