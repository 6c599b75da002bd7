//! Stage 3, FollowTrajectory: move each reaching hand's desired wrist pose along
//! its timed spline, and its base where the trunk's lean carries the
//! shoulder then ([`crate::motion::trajectory::Trajectory::base_at`]); on
//! arrival the hand starts enclosing.

use crate::ecs::components::{GraspPlan, Hand, Phase, SimClock, WristTarget};
use crate::ecs::tiles::HandTiles;
use bevy_ecs::prelude::*;

pub fn follow_trajectory(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&GraspPlan, &mut WristTarget, &mut Phase, &mut Hand)>,
) {
    let t = clock.time();
    for (plan, mut target, mut phase, mut hand) in hands.iter_many_unique_mut(tiles.current()).flatten() {
        if *phase != Phase::Reaching {
            continue;
        }
        let duration = plan.trajectory.duration;
        let base = plan.trajectory.base_at(&hand.upright_base, t);
        if hand.base != base {
            hand.base = base;
        }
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

    /// The demo's plan, made by the first two stages, its path leaned to
    /// carry the shoulder 5 cm forward and 1 cm down; and its hand.
    fn demo_plan() -> (GraspPlan, SimClock, Hand) {
        let sim = planned("lift_steel_cylinder.ron");
        let mut plan = sim.world.get::<GraspPlan>(sim.hands[0]).unwrap().clone();
        plan.trajectory.shoulder_shift = glam::Vec3::new(0.05, -0.01, 0.0);
        let hand = sim.world.get::<Hand>(sim.hands[0]).unwrap().clone();
        (plan, *sim.world.resource::<SimClock>(), hand)
    }

    /// FollowTrajectory alone, over a World of one entity (a plan, a wrist
    /// target, a phase, a hand): the target is the path's pose at the
    /// clock's time, exactly, and the hand's base where the path's lean
    /// has carried it from upright then (the whole shift at the end, none
    /// at the start); once the path's time is over the target is the
    /// plan's grasp pose and the hand encloses; a hand not reaching is left
    /// alone.
    #[test]
    fn follow_trajectory_puts_the_wrist_target_on_the_path_at_the_clock_s_time() {
        let (plan, clock, hand_of) = demo_plan();
        let upright = hand_of.upright_base;
        let mut world = World::new();
        let hand = world
            .spawn((
                plan.clone(),
                WristTarget {
                    pose: Pose::IDENTITY,
                    time: 0.0,
                },
                Phase::Reaching,
                hand_of.clone(),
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
                hand_of.clone(),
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
            let base = world.get::<Hand>(hand).unwrap().base;
            assert_eq!(base, plan.trajectory.base_at(&upright, t), "tick {tick}");
            assert_eq!(base.rotation, upright.rotation);
            if tick == 0 {
                assert_eq!(base, upright);
            }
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
        let end = upright.translation + plan.trajectory.shoulder_shift;
        assert!(world.get::<Hand>(hand).unwrap().base.translation.distance(end) < 1e-7);
        assert_eq!(world.get::<WristTarget>(idle).unwrap().pose, Pose::IDENTITY);
        assert_eq!(world.get::<Hand>(idle).unwrap().base, upright);
    }
}
