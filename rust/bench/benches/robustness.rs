//! Criterion benchmarks of the robustness criterion VI-C with four planar
//! contacts (two feet, two hands): fresh evaluations (each call on the next of
//! `SCENES` contact placements, so the facets are enumerated every time), by
//! `Robustness::evaluate` and by the reference `cone::facets` plus the minimum.
//! Prints the problem size.

use contactgym_bench::{four_planar_contacts, SCENES};
use contactgym_control::indicators::Robustness;
use contactgym_dynamics::spatial::Se3;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Vector6};

fn bench(c: &mut Criterion) {
    let scenes: Vec<(Vec<Vector6<f64>>, Vector6<f64>)> = (0..SCENES).map(|k| {
        let g = four_planar_contacts(k);
        let psi = g.iter().fold(Vector6::zeros(), |acc, x| acc + x * 10.0);
        (g, psi)
    }).collect();
    let matrices: Vec<DMatrix<f64>> = scenes.iter().map(|(g, _)| DMatrix::from_fn(6, g.len(), |r, c| g[c][r])).collect();
    let counts: Vec<usize> = matrices.iter().map(|g| contactgym_control::cone::facets(g, 1e-9).map_or(0, |f| f.len())).collect();
    println!(
        "robustness: 4 planar contacts, {} generators, {SCENES} placements, {}-{} facets",
        scenes[0].0.len(),
        counts.iter().min().unwrap(),
        counts.iter().max().unwrap()
    );
    let mut rob = Robustness::default();
    let mut k = 0;
    c.bench_function("robustness/fresh four planar contacts", |b| {
        b.iter(|| {
            let (g, psi) = &scenes[k % SCENES];
            k += 1;
            rob.evaluate(g, &Se3::identity(), psi, 1.0)
        })
    });
    let mut k = 0;
    c.bench_function("robustness/reference cone::facets four planar contacts", |b| {
        b.iter(|| {
            let (_, psi) = &scenes[k % SCENES];
            let facets = contactgym_control::cone::facets(&matrices[k % SCENES], 1e-9);
            k += 1;
            facets.map_or(0.0, |f| f.iter().map(|a| a.fixed_rows::<6>(0).dot(psi)).fold(f64::INFINITY, f64::min))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
