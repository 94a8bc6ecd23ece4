//! Criterion benchmarks of one physics step of the humanoid (rapier multibody), at the
//! default parameters (dt 1 ms, 1 substep) and with 4 substeps. Scenarios:
//! `standing`: dropped on its feet on the floor (two feet, ~8 contact points, zero
//! torques, measured during the first 0.1 s before it sags); `lying`: resting on its
//! back (many links touching); `floating`: no contact. Each benchmark prints its size.

use std::sync::Arc;

use contactgym_dynamics::spatial::{rot_to_quat, rpy_to_rot};
use contactgym_dynamics::Model;
use contactgym_sim::{Scene, SimParams, SimWorld};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::DVector;

fn humanoid() -> Arc<Model> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    Arc::new(Model::from_urdf_file(path, true).unwrap())
}

fn standing_q(m: &Model) -> DVector<f64> {
    let mut q = m.neutral();
    q[2] = 0.815;
    q
}

fn lying_q(m: &Model) -> DVector<f64> {
    let mut q = m.neutral();
    q.rows_mut(3, 4).copy_from_slice(&rot_to_quat(&rpy_to_rot(0.0, -std::f64::consts::FRAC_PI_2, 0.0)));
    q[2] = 0.3;
    q
}

fn bench(c: &mut Criterion) {
    let model = humanoid();
    let zeros = vec![0.0; model.nv];
    for substeps in [1usize, 4] {
        let params = SimParams { substeps, ..SimParams::default() };
        // Standing: reset, let the contacts form (30 steps), time the next step.
        let mut w = SimWorld::new(model.clone(), &Scene::flat_floor(0.8), params.clone()).unwrap();
        let q0 = standing_q(&model);
        w.reset(q0.as_slice(), &zeros).unwrap();
        for _ in 0..30 {
            w.step(&zeros).unwrap();
        }
        let pts: usize = w.contacts().iter().map(|c| c.points.len()).sum();
        eprintln!(
            "sim.step standing: nv {} ({} joints), {} robot colliders, {} surfaces, {} contact points, dt {} s, {} substep(s)",
            model.nv, model.njoints(), w.ncolliders(), w.surfaces().len(), pts, params.dt, substeps
        );
        c.bench_function(&format!("sim.step/standing/substeps{substeps}"), |b| {
            b.iter_batched_ref(
                || {
                    let mut w = SimWorld::new(model.clone(), &Scene::flat_floor(0.8), params.clone()).unwrap();
                    w.reset(q0.as_slice(), &zeros).unwrap();
                    for _ in 0..30 {
                        w.step(&zeros).unwrap();
                    }
                    w
                },
                |w| {
                    for _ in 0..50 {
                        w.step(&zeros).unwrap();
                    }
                },
                BatchSize::LargeInput,
            )
        });

        // Lying: settled on its back, many contacts; steady state, so step in place.
        let mut w = SimWorld::new(model.clone(), &Scene::flat_floor(0.8), params.clone()).unwrap();
        w.reset(lying_q(&model).as_slice(), &zeros).unwrap();
        for _ in 0..3000 {
            w.step(&zeros).unwrap();
        }
        let pts: usize = w.contacts().iter().map(|c| c.points.len()).sum();
        let links = w.contacts().iter().filter(|c| c.touching).count();
        eprintln!("sim.step lying: {links} links touching, {pts} contact points, {substeps} substep(s)");
        c.bench_function(&format!("sim.step/lying/substeps{substeps}"), |b| b.iter(|| w.step(&zeros).unwrap()));

        // Floating: no contact at all.
        let mut w = SimWorld::new(model.clone(), &Scene::empty(), SimParams { gravity: Some([0.0; 3]), ..params.clone() }).unwrap();
        w.reset(model.neutral().as_slice(), &zeros).unwrap();
        eprintln!("sim.step floating: no contact, {substeps} substep(s)");
        c.bench_function(&format!("sim.step/floating/substeps{substeps}"), |b| b.iter(|| w.step(&zeros).unwrap()));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
