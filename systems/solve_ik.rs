//! Stage 4, SolveIk: arm angles for each hand's desired wrist pose (position and
//! orientation) from the closed-form arm solver ([`ArmSolver::solve_near`]):
//! the elbow stays on the last tick's branch and its swivel moves only as far
//! as the limits push it. The residual is recorded, and kept as the arrival
//! residual when the reach ends.
//!
//! When the target leaves what the arm can reach on its branch without a
//! swing (beyond reach, or no nearby swivel within the limits), the arm holds
//! its last posture, the nearest it has, and the miss is recorded with the
//! time of the first one; the arm takes the target again once it can.
//!
//! Where planning found that the tracking alone would miss and planned the
//! elbow's swivel tick by tick with look-ahead (the plan's swivels), each
//! tick takes its planned swivel ([`ArmSolver::solve_at_swivel`]); should
//! that ever fail (it met the same target in planning), the tracking's
//! nearest posture.
//!
//! A hand whose arm already meets its target (the last solve met this
//! target from these arm angles: a hand closing its fingers or holding) is
//! not solved again; the solve would give the same angles (to 1e-5 rad:
//! the target is their own forward kinematics, rounded).

use crate::ecs::components::{GraspPlan, Hand, HandState, IkMet, IkStatus, Phase, Skeleton, WristTarget};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::geometry::pose::rotation_angle_between;
#[cfg(doc)]
use crate::model::ArmSolver;
use bevy_ecs::prelude::*;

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
    hands
        .par_iter_many_unique_mut(tiles.current())
        .for_each_init(Vec::new, |q, item| {
            let Ok((hand, skel, plan, target, phase, mut status, mut state)) = item else {
                return;
            };
            if matches!(phase, Phase::Planning | Phase::Failed { .. }) {
                return;
            }
            // Planning refuses an arm without a solver, so a planned hand has one.
            let Ok(solver) = skel.model.arm_solver() else {
                return;
            };
            let arm_dofs = skel.model.arm_dofs().end;
            let unchanged = IkMet::new(target.pose, hand.base, &state.0, arm_dofs);
            if status.met != Some(unchanged) {
                load_state(&state, q);
                let frame = solver.shoulder_frame(&hand.base);
                let to = frame.inverse().mul(&target.pose);
                let planned = plan.swivels.as_ref().and_then(|s| {
                    let swivel = s.at(target.time, plan.trajectory.duration)?;
                    solver.solve_at_swivel(&to, swivel, s.branch).ok()
                });
                match planned.map_or_else(|| solver.solve_near(&to, &solver.read(q)), Ok) {
                    Ok(p) => {
                        solver.write(q, &p.angles);
                        status.missed_ticks = 0;
                        status.met = Some(IkMet::new(target.pose, hand.base, q, arm_dofs));
                    }
                    Err(miss) => {
                        status.missed_ticks += 1;
                        status.met = None;
                        status.first_miss.get_or_insert((target.time, miss));
                    }
                }
                let reached = frame.mul(&solver.forward(&solver.read(q)));
                store_state(&mut state, q);
                status.position_error_m = reached.translation.distance(target.pose.translation);
                status.angle_error_rad = rotation_angle_between(reached.rotation, target.pose.rotation);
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
    use crate::model::arm_ik::wrist_pose;
    use crate::systems::stage_test::{planned, run};

    /// SolveIk alone, on a planned hand whose wrist target moves along its
    /// path in steps of 10 ms to half way: the arm meets each target to the
    /// solver's precision, the digits keep their angles, and the solve is
    /// recorded as met; solved again toward the same target from the same
    /// angles, nothing changes.
    #[test]
    fn solve_ik_meets_the_wrist_target_and_leaves_the_digits() {
        let mut sim = planned("lift_steel_cylinder.ron");
        let e = sim.hands[0];
        let trajectory = sim.world.get::<GraspPlan>(e).unwrap().trajectory.clone();
        let before = sim.world.get::<HandState>(e).unwrap().0.clone();
        let mut pose = trajectory.pose_at(0.0);
        for k in 1..=60 {
            let time = k as f32 * 0.01;
            pose = trajectory.pose_at(time);
            *sim.world.get_mut::<WristTarget>(e).unwrap() = WristTarget { pose, time };
            run(&mut sim.world, solve_ik);
            let status = sim.world.get::<IkStatus>(e).unwrap();
            assert!(status.position_error_m < 1e-5, "{time} s: {:?}", status.first_miss);
        }
        let w = &sim.world;
        let (hand, skel) = (w.get::<Hand>(e).unwrap(), w.get::<Skeleton>(e).unwrap());
        let q = &w.get::<HandState>(e).unwrap().0;
        let wrist = wrist_pose(&skel.model, &hand.base, q);
        assert!((wrist.translation - pose.translation).length() < 1e-5);
        assert!(rotation_angle_between(wrist.rotation, pose.rotation) < 1e-3);
        let arm = skel.model.arm_dofs();
        assert_ne!(q[arm.clone()], before[arm.clone()], "the arm moved");
        assert_eq!(q[arm.end..], before[arm.end..], "the digits did not");
        let status = *w.get::<IkStatus>(e).unwrap();
        assert!(status.met.is_some() && status.missed_ticks == 0);
        assert!(status.position_error_m < 1e-5 && status.first_miss.is_none());
        assert!(
            status.arrival.is_none(),
            "not arrived at 0.6 s of {} s",
            trajectory.duration
        );
        let solved = q.clone();
        run(&mut sim.world, solve_ik);
        assert_eq!(sim.world.get::<HandState>(e).unwrap().0, solved);
    }
}
