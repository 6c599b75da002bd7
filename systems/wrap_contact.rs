//! Stage 6, WrapContact: once a hand has arrived, close its thumb and VF2
//! fingers until each touches the object (or the table, or a limit): joint by
//! joint for power grasps, toward the library posture for pad and side grasps.
//! The hand holds when every closing digit has stopped.

use crate::ecs::components::{
    GlobalPose, GraspObject, GraspPlan, Hand, HandState, Phase, SimClock, Skeleton, WrapState,
};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::io::report::FailureKind;
use crate::model::skeleton::Digit;
use crate::motion::wrap::{DigitWrap, StopCause, WrapScene, wrap_tick};
use bevy_ecs::prelude::*;

pub fn wrap_contact(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&Hand, &Skeleton, &GraspPlan, &mut WrapState, &mut Phase, &mut HandState)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    let step = (clock.close_speed * clock.dt).min(0.1);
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
            let model = &skel.model;
            let posture = plan.pinch.as_ref().map_or(&[][..], |p| &p.posture_state[..]);
            let scene = WrapScene::new(model, &hand.base, q, &object.shape, opose.0).closing_toward(posture);
            for digit in wrap.digits.iter_mut() {
                wrap_tick(&scene, q, digit, step);
            }
            store_state(&mut state, q);
            if wrap.digits.iter().all(|d| d.done()) {
                // Held when opposition exists: a VF2 finger on the object, and for
                // pad and side grasps the thumb (VF1) as well.
                let on = |d: &DigitWrap| d.stopped_by == Some(StopCause::Object);
                let vf2 = wrap.digits.iter().any(|d| d.digit != Digit::Thumb && on(d));
                let thumb = plan.pinch.is_none() || wrap.digits.iter().any(|d| d.digit == Digit::Thumb && on(d));
                *phase = if vf2 && thumb {
                    Phase::Holding
                } else {
                    let stops: Vec<String> = wrap
                        .digits
                        .iter()
                        .map(|d| {
                            let by = d.stopped_by.map_or("nothing".to_string(), |c| c.to_string());
                            format!("{} by {by}", d.digit)
                        })
                        .collect();
                    Phase::Failed {
                        kind: FailureKind::NotHeld,
                        reason: format!(
                            "the digits closed without opposing each other on the object: {}",
                            stops.join(", ")
                        ),
                    }
                };
            }
        });
}
