//! Replays a recorded tick sequence (a directory of corpus files, in name
//! order) warm-started, as the controller does, and prints per tick the
//! active-set changes, the status and the solve time (median over repeats).
//!
//! ```sh
//! cargo run --release -p contactgym-hqp --example replay -- [DIR] [REPEATS]
//! ```

use std::time::Instant;

use contactgym_hqp::corpus::{default_dir, load_dir};
use contactgym_hqp::{ActiveSetSolver, Options};

fn solver_active_set(solver: &ActiveSetSolver) -> Option<contactgym_hqp::ActiveSet> {
    solver.last().map(|s| s.active_set.clone())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = args.get(1).map(Into::into).unwrap_or_else(|| default_dir().join("sequences").join("push_forward"));
    let repeats: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(5);
    let seq = load_dir(&dir).expect("sequence loads");
    println!("{}: {} ticks, {}", dir.display(), seq.len(), seq[0].size());
    let mut times = vec![Vec::new(); seq.len()];
    let mut info = vec![(0, String::new()); seq.len()];
    for _ in 0..repeats {
        let mut solver = ActiveSetSolver::new(Options::default());
        for (t, p) in seq.iter().enumerate() {
            let before = solver_active_set(&solver);
            let start = Instant::now();
            let s = solver.solve(&p.hierarchy).unwrap().clone();
            times[t].push(start.elapsed().as_secs_f64() * 1e6);
            let f = solver.factorizations();
            let diff = before.map(|b| b.changes_from(&s.active_set)).unwrap_or(0);
            info[t] = (s.iterations, format!("{:?}, {f} factorizations, {diff} rows differ from the warm start", s.status));
        }
    }
    let mut med = Vec::new();
    for (t, p) in seq.iter().enumerate() {
        times[t].sort_by(f64::total_cmp);
        let m = times[t][times[t].len() / 2];
        if t > 0 {
            med.push(m);
        }
        println!("{:24} {:4} changes {:62} {:9.0} us", p.name, info[t].0, info[t].1, m);
    }
    med.sort_by(f64::total_cmp);
    let mean = med.iter().sum::<f64>() / med.len() as f64;
    println!("warm ticks (first excluded): median {:.0} us, mean {:.0} us, max {:.0} us", med[med.len() / 2], mean, med[med.len() - 1]);
}
