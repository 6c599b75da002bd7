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
use crate::geometry::pose::Pose;
use crate::io::report::FailureKind;
use crate::motion::wrap::{
    CONTACT_REPORT_M, DigitWrap, WrapScene, close_step, close_tick, member_gap, opposition_held,
};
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
                let m = &skel.model;
                let mut poses = vec![Pose::IDENTITY; m.joints.len()];
                m.hand_poses_from_wrist(&scene.wrist, q, &mut poses);
                let touches = |d| member_gap(m, &poses, Some(d), &object.shape, &opose.0) <= CONTACT_REPORT_M;
                *phase = match opposition_held(&wrap.digits, plan.pinch.is_some(), touches) {
                    Ok(()) => Phase::Holding,
                    Err(reason) => Phase::Failed {
                        kind: FailureKind::NotHeld,
                        reason,
                    },
                };
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::wrap::{CONTACT_GAP_M, StopCause, digit_clearance};
    use crate::systems::stage_test::{run, simulation};

    /// WrapContact alone, run tick by tick on the demo's hand once it has
    /// arrived: no DOF moves more than a closing step a tick, the digits stop
    /// one by one until all have (on the object, each within the contact gap
    /// of it), and the hand then holds.
    #[test]
    fn wrap_contact_closes_each_digit_until_it_touches() {
        let mut sim = simulation("lift_steel_cylinder.ron");
        let e = sim.hands[0];
        while *sim.world.get::<Phase>(e).unwrap() != Phase::Enclosing {
            sim.step();
        }
        let clock = *sim.world.resource::<SimClock>();
        let step = close_step(clock.close_speed, clock.dt);
        let mut ticks = 0;
        while *sim.world.get::<Phase>(e).unwrap() == Phase::Enclosing {
            let before = sim.world.get::<HandState>(e).unwrap().0.clone();
            run(&mut sim.world, wrap_contact);
            let after = &sim.world.get::<HandState>(e).unwrap().0;
            for (i, (a, b)) in before.iter().zip(after).enumerate() {
                assert!((b - a).abs() <= step + 1e-6, "DOF {i} moved {} rad in a tick", b - a);
            }
            ticks += 1;
            assert!(ticks < 100, "the digits stop");
        }
        assert_eq!(*sim.world.get::<Phase>(e).unwrap(), Phase::Holding);
        let w = &sim.world;
        let (hand, skel) = (w.get::<Hand>(e).unwrap(), w.get::<Skeleton>(e).unwrap());
        let (object, pose) = (
            w.get::<GraspObject>(hand.object).unwrap(),
            w.get::<GlobalPose>(hand.object).unwrap(),
        );
        let q = &w.get::<HandState>(e).unwrap().0;
        let scene = WrapScene::new(&skel.model, &hand.base, q, &object.shape, pose.0);
        for d in &w.get::<WrapState>(e).unwrap().digits {
            assert!(d.done());
            assert_eq!(d.stopped_by, Some(StopCause::Object), "{:?}", d.digit);
            let (gap, _, cause) = digit_clearance(&scene, d.digit, q, 0);
            assert_eq!(cause, StopCause::Object);
            assert!(
                (0.0..=CONTACT_GAP_M).contains(&gap),
                "{:?} stopped {gap} m from the bar",
                d.digit
            );
        }
    }
}
