//! The per-tick pipeline, the ECS layer's stages: one system per file, in
//! run order, each gathering its inputs from the World, calling the plain
//! functions of the layers below and writing back. `GraspSystems` is the
//! single set enum; `build_schedule` chains its variants once, with
//! ambiguity detection as an error and the single-threaded executor.
//!
//! A tick runs the schedule once per tile of hands ([`HandTiles`](crate::ecs::HandTiles), at most
//! [`TILE_HANDS`](crate::ecs::TILE_HANDS) hands each): every system visits the current tile's hands
//! only, so a tile passes through all eight stages while its data is still
//! in the cache: a large World reads each hand's data from memory once a
//! tick, not once per stage.
//!
//! The per-tick systems visit a tile's hands with `par_iter`: serially in the
//! default build, over bevy's compute pool with the `bevy-multi-threaded`
//! feature. Hands are independent (a joint or segment belongs to one hand),
//! so any tiling and either build give the same bytes. They work on each
//! hand's state vector (`HandState`, on the hand); PropagatePoses turns it
//! into the global poses of the hand's joint and segment entities.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, SingleThreadedExecutor};

pub(crate) mod capture_keyframe;
pub(crate) mod follow_trajectory;
pub(crate) mod infer_rules;
pub(crate) mod preshape;
pub(crate) mod propagate_poses;
pub(crate) mod search_opposition;
pub(crate) mod solve_ik;
pub(crate) mod wrap_contact;

pub use capture_keyframe::capture_keyframe;
pub use follow_trajectory::follow_trajectory;
pub use infer_rules::infer_rules;
pub use preshape::preshape;
pub use propagate_poses::propagate_poses;
pub use search_opposition::search_opposition;
pub use solve_ik::solve_ik;
pub use wrap_contact::wrap_contact;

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

/// What the per-stage tests share: a shipped scene spawned into a World,
/// and a schedule holding one system.
#[cfg(test)]
pub(crate) mod stage_test {
    use crate::ecs::Simulation;
    use crate::io::Scene;
    use bevy_ecs::prelude::*;
    use bevy_ecs::schedule::IntoScheduleConfigs;
    use bevy_ecs::system::ScheduleSystem;

    /// The shipped scene `file`, spawned (nothing run yet).
    pub(crate) fn simulation(file: &str) -> Simulation {
        let path = format!("{}/scenes/{file}", env!("CARGO_MANIFEST_DIR"));
        Simulation::new(&Scene::load(std::path::Path::new(&path), None, None).expect("scene loads"))
    }

    /// The shipped scene `file` after the first two stages, InferRules and
    /// SearchOpposition, each run once alone: its hands planned.
    pub(crate) fn planned(file: &str) -> Simulation {
        let mut sim = simulation(file);
        run(&mut sim.world, super::infer_rules);
        run(&mut sim.world, super::search_opposition);
        sim
    }

    /// Runs `system` alone, once, over `world` (its HandTiles' current tile).
    pub(crate) fn run<M>(world: &mut World, system: impl IntoScheduleConfigs<ScheduleSystem, M>) {
        let mut schedule = Schedule::default();
        schedule.add_systems(system);
        schedule.run(world);
    }
}
