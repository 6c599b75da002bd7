//! Stage 4, SolveIk: arm angles for each hand's desired wrist pose (position and
//! orientation), warm-started from the last tick; the residual is recorded, and
//! kept as the arrival residual when the reach ends.

use crate::components::{GraspPlan, Hand, IkStatus, Joint, Phase, Skeleton, WristTarget};
use crate::ik::{ArmIk, IkError};
use crate::systems::{gather_state, scatter_state};
use bevy_ecs::prelude::*;

pub fn solve_ik(
    mut hands: Query<(&Hand, &Skeleton, &GraspPlan, &WristTarget, &Phase, &mut IkStatus)>,
    mut joints: Query<&mut Joint>,
) {
    let ik = ArmIk::default();
    let mut q = Vec::new();
    for (hand, skel, plan, target, phase, mut status) in &mut hands {
        if matches!(phase, Phase::Planning | Phase::Failed { .. }) {
            continue;
        }
        gather_state(skel, &joints, &mut q);
        let (pos, ang) = match ik.solve_with_restarts(&skel.model, &hand.base, &mut q, &target.pose) {
            Ok(r) => (r.position_error_m, r.angle_error_rad),
            Err(IkError::NotConverged {
                position_error_m,
                angle_error_deg,
            }) => (position_error_m, angle_error_deg.to_radians()),
            Err(IkError::OutOfReach { distance_m, reach_m }) => (distance_m - reach_m, 0.0),
        };
        scatter_state(skel, &mut joints, &q);
        status.position_error_m = pos;
        status.angle_error_rad = ang;
        if status.arrival.is_none() && target.time >= plan.trajectory.duration {
            status.arrival = Some((pos, ang));
        }
    }
}
