//! Stage 1, InferRules: for each hand still planning without a choice, run the
//! knowledge base's rules on its task and object (inferring what is missing),
//! record the fired rule, and spawn its virtual fingers as children of the
//! hand: VF1 (palm or thumb), VF2 (fingers, or the index's side) and, for
//! palm opposition, VF3 (the thumb closing over the object).

use crate::ecs::components::{
    GraspChoice, GraspObject, Hand, Inferred, Knowledge, Phase, Skeleton, Task, VfRole, VirtualFinger,
};
use crate::ecs::tiles::HandTiles;
use crate::io::report::FailureKind;
use crate::knowledge::Opposition;
use crate::knowledge::VfMember;
use crate::model::skeleton::Digit;
use bevy_ecs::prelude::*;

pub fn infer_rules(
    mut commands: Commands,
    kb: Res<Knowledge>,
    tiles: Res<HandTiles>,
    mut hands: Query<(Entity, &Hand, &Task, &Skeleton, &mut Phase), Without<GraspChoice>>,
    objects: Query<&GraspObject>,
) {
    for (entity, hand, task, skeleton, mut phase) in hands.iter_many_unique_mut(tiles.current()).flatten() {
        if *phase != Phase::Planning {
            continue;
        }
        let Ok(object) = objects.get(hand.object) else {
            continue;
        };
        match kb.0.infer(&object.facts, &task.attributes, skeleton.model.palm_width()) {
            Ok(inf) => {
                let fingers = inf.vf2.iter().copied();
                let thumb = vec![VfMember::Digit(Digit::Thumb)];
                let vfs: Vec<(VfRole, Vec<VfMember>)> = match inf.decision.opposition {
                    Opposition::Palm => vec![
                        (VfRole::Vf1, vec![VfMember::Palm]),
                        (VfRole::Vf2, fingers.map(VfMember::Digit).collect()),
                        (VfRole::Vf3, thumb),
                    ],
                    Opposition::Pad => vec![
                        (VfRole::Vf1, thumb),
                        (VfRole::Vf2, fingers.map(VfMember::Digit).collect()),
                    ],
                    Opposition::Side => vec![
                        (VfRole::Vf1, thumb),
                        (VfRole::Vf2, fingers.map(VfMember::DigitSide).collect()),
                    ],
                };
                for (role, members) in vfs {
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
                    posture: inf.posture,
                    rule: inf.rule,
                    trace: inf.trace,
                });
                commands.entity(entity).insert(Inferred {
                    task: inf.task,
                    mass_kg: inf.mass_kg,
                    assumptions: inf.assumptions,
                });
            }
            Err(e) => {
                *phase = Phase::Failed {
                    kind: FailureKind::NoRule,
                    reason: if e.assumptions.is_empty() {
                        format!("no rule matches the task and object: {}", e.trace.join("; "))
                    } else {
                        format!(
                            "no rule matches the task and object: {} (assumed: {})",
                            e.trace.join("; "),
                            e.assumptions.join("; ")
                        )
                    },
                };
                commands.entity(entity).insert(Inferred {
                    task: e.task,
                    mass_kg: e.mass_kg,
                    assumptions: e.assumptions,
                });
            }
        }
    }
}
