//! Stage 8, CaptureKeyframe: at constant intervals record each moving hand's
//! state vector and root translation, and count the joint-limit violations
//! the keyframe shows. Every tick, measure each moving hand's penetration
//! into its object and below the table top (the deepest, where and when),
//! and, for a hand on an edited reach path, how close its wrist comes to each
//! control point.

use crate::ecs::components::{
    GlobalPose, GraspObject, Hand, HandState, Penetration, Phase, Recording, Segment, SegmentCheck, SimClock, Skeleton,
};
use crate::ecs::tiles::HandTiles;
use crate::geometry::contact::{height_above_table, penetration_depth};
use crate::geometry::pose::Pose;
use crate::io::sequence::Keyframe;
use bevy_ecs::prelude::*;

/// Tolerance on joint limits when counting violations, radians.
pub(crate) const LIMIT_TOLERANCE_RAD: f32 = 1e-5;

/// A tick this close after the scene's end still records (rounding), seconds.
const LAST_TICK_S: f32 = 1e-4;

pub fn capture_keyframe(
    clock: Res<SimClock>,
    tiles: Res<HandTiles>,
    mut hands: Query<(&Hand, &Skeleton, &Phase, &mut Recording, &HandState)>,
    segments: Query<(&Segment, &GlobalPose)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
    poses: Query<&GlobalPose>,
) {
    for (hand, skel, phase, mut rec, _) in hands.iter_many_unique_mut(tiles.current()).flatten() {
        if hand.path.is_empty() || *phase != Phase::Reaching {
            continue;
        }
        let Ok(wrist) = poses.get(skel.joints()[skel.model.wrist]) else {
            continue;
        };
        if rec.path_miss_m.len() != hand.path.len() {
            rec.path_miss_m = vec![f32::INFINITY; hand.path.len()];
        }
        for (miss, p) in rec.path_miss_m.iter_mut().zip(&hand.path) {
            *miss = miss.min((wrist.0.translation - *p).length());
        }
    }
    if clock.time() > clock.duration_s + LAST_TICK_S {
        return;
    }
    let keyframe = clock.tick.is_multiple_of(u64::from(clock.ticks_per_keyframe));
    hands.par_iter_many_unique_mut(tiles.current()).for_each(|item| {
        let Ok((hand, skel, phase, mut rec, state)) = item else {
            return;
        };
        if matches!(phase, Phase::Planning | Phase::Failed { .. }) {
            return;
        }
        let Ok((object, opose)) = objects.get(hand.object) else {
            return;
        };
        // A hand whose every segment is provably clear of the object and no
        // lower than the lowest it has been costs no measurement: its wrist
        // farther from each than the hand reaches.
        let reach = skel.model.hand_reach();
        let clear = poses.get(skel.joints()[skel.model.wrist]).is_ok_and(|w| {
            w.0.translation.y - reach > rec.min_table_clearance_m
                && w.0.translation.distance(opose.0.translation) > reach + object.shape.bounding_radius()
        });
        if !clear {
            measure(&mut rec, skel, &segments, object, &opose.0, clock.time());
        }
        if !keyframe {
            return;
        }
        rec.joint_limit_violations += skel.model.limit_violations(&state.0, LIMIT_TOLERANCE_RAD);
        rec.keyframes.push(Keyframe {
            time: clock.time(),
            angles: state.0.clone(),
            root_translation: hand.base.translation,
        });
    });
}

/// Measures hand `skel`'s segments against `object` at `object_pose` and
/// the table top at time `t`: the deepest penetration so far (where and
/// when) and the lowest clearance. A segment that has not moved against the
/// object since its last measurement (the palm while the fingers close, a
/// hand holding still) overlaps it as deeply as it did then.
fn measure(
    rec: &mut Recording,
    skel: &Skeleton,
    segments: &Query<(&Segment, &GlobalPose)>,
    object: &GraspObject,
    object_pose: &Pose,
    t: f32,
) {
    let mut deepest = (0f32, 0, false);
    let mut lowest = f32::INFINITY;
    let floor = rec.min_table_clearance_m;
    let object_radius = object.shape.bounding_radius();
    rec.segment_checks
        .resize(skel.segments().len(), SegmentCheck::default());
    if rec.checked_object != Some(*object_pose) {
        // The object moved: every segment is measured afresh.
        rec.segment_checks.iter_mut().for_each(|c| c.at = None);
        rec.checked_object = Some(*object_pose);
    }
    for (k, (&e, check)) in skel.segments().iter().zip(rec.segment_checks.iter_mut()).enumerate() {
        let Ok((seg, pose)) = segments.get(e) else {
            continue;
        };
        let seg = skel.model.packed_segment(seg.index);
        if check.at != Some(pose.0) {
            // Only a segment whose bounding sphere meets the object's can be
            // in it; the others cost no distance query.
            let apart = (pose.0.translation - object_pose.translation).length();
            check.depth = if apart <= seg.shape.bounding_radius() + object_radius {
                penetration_depth(&seg.shape, &pose.0, &object.shape, object_pose, &mut check.axis)
            } else {
                0.0
            };
            check.at = Some(pose.0);
        }
        if check.depth > deepest.0 {
            deepest = (check.depth, k, false);
        }
        // A segment whose bounding sphere stays higher than the lowest the
        // hand has been can lower neither figure.
        if pose.0.translation.y - seg.shape.bounding_radius() > floor {
            continue;
        }
        let h = height_above_table(&seg.shape, &pose.0);
        if -h > deepest.0 {
            deepest = (-h, k, true);
        }
        lowest = lowest.min(h);
    }
    if deepest.0 > rec.max_penetration_m {
        rec.max_penetration_m = deepest.0;
        rec.deepest = Some(Penetration {
            depth_m: deepest.0,
            segment: deepest.1,
            time_s: t,
            table: deepest.2,
        });
    }
    rec.min_table_clearance_m = rec.min_table_clearance_m.min(lowest);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::stage_test::{planned, run};

    /// CaptureKeyframe alone, on a reaching hand, one run per tick with 3
    /// ticks per keyframe: a keyframe at ticks 0, 3, 6 only, each with the
    /// clock's time, the hand's state and its root; a hand still planning
    /// records nothing.
    #[test]
    fn capture_keyframe_records_at_the_keyframe_interval_only() {
        let mut sim = planned("two_hands.ron");
        let (reaching, planning) = (sim.hands[0], sim.hands[1]);
        *sim.world.get_mut::<Phase>(planning).unwrap() = Phase::Planning;
        assert_eq!(*sim.world.get::<Phase>(reaching).unwrap(), Phase::Reaching);
        sim.world.resource_mut::<SimClock>().ticks_per_keyframe = 3;
        let mut states = Vec::new();
        for tick in 0..8 {
            sim.world.resource_mut::<SimClock>().tick = tick;
            sim.world.get_mut::<HandState>(reaching).unwrap().0[0] = 0.01 * tick as f32;
            states.push(sim.world.get::<HandState>(reaching).unwrap().0.clone());
            run(&mut sim.world, capture_keyframe);
        }
        let dt = sim.world.resource::<SimClock>().dt;
        let rec = sim.world.get::<Recording>(reaching).unwrap();
        let base = sim.world.get::<Hand>(reaching).unwrap().base;
        let times: Vec<f32> = rec.keyframes.iter().map(|k| k.time).collect();
        assert_eq!(times, [0.0, 3.0 * dt, 6.0 * dt]);
        for (k, tick) in rec.keyframes.iter().zip([0, 3, 6]) {
            assert_eq!(k.angles, states[tick]);
            assert_eq!(k.root_translation, base.translation);
        }
        assert_eq!(rec.joint_limit_violations, 0);
        assert!(rec.max_penetration_m == 0.0 && rec.min_table_clearance_m > 0.0);
        assert!(sim.world.get::<Recording>(planning).unwrap().keyframes.is_empty());
    }
}
