//! A frame allocates nothing once the renderer has drawn the scene once (its framebuffer,
//! depth buffer, triangle and hull buffers are reused). The counting global allocator
//! of rust/control/tests/alloc wraps the system one for this test binary only.

#[path = "../../control/tests/alloc/mod.rs"]
mod alloc;
mod fixture;

use contactgym_sim::{Camera, Overlay, Renderer};

#[test]
fn frames_after_the_first_allocate_nothing() {
    let w = fixture::standing_world(&fixture::scene("armchair"), 30);
    let mut r = Renderer::new(320, 240).unwrap();
    let mut o = Overlay::default();
    let mut out = vec![0u8; 320 * 240 * 3];
    o.update_from_world(&w, Some([0.0, 0.0, 0.0]), 1.0);
    r.render_into(&w, &Camera::default(), Some(&o), &mut out).unwrap();
    let before = alloc::allocations();
    for k in 0..20 {
        o.update_from_world(&w, Some([0.01 * k as f64, 0.0, 0.0]), 1.0);
        let cam = if k % 2 == 0 { Camera::track(10.0 * k as f64, 20.0, 3.0) } else { Camera::fixed([2.0, 1.0, 1.5], [0.0, 0.0, 0.7]) };
        r.render_into(&w, &cam, Some(&o), &mut out).unwrap();
    }
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 20 frames");
    assert!(r.arrows() > 0 && !o.support.is_empty());
}
