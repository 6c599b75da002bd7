//! Stage 6, WrapContact: once a hand has arrived, close its thumb and VF2
//! fingers until each touches the object (or the table, or a limit): joint by
//! joint for power grasps, toward the library posture for pad and side grasps
//! (`motion::wrap::close_tick`, the closing planning's dry runs repeat). The
//! hand holds when every closing digit has stopped and they oppose each
//! other on the object.

use crate::ecs::components::{
    GlobalPose, GraspObject, GraspPlan, Hand, HandState, Phase, SimClock, Skeleton, WrapState,
};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::io::report::FailureKind;
use crate::motion::wrap::{DigitWrap, WrapScene, close_step, close_tick, opposition_held};
use bevy_ecs::prelude::*;

pub fn wrap_contact(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&Hand, &Skeleton, &GraspPlan, &mut WrapState, &mut Phase, &mut HandState)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    let step = close_step(clock.close_speed, clock.dt);
    hands
        .par_iter_many_unique_mut(tiles.current())
        .for_each_init(Vec::new, |q, item| {
            let Ok((hand, skel, plan, mut wrap, mut phase, mut state)) = item else {
                return;
            };
            if *phase != Phase::Enclosing {
                return;
            }
            let Ok((object, opose)) = objects.get(hand.object) else {
                return;
            };
            load_state(&state, q);
            let posture = plan.pinch.as_ref().map_or(&[][..], |p| &p.posture_state[..]);
            let scene = WrapScene::new(&skel.model, &hand.base, q, &object.shape, opose.0).closing_toward(posture);
            close_tick(&scene, q, &mut wrap.digits, step);
            store_state(&mut state, q);
            if wrap.digits.iter().all(DigitWrap::done) {
                *phase = match opposition_held(&wrap.digits, plan.pinch.is_some()) {
                    Ok(()) => Phase::Holding,
                    Err(reason) => Phase::Failed {
                        kind: FailureKind::NotHeld,
                        reason,
                    },
                };
            }
        });
}
