//! Checks of the tangent-space algorithms against finite differences and
//! against each other (Pinocchio is the third truth, in the Python tests).

mod common;

use common::{humanoid, log3, random_vector, rel, rng};
use contactgym_dynamics::kinematics::{forward_kinematics, frame_placement, integrate, kinetic_energy};
use contactgym_dynamics::{aba, com, crba, jacobian, rnea, Data, Reference};
use nalgebra::{DMatrix, DVector};

const EPS: f64 = 1e-6;
/// Central differences at EPS = 1e-6 have O(1e-12) truncation error; round-off
/// dominates around 1e-10. The acceptance bound is 1e-6 relative.
const FD_TOL: f64 = 1e-6;

#[test]
fn frame_jacobians_match_finite_differences_in_all_references() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(7);
    for trial in 0..5 {
        let q = model.random_configuration(trial);
        let dq = random_vector(&mut r, model.nv, 1.0);
        let qp = integrate(&model, q.as_slice(), (&dq * EPS).as_slice()).unwrap();
        let qm = integrate(&model, q.as_slice(), (&dq * -EPS).as_slice()).unwrap();
        for f in 0..model.frames.len() {
            forward_kinematics(&model, &mut data, qp.as_slice()).unwrap();
            let mp = frame_placement(&model, &data, f);
            forward_kinematics(&model, &mut data, qm.as_slice()).unwrap();
            let mm = frame_placement(&model, &data, f);
            forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
            let m0 = frame_placement(&model, &data, f);
            let pdot = (mp.trans - mm.trans) / (2.0 * EPS);
            let w = log3(&(mp.rot * mm.rot.transpose())) / (2.0 * EPS);
            let expected = [
                (Reference::WorldAligned, pdot, w),
                (Reference::Local, m0.rot.transpose() * pdot, m0.rot.transpose() * w),
                (Reference::World, pdot - w.cross(&m0.trans), w),
            ];
            for (reference, lin, ang) in expected {
                let j = jacobian::frame_jacobian(&model, &mut data, q.as_slice(), f, reference).unwrap();
                let jv = j * &dq;
                let fd: Vec<f64> = lin.iter().chain(ang.iter()).copied().collect();
                let e = rel(jv.as_slice(), &fd);
                assert!(e < FD_TOL, "frame {} {:?}: rel error {e}\n{jv}\n{fd:?}", model.frames[f].name, reference);
            }
        }
    }
}

#[test]
fn jdot_v_matches_the_derivative_of_j_v_along_the_motion() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(11);
    for trial in 0..5 {
        let q = model.random_configuration(100 + trial);
        let v = random_vector(&mut r, model.nv, 1.0);
        let qp = integrate(&model, q.as_slice(), (&v * EPS).as_slice()).unwrap();
        let qm = integrate(&model, q.as_slice(), (&v * -EPS).as_slice()).unwrap();
        for name in ["l_sole", "r_gripper_pad", "head_camera", "chest"] {
            let f = model.frame_id(name).unwrap();
            for reference in [Reference::WorldAligned, Reference::Local, Reference::World] {
                let jp = jacobian::frame_jacobian(&model, &mut data, qp.as_slice(), f, reference).unwrap() * &v;
                let jm = jacobian::frame_jacobian(&model, &mut data, qm.as_slice(), f, reference).unwrap() * &v;
                let fd = (jp - jm) / (2.0 * EPS);
                let drift = jacobian::frame_jdot_v(&model, &mut data, q.as_slice(), v.as_slice(), f, reference).unwrap();
                let e = rel(drift.to_vector6().as_slice(), fd.as_slice());
                assert!(e < FD_TOL, "{name} {reference:?}: Jdot v rel error {e}");
            }
        }
    }
}

#[test]
fn com_jacobian_matches_finite_differences() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(3);
    for trial in 0..5 {
        let q = model.random_configuration(200 + trial);
        let dq = random_vector(&mut r, model.nv, 1.0);
        let qp = integrate(&model, q.as_slice(), (&dq * EPS).as_slice()).unwrap();
        let qm = integrate(&model, q.as_slice(), (&dq * -EPS).as_slice()).unwrap();
        let cp = com::com(&model, &mut data, qp.as_slice()).unwrap();
        let cm = com::com(&model, &mut data, qm.as_slice()).unwrap();
        let fd = (cp - cm) / (2.0 * EPS);
        let jc = com::com_jacobian(&model, &mut data, q.as_slice()).unwrap() * &dq;
        assert!(rel(jc.as_slice(), fd.as_slice()) < FD_TOL);
    }
}

#[test]
fn rnea_crba_aba_and_energy_are_mutually_consistent() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(5);
    for trial in 0..10 {
        let q = model.random_configuration(300 + trial);
        let v = random_vector(&mut r, model.nv, 2.0);
        let a = random_vector(&mut r, model.nv, 5.0);
        let tau = rnea::rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
        let h = rnea::nle(&model, &mut data, q.as_slice(), v.as_slice()).unwrap().clone();
        let m = crba::crba(&model, &mut data, q.as_slice()).unwrap().clone();
        assert!((&m - m.transpose()).norm() < 1e-12 * m.norm());
        assert!(m.clone().cholesky().is_some(), "M must be positive definite");
        assert!(rel((&m * &a + &h).as_slice(), tau.as_slice()) < 1e-11);
        let back = aba::aba(&model, &mut data, q.as_slice(), v.as_slice(), tau.as_slice(), None).unwrap();
        assert!(rel(back.as_slice(), a.as_slice()) < 1e-9, "ABA(RNEA(a)) != a");
        let ke = kinetic_energy(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        assert!((ke - 0.5 * v.dot(&(&m * &v))).abs() < 1e-11 * ke.max(1.0));
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(9);
    let mass = model.mass();
    for trial in 0..5 {
        let q = model.random_configuration(400 + trial);
        let dq = random_vector(&mut r, model.nv, 1.0);
        let potential = |data: &mut Data, q: &DVector<f64>| -mass * model.gravity.dot(&com::com(&model, data, q.as_slice()).unwrap());
        let qp = integrate(&model, q.as_slice(), (&dq * EPS).as_slice()).unwrap();
        let qm = integrate(&model, q.as_slice(), (&dq * -EPS).as_slice()).unwrap();
        let fd = (potential(&mut data, &qp) - potential(&mut data, &qm)) / (2.0 * EPS);
        let g = rnea::gravity(&model, &mut data, q.as_slice()).unwrap();
        assert!((g.dot(&dq) - fd).abs() < FD_TOL * fd.abs().max(1.0));
    }
}

#[test]
fn centroidal_momentum_matrix_gives_the_momentum_about_the_com() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(13);
    let q = model.random_configuration(500);
    let v = random_vector(&mut r, model.nv, 1.0);
    com::com_jacobian_and_centroidal(&model, &mut data, q.as_slice()).unwrap();
    let hg = &data.ag * &v;
    let c = data.com;
    // Independent sum over bodies of m_i v_ci and I_ci w_i + (c_i - c) x m_i v_ci.
    kinetic_energy(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let (mut lin, mut ang) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
    for i in 0..model.nbodies() {
        let inertia = data.oinertia[i];
        let ci = inertia.com();
        let vci = data.ov[i].point_velocity(&ci);
        lin += vci * inertia.mass;
        ang += inertia.i_com() * data.ov[i].ang + (ci - c).cross(&(vci * inertia.mass));
    }
    let expected: Vec<f64> = lin.iter().chain(ang.iter()).copied().collect();
    assert!(rel(hg.as_slice(), &expected) < 1e-12);
}

#[test]
fn fixed_base_model_has_no_base_dofs() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    let model = contactgym_dynamics::Model::from_urdf_file(path, false).unwrap();
    assert_eq!(model.nq, 30);
    assert_eq!(model.nv, 30);
    let mut data = Data::new(&model);
    let q = model.random_configuration(1);
    let v = DVector::from_element(30, 0.3);
    let a = DVector::from_element(30, -0.2);
    let tau = rnea::rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
    let back = aba::aba(&model, &mut data, q.as_slice(), v.as_slice(), tau.as_slice(), None).unwrap();
    assert!(rel(back.as_slice(), a.as_slice()) < 1e-9);
    let m: DMatrix<f64> = crba::crba(&model, &mut data, q.as_slice()).unwrap().clone();
    assert_eq!(m.nrows(), 30);
}

#[test]
fn com_drift_matches_the_derivative_of_the_com_velocity() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut r = rng(17);
    for trial in 0..5 {
        let q = model.random_configuration(600 + trial);
        let v = random_vector(&mut r, model.nv, 1.0);
        let qp = integrate(&model, q.as_slice(), (&v * EPS).as_slice()).unwrap();
        let qm = integrate(&model, q.as_slice(), (&v * -EPS).as_slice()).unwrap();
        let vp = com::com_jacobian(&model, &mut data, qp.as_slice()).unwrap() * &v;
        let vm = com::com_jacobian(&model, &mut data, qm.as_slice()).unwrap() * &v;
        let fd = (vp - vm) / (2.0 * EPS);
        let drift = com::com_drift(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        assert!(rel(drift.as_slice(), fd.as_slice()) < FD_TOL);
    }
}

#[test]
fn all_terms_match_the_separate_algorithms() {
    let model = humanoid();
    let (mut all, mut data) = (Data::new(&model), Data::new(&model));
    let mut r = rng(11);
    for trial in 0..5 {
        let q = model.random_configuration(trial);
        let v = random_vector(&mut r, model.nv, 1.0);
        contactgym_dynamics::all_terms::all_terms(&model, &mut all, q.as_slice(), v.as_slice()).unwrap();
        let nle = rnea::nle(&model, &mut data, q.as_slice(), v.as_slice()).unwrap().clone();
        assert!(rel(all.tau.as_slice(), nle.as_slice()) < 1e-12, "nle");
        let m = crba::crba(&model, &mut data, q.as_slice()).unwrap().clone();
        assert!(rel(all.mass_matrix.as_slice(), m.as_slice()) < 1e-12, "mass matrix");
        com::com_jacobian_and_centroidal(&model, &mut data, q.as_slice()).unwrap();
        assert!(rel(all.com.as_slice(), data.com.as_slice()) < 1e-12, "com");
        assert!(rel(all.com_jacobian.as_slice(), data.com_jacobian.as_slice()) < 1e-12, "com jacobian");
        assert!(rel(all.ag.as_slice(), data.ag.as_slice()) < 1e-12, "centroidal matrix");
        let drift = com::com_drift(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        assert!(rel(com::com_drift_from_data(&model, &all).as_slice(), drift.as_slice()) < 1e-12, "com drift");
        for f in 0..model.frames.len() {
            let a = jacobian::drift_from_data(&model, &all, f, Reference::WorldAligned).to_vector6();
            let b = jacobian::frame_jdot_v(&model, &mut data, q.as_slice(), v.as_slice(), f, Reference::WorldAligned).unwrap().to_vector6();
            assert!(rel(a.as_slice(), b.as_slice()) < 1e-12, "frame {f} drift");
        }
    }
}
