//! Contact sensing: forces against m g and an applied push, touch events.


use std::sync::Arc;

use contactgym_dynamics::spatial::rpy_to_rot;
use contactgym_dynamics::spatial::rot_to_quat;
use nalgebra::Vector3;

use super::*;
use crate::{Contactee, TouchKind};

/// A free-floating 5 kg box, 0.3 x 0.2 x 0.1 m.
fn box_model() -> Arc<Model> {
    let urdf = r#"<robot name="box"><link name="box">
        <inertial><mass value="5"/><inertia ixx="0.02083" iyy="0.04167" izz="0.05417" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><box size="0.3 0.2 0.1"/></geometry></collision>
        </link></robot>"#;
    Arc::new(Model::from_urdf_str(urdf, true).unwrap())
}

fn box_world(friction: f64) -> SimWorld {
    let m = box_model();
    let mut w = SimWorld::new(m.clone(), &Scene::flat_floor(friction), SimParams::default()).unwrap();
    let mut q = m.neutral();
    q[2] = 0.05 + 0.01;
    w.reset(q.as_slice(), vec![0.0; m.nv].as_slice()).unwrap();
    w
}

#[test]
fn a_box_resting_on_the_floor_reports_m_g_and_a_centred_pressure() {
    let mut w = box_world(0.8);
    let floor = w.surface_id("floor").unwrap();
    let mut events = Vec::new();
    for _ in 0..1500 {
        w.step(&[0.0; 6]).unwrap();
        events.extend_from_slice(w.touch_events());
    }
    let c = w.link_contact(0).clone();
    let mg = 5.0 * 9.81;
    eprintln!("box at rest: {} points, wrench {:?}", c.points.len(), c.wrench.as_slice());
    assert!(c.touching && c.points.len() >= 4, "{c:?}");
    assert!((c.normal_force - mg).abs() / mg < 1e-3, "normal {} vs m g {mg}", c.normal_force);
    assert!((c.force() - Vector3::new(0.0, 0.0, mg)).norm() / mg < 1e-3, "force {:?}", c.force());
    // Moment about the box centre (its link origin, 5 cm above the floor): zero at rest.
    assert!(c.moment().norm() < 1e-3 * mg * 0.1, "moment {:?}", c.moment());
    for p in &c.points {
        assert_eq!(p.other, Contactee::Surface(floor));
        assert!((p.normal - Vector3::z()).norm() < 1e-9 && p.point.z.abs() < 2e-3);
    }
    // One touch start, no end.
    assert_eq!(events.iter().filter(|e| e.kind == TouchKind::Started).count(), 1, "{events:?}");
    assert_eq!(events.iter().filter(|e| e.kind == TouchKind::Ended).count(), 0, "{events:?}");
}

#[test]
fn friction_holds_a_small_push_and_caps_a_large_one() {
    let mg = 5.0 * 9.81;
    for (mu, push) in [(0.8, 10.0), (0.5, 60.0)] {
        let mut w = box_world(mu);
        for _ in 0..500 {
            w.step(&[0.0; 6]).unwrap();
        }
        // Push at the centre, along +x, for 1 s.
        w.apply_external_force(0, Vector3::zeros(), Vector3::new(push, 0.0, 0.0), 1.0).unwrap();
        let (mut f, mut n, mut v_mid) = (Vector3::zeros(), 0, 0.0);
        for k in 0..1000 {
            w.step(&[0.0; 6]).unwrap();
            if k == 499 {
                v_mid = w.v()[0];
            }
            if k >= 500 {
                f += w.link_contact(0).force();
                n += 1;
            }
        }
        let f = f / n as f64;
        // Momentum balance over the last 0.5 s: m dv/dt = push + friction.
        let expect = 5.0 * (w.v()[0] - v_mid) / (n as f64 * w.dt()) - push;
        eprintln!("mu {mu}, push {push} N: reported friction {:.3} N, from the motion {expect:.3} N, mu m g = {:.3} N", f.x, mu * mg);
        assert!((f.x - expect).abs() < 0.01 * push, "friction {} vs {expect}", f.x);
        assert!(f.x.abs() <= mu * mg * 1.001, "inside the friction cone");
        assert!((f.z - mg).abs() < 1e-2 * mg);
        if push > mu * mg {
            assert!(w.v()[0] > 0.1, "the box slides");
        } else {
            assert!(w.v()[0].abs() < 1e-3, "the box sticks");
        }
    }
}

#[test]
fn the_humanoid_lying_on_the_floor_rests_on_its_links() {
    // Dropped on its back with zero torques, it settles; the contact forces over all
    // links then carry its weight.
    let model = humanoid();
    let mut w = SimWorld::new(model.clone(), &Scene::flat_floor(0.8), SimParams::default()).unwrap();
    let mut q = model.neutral();
    let quat = rot_to_quat(&rpy_to_rot(0.0, -std::f64::consts::FRAC_PI_2, 0.0));
    q.rows_mut(3, 4).copy_from_slice(&quat);
    q[2] = 0.3;
    w.reset(q.as_slice(), vec![0.0; model.nv].as_slice()).unwrap();
    let tau = vec![0.0; model.nv];
    let (mut fz, mut n) = (0.0, 0);
    for k in 0..4000 {
        w.step(&tau).unwrap();
        if k >= 3000 {
            fz += w.contacts().iter().map(|c| c.force().z).sum::<f64>();
            n += 1;
        }
    }
    let mg = model.mass() * 9.81;
    let fz = fz / n as f64;
    let touching: Vec<_> = w.contacts().iter().filter(|c| c.touching).map(|c| model.bodies[c.body].name.clone()).collect();
    eprintln!("lying: mean vertical contact force {fz:.2} N (m g = {mg:.2}), max |v| {:.3}, touching {touching:?}", w.v().amax());
    assert!(touching.iter().any(|n| n == "chest"), "the back pack touches");
    assert!((fz - mg).abs() / mg < 0.02, "vertical contact force {fz} vs m g {mg}");
}
