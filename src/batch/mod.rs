//! Batch runs for grasp data sets: a population of hands (sizes, sides),
//! objects (shapes, sizes, places on the table) and tasks, sampled per hand
//! from (seed, id) alone, run many hands to a World, split into shards by
//! id for many machines and into sub-worlds for the cores of one.
//!
//! `spec.rs` reads a spec and draws its hands, `record.rs` is what a run
//! writes (a line per hand, the summary and its digest), `digest.rs` the
//! checksums, `output.rs` the output directory (written at the end, verified
//! on a rerun, merged), `parallel.rs` the sub-worlds on the threads.

mod digest;
mod output;
mod parallel;
mod record;
mod spec;

pub use digest::FileCheck;
pub use output::{Finished, finished, merge};
pub use record::{BatchHand, BatchSummary, GoalSummary, HANDS_FORMAT_VERSION, spec_digest, to_jsonl};
pub use spec::{
    BATCH_VERSION, BatchSpec, BatchTiming, HandPopulation, MAX_BATCH_HANDS, MAX_HAND_KEYFRAMES, MAX_TICKS,
    ObjectPopulation, Resting, Sampled, Shard, SplitMix64,
};

use crate::ecs::simulation::Simulation;
use crate::error::GraspError;
use crate::io::scene::TaskSpec;
use crate::model::hand::HandDimensions;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Hands per sub-world in a batch, the unit of work a thread takes: about
/// 2.5 MiB of hand state, which stays in this machine's 8 MiB L3 cache
/// across ticks (one World's tiles keep a tile's hands in the cache within
/// a tick, but a World of 10,000 still reads each hand from memory once a
/// tick, about 1.2x slower per hand), and small enough to keep the threads
/// evenly loaded.
pub const SUBWORLD_HANDS: usize = 100;

/// Runs the shard's hands in sub-worlds of [`SUBWORLD_HANDS`] hands, on
/// `threads` threads that each take the next sub-world when done (hands never
/// meet, so the split changes nothing but the speed); the hands come back in
/// id order. Every hand's drawn values are checked first ([`validate`]).
pub fn run(spec: &BatchSpec, shard: Shard, threads: usize) -> Result<(Vec<BatchHand>, BatchSummary), GraspError> {
    run_counting(spec, shard, threads, &AtomicU64::new(0))
}

/// As `run`, adding every hand-tick stepped to `done` as it goes (for a
/// progress bar). A spec error is returned before the first tick.
pub fn run_counting(
    spec: &BatchSpec,
    shard: Shard,
    threads: usize,
    done: &AtomicU64,
) -> Result<(Vec<BatchHand>, BatchSummary), GraspError> {
    let started = std::time::Instant::now();
    validate(spec, shard, threads)?;
    let mut hands = Vec::new();
    // What `hands.jsonl` would hold, for the summary.
    let mut lines = digest::Checked::new(std::io::sink());
    let tally = run_parts(spec, shard, threads, done, |part| {
        for h in &part {
            record::write_line(&mut lines, h).expect("a sink takes every line");
        }
        hands.extend(part);
        Ok(())
    })?;
    let summary = tally.summary(spec, shard, lines.check(), started.elapsed().as_secs_f64());
    Ok((hands, summary))
}

/// Runs `spec`'s `shard` as [`run_counting`] does and writes its results
/// into `dir`: `hands.jsonl` (streamed, sub-world by sub-world, to a
/// temporary) and `summary.json`, each renamed into place at the end,
/// `hands.jsonl` first. On any error nothing new is left in `dir` (and a
/// spec error is found before `dir` is touched).
pub fn run_to_dir(
    spec: &BatchSpec,
    shard: Shard,
    threads: usize,
    done: &AtomicU64,
    dir: &Path,
) -> Result<BatchSummary, GraspError> {
    let started = std::time::Instant::now();
    validate(spec, shard, threads)?;
    let mut staged = output::Staged::create(dir)?;
    let tally = run_parts(spec, shard, threads, done, |part| staged.write(&part))?;
    let summary = tally.summary(spec, shard, staged.check(), started.elapsed().as_secs_f64());
    staged.commit(&summary)?;
    Ok(summary)
}

/// Checks every hand of `spec`'s `shard` as drawn (its sizes, its object's
/// shape and place, with the scene's rules), sub-world by sub-world on
/// `threads` threads, without stepping any: the first hand in id order
/// that drew a value breaking a rule, with the spec's field path and the
/// hand's id (`objects[1].shape.x_m (hand 35)`).
pub fn validate(spec: &BatchSpec, shard: Shard, threads: usize) -> Result<(), GraspError> {
    let parts = Parts::of(spec, shard);
    parallel::in_order(
        threads,
        parts.count(),
        |k| spec.draw_scene(&parts.ids(k)).map(|_| ()),
        |r| r,
    )
}

/// Hand-ticks a run of `spec`'s `shard` steps in all.
pub fn hand_ticks(spec: &BatchSpec, shard: Shard) -> u64 {
    spec.ticks_per_hand().saturating_mul(shard.len(spec.count))
}

/// A shard's ids cut into sub-worlds of [`SUBWORLD_HANDS`], each listed
/// only when it is run.
struct Parts {
    shard: Shard,
    hands: u64,
}

impl Parts {
    fn of(spec: &BatchSpec, shard: Shard) -> Parts {
        Parts {
            shard,
            hands: shard.len(spec.count),
        }
    }

    fn count(&self) -> usize {
        self.hands.div_ceil(SUBWORLD_HANDS as u64) as usize
    }

    /// The ids of sub-world `k`.
    fn ids(&self, k: usize) -> Vec<u32> {
        let start = (k * SUBWORLD_HANDS) as u64;
        (start..self.hands.min(start + SUBWORLD_HANDS as u64))
            .map(|n| self.shard.id(n))
            .collect()
    }
}

/// Runs the shard's sub-worlds on `threads` threads, giving each one's
/// records to `take` in id order; the tally of them all. The first error (in
/// id order) stops the run.
fn run_parts(
    spec: &BatchSpec,
    shard: Shard,
    threads: usize,
    done: &AtomicU64,
    mut take: impl FnMut(Vec<BatchHand>) -> Result<(), GraspError>,
) -> Result<record::Tally, GraspError> {
    let parts = Parts::of(spec, shard);
    let mut tally = record::Tally::default();
    parallel::in_order(
        threads,
        parts.count(),
        |k| run_part(spec, &parts.ids(k), done),
        |r| {
            let (hands, ticks) = r?;
            hands.iter().for_each(|h| tally.add(h));
            tally.ticks += ticks;
            take(hands)
        },
    )?;
    Ok(tally)
}

/// Runs the hands `ids` of `spec` in one World, adding each tick's
/// hand-ticks to `done`: their batch records and the hand-ticks stepped.
fn run_part(spec: &BatchSpec, ids: &[u32], done: &AtomicU64) -> Result<(Vec<BatchHand>, u64), GraspError> {
    let (hands, objects, scene) = spec.draw_scene(ids)?;
    let mut sim = Simulation::new(&scene);
    sim.run_with(|| {
        done.fetch_add(ids.len() as u64, Ordering::Relaxed);
    });
    let report = sim.report();
    let records = ids
        .iter()
        .zip(hands.into_iter().zip(objects))
        .zip(report.hands)
        .map(|((&id, (h, o)), r)| BatchHand {
            id,
            side: h.side,
            hand: HandDimensions {
                length: h.hand_length_m,
                breadth: h.hand_breadth_m,
            },
            object: o.shape,
            object_position_m: o.position_m,
            task: match h.task {
                TaskSpec::Goal(g) => g,
                TaskSpec::Attributes(_) => String::new(),
            },
            report: r,
        })
        .collect();
    Ok((records, sim.total_ticks * ids.len() as u64))
}
