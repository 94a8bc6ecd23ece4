//! The eq. (37) tick (the paper coordinates of Bouyarmane & Kheddar, quaternion
//! chart, as `Episode` runs it with `Formulation::Gauss`) does not allocate once
//! the stack's shape is set up (DESIGN: no heap allocation inside a control
//! tick), with and without the tangent comparison. Its own test binary: the
//! counting global allocator of `tests/alloc` counts every thread, so no other
//! test may run beside it.

mod alloc;

use std::sync::Arc;

use contactgym_control::gauss_formulation::GaussFormulation;
use contactgym_control::stacks::stack_a;
use contactgym_control::{ControlStatus, RobotProfile};
use contactgym_dynamics::gauss::Chart;
use contactgym_dynamics::Model;
use nalgebra::DVector;

#[test]
fn steady_ticks_of_the_gauss_formulation_allocate_nothing() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    let model = Arc::new(Model::from_urdf_file(path, true).unwrap());
    let profile = RobotProfile::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.profile.toml")).expect("profile loads");
    let q = profile.standing_configuration(&model).unwrap();
    let v = DVector::zeros(model.nv);
    let mut ctrl = stack_a(&model, &profile, &q).unwrap();
    let mut paper = GaussFormulation::new(model.clone(), Chart::Quaternion, ctrl.params.hqp.clone()).unwrap();
    let (mut tau, mut qdd) = (DVector::zeros(model.njoints()), DVector::zeros(model.nv));
    // Warm-up: shapes, workspaces, cone facets.
    for _ in 0..5 {
        paper.tick(&mut ctrl, q.as_slice(), v.as_slice(), Some((&mut tau, &mut qdd))).unwrap();
    }
    let before = alloc::allocations();
    for i in 0..100 {
        let tangent = if i % 2 == 0 { Some((&mut tau, &mut qdd)) } else { None };
        paper.tick(&mut ctrl, q.as_slice(), v.as_slice(), tangent).unwrap();
    }
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 100 eq. (37) ticks");
    assert_eq!(ctrl.output().status, Some(ControlStatus::Ok));
}
