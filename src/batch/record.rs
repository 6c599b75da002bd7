//! What a batch writes: a line of `hands.jsonl` per hand ([`BatchHand`]) and
//! `summary.json` ([`BatchSummary`]), with the digest that says which spec,
//! shard and program the results are of.

use super::digest::{Checked, FileCheck, Fnv1a64};
use super::spec::{BATCH_VERSION, BatchSpec, Shard};
use crate::geometry::shapes::ShapeSpec;
use crate::io::report::HandReport;
use crate::knowledge::{DEFAULT_KNOWLEDGE, DEFAULT_POSTURES, KNOWLEDGE_VERSION};
use crate::model::hand::HandDimensions;
use crate::model::skeleton::Side;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;

/// Version of the `hands.jsonl` line format ([`BatchHand`]) this build writes.
pub const HANDS_FORMAT_VERSION: u32 = 1;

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

/// Counts and speed of a batch run, and what its results are of.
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
    /// Hands by task goal: their outcomes and the share that grasped.
    #[serde(default)]
    pub goals: BTreeMap<String, GoalSummary>,
    /// Wall-clock seconds of the run (the only figure that varies between runs).
    pub wall_s: f64,
    pub hand_ticks_per_second: f64,
    /// The program that wrote the results (its Cargo version).
    pub grasp_version: String,
    /// [`spec_digest`] of the spec the results are of.
    pub spec_digest: String,
    /// What `hands.jsonl` holds, to verify it by.
    pub hands_jsonl: FileCheck,
}

/// One task goal's hands in a batch.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GoalSummary {
    pub hands: usize,
    /// By outcome, as the report names them.
    pub outcomes: BTreeMap<String, usize>,
    /// The share of the goal's hands that grasped (0 to 1).
    pub valid_rate: f64,
}

/// The digest of everything a batch's results depend on but the shard: the
/// spec as parsed (its canonical serialisation, so comments, layout and
/// defaults written out or left out do not count), the program's version,
/// the formats it reads and writes and the embedded knowledge base and
/// posture library the hands run with. FNV-1a, `fnv1a64:` and 16 hex digits.
pub fn spec_digest(spec: &BatchSpec) -> String {
    let mut h = Fnv1a64::new();
    let head = format!(
        "grasp {}\nbatch spec {BATCH_VERSION}\nhands.jsonl {HANDS_FORMAT_VERSION}\nknowledge {KNOWLEDGE_VERSION}\n",
        env!("CARGO_PKG_VERSION")
    );
    h.update(head.as_bytes());
    for library in [DEFAULT_KNOWLEDGE, DEFAULT_POSTURES] {
        h.update(&(library.len() as u64).to_le_bytes());
        h.update(library.as_bytes());
    }
    h.update(serde_json::to_string(spec).expect("a batch spec serialises").as_bytes());
    h.hex()
}

/// The counts of a summary, taken hand by hand.
#[derive(Debug, Default)]
pub(super) struct Tally {
    pub(super) hands: usize,
    pub(super) ticks: u64,
    outcomes: BTreeMap<String, usize>,
    grasps: BTreeMap<String, usize>,
    goals: BTreeMap<String, GoalSummary>,
}

impl Tally {
    pub(super) fn add(&mut self, h: &BatchHand) {
        self.hands += 1;
        // Keyed by the names the report writes ("" when no rule fired).
        let outcome = h.report.outcome.to_string();
        let goal = self.goals.entry(h.task.clone()).or_default();
        goal.hands += 1;
        *goal.outcomes.entry(outcome.clone()).or_insert(0) += 1;
        *self.outcomes.entry(outcome).or_insert(0) += 1;
        *self
            .grasps
            .entry(h.report.grasp.map(|g| g.to_string()).unwrap_or_default())
            .or_insert(0) += 1;
    }

    /// The summary of a run of `spec`'s `shard` whose `hands.jsonl` is `file`.
    pub(super) fn summary(self, spec: &BatchSpec, shard: Shard, file: FileCheck, wall_s: f64) -> BatchSummary {
        let head = Head {
            name: spec.name.clone(),
            seed: spec.seed,
            grasp_version: env!("CARGO_PKG_VERSION").to_string(),
            spec_digest: spec_digest(spec),
        };
        self.summary_of(head, shard, file, wall_s)
    }

    /// The summary of results of the batch `head` names.
    pub(super) fn summary_of(mut self, head: Head, shard: Shard, file: FileCheck, wall_s: f64) -> BatchSummary {
        let grasped = crate::io::Outcome::Grasped.to_string();
        for g in self.goals.values_mut() {
            g.valid_rate = g.outcomes.get(&grasped).copied().unwrap_or(0) as f64 / g.hands.max(1) as f64;
        }
        BatchSummary {
            name: head.name,
            seed: head.seed,
            shard,
            hands: self.hands,
            ticks: self.ticks,
            outcomes: self.outcomes,
            grasps: self.grasps,
            goals: self.goals,
            wall_s,
            hand_ticks_per_second: self.ticks as f64 / wall_s.max(1e-9),
            grasp_version: head.grasp_version,
            spec_digest: head.spec_digest,
            hands_jsonl: file,
        }
    }
}

/// Which batch a summary is of.
pub(super) struct Head {
    pub(super) name: String,
    pub(super) seed: u64,
    pub(super) grasp_version: String,
    pub(super) spec_digest: String,
}

impl Head {
    pub(super) fn of(s: &BatchSummary) -> Head {
        Head {
            name: s.name.clone(),
            seed: s.seed,
            grasp_version: s.grasp_version.clone(),
            spec_digest: s.spec_digest.clone(),
        }
    }
}

/// Writes hand `h`'s line of `hands.jsonl`.
pub(super) fn write_line<W: Write>(out: &mut Checked<W>, h: &BatchHand) -> std::io::Result<()> {
    serde_json::to_writer(&mut *out, h).map_err(std::io::Error::other)?;
    out.write_all(b"\n")
}

/// The JSON lines of hands, one per hand, in the order given.
pub fn to_jsonl(hands: &[BatchHand]) -> String {
    hands
        .iter()
        .map(|h| serde_json::to_string(h).expect("a batch hand serialises") + "\n")
        .collect()
}
