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
            let progress = preshape_progress(&plan.trajectory, clock.time() + clock.dt, plan.lateral());
            load_state(&state, q);
            let scene = WrapScene::new(&skel.model, &hand.base, q, &object.shape, opose.0);
            preshape_tick(&scene, q, &plan.preshape, progress, &plan.closing);
            store_state(&mut state, q);
        });
}
