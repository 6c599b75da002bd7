//! Stage 1, InferRules: for each hand still planning without a choice, run the
//! knowledge base's rules on its task and object, record the fired rule, and
//! spawn its virtual fingers (VF1, VF2) as children of the hand.

use crate::components::GlobalPose;
use crate::components::{
    FailureKind, GraspChoice, GraspObject, Hand, Knowledge, Phase, Skeleton, Task, VfMember, VfRole, VirtualFinger,
};
use crate::knowledge::{ObjectFacts, Opposition};
use crate::opposition::half_extent;
use bevy_ecs::prelude::*;
use glam::Vec3;

pub fn infer_rules(
    mut commands: Commands,
    kb: Res<Knowledge>,
    mut hands: Query<(Entity, &Hand, &Task, &Skeleton, &mut Phase), Without<GraspChoice>>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    for (entity, hand, task, skeleton, mut phase) in &mut hands {
        if *phase != Phase::Planning {
            continue;
        }
        let Ok((object, pose)) = objects.get(hand.object) else {
            continue;
        };
        let extents =
            [Vec3::X, Vec3::Y, Vec3::Z].map(|a| 2.0 * half_extent(&object.shape, &pose.0, pose.0.rotation * a));
        let facts = ObjectFacts {
            shape: object.kind,
            length_m: extents.iter().copied().fold(0.0, f32::max),
            width_m: extents.iter().copied().fold(f32::INFINITY, f32::min),
            mass_kg: object.mass_kg,
        };
        let palm_width = skeleton.model.palm_width();
        match kb.0.infer(&facts, &task.attributes, palm_width) {
            Ok(inf) => {
                let (vf1, vf2) = match inf.decision.opposition {
                    Opposition::Palm => (
                        vec![VfMember::Palm],
                        inf.vf2.iter().map(|d| VfMember::Digit(*d)).collect(),
                    ),
                    Opposition::Pad | Opposition::Side => (
                        vec![VfMember::Digit(crate::skeleton::Digit::Thumb)],
                        inf.vf2.iter().map(|d| VfMember::Digit(*d)).collect(),
                    ),
                };
                for (role, members) in [(VfRole::Vf1, vf1), (VfRole::Vf2, vf2)] {
                    commands.spawn((
                        VirtualFinger {
                            hand: entity,
                            role,
                            members,
                        },
                        ChildOf(entity),
                    ));
                }
                commands.entity(entity).insert(GraspChoice {
                    opposition: inf.decision.opposition,
                    grasp: inf.decision.grasp,
                    prefer_faces: inf.decision.prefer_faces,
                    rule: inf.rule,
                    trace: inf.trace,
                });
            }
            Err(trace) => {
                *phase = Phase::Failed {
                    kind: FailureKind::NoRule,
                    reason: format!("no rule matches the task and object: {}", trace.join("; ")),
                };
            }
        }
    }
}
