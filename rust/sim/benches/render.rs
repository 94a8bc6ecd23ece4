//! Criterion benchmark of one 640 x 480 frame of the standing humanoid on the floor scene
//! (tracking camera, overlays: contact arrows, CoM, ZMP, support polygon). Prints the size.

#[path = "../tests/fixture/mod.rs"]
mod fixture;

use contactgym_sim::{Camera, Overlay, Renderer};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let w = fixture::standing_world(&fixture::scene("floor"), 30);
    let (width, height) = (640, 480);
    let mut r = Renderer::new(width, height).unwrap();
    let mut o = Overlay::default();
    o.update_from_world(&w, Some([0.0, 0.0, 0.0]), 1.0);
    let cam = Camera::default();
    r.render(&w, &cam, Some(&o)).unwrap();
    eprintln!(
        "render.frame standing: {width} x {height}, {} triangles tessellated ({} rasterized), {} robot colliders, {} surfaces, {} contact arrows",
        r.triangles(),
        r.rasterized(),
        w.ncolliders(),
        w.surfaces().len(),
        r.arrows()
    );
    c.bench_function("render.frame/standing/640x480", |b| {
        b.iter(|| {
            r.render(&w, &cam, Some(&o)).unwrap();
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
