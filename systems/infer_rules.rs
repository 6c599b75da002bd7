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
                for (role, members) in virtual_fingers(inf.decision.opposition, &inf.vf2) {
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
                    fewer_fingers: inf.fewer_fingers,
                    rule_vf2: Vec::new(),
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

/// The members of each virtual finger of `opposition` with VF2 `fingers`:
/// the palm, the fingers and the thumb over the object (palm); the thumb
/// and the finger pads (pad) or the index's side (side).
fn virtual_fingers(opposition: Opposition, fingers: &[Digit]) -> Vec<(VfRole, Vec<VfMember>)> {
    let fingers = fingers.iter().copied();
    let thumb = vec![VfMember::Digit(Digit::Thumb)];
    match opposition {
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::ShapeSpec;
    use crate::knowledge::{GraspKind, Level, ObjectFacts, TaskQuery};
    use crate::systems::stage_test::{run, simulation};

    fn vfs_of(world: &World, hand: Entity) -> Vec<VirtualFinger> {
        let children = world.get::<Children>(hand).map(|c| c.to_vec()).unwrap_or_default();
        children
            .iter()
            .filter_map(|&c| world.get::<VirtualFinger>(c).cloned())
            .collect()
    }

    /// InferRules alone on the demo: the rule that fires, the task and mass
    /// after inference, and the three virtual fingers of a palm grasp as
    /// children of the hand; run again, it changes nothing.
    #[test]
    fn infer_rules_records_the_choice_and_spawns_the_virtual_fingers() {
        let mut sim = simulation("lift_steel_cylinder.ron");
        let hand = sim.hands[0];
        run(&mut sim.world, infer_rules);
        let choice = sim.world.get::<GraspChoice>(hand).expect("a rule fired");
        assert_eq!(choice.rule, "cylinder_precision_small_dimensions_large_palm");
        assert_eq!(
            (choice.opposition, choice.grasp),
            (Opposition::Palm, GraspKind::PowerThumbAbducted)
        );
        let inferred = sim.world.get::<Inferred>(hand).unwrap();
        assert_eq!(
            (inferred.task.force, inferred.task.precision),
            (Level::High, Level::Low)
        );
        assert!((inferred.mass_kg - 2.96).abs() < 1e-6, "given: {}", inferred.mass_kg);
        let vfs = vfs_of(&sim.world, hand);
        let members = |role| vfs.iter().find(|v| v.role == role).map(|v| v.members.clone());
        assert_eq!(members(VfRole::Vf1), Some(vec![VfMember::Palm]));
        assert_eq!(members(VfRole::Vf2), Some(Digit::FINGERS.map(VfMember::Digit).to_vec()));
        assert_eq!(members(VfRole::Vf3), Some(vec![VfMember::Digit(Digit::Thumb)]));
        assert!(vfs.iter().all(|v| v.hand == hand));
        run(&mut sim.world, infer_rules);
        assert_eq!(
            vfs_of(&sim.world, hand).len(),
            3,
            "a hand with a choice is not inferred again"
        );
        assert_eq!(*sim.world.get::<Phase>(hand).unwrap(), Phase::Planning);
    }

    /// An object and task no rule covers: the hand fails as `no_rule`, each
    /// rule's failure in the reason, and still gets what inference completed.
    #[test]
    fn a_task_no_rule_covers_fails_the_hand() {
        let mut sim = simulation("lift_heavy_box.ron");
        let (hand, object) = (sim.hands[0], sim.objects[0]);
        let huge = ShapeSpec::Cuboid {
            size_m: (0.5, 0.5, 0.5),
        };
        sim.world.get_mut::<GraspObject>(object).unwrap().facts = ObjectFacts::of(&huge, Some(1.0), None);
        sim.world.get_mut::<Task>(hand).unwrap().attributes = TaskQuery {
            force: Some(Level::Low),
            precision: Some(Level::High),
        };
        run(&mut sim.world, infer_rules);
        let Phase::Failed { kind, reason } = sim.world.get::<Phase>(hand).unwrap() else {
            panic!("the hand fails");
        };
        assert_eq!(*kind, FailureKind::NoRule);
        for rule in &sim.world.resource::<Knowledge>().0.rules {
            assert!(
                reason.contains(&format!("{}: ", rule.name)),
                "{} not in {reason}",
                rule.name
            );
        }
        assert!(sim.world.get::<GraspChoice>(hand).is_none());
        assert!(sim.world.get::<Inferred>(hand).is_some());
        assert!(vfs_of(&sim.world, hand).is_empty());
    }
}
