//! Writes the benchmark corpus, `benches/data/*.json`, with
//! [`contactgym_hqp::corpus::generate`]:
//!
//! ```text
//! cargo run -p contactgym-hqp --example generate_corpus
//! ```

use contactgym_hqp::corpus::{default_dir, generate, ControllerShape};

fn main() -> std::io::Result<()> {
    let dir = default_dir();
    std::fs::create_dir_all(&dir)?;
    let problems = [
        // Double support, standing: 4 levels.
        ("stand_2f_30j", 1, ControllerShape { feet: 2, hands: 0, joints: 30, acc_limited: 30, posture: 10, gaze: false }),
        // Double support and one hand on a wall, with gaze: 6 levels.
        ("wall_2f1h_30j", 2, ControllerShape { feet: 2, hands: 1, joints: 30, acc_limited: 24, posture: 10, gaze: true }),
        // Feet and both hands on an armchair, a larger robot: 5 levels.
        ("armchair_2f2h_40j", 3, ControllerShape { feet: 2, hands: 2, joints: 40, acc_limited: 12, posture: 10, gaze: false }),
    ];
    for (name, seed, shape) in problems {
        let p = generate(name, seed, shape);
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, p.to_json())?;
        println!("{}: {}", path.display(), p.size());
    }
    Ok(())
}
