//! The robustness criterion VI-C on contacts that move every tick (each call a
//! fresh facet enumeration) does not allocate once its workspace has grown to
//! the problem's size (DESIGN: no heap allocation inside a control tick). Its
//! own test binary: the counting global allocator of `tests/alloc` counts every
//! thread, so no other test may run beside it.

mod alloc;

use contactgym_control::indicators::Robustness;
use contactgym_control::ContactSpec;
use contactgym_dynamics::spatial::Se3;
use nalgebra::{Matrix3, Vector3, Vector6};

/// Generator wrenches (world axes, world origin) of two feet and two hands on a
/// wall in front, the hands `slide` metres along the wall (y) and up or down (z).
fn four_contacts(foot: &ContactSpec, hand: &ContactSpec, slide: f64, out: &mut Vec<Vector6<f64>>) {
    out.clear();
    let wall = Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]);
    let placements = [
        (foot, Se3::new(Matrix3::identity(), Vector3::new(0.0, 0.1, 0.0))),
        (foot, Se3::new(Matrix3::identity(), Vector3::new(0.05, -0.1, 0.0))),
        (hand, Se3::new(wall, Vector3::new(0.5, 0.3 + slide, 1.1 + 0.5 * slide))),
        (hand, Se3::new(wall, Vector3::new(0.5, -0.3 + slide, 1.0 - slide))),
    ];
    for (spec, pose) in placements {
        for i in 0..spec.vertices.len() {
            for k in 0..spec.generators {
                let w = spec.generator_wrench(&pose.rot, i, k);
                let n = pose.trans.cross(&Vector3::new(w[0], w[1], w[2]));
                out.push(Vector6::new(w[0], w[1], w[2], w[3] + n.x, w[4] + n.y, w[5] + n.z));
            }
        }
    }
}

#[test]
fn fresh_robustness_evaluations_allocate_nothing_once_grown() {
    let mut rob = Robustness::default();
    let foot = ContactSpec::rectangle("foot", 0, Se3::identity(), 0.22, 0.13, 0.8);
    let hand = ContactSpec::rectangle("hand", 0, Se3::identity(), 0.08, 0.06, 0.6);
    let mut gens = Vec::with_capacity(64);
    let psi = Vector6::new(5.0, -3.0, 700.0, 10.0, -20.0, 4.0);
    // Hands sliding 5 mm per tick (beyond the cache's threshold): 50 ticks to
    // grow the workspace, then the same 50 placements again, counted.
    let mut values = Vec::with_capacity(100);
    for pass in 0..2 {
        let before = alloc::allocations();
        for t in 0..50 {
            four_contacts(&foot, &hand, 0.005 * t as f64, &mut gens);
            values.push(rob.evaluate(&gens, &Se3::identity(), &psi, 1.0));
        }
        let n = alloc::allocations() - before;
        if pass == 1 {
            assert_eq!(n, 0, "{n} allocations in 50 fresh evaluations");
        }
    }
    assert_eq!(rob.refreshes(), 100);
    assert_eq!(values[..50], values[50..]);
    assert!(values.iter().all(|r| r.is_finite() && *r > 0.0), "{values:?}");
}
