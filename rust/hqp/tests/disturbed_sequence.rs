//! Recorded closed-loop ticks (`benches/data/sequences`, written by
//! `cargo run --release -p contactgym-sim --example dump_hierarchies`): the
//! controller's hierarchies of consecutive ticks after a forward push of
//! 100 N x 0.2 s at the chest (control 10 ms, `forces_first`), where the
//! robot tips over its toes, the non-motion level yields and the joint-limit
//! level (52) is infeasible with the rank exhausted; and quiet standing.
//! Replayed in order and warm-started as the controller does, every tick must
//! match the clarabel cascade level by level: the slack norms within the
//! tolerance of the corpus test (`1e-6` of the scale), the same `x`-norm
//! minimality, and the reported slacks those of the returned `x`.

use contactgym_hqp::corpus::{default_dir, load_dir};
use contactgym_hqp::{cascade, ActiveSetSolver, Options, Status};

fn replay(name: &str) -> usize {
    let seq = load_dir(&default_dir().join("sequences").join(name)).expect("committed sequence");
    assert!(seq.len() >= 4, "{name}: {} ticks", seq.len());
    let mut solver = ActiveSetSolver::new(Options::default());
    let mut changes = 0;
    for p in &seq {
        let h = &p.hierarchy;
        let native = solver.solve(h).unwrap().clone();
        let reference = cascade::solve(h, &Options::default()).unwrap();
        assert_eq!(native.status, Status::Optimal, "{}", p.name);
        assert_eq!(reference.status, Status::Optimal, "{}: cascade", p.name);
        changes += native.iterations;
        let scale = h.scale() * (1.0 + reference.x.amax());
        for (k, (w, v)) in native.slacks.iter().zip(h.slacks(&native.x)).enumerate() {
            assert!((w - &v).amax() <= 1e-12 * h.scale(), "{} level {k}: reported slack differs from the slack at x", p.name);
        }
        let mut worst = 0.0f64;
        for (k, (a, b)) in native.slack_norms().iter().zip(reference.slack_norms()).enumerate() {
            let gap = (a - b).abs() / scale;
            assert!(gap <= 1e-6, "{} level {k}: native {a:.9e} cascade {b:.9e} (gap/scale {gap:.1e})", p.name);
            worst = worst.max(gap);
        }
        let dx = (&native.x - &reference.x).amax() / (1.0 + reference.x.amax());
        println!(
            "{}: {} changes, slacks {:?}, worst gap/scale {worst:.1e}, |x - x_cascade|/(1 + |x|) {dx:.1e}",
            p.name,
            native.iterations,
            native.slack_norms().iter().map(|s| format!("{s:.2e}")).collect::<Vec<_>>()
        );
        // The least-norm level: x no longer than the cascade's.
        assert!(native.x.norm() <= reference.x.norm() * (1.0 + 1e-6) + 1e-6 * scale, "{}: |x| {} > cascade {}", p.name, native.x.norm(), reference.x.norm());
    }
    changes
}

#[test]
fn push_forward_sequence_matches_cascade_tick_by_tick() {
    let changes = replay("push_forward");
    println!("push_forward: {changes} active-set changes in all");
}

#[test]
fn standing_sequence_matches_cascade_and_stays_warm() {
    let changes = replay("standing");
    println!("standing: {changes} active-set changes in all");
    // The controller made none on these ticks; a replay of the exact
    // problems must not walk either.
    assert!(changes <= 4, "standing: {changes} active-set changes");
}
