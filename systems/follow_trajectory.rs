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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::tiles::HandTiles;
    use crate::geometry::pose::Pose;
    use crate::systems::stage_test::{planned, run};

    /// The demo's plan, made by the first two stages.
    fn demo_plan() -> (GraspPlan, SimClock) {
        let sim = planned("lift_steel_cylinder.ron");
        let plan = sim.world.get::<GraspPlan>(sim.hands[0]).unwrap().clone();
        (plan, *sim.world.resource::<SimClock>())
    }

    /// FollowTrajectory alone, over a World of one entity (a plan, a wrist
    /// target, a phase): the target is the path's pose at the clock's time,
    /// exactly; once the path's time is over it is the plan's grasp pose and
    /// the hand encloses; a hand not reaching is left alone.
    #[test]
    fn follow_trajectory_puts_the_wrist_target_on_the_path_at_the_clock_s_time() {
        let (plan, clock) = demo_plan();
        let mut world = World::new();
        let hand = world
            .spawn((
                plan.clone(),
                WristTarget {
                    pose: Pose::IDENTITY,
                    time: 0.0,
                },
                Phase::Reaching,
            ))
            .id();
        let idle = world
            .spawn((
                plan.clone(),
                WristTarget {
                    pose: Pose::IDENTITY,
                    time: 0.0,
                },
                Phase::Holding,
            ))
            .id();
        world.insert_resource(HandTiles::new([hand, idle], 8));
        // The first tick whose time is the path's end or later.
        let reach_ticks = (0..)
            .find(|&k| k as f32 * clock.dt >= plan.trajectory.duration)
            .unwrap();
        for tick in [0, 1, 17, reach_ticks - 1] {
            world.insert_resource(SimClock { tick, ..clock });
            run(&mut world, follow_trajectory);
            let t = tick as f32 * clock.dt;
            let target = world.get::<WristTarget>(hand).unwrap();
            assert_eq!(target.pose, plan.trajectory.pose_at(t), "tick {tick}");
            assert_eq!(target.time, t);
            assert_eq!(*world.get::<Phase>(hand).unwrap(), Phase::Reaching);
        }
        world.insert_resource(SimClock {
            tick: reach_ticks,
            ..clock
        });
        run(&mut world, follow_trajectory);
        let target = world.get::<WristTarget>(hand).unwrap();
        assert_eq!(target.pose, plan.target);
        assert_eq!(target.time, plan.trajectory.duration);
        assert_eq!(*world.get::<Phase>(hand).unwrap(), Phase::Enclosing);
        assert_eq!(world.get::<WristTarget>(idle).unwrap().pose, Pose::IDENTITY);
    }
}
