//! Batch runs for grasp data sets: a population of hands (sizes, sides),
//! objects (shapes, sizes, places on the table) and tasks, sampled per hand
//! from (seed, id) alone, run many hands to a World, split into shards by
//! id for many machines and into sub-worlds for the cores of one.

mod spec;

pub use spec::{BATCH_VERSION, BatchSpec, BatchTiming, HandPopulation, ObjectPopulation, Sampled, Shard, SplitMix64};

use crate::ecs::simulation::Simulation;
use crate::error::GraspError;
use crate::geometry::shapes::ShapeSpec;
use crate::io::report::HandReport;
use crate::io::scene::{HandSpec, ObjectSpec, TaskSpec};
use crate::model::hand::HandDimensions;
use crate::model::skeleton::Side;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// One hand of a batch: its id, what was drawn for it, and its report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BatchHand {
    pub id: u32,
    pub side: Side,
    pub hand: HandDimensions,
    pub object: ShapeSpec,
    pub object_position_m: (f32, f32, f32),
    pub task: String,
    pub report: HandReport,
}

/// Counts and speed of a batch run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BatchSummary {
    pub name: String,
    pub seed: u64,
    pub shard: Shard,
    pub hands: usize,
    /// Hand-ticks stepped: hands x ticks per hand.
    pub ticks: u64,
    /// Hands by outcome and by grasp kind ("" when no rule fired).
    pub outcomes: BTreeMap<String, usize>,
    pub grasps: BTreeMap<String, usize>,
    /// Wall-clock seconds of the run (the only figure that varies between runs).
    pub wall_s: f64,
    pub hand_ticks_per_second: f64,
}

/// Runs the shard's hands in sub-worlds of [`SUBWORLD_HANDS`] hands, on
/// `threads` threads that each take the next sub-world when done (hands never
/// meet, so the split changes nothing but the speed); the hands come back in
/// id order.
pub fn run(spec: &BatchSpec, shard: Shard, threads: usize) -> Result<(Vec<BatchHand>, BatchSummary), GraspError> {
    run_counting(spec, shard, threads, &AtomicU64::new(0))
}

/// Hand-ticks a run of `spec`'s `shard` steps in all.
pub fn hand_ticks(spec: &BatchSpec, shard: Shard) -> u64 {
    crate::io::scene::tick_count(spec.timing.duration_s, spec.timing.tick_rate_hz)
        * shard.ids(spec.count).count() as u64
}

/// One sub-world's hands and hand-ticks, or why its scene could not be built.
type PartResult = Result<(Vec<BatchHand>, u64), GraspError>;

/// Hands per sub-world in a batch, the unit of work a thread takes: about
/// 2.5 MiB of hand state, which stays in this machine's 8 MiB L3 cache
/// across ticks (one World's tiles keep a tile's hands in the cache within
/// a tick, but a World of 10,000 still reads each hand from memory once a
/// tick, about 1.2x slower per hand), and small enough to keep the threads
/// evenly loaded.
pub const SUBWORLD_HANDS: usize = 100;

/// As `run`, adding every hand-tick stepped to `done` as it goes (for a
/// progress bar). When sub-worlds fail (a spec error), the first one's
/// error (in id order) is returned, whichever thread met it.
pub fn run_counting(
    spec: &BatchSpec,
    shard: Shard,
    threads: usize,
    done: &AtomicU64,
) -> Result<(Vec<BatchHand>, BatchSummary), GraspError> {
    let started = std::time::Instant::now();
    let ids: Vec<u32> = shard.ids(spec.count).collect();
    let threads = threads.clamp(1, ids.len().max(1));
    // Sub-worlds small enough that their hands stay in the caches, taken by
    // the threads from a shared counter as each finishes the last.
    let parts: Vec<&[u32]> = ids.chunks(SUBWORLD_HANDS).collect();
    let next = AtomicUsize::new(0);
    let mut results: Vec<(usize, PartResult)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(part) = parts.get(k) else { break out };
                        out.push((k, run_part(spec, part, done)));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a batch worker"))
            .collect()
    });
    // In sub-world order, so the error reported does not depend on the threads.
    results.sort_by_key(|(k, _)| *k);
    let mut hands = Vec::with_capacity(ids.len());
    let mut ticks = 0;
    for (_, r) in results {
        let (h, t) = r?;
        hands.extend(h);
        ticks += t;
    }
    hands.sort_by_key(|h| h.id);
    let summary = summarize(
        &spec.name,
        spec.seed,
        shard,
        &hands,
        ticks,
        started.elapsed().as_secs_f64(),
    );
    Ok((hands, summary))
}

/// Runs the hands `part` of `spec` in one World, adding each tick's
/// hand-ticks to `done`: their batch records and the hand-ticks stepped.
fn run_part(spec: &BatchSpec, part: &[u32], done: &AtomicU64) -> PartResult {
    let drawn: Vec<(HandSpec, ObjectSpec)> = part.iter().map(|&id| spec.draw(id)).collect();
    let scene = spec.scene_of(&drawn)?;
    let mut sim = Simulation::new(&scene);
    sim.run_with(|| {
        done.fetch_add(part.len() as u64, Ordering::Relaxed);
    });
    let report = sim.report();
    let hands = part
        .iter()
        .zip(drawn)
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
    Ok((hands, sim.total_ticks * part.len() as u64))
}

/// The summary of `hands`: counts per outcome and grasp kind, and the speed.
fn summarize(name: &str, seed: u64, shard: Shard, hands: &[BatchHand], ticks: u64, wall_s: f64) -> BatchSummary {
    let mut outcomes = BTreeMap::new();
    let mut grasps = BTreeMap::new();
    for h in hands {
        // Keyed by the names the report writes ("" when no rule fired).
        *outcomes.entry(h.report.outcome.to_string()).or_insert(0) += 1;
        *grasps
            .entry(h.report.grasp.map(|g| g.to_string()).unwrap_or_default())
            .or_insert(0) += 1;
    }
    BatchSummary {
        name: name.to_string(),
        seed,
        shard,
        hands: hands.len(),
        ticks,
        outcomes,
        grasps,
        wall_s,
        hand_ticks_per_second: ticks as f64 / wall_s.max(1e-9),
    }
}

/// The JSON lines of hands, one per hand, in the order given.
pub fn to_jsonl(hands: &[BatchHand]) -> String {
    hands
        .iter()
        .map(|h| serde_json::to_string(h).expect("a batch hand serialises") + "\n")
        .collect()
}

/// Joins shard outputs: every DIR/hands.jsonl, by id (an id twice is an
/// error), and a summary of them all, into OUT.
pub fn merge(dirs: &[std::path::PathBuf], out: &std::path::Path) -> Result<BatchSummary, GraspError> {
    let mut hands: Vec<BatchHand> = Vec::new();
    let mut first: Option<BatchSummary> = None;
    let (mut ticks, mut wall_s) = (0u64, 0f64);
    for dir in dirs {
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read_to_string(&p).map_err(|e| GraspError::io(&p, e))
        };
        let summary: BatchSummary = serde_json::from_str(&read("summary.json")?).map_err(|e| {
            GraspError::invalid(
                &dir.join("summary.json").display().to_string(),
                "summary",
                e.to_string(),
            )
        })?;
        if let Some(f) = &first
            && (f.name != summary.name || f.seed != summary.seed)
        {
            return Err(GraspError::invalid(
                &dir.display().to_string(),
                "summary",
                format!(
                    "is of batch {:?} seed {}, not {:?} seed {}",
                    summary.name, summary.seed, f.name, f.seed
                ),
            ));
        }
        ticks += summary.ticks;
        wall_s += summary.wall_s;
        first.get_or_insert(summary);
        let origin = dir.join("hands.jsonl").display().to_string();
        for (k, line) in read("hands.jsonl")?.lines().enumerate() {
            let h: BatchHand = serde_json::from_str(line)
                .map_err(|e| GraspError::invalid(&origin, format!("line {}", k + 1), e.to_string()))?;
            hands.push(h);
        }
    }
    hands.sort_by_key(|h| h.id);
    if let Some(w) = hands.windows(2).find(|w| w[0].id == w[1].id) {
        return Err(GraspError::invalid(
            "merge",
            "hands",
            format!("hand {} is in two shards", w[0].id),
        ));
    }
    let first = first.expect("merge has at least one directory");
    let summary = summarize(&first.name, first.seed, Shard::ALL, &hands, ticks, wall_s);
    crate::io::files::write_atomic(&out.join("hands.jsonl"), to_jsonl(&hands).as_bytes())?;
    crate::io::files::write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary)
            .expect("summary serialises")
            .as_bytes(),
    )?;
    Ok(summary)
}
