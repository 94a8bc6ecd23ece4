//! The control tick does not allocate once the stack shape is set up
//! (DESIGN: no heap allocation inside a control tick). A counting global
//! allocator wraps the system one for this test binary only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use contactgym_control::stacks::{humanoid_standing, stack_a};
use contactgym_dynamics::Model;
use nalgebra::DVector;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_ticks_of_stack_a_allocate_nothing() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/humanoid/humanoid.urdf");
    let model = Arc::new(Model::from_urdf_file(path, true).unwrap());
    let q = humanoid_standing(&model).unwrap();
    let v = DVector::zeros(model.nv);
    let mut ctrl = stack_a(&model, &q).unwrap();
    // Warm-up: shapes, workspaces, cone facets.
    for _ in 0..5 {
        ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..100 {
        ctrl.compute(q.as_slice(), v.as_slice()).unwrap();
    }
    let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(n, 0, "{n} allocations in 100 ticks");
}
