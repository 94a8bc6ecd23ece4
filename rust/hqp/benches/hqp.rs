//! Criterion benchmarks on the controller-shaped corpus of `benches/data`
//! (see `contactgym_hqp::corpus`): native active search cold and warm (ticks
//! of the drifting sequence), and the clarabel cascade. Each prints its size.

use criterion::{criterion_group, criterion_main, Criterion};
use contactgym_hqp::corpus::{default_dir, load_dir};
use contactgym_hqp::{cascade, ActiveSetSolver, Options};
use std::hint::black_box;

fn corpus(c: &mut Criterion) {
    let problems = load_dir(&default_dir()).expect("the committed corpus loads");
    for mut p in problems {
        let size = p.size();
        println!("hqp/{}: {size}", p.name);
        let mut group = c.benchmark_group(format!("hqp/{}", p.name));
        let mut solver = ActiveSetSolver::new(Options::default());
        p.set_tick(0);
        group.bench_function("active_set_cold", |b| {
            b.iter(|| {
                solver.reset();
                black_box(solver.solve(black_box(&p.hierarchy)).unwrap().iterations)
            })
        });
        let mut tick = 0;
        let mut changes = 0;
        group.bench_function("active_set_warm", |b| {
            b.iter(|| {
                tick += 1;
                p.set_tick(tick);
                let s = solver.solve(black_box(&p.hierarchy)).unwrap();
                changes += s.iterations;
                black_box(s.x[0])
            })
        });
        println!(
            "hqp/{}: warm solves averaged {:.3} active-set changes over {tick} ticks",
            p.name,
            changes as f64 / tick.max(1) as f64
        );
        p.set_tick(0);
        group.sample_size(10);
        group.bench_function("clarabel", |b| {
            b.iter(|| black_box(cascade::solve(black_box(&p.hierarchy), &Options::default()).unwrap().x[0]))
        });
        group.finish();
    }
}

criterion_group!(benches, corpus);
criterion_main!(benches);
