//! `Sim::step` never allocates: a counting global allocator watches this thread while the
//! simulator steps, in both profiles, with and without the neighbour grid.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use socialforce::scenarios::circle_crossing;
use socialforce::{Profile, Sim, SocialForceConfig};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// The one unsafe block of the workspace: a test allocator that only counts and forwards.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    for (profile, cutoff) in [
        (Profile::PySocialForce, f64::INFINITY),
        (Profile::Corrected, f64::INFINITY),
        (Profile::Corrected, 4.0),
    ] {
        let scene = circle_crossing(60, true);
        let mut cfg = SocialForceConfig {
            profile,
            ..SocialForceConfig::default()
        };
        cfg.social_force.cutoff_distance = cutoff;
        let built = ALLOCATIONS.with(Cell::get);
        let mut sim = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles).unwrap();
        assert!(
            ALLOCATIONS.with(Cell::get) > built,
            "the counter sees construction allocate"
        );
        sim.step(); // the first step may size scratch space
        let before = ALLOCATIONS.with(Cell::get);
        sim.step_n(20);
        let after = ALLOCATIONS.with(Cell::get);
        assert_eq!(
            after - before,
            0,
            "{profile:?} cutoff {cutoff}: {} allocations",
            after - before
        );
    }
}
