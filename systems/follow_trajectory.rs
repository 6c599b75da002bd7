//! Stage 3, FollowTrajectory: move each reaching hand's desired wrist pose along
//! its timed spline; on arrival the hand starts enclosing.

use crate::ecs::components::{GraspPlan, Phase, SimClock, WristTarget};
use crate::ecs::tiles::HandTiles;
use bevy_ecs::prelude::*;

pub fn follow_trajectory(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&GraspPlan, &mut WristTarget, &mut Phase)>,
) {
    let t = clock.time();
    for (plan, mut target, mut phase) in hands.iter_many_unique_mut(tiles.current()).flatten() {
        if *phase != Phase::Reaching {
            continue;
        }
        let duration = plan.trajectory.duration;
        target.time = t.min(duration);
        target.pose = if t >= duration {
            plan.target
        } else {
            plan.trajectory.pose_at(t)
        };
        if t >= duration {
            *phase = Phase::Enclosing;
        }
    }
}
