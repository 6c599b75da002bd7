//! Stage 5, Preshape: while a hand travels, flex its fingers and swing its thumb
//! toward the planned shape in 0.1 rad steps (thesis 4.2.4), spread over the
//! reach, within joint limits, never stepping a digit into the object or table.
//! For pad and side grasps the goal is the opened pinch posture, so the hand
//! opens wider than the object before it closes (maximum grip aperture).

use crate::ecs::components::{GlobalPose, GraspObject, GraspPlan, Hand, HandState, Phase, SimClock, Skeleton};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::geometry::contact::SeparatingAxis;
use crate::model::skeleton::Digit;
use crate::motion::preshape::{preshape_progress, preshape_step};
use crate::motion::wrap::{CONTACT_GAP_M, WrapScene, digit_clear_of, digit_clearance};
use crate::plan::pinch::NON_CONTACT_CLEARANCE_M;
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
            // Grasps shape over the whole travel; a lateral pinch has its anvil
            // (the index) in place before the straight approach begins.
            let traj = &plan.trajectory;
            let lateral = plan
                .pinch
                .as_ref()
                .is_some_and(|p| p.geometry.site == crate::plan::pinch::ContactSite::Side);
            // The planned shape was checked at the grasp pose (a pinch's open
            // shape by the pinch search, a power preshape by fit_preshape), and
            // the closing starts from it, so it is complete one tick ahead
            // (FollowTrajectory ends the reach on the tick the hand arrives).
            let progress = preshape_progress(traj, clock.time() + clock.dt, lateral);
            load_state(&state, q);
            let model = &skel.model;
            let scene = WrapScene::new(model, &hand.base, q, &object.shape, opose.0);
            // Each digit segment's separating axis, carried between this tick's queries.
            let mut axes = [[SeparatingAxis::default(); 3]; Digit::ALL.len()];
            // Digits that are not to touch keep a wider berth than the closing
            // ones. A step is refused only when it brings the digit closer than
            // that and closer than it was: backing away is always allowed.
            let berth = |d| {
                if plan.closing.contains(&d) {
                    CONTACT_GAP_M
                } else {
                    NON_CONTACT_CLEARANCE_M
                }
            };
            if progress >= 1.0 {
                // The last step puts each digit in its planned shape at once (the
                // planner checked that shape), so the order of its joints' steps
                // cannot leave one of them behind.
                for d in Digit::ALL {
                    let goals = || {
                        plan.preshape
                            .iter()
                            .filter(move |(i, _)| model.digit_of_dof(*i) == Some(d))
                            .map(|&(i, goal)| (i, model.dof(i).clamp(goal)))
                    };
                    // Digits already in shape (every tick of a lateral pinch's approach) cost nothing.
                    if goals().all(|(i, goal)| q[i] == goal) {
                        continue;
                    }
                    let before = q.clone();
                    for (i, goal) in goals() {
                        q[i] = goal;
                    }
                    if !digit_clear_of(&scene, d, q, 0, berth(d), &mut axes[d.row()])
                        && digit_clearance(&scene, d, q, 0).0 < digit_clearance(&scene, d, &before, 0).0
                    {
                        *q = before;
                    }
                }
                for &(i, goal) in plan.preshape.iter().filter(|(i, _)| model.digit_of_dof(*i).is_none()) {
                    q[i] = model.dof(i).clamp(goal);
                }
                store_state(&mut state, q);
                return;
            }
            for &(i, goal) in &plan.preshape {
                let due = goal * progress;
                let Some(stepped) = preshape_step(q[i], due) else {
                    continue;
                };
                let old = q[i];
                q[i] = model.dof(i).clamp(stepped);
                let Some(d) = model.digit_of_dof(i) else {
                    continue;
                };
                if !digit_clear_of(&scene, d, q, 0, berth(d), &mut axes[d.row()]) {
                    // Too close: keep the step only if it backs away.
                    let after = digit_clearance(&scene, d, q, 0).0;
                    let new = q[i];
                    q[i] = old;
                    if after >= digit_clearance(&scene, d, q, 0).0 {
                        q[i] = new;
                    }
                }
            }
            store_state(&mut state, q);
        });
}
