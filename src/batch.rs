//! Batch runs for grasp data sets: a population of hands (sizes, sides),
//! objects (shapes, sizes, places on the table) and tasks, sampled per hand
//! from (seed, id) alone, run many hands to a World, split into shards by
//! id for many machines and into sub-worlds for the cores of one.

use crate::ecs::simulation::Simulation;
use crate::error::{GraspError, parse_ron};
use crate::geometry::shapes::{ShapeDraw, ShapeSpec};
use crate::io::report::HandReport;
use crate::io::scene::{HandSpec, ObjectSpec, Scene, SceneSpec, TaskSpec};
use crate::knowledge::KnowledgeBase;
use crate::knowledge::postures::PostureLibrary;
use crate::model::hand::HandDimensions;
use crate::model::skeleton::Side;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

/// Batch spec format version this build reads.
pub const BATCH_VERSION: u32 = 1;

/// A number drawn per hand: fixed, uniform in a range, or one of a list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Sampled {
    Fixed(f32),
    Range { min: f32, max: f32 },
    OneOf(Vec<f32>),
}

impl Sampled {
    fn draw(&self, rng: &mut SplitMix64) -> f32 {
        match self {
            Sampled::Fixed(v) => *v,
            Sampled::Range { min, max } => min + (max - min) * rng.unit(),
            Sampled::OneOf(v) => v[rng.below(v.len())],
        }
    }

    fn check(&self, field: &str, origin: &str) -> Result<(), GraspError> {
        let bad = |rule: String| Err(GraspError::invalid(origin, field, rule));
        match self {
            Sampled::Fixed(v) if !v.is_finite() => bad(format!("must be finite, got {v}")),
            Sampled::Range { min, max } if !(min.is_finite() && max.is_finite() && min <= max) => {
                bad(format!("needs finite min <= max, got ({min}, {max})"))
            }
            Sampled::OneOf(v) if v.is_empty() || !v.iter().all(|x| x.is_finite()) => {
                bad("must list one or more finite numbers".into())
            }
            _ => Ok(()),
        }
    }
}

/// Scene timing shared by every hand of a batch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchTiming {
    pub duration_s: f32,
    pub reach_fraction: f32,
    pub tick_rate_hz: f32,
    pub keyframe_rate_hz: f32,
    pub apex_height_m: f32,
}

impl Default for BatchTiming {
    fn default() -> Self {
        BatchTiming {
            duration_s: 2.0,
            reach_fraction: 0.6,
            tick_rate_hz: 60.0,
            keyframe_rate_hz: 30.0,
            apex_height_m: 0.25,
        }
    }
}

/// The hands to draw from. A left hand is the right one mirrored (z -> -z):
/// its shoulder, start and object are mirrored too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandPopulation {
    pub sides: Vec<Side>,
    pub hand_length_m: Sampled,
    pub hand_breadth_m: Sampled,
    pub upper_arm_m: Sampled,
    pub forearm_m: Sampled,
    /// For a right hand, world metres.
    pub shoulder_m: (f32, f32, f32),
    /// Wrist start on the table (x, z) for a right hand, metres.
    pub start_m: (f32, f32),
}

/// Objects to draw from: one of them per hand, standing on the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectPopulation {
    /// Its shape, each dimension drawn.
    pub shape: ShapeDraw<Sampled>,
    /// Centre on the table (x, z) for a right hand, metres.
    pub x_m: Sampled,
    pub z_m: Sampled,
    #[serde(default = "zero")]
    pub yaw_deg: Sampled,
    #[serde(default)]
    pub material: Option<String>,
    /// The tasks this object is used for; one is drawn per hand.
    pub tasks: Vec<String>,
}

fn zero() -> Sampled {
    Sampled::Fixed(0.0)
}

/// A batch: `count` hands with ids 0..count, each drawn from (seed, id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    pub version: u32,
    pub name: String,
    pub seed: u64,
    pub count: u32,
    #[serde(default)]
    pub timing: BatchTiming,
    pub hands: HandPopulation,
    pub objects: Vec<ObjectPopulation>,
}

/// SplitMix64 (Steele, Lea & Flood 2014): the per-hand random stream.
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The stream of hand `id` of a batch seeded `seed`.
    pub fn for_hand(seed: u64, id: u32) -> SplitMix64 {
        let mut s = SplitMix64(seed ^ (u64::from(id) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        s.next();
        s
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Which hands a run takes: ids with id mod `count` == `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses "i/n".
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text.split_once('/').ok_or_else(|| format!("{text:?} is not i/n"))?;
        let (index, count): (u32, u32) = (
            i.trim().parse().map_err(|_| format!("{i:?} is not a shard index"))?,
            n.trim().parse().map_err(|_| format!("{n:?} is not a shard count"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: needs 0 <= i < n"));
        }
        Ok(Shard { index, count })
    }

    pub fn ids(self, total: u32) -> impl Iterator<Item = u32> {
        (self.index..total).step_by(self.count as usize)
    }
}

impl BatchSpec {
    /// Parses and checks a batch spec; a syntax error gives file:line:column.
    pub fn from_ron(text: &str, origin: &str) -> Result<BatchSpec, GraspError> {
        let spec: BatchSpec = parse_ron(text, origin)?;
        let bad = |field: &str, rule: &str| Err(GraspError::invalid(origin, field, rule));
        if spec.version != BATCH_VERSION {
            return bad("version", &format!("must be {BATCH_VERSION}, got {}", spec.version));
        }
        if spec.count == 0 {
            return bad("count", "must be at least 1");
        }
        if spec.hands.sides.is_empty() {
            return bad("hands.sides", "must list Right, Left or both");
        }
        let h = &spec.hands;
        for (f, s) in [
            ("hands.hand_length_m", &h.hand_length_m),
            ("hands.hand_breadth_m", &h.hand_breadth_m),
            ("hands.upper_arm_m", &h.upper_arm_m),
            ("hands.forearm_m", &h.forearm_m),
        ] {
            s.check(f, origin)?;
        }
        if spec.objects.is_empty() {
            return bad("objects", "must list one or more object populations");
        }
        let kb = KnowledgeBase::default_base();
        for (k, o) in spec.objects.iter().enumerate() {
            let f = |name: &str| format!("objects[{k}].{name}");
            for (name, dimension) in o.shape.fields() {
                dimension.check(&f(&format!("shape.{name}")), origin)?;
            }
            o.x_m.check(&f("x_m"), origin)?;
            o.z_m.check(&f("z_m"), origin)?;
            o.yaw_deg.check(&f("yaw_deg"), origin)?;
            if o.tasks.is_empty() {
                return bad(&f("tasks"), "must name one or more task goals");
            }
            for (t, goal) in o.tasks.iter().enumerate() {
                if kb.task(goal).is_none() {
                    let known: Vec<&str> = kb.tasks.keys().map(String::as_str).collect();
                    return Err(GraspError::invalid(
                        origin,
                        format!("objects[{k}].tasks[{t}]"),
                        format!("unknown task goal {goal:?}; known goals: {}", known.join(", ")),
                    ));
                }
            }
        }
        Ok(spec)
    }

    /// The hand and object of hand `id`, drawn from (seed, id) alone.
    pub fn draw(&self, id: u32) -> (HandSpec, ObjectSpec) {
        let mut rng = SplitMix64::for_hand(self.seed, id);
        let h = &self.hands;
        let side = h.sides[rng.below(h.sides.len())];
        let mirror = if side == Side::Left { -1.0 } else { 1.0 };
        let length = h.hand_length_m.draw(&mut rng);
        // A breadth below the length, as hands have.
        let breadth = h.hand_breadth_m.draw(&mut rng).min(0.95 * length);
        let (upper, fore) = (h.upper_arm_m.draw(&mut rng), h.forearm_m.draw(&mut rng));
        let o = &self.objects[rng.below(self.objects.len())];
        let shape = o.shape.draw(|d| d.draw(&mut rng));
        let half_height = shape.standing_half_height_m();
        let (x, z, yaw) = (o.x_m.draw(&mut rng), o.z_m.draw(&mut rng), o.yaw_deg.draw(&mut rng));
        let task = o.tasks[rng.below(o.tasks.len())].clone();
        let object = ObjectSpec {
            name: format!("object_{id}"),
            shape,
            position_m: (x, half_height, mirror * z),
            rotation_deg: (0.0, mirror * yaw, 0.0),
            mass_kg: None,
            material: o.material.clone(),
        };
        let (sx, sy, sz) = h.shoulder_m;
        let hand = HandSpec {
            name: format!("hand_{id}"),
            side,
            hand_length_m: length,
            hand_breadth_m: breadth,
            upper_arm_m: upper,
            forearm_m: fore,
            shoulder_m: (sx, sy, mirror * sz),
            facing_deg: 0.0,
            start_m: (h.start_m.0, mirror * h.start_m.1),
            start_yaw_deg: 0.0,
            path_m: Vec::new(),
            object: object.name.clone(),
            task: TaskSpec::Goal(task),
        };
        (hand, object)
    }

    /// One scene with the given hands, each with its own object.
    pub fn scene(&self, ids: &[u32]) -> Result<Scene, GraspError> {
        let drawn: Vec<(HandSpec, ObjectSpec)> = ids.iter().map(|&id| self.draw(id)).collect();
        self.scene_of(&drawn)
    }

    /// One scene of hands already drawn.
    fn scene_of(&self, drawn: &[(HandSpec, ObjectSpec)]) -> Result<Scene, GraspError> {
        let (hands, objects): (Vec<HandSpec>, Vec<ObjectSpec>) = drawn.iter().cloned().unzip();
        let t = &self.timing;
        let spec = SceneSpec {
            name: self.name.clone(),
            duration_s: t.duration_s,
            reach_fraction: t.reach_fraction,
            tick_rate_hz: t.tick_rate_hz,
            keyframe_rate_hz: t.keyframe_rate_hz,
            apex_height_m: t.apex_height_m,
            close_speed_deg_s: 360.0,
            knowledge: None,
            postures: None,
            objects,
            hands,
        };
        Scene::validate(
            &spec,
            &format!("batch {}", self.name),
            KnowledgeBase::default_base(),
            PostureLibrary::default_library(),
        )
    }
}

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
    let next = std::sync::atomic::AtomicUsize::new(0);
    let run_part = |part: &[u32]| -> PartResult {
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
    };
    let mut results: Vec<(usize, PartResult)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(part) = parts.get(k) else { break out };
                        out.push((k, run_part(part)));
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
