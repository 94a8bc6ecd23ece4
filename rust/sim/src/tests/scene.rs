//! Scene files, sampling and validation errors (errors name the field).

use super::*;
use crate::{Param, SimError, SurfaceShape};

fn err(text: &str) -> String {
    Scene::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn every_shipped_scene_loads_builds_and_samples_reproducibly() {
    let model = humanoid();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let scene = Scene::from_file(&path).unwrap();
        names.push(scene.name.clone());
        let (a, b, c) = (scene.sample(1), scene.sample(1), scene.sample(2));
        assert_eq!(a, b, "{}: same seed, same scene", path.display());
        if scene.is_random() {
            assert_ne!(a, c, "{}: different seeds differ", path.display());
        }
        assert!(!a.is_random());
        a.validate().unwrap();
        let w = SimWorld::new(model.clone(), &a, SimParams::default()).unwrap();
        assert!(w.surface_id("floor").is_some(), "{}: has a floor", path.display());
    }
    names.sort();
    assert_eq!(names, ["armchair", "bar", "brace", "floor", "swing", "table", "wall_reach"]);
}

#[test]
fn sampled_parameters_stay_in_their_ranges_and_place_the_surfaces() {
    let scene = Scene::from_file(scenes_dir().join("wall.toml")).unwrap();
    for seed in 0..50 {
        let s = scene.sample(seed);
        let d = s.walls[0].distance.value();
        let h = s.walls[0].height.value();
        assert!((0.8..=1.35).contains(&d) && (1.6..=2.2).contains(&h), "seed {seed}: d {d} h {h}");
        let yaw = s.walls[0].yaw.value().to_radians();
        let wall = s.surfaces().into_iter().find(|x| x.name == "wall[0]").unwrap();
        // The near face is `distance` from the origin along the yaw direction.
        let SurfaceShape::Box { half_extents } = wall.shape else { panic!("wall is a box") };
        let dir = nalgebra::Vector3::new(yaw.cos(), yaw.sin(), 0.0);
        let face = wall.pose.trans.dot(&dir) - half_extents.x;
        assert!((face - d).abs() < 1e-12);
        assert!((wall.pose.trans.z + half_extents.z - h).abs() < 1e-12, "top of the wall at its height");
    }
    let chair = Scene::from_file(scenes_dir().join("armchair.toml")).unwrap().sample(3);
    let names: Vec<_> = chair.surfaces().into_iter().map(|s| s.name).collect();
    assert_eq!(names, ["floor", "armchair[0].seat", "armchair[0].left_armrest", "armchair[0].right_armrest"]);
}

#[test]
fn validation_errors_name_the_field() {
    assert_eq!(err("[[wall]]\ndistance = -0.2\n"), "wall[0].distance must be > 0 (got -0.2)");
    assert_eq!(err("[[wall]]\ndistance = 1\n[[wall]]\ndistance = 1\nheight = 0\n"), "wall[1].height must be > 0 (got 0)");
    assert!(err("[[wall]]\ndistance = { min = 0.7, max = 0.5 }\n").starts_with("wall[0].distance range has min 0.7 > max 0.5"));
    assert!(err("[[wall]]\ndistance = { min = -1, max = 0.5 }\n").starts_with("wall[0].distance.min must be > 0"));
    assert!(err("[floor]\nfriction = -1\n").starts_with("floor.friction must be >= 0"));
    assert!(err("[[table]]\nheight = 0.01\n").starts_with("table[0].height must be >= thickness"));
    assert!(err("[[armchair]]\narmrest_width = 0.4\n").starts_with("armchair[0].armrest_width"));
    assert!(err("[[bar]]\nradius = 0\n").starts_with("bar[0].radius must be > 0"));
    // Parser errors name the key.
    let e = err("[[wall]]\ndistance = 0.6\nhieght = 2\n");
    assert!(e.contains("hieght"), "{e}");
    let e = err("[[wall]]\ndistance = \"far\"\n");
    assert!(e.contains("distance"), "{e}");
    let e = err("[[wall]]\nheight = 2\n");
    assert!(e.contains("distance"), "missing field named: {e}");
    // File errors carry the file name.
    let e = Scene::from_file("/nonexistent/scene.toml").unwrap_err();
    assert!(matches!(e, SimError::InFile { .. }) && e.to_string().contains("/nonexistent/scene.toml"));
    assert_eq!(Param::Range { min: 1.0, max: 3.0 }.value(), 2.0);
}
