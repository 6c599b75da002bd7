//! Stage 8, CaptureKeyframe: at constant intervals record each moving hand's
//! state vector and root translation, and measure what the keyframe shows:
//! penetration into the object and the table, and joint-limit violations.
//! Every tick, for a hand on an edited reach path, how close its wrist comes
//! to each control point.

use crate::components::{GlobalPose, GraspObject, Hand, Joint, Phase, Recording, Segment, SimClock, Skeleton};
use crate::contact::{SeparatingAxis, height_above_table, penetration_depth};
use crate::sequence::Keyframe;
use crate::systems::gather_state;
use bevy_ecs::prelude::*;

/// Tolerance on joint limits when counting violations, radians.
pub const LIMIT_TOLERANCE_RAD: f32 = 1e-5;

pub fn capture_keyframe(
    clock: Res<SimClock>,
    mut hands: Query<(&Hand, &Skeleton, &Phase, &mut Recording)>,
    joints: Query<&mut Joint>,
    segments: Query<(&Segment, &GlobalPose)>,
    objects: Query<(&GraspObject, &GlobalPose)>,
    poses: Query<&GlobalPose>,
) {
    for (hand, skel, phase, mut rec) in &mut hands {
        if hand.path.is_empty() || *phase != Phase::Reaching {
            continue;
        }
        let Ok(wrist) = poses.get(skel.joints[skel.model.wrist]) else {
            continue;
        };
        if rec.path_miss_m.len() != hand.path.len() {
            rec.path_miss_m = vec![f32::INFINITY; hand.path.len()];
        }
        for (miss, p) in rec.path_miss_m.iter_mut().zip(&hand.path) {
            *miss = miss.min((wrist.0.translation - *p).length());
        }
    }
    if !clock.tick.is_multiple_of(u64::from(clock.ticks_per_keyframe)) || clock.time() > clock.duration_s + 1e-4 {
        return;
    }
    let mut q = Vec::new();
    for (hand, skel, phase, mut rec) in &mut hands {
        if matches!(phase, Phase::Planning | Phase::Failed { .. }) {
            continue;
        }
        let Ok((object, opose)) = objects.get(hand.object) else {
            continue;
        };
        gather_state(skel, &joints, &mut q);
        let still = rec.keyframes.last().is_some_and(|k| k.angles == q)
            && rec
                .last_measured
                .is_some_and(|(base, object, _)| base == hand.base && object == opose.0);
        if still {
            // Same state, base and object: the same penetration, clearance
            // and violations as the last keyframe.
            rec.joint_limit_violations += rec.last_measured.map_or(0, |m| m.2);
        } else {
            let mut deepest = 0f32;
            let mut lowest = f32::INFINITY;
            let object_radius = object.shape.bounding_radius();
            rec.separating_axes
                .resize(skel.segments.len(), SeparatingAxis::default());
            for (&e, s) in skel.segments.iter().zip(0..) {
                if let Ok((seg, pose)) = segments.get(e) {
                    // Only a segment whose bounding sphere meets the object's can
                    // be in it; the others cost no distance query.
                    let apart = (pose.0.translation - opose.0.translation).length();
                    if apart <= seg.def.shape.bounding_radius() + object_radius {
                        let axis = &mut rec.separating_axes[s];
                        deepest = deepest.max(penetration_depth(
                            &seg.def.shape,
                            &pose.0,
                            &object.shape,
                            &opose.0,
                            axis,
                        ));
                    }
                    let h = height_above_table(&seg.def.shape, &pose.0);
                    deepest = deepest.max(-h);
                    lowest = lowest.min(h);
                }
            }
            rec.max_penetration_m = rec.max_penetration_m.max(deepest);
            rec.min_table_clearance_m = rec.min_table_clearance_m.min(lowest);
            let violations = skel.model.limit_violations(&q, LIMIT_TOLERANCE_RAD);
            rec.joint_limit_violations += violations;
            rec.last_measured = Some((hand.base, opose.0, violations));
        }
        rec.keyframes.push(Keyframe {
            time: clock.time(),
            angles: q.clone(),
            root_translation: hand.base.translation,
        });
    }
}
