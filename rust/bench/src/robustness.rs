//! The robustness criterion VI-C with four planar contacts (two feet on the
//! ground, two hands on walls or tables): fresh evaluations, each on contacts
//! that moved since the last one, so that the facets of the contact wrench cone
//! are enumerated every time; and the same with the reference facets of
//! `contactgym_control::cone::facets`, for the before/after ratio of one run.

use contactgym_control::indicators::Robustness;
use contactgym_control::ContactSpec;
use contactgym_dynamics::spatial::Se3;
use contactgym_dynamics::timing;
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3, Vector6};

use crate::{check_seconds, Record, Result, MIN_ITERS};

/// Number of contact placements the benchmarks cycle through.
pub const SCENES: usize = 64;

/// A uniform number in `[lo, hi)` from a counter (splitmix64), so the scenes
/// are the same on every machine without a random-number crate.
fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Generator wrenches (world axes, world origin) of a contact at `pose`.
fn push_generators(spec: &ContactSpec, pose: &Se3, out: &mut Vec<Vector6<f64>>) {
    for i in 0..spec.vertices.len() {
        for k in 0..spec.generators {
            let w = spec.generator_wrench(&pose.rot, i, k);
            let f = Vector3::new(w[0], w[1], w[2]);
            let n = pose.trans.cross(&f);
            out.push(Vector6::new(w[0], w[1], w[2], w[3] + n.x, w[4] + n.y, w[5] + n.z));
        }
    }
}

/// Placement `k` of the four contacts: the feet (0.22 x 0.13 m) on z = 0 near
/// the origin, the hands (0.08 x 0.06 m) at 0.6-1.3 m on a wall in front
/// (normal -x) or on a table (normal up), tilted and turned, friction
/// coefficients in [0.3, 1). 64 generators.
pub fn four_planar_contacts(k: usize) -> Vec<Vector6<f64>> {
    let mut s = k as u64;
    let mut gens = Vec::with_capacity(64);
    for side in [1.0, -1.0] {
        let foot = ContactSpec::rectangle("foot", 0, Se3::identity(), 0.22, 0.13, uniform(&mut s, 0.3, 1.0));
        let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), uniform(&mut s, -0.4, 0.4));
        let p = Vector3::new(uniform(&mut s, -0.15, 0.15), side * uniform(&mut s, 0.05, 0.2), 0.0);
        push_generators(&foot, &Se3::new(*yaw.matrix(), p), &mut gens);
    }
    for side in [1.0, -1.0] {
        let hand = ContactSpec::rectangle("hand", 0, Se3::identity(), 0.08, 0.06, uniform(&mut s, 0.3, 1.0));
        let surface = if uniform(&mut s, 0.0, 1.0) < 0.5 { Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]) } else { Matrix3::identity() };
        let tilt = Rotation3::from_euler_angles(uniform(&mut s, -0.3, 0.3), uniform(&mut s, -0.3, 0.3), uniform(&mut s, -1.0, 1.0));
        let p = Vector3::new(uniform(&mut s, 0.2, 0.6), side * uniform(&mut s, 0.1, 0.5), uniform(&mut s, 0.6, 1.3));
        push_generators(&hand, &Se3::new(surface * tilt.matrix(), p), &mut gens);
    }
    gens
}

/// A base wrench inside the cone: the sum of the generators, 10 N each.
fn inside_wrench(gens: &[Vector6<f64>]) -> Vector6<f64> {
    gens.iter().fold(Vector6::zeros(), |acc, g| acc + g * 10.0)
}

/// `control.robustness`: [`Robustness::evaluate`] on the [`SCENES`] placements
/// in turn (every call enumerates the facets), base at the identity, L = 1 m;
/// `control.robustness.reference`: the same criterion from
/// `contactgym_control::cone::facets` and the minimum over its facets. `size`
/// holds `contacts`, `generators`, `scenes` and the facet counts' `facets_min`
/// and `facets_max`.
pub fn robustness(seconds: f64) -> Result<Vec<Record>> {
    let seconds = check_seconds(seconds)?;
    let scenes: Vec<(Vec<Vector6<f64>>, Vector6<f64>)> = (0..SCENES).map(|k| {
        let g = four_planar_contacts(k);
        let psi = inside_wrench(&g);
        (g, psi)
    }).collect();
    let matrices: Vec<DMatrix<f64>> = scenes.iter().map(|(g, _)| DMatrix::from_fn(6, g.len(), |r, c| g[c][r])).collect();
    let counts: Vec<usize> = matrices.iter().map(|g| contactgym_control::cone::facets(g, 1e-9).map_or(0, |f| f.len())).collect();
    let size = vec![
        ("contacts", 4),
        ("generators", 64),
        ("scenes", SCENES),
        ("facets_min", counts.iter().copied().min().unwrap_or(0)),
        ("facets_max", counts.iter().copied().max().unwrap_or(0)),
    ];
    let mut rob = Robustness::default();
    let mut k = 0;
    let fast = timing::time(MIN_ITERS, seconds, || {
        let (g, psi) = &scenes[k % SCENES];
        std::hint::black_box(rob.evaluate(g, &Se3::identity(), psi, 1.0));
        k += 1;
    });
    let mut k = 0;
    let reference = timing::time(MIN_ITERS, seconds, || {
        let psi = &scenes[k % SCENES].1;
        let facets = contactgym_control::cone::facets(&matrices[k % SCENES], 1e-9);
        let r = facets.map_or(0.0, |f| f.iter().map(|a| a.fixed_rows::<6>(0).dot(psi)).fold(f64::INFINITY, f64::min));
        std::hint::black_box(r);
        k += 1;
    });
    let model = "four planar contacts (two feet, two hands), fresh evaluations".to_string();
    Ok(vec![
        Record { name: "control.robustness".into(), model: model.clone(), size: size.clone(), timing: fast },
        Record { name: "control.robustness.reference".into(), model, size, timing: reference },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_name_the_size_and_time_positive() {
        let recs = robustness(0.01).unwrap();
        let names: Vec<&str> = recs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["control.robustness", "control.robustness.reference"]);
        for r in &recs {
            assert!(r.timing.n >= MIN_ITERS && r.timing.median_us > 0.0, "{}: {:?}", r.name, r.timing);
            let size = |k: &str| r.size.iter().find(|(n, _)| *n == k).map(|(_, v)| *v).unwrap();
            assert_eq!((size("contacts"), size("generators"), size("scenes")), (4, 64, SCENES));
            assert!(size("facets_min") >= 100 && size("facets_max") >= size("facets_min"));
        }
        assert!(matches!(robustness(0.0), Err(crate::BenchError::Input(_))));
    }
}
