//! Criterion benchmarks on the controller-shaped corpus of `benches/data`
//! (see `contactgym_hqp::corpus`): native active search cold and warm (ticks
//! of the drifting sequence), and the clarabel cascade. Each prints its size.
//!
//! `sequences`: the recorded closed-loop ticks of `benches/data/sequences/*`
//! (`dump_hierarchies` example of `contactgym-sim`: a forward push of 100 N x
//! 0.2 s at control 10 ms, and quiet standing), replayed in order, each tick
//! warm-started from the previous one as in the controller. One criterion
//! iteration is one whole sequence (the first, cold, tick excluded from the
//! per-tick figures printed after it: median, mean and p99 of the solve time
//! over all replays).
//!
//! `hard`: the hard ticks of `benches/data/hard/*` (`dump_hierarchies hard`:
//! the ticks right after a push, each hand's touch of the wall and a release,
//! WallReach recipe), with the factorization updates and without them
//! (`.refactorize`, every active-set change refactorizes), in one run: a
//! criterion iteration is one warm replay of a window (lead-in included) or
//! the cold solves of its hard ticks; then the per-tick cold and warm figures
//! of [`corpus::bench_hard`] over all windows and their ratio are printed.

use criterion::{criterion_group, criterion_main, Criterion};
use contactgym_hqp::corpus::{self, default_dir, load_dir, load_hard};
use contactgym_hqp::{cascade, ActiveSetSolver, Options};
use std::hint::black_box;
use std::time::Instant;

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

fn sequences(c: &mut Criterion) {
    let root = default_dir().join("sequences");
    let mut dirs: Vec<_> = std::fs::read_dir(&root).expect("recorded sequences").filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_dir()).collect();
    dirs.sort();
    for dir in dirs {
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let seq = load_dir(&dir).expect("sequence loads");
        println!("hqp.sequence/{name}: {} ticks, {}", seq.len(), seq[0].size());
        let mut group = c.benchmark_group(format!("hqp.sequence/{name}"));
        group.sample_size(10);
        let mut per_tick: Vec<f64> = Vec::new();
        let (mut changes, mut factorizations, mut ticks) = (0, 0, 0);
        group.bench_function("warm_replay", |b| {
            b.iter(|| {
                let mut solver = ActiveSetSolver::new(Options::default());
                for (t, p) in seq.iter().enumerate() {
                    let start = Instant::now();
                    let s = solver.solve(black_box(&p.hierarchy)).unwrap();
                    let us = start.elapsed().as_secs_f64() * 1e6;
                    if t > 0 {
                        per_tick.push(us);
                        changes += s.iterations;
                        factorizations += solver.factorizations();
                        ticks += 1;
                    }
                }
            })
        });
        group.finish();
        per_tick.sort_by(f64::total_cmp);
        let n = per_tick.len().max(1);
        let pick = |q: f64| per_tick.get(((n as f64 * q) as usize).min(n - 1)).copied().unwrap_or(0.0);
        println!(
            "hqp.sequence/{name}: per warm tick median {:.0} us, mean {:.0} us, p99 {:.0} us over {} ticks; {:.1} active-set changes, {:.1} factorizations per tick",
            pick(0.5),
            per_tick.iter().sum::<f64>() / n as f64,
            pick(0.99),
            per_tick.len(),
            changes as f64 / ticks.max(1) as f64,
            factorizations as f64 / ticks.max(1) as f64
        );
    }
}

fn hard(c: &mut Criterion) {
    let windows = load_hard(&default_dir().join("hard")).expect("the recorded hard ticks load");
    for (name, ticks) in &windows {
        println!("hqp.hard/{name}: {} ticks after the lead-in, {}", ticks.len() - 1, ticks[1].size());
        let mut group = c.benchmark_group(format!("hqp.hard/{name}"));
        group.sample_size(10);
        for updates in [false, true] {
            let options = Options { factorization_updates: updates, ..Options::default() };
            let suffix = if updates { "" } else { ".refactorize" };
            let mut solver = ActiveSetSolver::new(options.clone());
            group.bench_function(format!("warm_replay{suffix}"), |b| {
                b.iter(|| {
                    solver.reset();
                    for p in ticks {
                        black_box(solver.solve(black_box(&p.hierarchy)).unwrap().iterations);
                    }
                })
            });
            group.bench_function(format!("cold{suffix}"), |b| {
                b.iter(|| {
                    for p in &ticks[1..] {
                        solver.reset();
                        black_box(solver.solve(black_box(&p.hierarchy)).unwrap().iterations);
                    }
                })
            });
        }
        group.finish();
    }
    for updates in [false, true] {
        let timings = corpus::bench_hard(&windows, 20, updates).expect("the hard ticks solve");
        let all: Vec<_> = timings.iter().filter(|t| t.model == "hard").collect();
        let (cold, warm) = (all[0], all[1]);
        println!(
            "{} / {}: per hard tick cold mean {:.0} us (median {:.0}, p99 {:.0}), warm mean {:.0} us (median {:.0}, p99 {:.0}) over {} solves; cold / warm {:.1} (means)",
            cold.name,
            warm.name,
            cold.mean_us,
            cold.median_us,
            cold.p99_us,
            warm.mean_us,
            warm.median_us,
            warm.p99_us,
            cold.n,
            cold.mean_us / warm.mean_us
        );
    }
}

criterion_group!(benches, corpus, sequences, hard);
criterion_main!(benches);
