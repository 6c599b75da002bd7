//! Stage 6, WrapContact: once a hand has arrived, close its thumb and VF2
//! fingers joint by joint until each touches the object (or the table, or a
//! limit); the hand holds when every closing digit has stopped.

use crate::components::{GlobalPose, GraspObject, Hand, Joint, Phase, SimClock, Skeleton, WrapState};
use crate::systems::{gather_state, scatter_state};
use crate::wrap::{WrapScene, wrap_tick};
use bevy_ecs::prelude::*;

pub fn wrap_contact(
    clock: Res<SimClock>,
    mut hands: Query<(&Hand, &Skeleton, &mut WrapState, &mut Phase)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
    mut joints: Query<&mut Joint>,
) {
    let step = (clock.close_speed * clock.dt).min(0.1);
    let mut q = Vec::new();
    for (hand, skel, mut wrap, mut phase) in &mut hands {
        if *phase != Phase::Enclosing {
            continue;
        }
        let Ok((object, opose)) = objects.get(hand.object) else {
            continue;
        };
        gather_state(skel, &joints, &mut q);
        let model = &skel.model;
        let scene = WrapScene::new(model, &hand.base, &q, &object.shape, opose.0);
        for digit in wrap.digits.iter_mut() {
            wrap_tick(&scene, &mut q, digit, step);
        }
        scatter_state(skel, &mut joints, &q);
        if wrap.digits.iter().all(|d| d.done()) {
            *phase = Phase::Holding;
        }
    }
}
