//! Shared helpers of the integration tests: model loading, random states,
//! rotation logarithm for finite differences.

#![allow(dead_code)]

use contactgym_dynamics::Model;
use nalgebra::{DVector, Matrix3, Vector3};
use rand::{Rng, SeedableRng};

pub fn humanoid() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    Model::from_urdf_file(path, true).expect("humanoid loads")
}

pub fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed)
}

pub fn random_vector(rng: &mut impl Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-scale..scale))
}

/// Rotation vector of `r` (inverse of the exponential map).
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    // atan2 of the skew and symmetric parts stays accurate for tiny angles,
    // unlike acos of the trace.
    let w = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let s = w.norm();
    let c = (r.trace() - 1.0) * 0.5;
    let theta = s.atan2(c);
    if s < 1e-300 { Vector3::zeros() } else { w * (theta / s) }
}

/// Relative error `|a - b| / max(1, |b|)`.
pub fn rel(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    num / den.max(1.0)
}
