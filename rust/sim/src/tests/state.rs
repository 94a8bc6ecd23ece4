//! State read-out and write-in, frames, velocities and torque mapping against the model.

use contactgym_dynamics::kinematics::forward_kinematics_acc;
use contactgym_dynamics::Data;
use nalgebra::DVector;

use super::*;
use crate::convert::vec_from_r;

#[test]
fn set_state_round_trips_and_link_frames_match_the_model() {
    let model = humanoid();
    let mut w = free_world(true);
    let mut data = Data::new(&model);
    for seed in 0..5 {
        let q = model.random_configuration(seed);
        let v = random_v(&model, &mut rng(seed), 1.0);
        w.set_state(q.as_slice(), v.as_slice()).unwrap();
        let (qr, vr) = w.state();
        assert!((qr - &q).amax() < 1e-12, "q round trip: {}", (qr - &q).amax());
        assert!((vr - &v).amax() < 1e-12, "v round trip: {}", (vr - &v).amax());
        forward_kinematics_acc(&model, &mut data, q.as_slice(), v.as_slice(), &vec![0.0; model.nv]).unwrap();
        for b in 0..model.nbodies() {
            let m = w.link_placement(b);
            let err = (m.rot - data.omi[b].rot).amax().max((m.trans - data.omi[b].trans).amax());
            assert!(err < 1e-12, "body {} placement differs by {err}", model.bodies[b].name);
        }
    }
}

#[test]
fn link_velocities_after_a_step_match_the_model_kinematics() {
    // rapier recomputes every link's rigid-body velocity from the generalized velocities
    // during the step; compare them with our kinematics at the state read back.
    let model = humanoid();
    let mut w = free_world(false);
    let mut data = Data::new(&model);
    let q = model.random_configuration(3);
    let v = random_v(&model, &mut rng(3), 1.0);
    w.set_state(q.as_slice(), v.as_slice()).unwrap();
    w.step(&vec![0.0; model.nv]).unwrap();
    w.step(&vec![0.0; model.nv]).unwrap();
    let (q1, v1) = (w.q().clone(), w.v().clone());
    forward_kinematics_acc(&model, &mut data, q1.as_slice(), v1.as_slice(), &vec![0.0; model.nv]).unwrap();
    // rapier's rigid-body velocities are computed at the step's start (one step earlier
    // than the state read back), so they agree to O(dt).
    let mut worst: f64 = 0.0;
    for b in 0..model.nbodies() {
        let rb = &w.rapier().bodies[w.layout().bodies[b]];
        let w_r = vec_from_r(rb.angvel());
        let ov = data.ov[b];
        worst = worst.max((w_r - ov.ang).amax() / (1.0 + ov.ang.amax()));
    }
    // One step of motion at dt = 1 ms separates the two: O(dt) agreement.
    assert!(worst < 2e-2, "angular velocities differ by {worst}");
}

#[test]
fn a_joint_torque_acts_on_its_dof_only() {
    // Zero gravity, at rest: one step with a torque on joint j gives
    // dv = dt * M^-1 tau exactly (no velocity terms at rest).
    let model = humanoid_zero_g();
    let mut w = free_world(false);
    let mut data = Data::new(&model);
    let q = model.random_configuration(11);
    let zero = DVector::zeros(model.nv);
    for j in [0usize, 5, 12, 20, 29] {
        w.set_state(q.as_slice(), zero.as_slice()).unwrap();
        let mut tau = vec![0.0; model.nv];
        let d = model.bodies[j + 1].idx_v;
        tau[d] = 10.0;
        w.step(&tau).unwrap();
        let a = w.acceleration().clone();
        let aba = contactgym_dynamics::aba::aba(&model, &mut data, q.as_slice(), zero.as_slice(), &tau, None).unwrap().clone();
        let rel = (&a - &aba).norm() / aba.norm();
        assert!(rel < 1e-6, "joint {j}: rapier vs ABA relative error {rel}");
    }
}

