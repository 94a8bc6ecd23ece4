//! The indicators.
//!
//! (a) The robustness criterion VI-C of [`Robustness::evaluate`] against two
//!     independent computations: the facets of the contact wrench cone by brute
//!     force (every hyperplane through 5 generators that leaves all of them on one
//!     side), and membership tests by the clarabel cascade (non-negative least
//!     squares as a 2-level HQP: `lambda >= 0` then `G lambda = y`), for one
//!     foot, two feet, and two feet plus a hand on a wall; with the base at the
//!     identity, and at a general placement (invariance under the documented
//!     base/world force transform); and end to end on the controller's output.
//!     With four planar contacts (two feet, two hands on walls or tables), the
//!     fast facets of [`Robustness::evaluate`] against the reference double
//!     description `cone::facets` on 1000 random cases.
//! (b) Proposition VI.1: on a flat floor, feasibility of `f_perp >= 0` under the
//!     reduced contact equations (38) is equivalent to the ZMP being inside the
//!     foot rectangle, on random wrenches.

mod common;

use contactgym_control::indicators::{zmp, Robustness, FACET_REFRESH};
use contactgym_control::ContactSpec;
use contactgym_dynamics::spatial::Se3;
use contactgym_hqp::{ActiveSetSolver, Backend, Hierarchy, Level, Options};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix5, Matrix6, Rotation3, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type Rng8 = ChaCha8Rng;

/// Generator wrenches (world axes, world origin) of a contact whose frame is at `pose`.
fn contact_generators(spec: &ContactSpec, pose: &Se3) -> Vec<Vector6<f64>> {
    let mut out = Vec::new();
    for vtx in &spec.vertices {
        let p = pose.act_point(vtx);
        for k in 0..spec.generators {
            let g = pose.rot * spec.generator(k);
            let n = p.cross(&g);
            out.push(Vector6::new(g.x, g.y, g.z, n.x, n.y, n.z));
        }
    }
    out
}

fn foot(name: &str) -> ContactSpec {
    ContactSpec::rectangle(name, 0, Se3::identity(), 0.22, 0.13, 0.8)
}

fn yaw(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::z_axis(), a).matrix()
}

/// The three contact configurations: (name, generator wrenches).
fn configurations() -> Vec<(&'static str, Vec<Vector6<f64>>)> {
    let one = contact_generators(&foot("l"), &Se3::new(yaw(0.2), Vector3::new(0.05, 0.1, 0.0)));
    let mut two = contact_generators(&foot("l"), &Se3::new(yaw(0.1), Vector3::new(0.0, 0.1, 0.0)));
    two.extend(contact_generators(&foot("r"), &Se3::new(yaw(-0.15), Vector3::new(0.06, -0.11, 0.0))));
    // A hand point contact on a wall in front (x = 0.55): the reaction pushes along -x.
    let wall = Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]);
    let hand = ContactSpec::point("hand", 0, Se3::identity(), 0.6);
    let mut three = two.clone();
    three.extend(contact_generators(&hand, &Se3::new(wall, Vector3::new(0.55, -0.3, 1.1))));
    vec![("one foot", one), ("two feet", two), ("two feet + hand on a wall", three)]
}

/// `[f; n / L]`.
fn scaled(w: &Vector6<f64>, l: f64) -> Vector6<f64> {
    Vector6::new(w[0], w[1], w[2], w[3] / l, w[4] / l, w[5] / l)
}

/// Brute-force facets of cone(gens) in R^6: unit normals `a` of the hyperplanes
/// spanned by 5 independent generators with every generator on the side `a . g >= 0`.
fn brute_force_facets(gens: &[Vector6<f64>]) -> Vec<Vector6<f64>> {
    let g: Vec<Vector6<f64>> = gens.iter().map(|x| x.normalize()).collect();
    let n = g.len();
    let mut out: Vec<Vector6<f64>> = Vec::new();
    let mut idx = [0usize, 1, 2, 3, 4];
    loop {
        // Generalized cross product of the 5 generators: signed 5x5 cofactors.
        let a = Vector6::from_fn(|i, _| {
            let minor = Matrix5::from_fn(|r, c| g[idx[c]][if r < i { r } else { r + 1 }]);
            if i % 2 == 0 { minor.determinant() } else { -minor.determinant() }
        });
        if a.norm() > 1e-9 {
            let a = a.normalize();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for gj in &g {
                let d = a.dot(gj);
                lo = lo.min(d);
                hi = hi.max(d);
            }
            for s in [1.0, -1.0] {
                let ok = if s > 0.0 { lo >= -1e-10 } else { hi <= 1e-10 };
                if ok && !out.iter().any(|b| (b - a * s).norm() < 1e-7) {
                    out.push(a * s);
                }
            }
        }
        // Next 5-subset in lexicographic order.
        let mut i = 5;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if idx[i] < n - 5 + i {
                idx[i] += 1;
                for k in i + 1..5 {
                    idx[k] = idx[k - 1] + 1;
                }
                break;
            }
        }
    }
}

/// min over facets of `a . psi`, and the minimizing facet.
fn facet_distance(facets: &[Vector6<f64>], psi: &Vector6<f64>) -> (f64, Vector6<f64>) {
    facets.iter().map(|a| (a.dot(psi), *a)).fold((f64::INFINITY, Vector6::zeros()), |m, x| if x.0 < m.0 { x } else { m })
}

/// Distance from `y` to cone(gens) by the clarabel cascade: level 1 `lambda >= 0`,
/// level 2 `G lambda = y`; the level-2 slack norm is the non-negative least-squares residual.
fn cone_distance(gens: &[Vector6<f64>], y: &Vector6<f64>) -> f64 {
    let n = gens.len();
    let g = DMatrix::from_fn(6, n, |r, c| gens[c][r]);
    let h = Hierarchy::new(
        n,
        vec![
            Level::new(DMatrix::identity(n, n), DVector::zeros(n), DVector::from_element(n, f64::INFINITY)),
            Level::equality(g, DVector::from_column_slice(y.as_slice())),
        ],
    )
    .unwrap();
    let sol = contactgym_hqp::solve(&h, Backend::Clarabel, &Options::default()).unwrap();
    sol.slacks[1].norm()
}

fn random_unit(rng: &mut Rng8) -> Vector6<f64> {
    loop {
        let u = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if u.norm() > 0.1 && u.norm() <= 1.0 {
            return u.normalize();
        }
    }
}

/// A random wrench inside the cone: a random non-negative combination, some sparse (near a facet).
fn random_inside(gens: &[Vector6<f64>], rng: &mut Rng8, sparse: bool) -> Vector6<f64> {
    let mut psi = Vector6::zeros();
    for g in gens {
        let l: f64 = if sparse && rng.random_bool(0.7) { 0.0 } else { rng.random_range(0.0..40.0) };
        psi += g * l;
    }
    psi
}

/// Force transform from base to world: `psi_w = X psi_b`.
fn force_map(m: &Se3, w: &Vector6<f64>) -> Vector6<f64> {
    let f = m.rot * Vector3::new(w[0], w[1], w[2]);
    let n = m.rot * Vector3::new(w[3], w[4], w[5]) + m.trans.cross(&f);
    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// Its inverse: `psi_b = X^-1 psi_w`.
fn force_map_inv(m: &Se3, w: &Vector6<f64>) -> Vector6<f64> {
    let fw = Vector3::new(w[0], w[1], w[2]);
    let f = m.rot.transpose() * fw;
    let n = m.rot.transpose() * (Vector3::new(w[3], w[4], w[5]) - m.trans.cross(&fw));
    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

#[test]
fn robustness_matches_brute_force_facets_and_cone_membership() {
    let mut rng = Rng8::seed_from_u64(7);
    let mut worst_facets = 0.0f64;
    let mut worst_bracket: f64 = 0.0;
    for (name, gens) in configurations() {
        for &l in &[1.0, 0.5] {
            let sg: Vec<Vector6<f64>> = gens.iter().map(|g| scaled(g, l)).collect();
            let facets = brute_force_facets(&sg);
            assert!(facets.len() >= 6, "{name}: only {} facets", facets.len());
            let mut rob = Robustness::default();
            let (mut inside, mut outside) = (0, 0);
            for trial in 0..40 {
                let psi = match trial % 4 {
                    0 | 1 => random_inside(&gens, &mut rng, false),
                    2 => random_inside(&gens, &mut rng, true),
                    // Anywhere: mostly outside (a pulling foot, a sideways push...).
                    _ => random_inside(&gens, &mut rng, false) + random_unit(&mut rng) * rng.random_range(0.0..800.0),
                };
                let r = rob.evaluate(&gens, &Se3::identity(), &psi, l);
                let ps = scaled(&psi, l);
                let (r_bf, a_bf) = facet_distance(&facets, &ps);
                let err = (r - r_bf).abs() / (1.0 + ps.norm());
                worst_facets = worst_facets.max(err);
                assert!(err <= 1e-6, "{name}, L = {l}, trial {trial}: robustness {r} vs brute-force facets {r_bf}");
                if r_bf > 0.0 {
                    inside += 1;
                } else {
                    outside += 1;
                }
                // Membership checks by the clarabel cascade (only where the facet set matters).
                if trial % 4 == 3 && r_bf <= 0.0 {
                    let d = cone_distance(&sg, &ps);
                    assert!(d > 1e-6 * (1.0 + ps.norm()), "{name}: psi with negative robustness {r_bf} is inside (NNLS residual {d:e})");
                    continue;
                }
                if r_bf < 1e-3 * ps.norm() {
                    continue;
                }
                let delta = 1e-6 * (1.0 + ps.norm());
                // Stepping to the nearest facet: r - delta stays inside, r + delta leaves the cone by at least delta.
                let d_in = cone_distance(&sg, &(ps - a_bf * (r - delta)));
                let d_out = cone_distance(&sg, &(ps - a_bf * (r + delta)));
                worst_bracket = worst_bracket.max(d_in / delta);
                assert!(d_in <= 0.1 * delta, "{name}: psi - (r - delta) a* should be inside: residual {d_in:e}, delta {delta:e}");
                assert!(d_out >= 0.9 * delta, "{name}: psi - (r + delta) a* should be outside: residual {d_out:e}, delta {delta:e}");
                // The whole ball of radius r - delta is inside: random directions.
                for _ in 0..5 {
                    let u = random_unit(&mut rng);
                    let d = cone_distance(&sg, &(ps + u * (r - delta)));
                    worst_bracket = worst_bracket.max(d / delta);
                    assert!(d <= 0.1 * delta, "{name}: psi + (r - delta) u should be inside: residual {d:e}");
                }
            }
            println!("{name}, L = {l}: {} generators, {} facets (brute force); {inside} wrenches inside, {outside} outside", gens.len(), facets.len());
            assert!(inside >= 20 && outside >= 3, "{name}: {inside} inside, {outside} outside");
        }
    }
    println!("worst |r - r_bruteforce| / (1 + |psi|) = {worst_facets:.2e}; worst inside residual / delta = {worst_bracket:.2e}");
}

#[test]
fn robustness_in_base_coordinates_is_the_cone_expressed_in_the_base() {
    let mut rng = Rng8::seed_from_u64(11);
    let (name, gens) = configurations().swap_remove(2);
    let rot = *Rotation3::from_euler_angles(0.3, -0.2, 0.7).matrix();
    let base = Se3::new(rot, Vector3::new(0.3, -0.2, 0.9));
    // The cone in base coordinates: X^-1 applied to every generator.
    let gens_b: Vec<Vector6<f64>> = gens.iter().map(|g| force_map_inv(&base, g)).collect();
    for (gb, gw) in gens_b.iter().zip(&gens) {
        assert!((force_map(&base, gb) - gw).norm() < 1e-9);
    }
    let facets_b = brute_force_facets(&gens_b);
    let rotation_only = Se3::new(rot, Vector3::zeros());
    let mut worst = 0.0f64;
    for trial in 0..30 {
        let psi_w = random_inside(&gens, &mut rng, trial % 3 == 0);
        let psi_b = force_map_inv(&base, &psi_w);
        let (mut r1, mut r2) = (Robustness::default(), Robustness::default());
        let r_base = r1.evaluate(&gens, &base, &psi_b, 1.0);
        let r_expressed = r2.evaluate(&gens_b, &Se3::identity(), &psi_b, 1.0);
        let (r_bf, _) = facet_distance(&facets_b, &psi_b);
        let e = (r_base - r_expressed).abs().max((r_base - r_bf).abs()) / (1.0 + psi_b.norm());
        worst = worst.max(e);
        assert!(e <= 1e-6, "{name}, trial {trial}: base {r_base}, expressed {r_expressed}, brute force {r_bf}");
        assert!(r_base >= -1e-9 * psi_b.norm(), "a wrench inside the cone has robustness {r_base}");
        // A pure rotation is an isometry: the distance is the world one.
        let mut r3 = Robustness::default();
        let mut r4 = Robustness::default();
        let r_rot = r3.evaluate(&gens, &rotation_only, &force_map_inv(&rotation_only, &psi_w), 1.0);
        let r_world = r4.evaluate(&gens, &Se3::identity(), &psi_w, 1.0);
        assert!((r_rot - r_world).abs() <= 1e-9 * (1.0 + psi_w.norm()), "rotation: {r_rot} vs world {r_world}");
    }
    println!("{name}: base-placement invariance, worst relative difference {worst:.2e}");
}

#[test]
fn controller_robustness_matches_brute_force_on_its_own_contacts() {
    let model = common::humanoid();
    let q = common::standing_configuration(&model);
    let v = DVector::zeros(model.nv);
    let mut ctrl = common::standing_controller(&model, &q);
    let out = ctrl.compute(q.as_slice(), v.as_slice()).unwrap().clone();
    let mut gens_w = Vec::new();
    for side in ["l", "r"] {
        let spec = common::sole_contact(&model, side, 0.22, 0.13);
        let pose = common::placement(&model, &q, &format!("{side}_sole")).compose(&spec.offset);
        gens_w.extend(contact_generators(&spec, &pose));
        let ci = out.contact_names.iter().position(|n| n == &spec.name).unwrap();
        for (i, p) in out.vertex_positions[ci].iter().enumerate() {
            assert!((p - pose.act_point(&spec.vertices[i])).norm() < 1e-12);
        }
    }
    let base = contactgym_dynamics::kinematics::base_placement(&model, q.as_slice());
    let gens_b: Vec<Vector6<f64>> = gens_w.iter().map(|g| force_map_inv(&base, g)).collect();
    let (r_bf, _) = facet_distance(&brute_force_facets(&gens_b), &out.base_wrench);
    let err = (out.robustness - r_bf).abs() / (1.0 + out.base_wrench.norm());
    println!("controller: robustness {:.6} vs brute force {r_bf:.6} (rel. error {err:.2e}); |psi*| = {:.3}", out.robustness, out.base_wrench.norm());
    assert!(r_bf > 1.0, "standing should be well inside the cone: {r_bf}");
    assert!(err <= 1e-6, "controller robustness {} vs brute force {r_bf}", out.robustness);
}

/// Prop. VI.1 for one rectangular foot whose contact frame has its origin `c`
/// at height `cz` above the sole centre `o`.
fn proposition_vi1(cz: f64, seed: u64, samples: usize) -> (usize, usize, usize) {
    let (hx, hy) = (0.11, 0.065);
    let verts = [Vector3::new(hx, hy, 0.0), Vector3::new(-hx, hy, 0.0), Vector3::new(-hx, -hy, 0.0), Vector3::new(hx, -hy, 0.0)];
    // Variables x = (phi (6), f_perp (4)). Level 1: phi = given and Q_c x = 0 (eq. 38); level 2: f_perp >= 0.
    let mut a1 = DMatrix::zeros(9, 10);
    for i in 0..6 {
        a1[(i, i)] = 1.0;
    }
    let q_c: [[f64; 6]; 3] = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.0, cz, 0.0, -1.0, 0.0, 0.0], [-cz, 0.0, 0.0, 0.0, -1.0, 0.0]];
    for r in 0..3 {
        for c in 0..6 {
            a1[(6 + r, c)] = q_c[r][c];
        }
        for (i, p) in verts.iter().enumerate() {
            a1[(6 + r, 6 + i)] = [1.0, p.y, -p.x][r];
        }
    }
    let mut a2 = DMatrix::zeros(4, 10);
    for i in 0..4 {
        a2[(i, 6 + i)] = 1.0;
    }
    let mut rng = Rng8::seed_from_u64(seed);
    let mut solver = ActiveSetSolver::new(Options::default());
    let (mut inside, mut outside, mut skipped) = (0, 0, 0);
    while inside + outside < samples {
        let fz: f64 = rng.random_range(5.0..1500.0);
        let (zx, zy) = (rng.random_range(-1.6 * hx..1.6 * hx), rng.random_range(-1.6 * hy..1.6 * hy));
        let (fx, fy, nz) = (rng.random_range(-0.8..0.8) * fz, rng.random_range(-0.8..0.8) * fz, rng.random_range(-50.0..50.0));
        // Torques at c giving the ZMP (zx, zy): o-torques (fz zy, -fz zx), then (37).
        let (nx, ny) = (fz * zy + cz * fy, -fz * zx - cz * fx);
        let phi = [fx, fy, fz, nx, ny, nz];
        // The ZMP from the wrench alone (independent of the sampling above).
        let z = Vector3::new(-(phi[4] + cz * phi[0]) / phi[2], (phi[3] - cz * phi[1]) / phi[2], 0.0);
        let margin = (hx - z.x.abs()).min(hy - z.y.abs());
        if margin.abs() < 1e-3 {
            skipped += 1;
            continue;
        }
        let mut b1 = DVector::zeros(9);
        for i in 0..6 {
            b1[i] = phi[i];
        }
        let h = Hierarchy::new(
            10,
            vec![Level::equality(a1.clone(), b1), Level::new(a2.clone(), DVector::zeros(4), DVector::from_element(4, f64::INFINITY))],
        )
        .unwrap();
        let sol = solver.solve(&h).unwrap().clone();
        let cl = contactgym_hqp::solve(&h, Backend::Clarabel, &Options::default()).unwrap();
        let scale = 1.0 + DVector::from_column_slice(&phi).norm();
        assert!(sol.slacks[0].norm() <= 1e-9 * scale, "level 1 of (38) is always feasible: slack {}", sol.slacks[0].norm());
        let (w_as, w_cl) = (sol.slacks[1].norm(), cl.slacks[1].norm());
        let feasible = w_as <= 1e-9 * scale;
        assert_eq!(feasible, w_cl <= 1e-6 * scale, "active set (slack {w_as:e}) and clarabel (slack {w_cl:e}) disagree on feasibility");
        let zmp_inside = margin > 0.0;
        assert_eq!(
            feasible, zmp_inside,
            "Prop. VI.1 fails: ZMP ({:.4}, {:.4}) inside = {zmp_inside}, f_perp >= 0 feasible = {feasible} (slack {w_as:e}), cz = {cz}",
            z.x, z.y
        );
        if feasible {
            inside += 1;
            // The feasible distribution's centre of pressure (41) is the ZMP.
            let f: Vec<f64> = (0..4).map(|i| sol.x[6 + i]).collect();
            assert!(f.iter().all(|x| *x >= -1e-9 * scale), "negative normal force {f:?}");
            let cop = zmp(verts.iter().zip(f.iter())).unwrap();
            assert!((cop - z).norm() <= 1e-9, "centre of pressure {cop:?} vs ZMP {z:?}");
        } else {
            outside += 1;
        }
    }
    (inside, outside, skipped)
}

#[test]
fn proposition_vi1_force_feasibility_iff_zmp_in_the_foot() {
    for (cz, seed) in [(0.0, 1u64), (0.105, 2u64)] {
        let (inside, outside, skipped) = proposition_vi1(cz, seed, 500);
        println!("Prop. VI.1, c^z = {cz}: {inside} feasible with the ZMP inside, {outside} infeasible with the ZMP outside, {skipped} skipped in the 1 mm band");
        assert!(inside >= 150 && outside >= 150, "{inside} inside, {outside} outside");
    }
}

#[test]
fn facets_are_cached_until_a_generator_moves_beyond_the_threshold() {
    let (_, gens) = configurations().swap_remove(1);
    let psi = gens.iter().fold(Vector6::zeros(), |acc, g| acc + g * 10.0);
    let mut rob = Robustness::default();
    let r0 = rob.evaluate(&gens, &Se3::identity(), &psi, 1.0);
    assert_eq!(rob.refreshes(), 1);
    assert!(r0 > 0.0);
    // The same generators, and the generators scaled within the threshold: cached.
    assert_eq!(rob.evaluate(&gens, &Se3::identity(), &psi, 1.0), r0);
    let within: Vec<Vector6<f64>> = gens.iter().map(|g| g * (1.0 + 0.5 * FACET_REFRESH)).collect();
    assert_eq!(rob.evaluate(&within, &Se3::identity(), &psi, 1.0), r0);
    assert_eq!(rob.refreshes(), 1);
    // The right foot moved 1 cm forward (moments change by ~1e-2 |g|): recomputed,
    // and equal to a fresh evaluation.
    let mut moved = contact_generators(&foot("l"), &Se3::new(yaw(0.1), Vector3::new(0.0, 0.1, 0.0)));
    moved.extend(contact_generators(&foot("r"), &Se3::new(yaw(-0.15), Vector3::new(0.07, -0.11, 0.0))));
    let r1 = rob.evaluate(&moved, &Se3::identity(), &psi, 1.0);
    assert_eq!(rob.refreshes(), 2);
    assert_eq!(r1, Robustness::default().evaluate(&moved, &Se3::identity(), &psi, 1.0));
    assert!(r1 != r0);
}

/// Two feet on the ground and two hands, each on a wall (normal horizontal,
/// facing the robot) or a table (normal up), at random placements, with random
/// friction coefficients and hand sizes: 4 planar contacts, 64 generators.
fn four_planar_contacts(rng: &mut Rng8) -> Vec<Vector6<f64>> {
    let mut gens = Vec::new();
    for side in [1.0, -1.0] {
        let spec = ContactSpec::rectangle("foot", 0, Se3::identity(), 0.22, 0.13, rng.random_range(0.2..1.2));
        let p = Vector3::new(rng.random_range(-0.2..0.2), side * rng.random_range(0.05..0.25), 0.0);
        gens.extend(contact_generators(&spec, &Se3::new(yaw(rng.random_range(-0.5..0.5)), p)));
    }
    for side in [1.0, -1.0] {
        let (lx, ly) = (rng.random_range(0.04..0.12), rng.random_range(0.03..0.1));
        let spec = ContactSpec::rectangle("hand", 0, Se3::identity(), lx, ly, rng.random_range(0.2..1.2));
        let wall_yaw = rng.random_range(-1.2..1.2);
        let surface = if rng.random_bool(0.5) {
            // A wall in front of the robot, turned by wall_yaw about z: the reaction pushes back.
            yaw(wall_yaw) * Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()])
        } else {
            yaw(wall_yaw)
        };
        let tilt = *Rotation3::from_euler_angles(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), rng.random_range(-3.0..3.0)).matrix();
        let p = Vector3::new(rng.random_range(-0.2..0.7), side * rng.random_range(0.0..0.6), rng.random_range(0.5..1.4));
        gens.extend(contact_generators(&spec, &Se3::new(surface * tilt, p)));
    }
    gens
}

/// The reference facets: the general double description (`cone::facets`,
/// scaled world coordinates, generators in their given order), normals mapped
/// to scaled base coordinates and normalized; `None` without interior.
fn reference_facets(gens: &[Vector6<f64>], base: &Se3, l: f64) -> Option<Vec<Vector6<f64>>> {
    let g = DMatrix::from_fn(6, gens.len(), |r, c| scaled(&gens[c], l)[r]);
    let facets = contactgym_control::cone::facets(&g, 1e-9)?;
    let x = Matrix6::from_fn(|r, c| force_map(base, &Vector6::from_fn(|i, _| if i == c { 1.0 } else { 0.0 }))[r]);
    let s = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1.0 / l, 1.0 / l, 1.0 / l));
    let s_inv = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, l, l, l));
    let map = s_inv * x.transpose() * s;
    Some(facets.iter().map(|a| (map * Vector6::from_column_slice(a.as_slice())).normalize()).collect())
}

/// `[f; n L]`, the inverse of [`scaled`].
fn unscaled(w: &Vector6<f64>, l: f64) -> Vector6<f64> {
    Vector6::new(w[0], w[1], w[2], w[3] * l, w[4] * l, w[5] * l)
}

#[test]
fn four_planar_contacts_match_the_reference_facets_on_1000_cases() {
    let mut rng = Rng8::seed_from_u64(17);
    // One workspace for all cases: every case is a fresh enumeration (the contacts moved).
    let mut rob = Robustness::default();
    let (mut inside, mut outside, mut everything) = (0, 0, 0);
    let mut worst = 0.0f64;
    for case in 0..1000 {
        let gens = four_planar_contacts(&mut rng);
        let rot = *Rotation3::from_euler_angles(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5), rng.random_range(-3.0..3.0)).matrix();
        let base = Se3::new(rot, Vector3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(0.6..1.0)));
        let l = if case % 2 == 0 { 1.0 } else { 0.5 };
        let facets = reference_facets(&gens, &base, l).expect("four planar contacts span R^6");
        let inside_b = force_map_inv(&base, &random_inside(&gens, &mut rng, case % 5 == 1));
        let psi_b = match case % 5 {
            // Inside (dense or sparse combinations).
            0 | 1 => inside_b,
            // Anywhere, mostly outside.
            2 => inside_b + random_unit(&mut rng) * rng.random_range(0.0..800.0),
            // Within 1e-6 |psi| of the closest facet's hyperplane, on either side.
            _ => {
                let ps = scaled(&inside_b, l);
                let (r, a) = facet_distance(&facets, &ps);
                unscaled(&(ps - a * (r + rng.random_range(-1e-6..1e-6) * ps.norm())), l)
            }
        };
        let ps = scaled(&psi_b, l);
        let r_ref = facet_distance(&facets, &ps).0;
        let r = rob.evaluate(&gens, &base, &psi_b, l);
        if r_ref == f64::INFINITY {
            // The contacts can produce any wrench: no facet.
            assert_eq!(r, r_ref, "case {case}: no reference facet");
            everything += 1;
            continue;
        }
        let err = (r - r_ref).abs() / ps.norm();
        worst = worst.max(err);
        assert!(err <= 1e-9, "case {case}: {r} vs the reference facets {r_ref} (|psi| = {:.3e})", ps.norm());
        if r_ref > 0.0 { inside += 1 } else { outside += 1 }
    }
    assert_eq!(rob.refreshes(), 1000);
    println!("1000 cases ({inside} inside, {outside} outside, 400 of them near the boundary, {everything} cones that are all of R^6): worst |r - r_ref| / |psi| = {worst:.2e}");
    assert!(inside >= 300 && outside >= 200, "{inside} inside, {outside} outside");
}

#[test]
fn cones_without_interior_give_zero_as_the_reference() {
    // Two point contacts (8 generators, no moment about the line through them) and one foot
    // with frictionless vertices (4 generators): neither spans R^6.
    let hand = ContactSpec::point("hand", 0, Se3::identity(), 0.6);
    let mut two_points = contact_generators(&hand, &Se3::new(Matrix3::identity(), Vector3::new(0.1, 0.2, 0.0)));
    two_points.extend(contact_generators(&hand, &Se3::new(yaw(0.3), Vector3::new(-0.1, -0.2, 0.0))));
    let mut frictionless = foot("l");
    frictionless.mu = 0.0;
    frictionless.generators = 1;
    let flat = contact_generators(&frictionless, &Se3::identity());
    let mut rob = Robustness::default();
    for gens in [two_points, flat] {
        let psi = Vector6::new(1.0, -2.0, 300.0, 0.5, 0.2, 0.1);
        assert!(reference_facets(&gens, &Se3::identity(), 1.0).is_none());
        assert_eq!(rob.evaluate(&gens, &Se3::identity(), &psi, 1.0), 0.0);
    }
}
