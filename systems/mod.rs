//! The per-tick pipeline: one system per file, in run order. `GraspSystems` is
//! the single set enum; `build_schedule` chains its variants once, with
//! ambiguity detection as an error and the single-threaded executor.
//!
//! A tick runs the schedule once per tile of hands ([`HandTiles`], at most
//! [`TILE_HANDS`] hands each): every system visits the current tile's hands
//! only, so a tile passes through all eight stages while its data is still
//! in the cache: a large World reads each hand's data from memory once a
//! tick, not once per stage.
//!
//! The per-tick systems visit a tile's hands with `par_iter`: serially in the
//! default build, over bevy's compute pool with the `bevy-multi-threaded`
//! feature. Hands are independent (a joint or segment belongs to one hand),
//! so any tiling and either build give the same bytes. They work on each
//! hand's state vector (`HandState`, on the hand); PropagatePoses writes it
//! out to the joint entities.

use crate::components::HandState;
use bevy_ecs::change_detection::Tick;
use bevy_ecs::entity::{EntityIndexSet, EntitySetIterator, UniqueEntitySlice, UniqueEntityVec};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, SingleThreadedExecutor};

pub mod capture_keyframe;
pub mod follow_trajectory;
pub mod infer_rules;
pub mod preshape;
pub mod propagate_poses;
pub mod search_opposition;
pub mod solve_ik;
pub mod wrap_contact;

/// The stages of one tick, in order:
/// 1. InferRules: task + object attributes -> opposition, grasp kind, VFs, fired rule
/// 2. SearchOpposition: choice -> opposable pair, target wrist pose, trajectory
/// 3. FollowTrajectory: advance along the spline -> desired wrist pose
/// 4. SolveIk: arm angles that meet that pose (position and orientation)
/// 5. Preshape: fingers toward the grasp's shape while travelling
/// 6. WrapContact: on arrival, close digits proximal -> distal until contact
/// 7. PropagatePoses: global poses of joints and segments down the tree
/// 8. CaptureKeyframe: record the state vector at constant intervals
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GraspSystems {
    InferRules,
    SearchOpposition,
    FollowTrajectory,
    SolveIk,
    Preshape,
    WrapContact,
    PropagatePoses,
    CaptureKeyframe,
}

/// The whole pipeline as one schedule.
pub fn build_schedule() -> Schedule {
    let mut schedule = Schedule::default();
    schedule.set_build_settings(ScheduleBuildSettings {
        ambiguity_detection: LogLevel::Error,
        ..Default::default()
    });
    schedule.set_executor(SingleThreadedExecutor::new());
    schedule.configure_sets(
        (
            GraspSystems::InferRules,
            GraspSystems::SearchOpposition,
            GraspSystems::FollowTrajectory,
            GraspSystems::SolveIk,
            GraspSystems::Preshape,
            GraspSystems::WrapContact,
            GraspSystems::PropagatePoses,
            GraspSystems::CaptureKeyframe,
        )
            .chain(),
    );
    schedule.add_systems((
        infer_rules::infer_rules.in_set(GraspSystems::InferRules),
        search_opposition::search_opposition.in_set(GraspSystems::SearchOpposition),
        follow_trajectory::follow_trajectory.in_set(GraspSystems::FollowTrajectory),
        solve_ik::solve_ik.in_set(GraspSystems::SolveIk),
        preshape::preshape.in_set(GraspSystems::Preshape),
        wrap_contact::wrap_contact.in_set(GraspSystems::WrapContact),
        propagate_poses::propagate_poses.in_set(GraspSystems::PropagatePoses),
        capture_keyframe::capture_keyframe.in_set(GraspSystems::CaptureKeyframe),
    ));
    schedule
}

/// Hands per tile. A tile's working set (about 25 KiB a hand) stays well
/// inside the last-level cache, and the schedule's fixed cost per run is
/// spread over enough hands to vanish.
pub const TILE_HANDS: usize = 64;

/// The hands the schedule runs over, in tiles, and the tile it is running
/// over now. [`crate::simulation::Simulation::step`] selects each tile in
/// turn and runs the schedule on it; the systems visit
/// [`HandTiles::current`] only. A World the schedule runs on needs this
/// resource ([`crate::simulation::Simulation::new`] inserts it), and a hand
/// it does not list is not simulated.
#[derive(Resource, Debug)]
pub struct HandTiles {
    hands: UniqueEntityVec,
    size: usize,
    current: usize,
    /// Per tile, the change tick of PropagatePoses' last run over it (None:
    /// never): a system's own last run is the previous tile's, so a change
    /// made to a hand between ticks is detected against its tile's.
    propagated: Vec<Option<Tick>>,
}

impl HandTiles {
    /// The hands (each once, in the given order) in tiles of `size` (at least 1).
    pub fn new(hands: impl IntoIterator<Item = Entity>, size: usize) -> HandTiles {
        let unique: EntityIndexSet = hands.into_iter().collect();
        let size = size.max(1);
        HandTiles {
            propagated: vec![None; unique.len().div_ceil(size)],
            hands: unique.into_iter().collect_set(),
            size,
            current: 0,
        }
    }

    /// How many tiles there are.
    pub fn count(&self) -> usize {
        self.hands.len().div_ceil(self.size)
    }

    /// Makes `tile` (below [`HandTiles::count`]) the current one.
    pub fn select(&mut self, tile: usize) {
        self.current = tile;
    }

    /// The hands of the current tile.
    pub fn current(&self) -> &UniqueEntitySlice {
        let len = self.hands.len();
        let start = self.current.saturating_mul(self.size).min(len);
        &self.hands[start..start.saturating_add(self.size).min(len)]
    }

    /// When PropagatePoses last ran over the current tile (None: never),
    /// recording `now` as the new last run.
    pub fn swap_propagated(&mut self, now: Tick) -> Option<Tick> {
        self.propagated.get_mut(self.current).and_then(|t| t.replace(now))
    }
}

/// Copies a hand's state vector into the scratch vector `q`.
pub fn load_state(state: &HandState, q: &mut Vec<f32>) {
    q.clear();
    q.extend_from_slice(&state.0);
}

/// Stores `q` as the hand's state, marking it changed only when it differs
/// (PropagatePoses skips hands whose state did not change).
pub fn store_state(state: &mut Mut<HandState>, q: &[f32]) {
    if state.0[..] != *q {
        state.0.copy_from_slice(q);
    }
}
