//! The native solver allocates nothing after setup for a given shape: a
//! counting allocator watches warm and cold solves of a moving target.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::moving::MovingTarget;
use contactgym_hqp::{ActiveSetSolver, Options, Status};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

#[test]
fn solves_allocate_nothing_after_setup() {
    let mut seq = MovingTarget::new(30, 3);
    let mut solver = ActiveSetSolver::new(Options {
        damping: vec![0.0, 0.01, 0.0],
        ..Options::default()
    });
    solver.solve(&seq.h).unwrap();
    let mut changes = 0;
    let count = allocations(|| {
        for t in 0..300 {
            seq.set_tick(t);
            if t % 50 == 0 {
                solver.reset();
            }
            let s = solver.solve(&seq.h).unwrap();
            assert_eq!(s.status, Status::Optimal);
            changes += s.iterations;
        }
    });
    assert!(changes > 50, "the solves must change the active set ({changes})");
    assert_eq!(count, 0, "{count} allocations after setup");
    // A new shape sets up a new workspace, which does allocate.
    let other = MovingTarget::new(31, 3);
    assert!(allocations(|| {
        solver.solve(&other.h).unwrap();
    }) > 0);
}

/// The least-norm level solved on its own (after a solve whose anti-cycling
/// rule kept rows, see `degenerate_split.rs`) allocates nothing either.
#[test]
fn least_norm_level_allocates_nothing() {
    let (before, after) = (common::standing_split("tick0434.json"), common::standing_split("tick0435.json"));
    let mut solver = ActiveSetSolver::new(Options::default());
    solver.solve(&before).unwrap();
    let mut norm = 0.0;
    let count = allocations(|| {
        for h in [&after, &before, &after] {
            norm = solver.solve(h).unwrap().x.norm();
        }
    });
    // 100.7219 is the cascade's least-norm |x| on tick 435; the active search alone stops at 117.1.
    assert!((norm - 100.7219).abs() < 1e-3, "|x| {norm}");
    assert_eq!(count, 0, "{count} allocations after setup");
}
