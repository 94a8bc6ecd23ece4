//! The headless renderer on the humanoid: image shape, determinism, the robot's pixels
//! follow its configuration, contact arrows only under force, the camera projection of
//! a hand-computed point, the overlays. `CONTACTGYM_RENDER_DUMP=dir` writes the frames
//! as PPM files there for a look.

mod fixture;

use contactgym_sim::render::{Overlay, ARROW_RGB, COM_RGB, SUPPORT_RGB, ZMP_RGB};
use contactgym_sim::{Camera, Renderer, Scene};
use fixture::{humanoid, standing_q, standing_world as world};

fn dump(name: &str, r: &Renderer) {
    if let Ok(dir) = std::env::var("CONTACTGYM_RENDER_DUMP") {
        let mut bytes = format!("P6\n{} {}\n255\n", r.width(), r.height()).into_bytes();
        bytes.extend_from_slice(r.image());
        std::fs::write(std::path::Path::new(&dir).join(format!("{name}.ppm")), bytes).unwrap();
    }
}

fn count(img: &[u8], rgb: [u8; 3]) -> usize {
    img.chunks_exact(3).filter(|p| *p == rgb).count()
}

fn pixel(r: &Renderer, x: usize, y: usize) -> [u8; 3] {
    let i = 3 * (y * r.width() + x);
    [r.image()[i], r.image()[i + 1], r.image()[i + 2]]
}

#[test]
fn render_shape_and_determinism() {
    let w = world(&Scene::flat_floor(0.8), 20);
    let mut r = Renderer::new(320, 240).unwrap();
    let o = Overlay::default();
    let a = r.render(&w, &Camera::default(), Some(&o)).unwrap().to_vec();
    assert_eq!(a.len(), 240 * 320 * 3);
    let b = r.render(&w, &Camera::default(), Some(&o)).unwrap().to_vec();
    assert!(a == b, "two renders of the same state differ");
    let mut r2 = Renderer::new(320, 240).unwrap();
    assert!(r2.render(&w, &Camera::default(), Some(&o)).unwrap() == &a[..], "a second renderer differs");
    assert!(r.triangles() > 500 && r.rasterized() > 100, "{} triangles, {} rasterized", r.triangles(), r.rasterized());
    // Not a blank image: sky, floor and robot give many distinct colours.
    let mut colours: Vec<&[u8]> = a.chunks_exact(3).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 100, "{} colours", colours.len());
    dump("standing", &r);
    // A bad camera is an error naming it, not a panic.
    let e = r.render(&w, &Camera::fixed([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]), None).unwrap_err();
    assert!(e.to_string().contains("camera"), "{e}");
    assert!(Renderer::new(0, 10).is_err());
}

#[test]
fn moving_the_robot_changes_its_pixels() {
    let m = humanoid();
    let mut w = world(&Scene::flat_floor(0.8), 0);
    let cam = Camera::fixed([3.0, 1.0, 1.2], [0.0, 0.0, 0.8]);
    let mut r = Renderer::new(320, 240).unwrap();
    let before = r.render(&w, &cam, None).unwrap().to_vec();
    // The robot's region: the bounding box of its link origins on the image.
    let view = *r.view().unwrap();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for b in 0..m.nbodies() {
        let p = view.project(&w.link_placement(b).trans, 0.05).unwrap();
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let mut q = standing_q(&m);
    let j = m.joint_names().iter().position(|n| n.contains("shoulder") && n.contains("pitch")).expect("a shoulder pitch joint");
    q[m.joint_q_offset() + j] -= 1.2;
    w.set_state(q.as_slice(), &vec![0.0; m.nv]).unwrap();
    let after = r.render(&w, &cam, None).unwrap();
    let (mut inside, mut outside) = (0, 0);
    for y in 0..240 {
        for x in 0..320 {
            let i = 3 * (y * 320 + x);
            if before[i..i + 3] != after[i..i + 3] {
                let (fx, fy) = (x as f64, y as f64);
                if fx >= x0 - 40.0 && fx <= x1 + 40.0 && fy >= y0 - 40.0 && fy <= y1 + 40.0 {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
    }
    dump("arm_raised", &r);
    assert!(inside > 300, "only {inside} pixels changed in the robot's region");
    assert_eq!(outside, 0, "pixels changed away from the robot");
}

#[test]
fn contact_arrows_only_under_force() {
    let w = world(&Scene::flat_floor(0.8), 30);
    let loaded: Vec<_> = w.contacts().iter().flat_map(|c| c.points.iter()).filter(|p| p.normal_force > 1.0).collect();
    assert!(loaded.len() >= 4, "the feet carry the robot: {} loaded points", loaded.len());
    let cam = Camera::fixed([1.2, 0.6, 0.4], [0.0, 0.0, 0.05]);
    let mut r = Renderer::new(320, 240).unwrap();
    // Zero torques: the legs give way and the feet carry ~11-23 N a point; 4 mm/N shows them.
    r.settings.force_scale = 4e-3;
    let o = Overlay::default();
    let n = count(r.render(&w, &cam, Some(&o)).unwrap(), ARROW_RGB);
    dump("arrows", &r);
    assert_eq!(r.arrows(), loaded.len());
    assert!(n > 100, "{n} arrow pixels");
    // The same contact points carrying no force: no arrow.
    let mut unloaded = w.contacts().to_vec();
    for c in &mut unloaded {
        for p in &mut c.points {
            p.normal_force = 0.0;
            p.force.fill(0.0);
        }
    }
    assert_eq!(count(r.render_contacts(&w, &cam, Some(&o), &unloaded).unwrap(), ARROW_RGB), 0);
    assert_eq!(r.arrows(), 0);
    // Nor with the arrows switched off, nor without an overlay, nor before any contact.
    let off = Overlay { contact_forces: false, ..Overlay::default() };
    assert_eq!(count(r.render(&w, &cam, Some(&off)).unwrap(), ARROW_RGB), 0);
    assert_eq!(count(r.render(&w, &cam, None).unwrap(), ARROW_RGB), 0);
    let fresh = world(&Scene::flat_floor(0.8), 0);
    assert_eq!(count(r.render(&fresh, &cam, Some(&o)).unwrap(), ARROW_RGB), 0);
    // Arrow length follows the force scale.
    r.settings.force_scale = 8e-3;
    let longer = count(r.render(&w, &cam, Some(&o)).unwrap(), ARROW_RGB);
    assert!(longer > n + n / 2, "{longer} vs {n}");
}

/// Fixed camera at (5, 0, 1) looking at (0, 0, 1) with a 90° vertical field of view on
/// 640 x 480: f = 240 px. The ZMP marker at (0, 1, 0) on the floor is 5 m deep, 1 m
/// right and 1 m below the eye: pixel (320 + 240/5, 240 + 240/5) = (368, 288).
#[test]
fn projection_of_a_hand_computed_point() {
    let w = world(&Scene::flat_floor(0.8), 0);
    let mut r = Renderer::new(640, 480).unwrap();
    r.settings.fovy = 90.0;
    let o = Overlay { zmp: Some([0.0, 1.0, 0.3]), ..Overlay::default() };
    r.render(&w, &Camera::fixed([5.0, 0.0, 1.0], [0.0, 0.0, 1.0]), Some(&o)).unwrap();
    assert_eq!(pixel(&r, 368, 288), ZMP_RGB);
    for (x, y) in [(368 + 5, 288), (368 - 5, 288), (368, 288 + 5), (368, 288 - 5)] {
        assert_ne!(pixel(&r, x, y), ZMP_RGB, "the marker is 3 px in radius around (368, 288), not at ({x}, {y})");
    }
    // The floor's depth: the ray through the centre of row 288, 48.5 px below the
    // principal point, descends 48.5 / 240 m per metre of depth and meets z = 0 at
    // depth 240 / 48.5 (the same at every column).
    for x in [0, 100, 639] {
        let iz = r.inverse_depth()[288 * 640 + x] as f64;
        assert!((iz - 48.5 / 240.0).abs() < 1e-6, "inverse depth {iz} at column {x}");
    }
}

#[test]
fn com_zmp_and_support_polygon() {
    let w = world(&Scene::flat_floor(0.8), 30);
    let mut o = Overlay::default();
    o.update_from_world(&w, Some([0.0, 0.0, 0.0]), 1.0);
    assert!(o.support.len() >= 4);
    let com = o.com.unwrap();
    assert!(com[2] > 0.5 && com[2] < 1.0 && com[0].abs() < 0.1, "CoM {com:?}");
    let mut r = Renderer::new(320, 240).unwrap();
    let cam = Camera::track(20.0, 50.0, 2.0);
    let img = r.render(&w, &cam, Some(&o)).unwrap();
    let (s, c, z) = (count(img, SUPPORT_RGB), count(img, COM_RGB), count(img, ZMP_RGB));
    dump("overlay", &r);
    assert!(s > 100 && c > 20 && z > 10, "support {s}, com {c}, zmp {z} pixels");
    let img = r.render(&w, &cam, None).unwrap();
    assert_eq!(count(img, SUPPORT_RGB) + count(img, COM_RGB) + count(img, ZMP_RGB), 0);
}

#[test]
fn scene_surfaces_are_drawn() {
    let mut r = Renderer::new(320, 240).unwrap();
    let cam = Camera::track(-150.0, 20.0, 3.5);
    let bare = r.render(&world(&Scene::flat_floor(0.8), 0), &cam, None).unwrap().to_vec();
    for name in ["wall", "armchair", "table", "bar"] {
        let w = world(&fixture::scene(name), 0);
        let n = w.surfaces().len();
        let img = r.render(&w, &cam, None).unwrap();
        let changed = img.chunks_exact(3).zip(bare.chunks_exact(3)).filter(|(a, b)| a != b).count();
        dump(name, &r);
        assert!(changed > 200, "{name}: {n} surfaces, {changed} pixels changed");
    }
}
