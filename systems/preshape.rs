//! Stage 5, Preshape: while a hand travels, flex its fingers and swing its thumb
//! toward the planned shape in 0.1 rad steps (thesis 4.2.4), spread over the
//! reach, within joint limits, never stepping a digit into the object or table
//! (`motion::preshape::preshape_tick`, the rule planning's reach check replays).
//! For pad and side grasps the goal is the opened pinch posture, so the hand
//! opens wider than the object before it closes (maximum grip aperture).

use crate::ecs::components::{GlobalPose, GraspObject, GraspPlan, Hand, HandState, Phase, SimClock, Skeleton};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::motion::preshape::{preshape_progress, preshape_tick};
use crate::motion::wrap::WrapScene;
use bevy_ecs::prelude::*;

pub fn preshape(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&Hand, &Skeleton, &GraspPlan, &Phase, &mut HandState)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    hands
        .par_iter_many_unique_mut(tiles.current())
        .for_each_init(Vec::new, |q, item| {
            let Ok((hand, skel, plan, phase, mut state)) = item else {
                return;
            };
            if *phase != Phase::Reaching {
                return;
            }
            let Ok((object, opose)) = objects.get(hand.object) else {
                return;
            };
            // The planned shape was checked at the grasp pose (a pinch's open
            // shape by the pinch search, a power preshape by fit_preshape), and
            // the closing starts from it, so it is complete one tick ahead
            // (FollowTrajectory ends the reach on the tick the hand arrives).
            let progress = preshape_progress(&plan.trajectory, clock.time() + clock.dt, plan.shaped_before_approach);
            load_state(&state, q);
            let scene = WrapScene::new(&skel.model, &hand.base, q, &object.shape, opose.0);
            preshape_tick(&scene, q, &plan.preshape, progress, &plan.closing);
            store_state(&mut state, q);
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::skeleton::Digit;
    use crate::motion::preshape::PRESHAPE_STEP_RAD;
    use crate::systems::stage_test::{planned, run};

    /// Preshape alone, on the demo's planned hand lifted 20 cm off the table
    /// at its start (far from the object): one tick mid-reach moves each
    /// preshape DOF one 0.1 rad step toward its share of the shape (none when
    /// within a step of it) and nothing else; on the tick before arrival
    /// every DOF takes its goal. On the table, a step that would take the
    /// thumb into it is refused.
    #[test]
    fn preshape_steps_each_dof_toward_its_share_of_the_shape() {
        let mut sim = planned("lift_steel_cylinder.ron");
        let e = sim.hands[0];
        let plan = sim.world.get::<GraspPlan>(e).unwrap().clone();
        let clock = *sim.world.resource::<SimClock>();
        let before = sim.world.get::<HandState>(e).unwrap().0.clone();
        let tick = (0.5 * plan.trajectory.duration / clock.dt) as u64;
        sim.world.resource_mut::<SimClock>().tick = tick;
        // On the table (its start pose is 0.5 mm above it) the thumb's
        // palmar abduction, toward the table, is refused.
        run(&mut sim.world, preshape);
        let abduction = sim
            .world
            .get::<Skeleton>(e)
            .unwrap()
            .model
            .abduction_dof(Digit::Thumb, 0);
        assert!(
            plan.preshape
                .iter()
                .any(|p| p.index == abduction && p.goal > p.from + 0.2)
        );
        assert_eq!(sim.world.get::<HandState>(e).unwrap().0[abduction], before[abduction]);
        sim.world.get_mut::<HandState>(e).unwrap().0 = before.clone();
        sim.world.get_mut::<Hand>(e).unwrap().base.translation.y += 0.2;
        run(&mut sim.world, preshape);
        let after = sim.world.get::<HandState>(e).unwrap().0.clone();
        let progress = preshape_progress(
            &plan.trajectory,
            clock.dt * (tick + 1) as f32,
            plan.shaped_before_approach,
        );
        assert!(progress > 0.4 && progress < 0.7, "{progress}");
        let mut moved = 0;
        for (i, (a, b)) in before.iter().zip(&after).enumerate() {
            match plan.preshape.iter().find(|p| p.index == i) {
                Some(p) if (p.due(progress) - a).abs() >= PRESHAPE_STEP_RAD => {
                    assert!(((b - a).abs() - PRESHAPE_STEP_RAD).abs() < 1e-6, "DOF {i}: {a} -> {b}");
                    assert!(
                        (b - a).signum() == (p.goal - p.from).signum(),
                        "DOF {i} moves toward its goal"
                    );
                    moved += 1;
                }
                _ => assert_eq!(a, b, "DOF {i}"),
            }
        }
        assert!(moved >= 4, "{moved} DOFs stepped");
        let last = (plan.trajectory.duration / clock.dt).ceil() as u64;
        sim.world.resource_mut::<SimClock>().tick = last;
        run(&mut sim.world, preshape);
        let shaped = &sim.world.get::<HandState>(e).unwrap().0;
        for p in &plan.preshape {
            assert_eq!(shaped[p.index], p.goal, "DOF {} in shape", p.index);
        }
    }
}
