//! The native solver keeps a level untransformed when its sparsity alone shows
//! that it adds no direction: its rows are supported on the first `e` columns
//! and `e` independent rows above are too (the controller's final damping,
//! once the tasks fix every acceleration). The native active search and the
//! clarabel cascade agree on such hierarchies, with the untransformed levels in
//! the middle of the hierarchy as well as at its end, feasible or not.

mod common;

use common::{gaussian, slack_gaps, TOL};
use contactgym_hqp::{cascade, ActiveSetSolver, Hierarchy, Level, Options, Status};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `m` random rows supported on columns `0..e` of `n`, with random bounds
/// around `A x0` (equalities, two- and one-sided inequalities), or around
/// another point when `feasible` is false.
fn level(rng: &mut ChaCha8Rng, m: usize, e: usize, n: usize, x0: &DVector<f64>, feasible: bool, equalities: bool) -> Level {
    let a = DMatrix::from_fn(m, n, |_, c| if c < e { gaussian(rng) } else { 0.0 });
    let center = if feasible { x0.clone() } else { DVector::from_fn(n, |_, _| 2.0 * gaussian(rng)) };
    let v = &a * center;
    let (mut lb, mut ub) = (v.clone(), v.clone());
    if !equalities {
        for i in 0..m {
            let margin = if rng.random_bool(0.3) { 0.0 } else { rng.random_range(0.0..1.0) };
            match rng.random_range(0..4) {
                0 => {}
                1 => (lb[i], ub[i]) = (v[i] - margin, v[i] + margin),
                2 => ub[i] = f64::INFINITY,
                _ => (lb[i], ub[i]) = (f64::NEG_INFINITY, v[i] + margin),
            }
        }
    }
    Level::new(a, lb, ub)
}

/// Dense level, `e` independent rows on `0..e`, a level on `0..e` (no new
/// direction), a dense level, a last level on `0..e`.
fn sparse_hierarchy(seed: u64) -> Hierarchy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(4..=40);
    let e = rng.random_range(1..n);
    let x0 = DVector::from_fn(n, |_, _| gaussian(&mut rng));
    let m0 = rng.random_range(1..=(n - e));
    let mut levels = vec![level(&mut rng, m0, n, n, &x0, true, false), level(&mut rng, e, e, n, &x0, true, true)];
    for (rows, support) in [(e + 3, e), (n, n), (e + 3, e)] {
        let (m, feasible, equalities) = (rng.random_range(1..=rows), rng.random_bool(0.6), rng.random_bool(0.3));
        levels.push(level(&mut rng, m, support, n, &x0, feasible, equalities));
    }
    Hierarchy::new(n, levels).expect("generated hierarchies are valid")
}

#[test]
fn backends_agree_when_levels_add_no_direction_by_sparsity() {
    let mut solver = ActiveSetSolver::new(Options::default());
    let mut failures = Vec::new();
    let mut worst: f64 = 0.0;
    let mut infeasible = 0;
    for seed in 0..300 {
        let h = sparse_hierarchy(seed);
        solver.reset();
        let native = solver.solve(&h).expect("valid").clone();
        let reference = cascade::solve(&h, &Options::default()).expect("valid");
        if native.status != Status::Optimal || reference.status != Status::Optimal {
            failures.push(format!("seed {seed}: native {:?}, clarabel {:?}", native.status, reference.status));
            continue;
        }
        for g in slack_gaps(&h, &native, &reference) {
            if g.infeasible {
                infeasible += 1;
            }
            if g.rel > TOL {
                failures.push(format!("seed {seed} (n {}, level {}): native {:.9e} clarabel {:.9e}", h.n, g.level, g.native, g.reference));
            }
            worst = worst.max(g.rel);
        }
    }
    println!("300 hierarchies, {infeasible} infeasible levels, worst relative slack-norm gap {worst:.2e}");
    assert!(infeasible > 50, "the generator should make infeasible levels, got {infeasible}");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}
