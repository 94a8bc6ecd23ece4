//! Random hierarchies for the property tests.
// Each test binary uses part of these helpers.
#![allow(dead_code)]

use contactgym_hqp::{Hierarchy, Level, Solution};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What to generate.
#[derive(Clone, Copy)]
pub struct Spec {
    pub max_n: usize,
    pub max_levels: usize,
    /// Only equality rows.
    pub equalities_only: bool,
}

/// A standard normal draw (Box-Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.random_range(1e-12..1.0);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// Relative tolerance of the backend comparisons on each level's slack norm, times
/// the problem scale.
pub const TOL: f64 = 1e-6;

/// One level of a native/reference comparison.
pub struct SlackGap {
    pub level: usize,
    pub native: f64,
    pub reference: f64,
    /// `|native - reference| / scale`, with `scale = h.scale() (1 + |x_ref|_inf)`.
    pub rel: f64,
    /// The reference's slack is above `TOL * scale`: the level is infeasible.
    pub infeasible: bool,
}

/// Per level, how the native solution's optimal slack norm compares with the
/// reference cascade's.
pub fn slack_gaps(h: &Hierarchy, native: &Solution, reference: &Solution) -> Vec<SlackGap> {
    let scale = h.scale() * (1.0 + reference.x.amax());
    native
        .slack_norms()
        .into_iter()
        .zip(reference.slack_norms())
        .enumerate()
        .map(|(level, (a, b))| SlackGap { level, native: a, reference: b, rel: (a - b).abs() / scale, infeasible: b > TOL * scale })
        .collect()
}

fn gaussian_matrix(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| gaussian(rng))
}

/// A random hierarchy: dense or rank-deficient `A_k`, rows duplicated within
/// and across levels, equalities and one- or two-sided inequalities, levels
/// feasible around a common point or set around another one (infeasible).
pub fn random_hierarchy(seed: u64, spec: Spec) -> Hierarchy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(2..=spec.max_n);
    let p = rng.random_range(1..=spec.max_levels);
    let x0 = DVector::from_fn(n, |_, _| gaussian(&mut rng));
    let mut levels: Vec<Level> = Vec::new();
    for _ in 0..p {
        let m = rng.random_range(1..=(n / 2 + 3).min(30));
        let mut a = if rng.random_bool(0.3) && m > 1 && n > 1 {
            let r = rng.random_range(1..m.min(n));
            gaussian_matrix(&mut rng, m, r) * gaussian_matrix(&mut rng, r, n)
        } else {
            gaussian_matrix(&mut rng, m, n)
        };
        // Duplicate rows, from this level or one above.
        if rng.random_bool(0.3) {
            for _ in 0..rng.random_range(1..=2) {
                let dst = rng.random_range(0..m);
                if !levels.is_empty() && rng.random_bool(0.5) {
                    let src = &levels[rng.random_range(0..levels.len())];
                    let i = rng.random_range(0..src.rows());
                    a.set_row(dst, &src.a.row(i));
                } else {
                    let i = rng.random_range(0..m);
                    let row = a.row(i).clone_owned();
                    a.set_row(dst, &row);
                }
            }
        }
        let feasible = rng.random_bool(0.6);
        let center = if feasible {
            x0.clone()
        } else {
            DVector::from_fn(n, |_, _| 2.0 * gaussian(&mut rng))
        };
        let v = &a * &center;
        let mut lb = DVector::zeros(m);
        let mut ub = DVector::zeros(m);
        for i in 0..m {
            let kind = if spec.equalities_only { 0 } else { rng.random_range(0..10) };
            let margin = |rng: &mut ChaCha8Rng| {
                if rng.random_bool(0.3) {
                    0.0
                } else {
                    rng.random_range(0.0..1.0)
                }
            };
            let (l, u) = match kind {
                0..=2 => (v[i], v[i]),
                3..=5 => (v[i] - margin(&mut rng), v[i] + margin(&mut rng)),
                6 | 7 => (v[i] - margin(&mut rng), f64::INFINITY),
                _ => (f64::NEG_INFINITY, v[i] + margin(&mut rng)),
            };
            lb[i] = l;
            ub[i] = u;
        }
        levels.push(Level::new(a, lb, ub));
    }
    Hierarchy::new(n, levels).expect("generated hierarchies are valid")
}

pub mod moving;

/// One of the two recorded standing ticks of `tests/data/standing_split/` (see
/// `degenerate_split.rs`), in the corpus format.
pub fn standing_split(name: &str) -> Hierarchy {
    let path = format!("{}/tests/data/standing_split/{name}", env!("CARGO_MANIFEST_DIR"));
    contactgym_hqp::corpus::CorpusProblem::from_json(&std::fs::read_to_string(path).expect("committed test data")).expect("corpus JSON").hierarchy
}
