//! Stage 4, SolveIk: arm angles for each hand's desired wrist pose (position and
//! orientation), warm-started from the last tick; the residual is recorded, and
//! kept as the arrival residual when the reach ends.
//!
//! A hand whose arm already meets its target (the last solve met this
//! target from these arm angles: a hand closing its fingers or holding) is
//! not solved again; the solve would start converged and change nothing.
//!
//! A warm start that misses the target restarts from the other arm branches
//! ([`RESTARTS_DEG`]) on the first tick it misses and then every
//! [`RESTART_EVERY_TICKS`] ticks while it keeps missing: in between, the arm
//! follows the nearest posture it has, and stays on its branch.

use crate::ecs::components::{GraspPlan, Hand, HandState, IkMet, IkStatus, Phase, Skeleton, WristTarget};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::model::arm_ik::{ArmIk, ArmPostureDeg, IkError, RESTARTS_DEG};
use bevy_ecs::prelude::*;

/// While the target stays out of the arm's reach, the restarts are retried
/// once in this many ticks.
pub(crate) const RESTART_EVERY_TICKS: u32 = 8;

/// The tracking solve's limit-avoidance gain: each step moves a DOF in the
/// outer margin of its range back by this fraction of its depth there
/// ([`ArmIk::limit_avoidance`]).
const TRACKING_LIMIT_AVOIDANCE: f32 = 0.5;

pub fn solve_ik(
    tiles: Res<HandTiles>,
    mut hands: Query<(
        &Hand,
        &Skeleton,
        &GraspPlan,
        &WristTarget,
        &Phase,
        &mut IkStatus,
        &mut HandState,
    )>,
) {
    let ik = ArmIk {
        limit_avoidance: TRACKING_LIMIT_AVOIDANCE,
        ..ArmIk::default()
    };
    hands
        .par_iter_many_unique_mut(tiles.current())
        .for_each_init(Vec::new, |q, item| {
            let Ok((hand, skel, plan, target, phase, mut status, mut state)) = item else {
                return;
            };
            if matches!(phase, Phase::Planning | Phase::Failed { .. }) {
                return;
            }
            let arm_dofs = skel.model.arm_dofs().end;
            let unchanged = IkMet::new(target.pose, hand.base, &state.0, arm_dofs);
            if status.met != Some(unchanged) {
                load_state(&state, q);
                let restarts: &[&ArmPostureDeg] = if status.missed_ticks.is_multiple_of(RESTART_EVERY_TICKS) {
                    &RESTARTS_DEG
                } else {
                    &[]
                };
                let solved = ik.solve_with_restarts(&skel.model, &hand.base, q, &target.pose, restarts);
                status.missed_ticks = if solved.is_ok() { 0 } else { status.missed_ticks + 1 };
                status.met = solved.is_ok().then(|| IkMet::new(target.pose, hand.base, q, arm_dofs));
                let (pos, ang) = match solved {
                    Ok(r) => (r.position_error_m, r.angle_error_rad),
                    Err(IkError::NotConverged {
                        position_error_m,
                        angle_error_deg,
                    }) => (position_error_m, angle_error_deg.to_radians()),
                    Err(IkError::OutOfReach { distance_m, reach_m }) => (distance_m - reach_m, 0.0),
                };
                store_state(&mut state, q);
                status.position_error_m = pos;
                status.angle_error_rad = ang;
            }
            let (pos, ang) = (status.position_error_m, status.angle_error_rad);
            if status.arrival.is_none() && target.time >= plan.trajectory.duration {
                status.arrival = Some((pos, ang));
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::rotation_angle_between;
    use crate::model::arm_ik::wrist_pose;
    use crate::systems::stage_test::{planned, run};

    /// SolveIk alone, on a planned hand whose wrist target is half way along
    /// its path: the arm meets it to the solver's tolerances, the digits keep
    /// their angles, and the solve is recorded as met; solved again toward
    /// the same target from the same angles, nothing changes.
    #[test]
    fn solve_ik_meets_the_wrist_target_and_leaves_the_digits() {
        let mut sim = planned("lift_steel_cylinder.ron");
        let e = sim.hands[0];
        let plan = sim.world.get::<GraspPlan>(e).unwrap();
        let pose = plan.trajectory.pose_at(0.5 * plan.trajectory.duration);
        *sim.world.get_mut::<WristTarget>(e).unwrap() = WristTarget { pose, time: 0.6 };
        let before = sim.world.get::<HandState>(e).unwrap().0.clone();
        run(&mut sim.world, solve_ik);
        let w = &sim.world;
        let (hand, skel) = (w.get::<Hand>(e).unwrap(), w.get::<Skeleton>(e).unwrap());
        let q = &w.get::<HandState>(e).unwrap().0;
        let wrist = wrist_pose(&skel.model, &hand.base, q);
        let ik = ArmIk::default();
        assert!((wrist.translation - pose.translation).length() < ik.position_tolerance);
        assert!(rotation_angle_between(wrist.rotation, pose.rotation) < ik.angle_tolerance);
        let arm = skel.model.arm_dofs();
        assert_ne!(q[arm.clone()], before[arm.clone()], "the arm moved");
        assert_eq!(q[arm.end..], before[arm.end..], "the digits did not");
        let status = *w.get::<IkStatus>(e).unwrap();
        assert!(status.met.is_some() && status.missed_ticks == 0);
        assert!(status.position_error_m < ik.position_tolerance);
        assert!(status.arrival.is_none(), "not arrived at 0.6 s of 1.2 s");
        let solved = q.clone();
        run(&mut sim.world, solve_ik);
        assert_eq!(sim.world.get::<HandState>(e).unwrap().0, solved);
    }
}
