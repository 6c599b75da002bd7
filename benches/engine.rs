//! Speed of the engine (`cargo bench --bench engine`): hand-ticks per second
//! with 1 to 10,000 hands in one World, in the reach phase and in the wrap
//! phase (a window of 40 ticks of the scene each; in tiles of 64 hands, and
//! in one tile for comparison), the planning tick per hand, and the latency of one complete grasp (plan, 2 s at 60 Hz, write
//! the sequence). Hands come from `scenes/grasp_study.batch.ron` (power grasps
//! of bars and boxes); the batch runs the coverage study
//! (`scenes/coverage.batch.ron`), planning included.

use grasp::Simulation;
use grasp::batch::BatchSpec;
use grasp::ecs::TILE_HANDS;
use grasp::ecs::components::SimClock;

fn main() {
    divan::main();
}

fn study(count: u32) -> BatchSpec {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/grasp_study.batch.ron");
    let mut spec = BatchSpec::from_ron(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    spec.count = count;
    spec
}

/// A World of `n` hands stepped to `tick` (planning is tick 0; the reach
/// runs to tick 72 of 121).
fn world_at(n: u32, tick: u64) -> Simulation {
    let ids: Vec<u32> = (0..n).collect();
    let mut sim = Simulation::new(&study(n).scene(&ids).unwrap());
    while sim.world.resource::<SimClock>().tick < tick {
        sim.step();
    }
    sim
}

/// Ticks in one sample: every sample times the same window of the scene
/// (a fresh World each, built outside the timing), so samples and hand
/// counts compare like for like.
const WINDOW: u32 = 40;

/// `WINDOW` ticks of `n` hands from `from` in tiles of `tile` hands
/// (counter: hand-ticks).
fn window(bencher: divan::Bencher, n: u32, from: u64, tile: usize) {
    bencher
        .counter(divan::counter::ItemsCount::new(n * WINDOW))
        .with_inputs(|| {
            let mut sim = world_at(n, from);
            sim.set_tile_hands(tile);
            sim
        })
        .bench_local_values(|mut sim| {
            for _ in 0..WINDOW {
                sim.step();
            }
            sim
        });
}

/// Ticks 5-44 of `n` hands, all reaching.
#[divan::bench(args = [1, 100, 1000, 10000], sample_count = 5, sample_size = 1)]
fn reach_tick(bencher: divan::Bencher, n: u32) {
    window(bencher, n, 5, TILE_HANDS);
}

/// Ticks 74-113 of `n` hands: closing until each digit touches, then holding.
#[divan::bench(args = [1, 100, 1000, 10000], sample_count = 5, sample_size = 1)]
fn wrap_tick(bencher: divan::Bencher, n: u32) {
    window(bencher, n, 74, TILE_HANDS);
}

/// As `reach_tick`, every system sweeping all the hands (one tile): what
/// the tiles are measured against.
#[divan::bench(args = [100, 10000], sample_count = 3, sample_size = 1)]
fn reach_tick_one_tile(bencher: divan::Bencher, n: u32) {
    window(bencher, n, 5, usize::MAX);
}

/// As `wrap_tick`, in one tile.
#[divan::bench(args = [100, 10000], sample_count = 3, sample_size = 1)]
fn wrap_tick_one_tile(bencher: divan::Bencher, n: u32) {
    window(bencher, n, 74, usize::MAX);
}

/// Tick 0 of `n` hands: each infers its grasp and plans it (the opposition
/// search, the reach, the preshape; counter: hands).
#[divan::bench(args = [100, 10000], sample_count = 3, sample_size = 1)]
fn planning_tick(bencher: divan::Bencher, n: u32) {
    bencher
        .counter(divan::counter::ItemsCount::new(n))
        .with_inputs(|| world_at(n, 0))
        .bench_local_values(|mut sim| {
            sim.step();
            sim
        });
}

/// One complete grasp: plan, 2 s at 60 Hz, the sequence written to RON.
#[divan::bench(sample_count = 20, sample_size = 1)]
fn complete_grasp() -> usize {
    let scene = grasp::io::Scene::from_ron(
        grasp::io::DEMO_SCENE,
        grasp::io::DEMO_SCENE_NAME,
        grasp::io::Libraries::embedded(),
    )
    .unwrap();
    let mut sim = Simulation::new(&scene);
    sim.run();
    sim.sequences()[0].1.to_ron().len()
}

/// The coverage study (`scenes/coverage.batch.ron`, issue 15: every goal of
/// the knowledge base at its sizes, poses and placements, hands from the 5th
/// to the 95th percentile, both sides) as `grasp batch` runs it on
/// `threads` threads, planning included: its first 400 hands (counter:
/// hand-ticks, 121 a hand).
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn coverage_batch(bencher: divan::Bencher, threads: usize) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/coverage.batch.ron");
    let mut spec = BatchSpec::from_ron(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    spec.count = 400;
    let ticks = grasp::batch::hand_ticks(&spec, grasp::batch::Shard::ALL);
    bencher.counter(divan::counter::ItemsCount::new(ticks)).bench(|| {
        grasp::batch::run(&spec, grasp::batch::Shard::ALL, threads)
            .unwrap()
            .1
            .hands
    });
}
