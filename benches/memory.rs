//! Memory per hand (`cargo bench --bench memory`): live heap bytes of a World
//! of n hands after planning, per hand, before any keyframe is recorded
//! (keyframes are the hand's output and grow with its duration).

use grasp::Simulation;
use grasp::batch::BatchSpec;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

/// The system allocator, counting live bytes.
struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);

#[expect(
    unsafe_code,
    reason = "a global allocator is an unsafe trait; this one counts and forwards"
)]
// SAFETY: every call is passed to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: `ptr` came from `alloc` above, that is from the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/grasp_study.batch.ron");
    let text = std::fs::read_to_string(path).unwrap();
    for n in [100u32, 1000] {
        let mut spec = BatchSpec::from_ron(&text, path).unwrap();
        spec.count = n;
        let ids: Vec<u32> = (0..n).collect();
        let scene = spec.scene(&ids).unwrap();
        let before = LIVE.load(Ordering::Relaxed);
        let mut sim = Simulation::new(&scene);
        // Tick 0 plans every hand (its path, preshape, closing digits).
        sim.step();
        let after = LIVE.load(Ordering::Relaxed);
        let keyframes: usize = sim
            .world
            .query::<&grasp::ecs::components::Recording>()
            .iter(&sim.world)
            .map(|r| r.keyframes.iter().map(|k| k.angles.capacity() * 4 + 48).sum::<usize>())
            .sum();
        let per_hand = (after - before - keyframes as isize) as f64 / f64::from(n);
        println!(
            "memory: {n} hands, {:.1} KiB per hand besides keyframes",
            per_hand / 1024.0
        );
    }
}
