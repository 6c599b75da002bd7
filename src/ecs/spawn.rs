//! A validated scene spawned into a World: each object an entity with its
//! shape and pose; each hand an entity with its skeleton's joints and
//! segments as entities of their own (`ChildOf` their joint), all at the
//! global poses of the neutral state, so the World is consistent before the
//! first tick.

use crate::ecs::components::*;
use crate::io::scene::{Scene, SceneHand};
use crate::model::hand::{build_skeleton, start_pose};
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// Spawns the scene's objects and hands; their entities in scene order.
pub(crate) fn spawn_scene(world: &mut World, scene: &Scene) -> (Vec<Entity>, Vec<Entity>) {
    let objects: Vec<Entity> = scene
        .objects
        .iter()
        .map(|o| {
            world
                .spawn((
                    GraspObject {
                        name: o.name.clone(),
                        shape: o.shape,
                        facts: o.facts.clone(),
                    },
                    GlobalPose(o.pose),
                ))
                .id()
        })
        .collect();
    let hands: Vec<Entity> = scene.hands.iter().map(|h| spawn_hand(world, h, &objects)).collect();
    if let Err(e) = check_skeletons(world, &hands) {
        unreachable!("each hand is spawned with its own joints and segments: {e}");
    }
    (hands, objects)
}

/// Spawns one hand (its object among `objects`), its joints and its segments.
fn spawn_hand(world: &mut World, h: &SceneHand, objects: &[Entity]) -> Entity {
    let model = Arc::new(build_skeleton(&h.hand, &h.arm, h.side));
    let start = start_pose(&model, h.start_xz, h.start_yaw);
    let q = model.neutral_state();
    let mut joint_poses = Vec::with_capacity(model.joints.len());
    model.joint_poses(&h.base, &q, &mut joint_poses);
    let root = world
        .spawn((
            Hand {
                name: h.name.clone(),
                base: h.base,
                upright_base: h.base,
                trunk: h.trunk,
                object: objects[h.object],
                start,
                path: h.path.clone(),
            },
            Task {
                attributes: h.task,
                goal: h.goal.clone(),
            },
            Phase::Planning,
            IkStatus::default(),
            Recording::default(),
            HandState(q),
        ))
        .id();
    let mut joints = Vec::with_capacity(model.joints.len());
    for (index, def) in model.joints.iter().enumerate() {
        let parent = def.parent.map_or(root, |p| joints[p]);
        let pose = GlobalPose(joint_poses[index]);
        joints.push(world.spawn((Joint { index }, pose, ChildOf(parent))).id());
    }
    let segments = model
        .segments
        .iter()
        .enumerate()
        .map(|(index, s)| {
            let pose = GlobalPose(model.segment_pose(index, &joint_poses));
            world.spawn((Segment { index }, pose, ChildOf(joints[s.joint]))).id()
        })
        .collect();
    let id = world.id();
    world
        .entity_mut(root)
        .insert(Skeleton::new(model, joints, segments, id));
    root
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::simulation::Simulation;
    use crate::systems::propagate_poses::propagate_poses;
    use bevy_ecs::schedule::Schedule;

    fn scene(file: &str) -> Scene {
        let path = format!("{}/scenes/{file}", env!("CARGO_MANIFEST_DIR"));
        Scene::load(std::path::Path::new(&path), None, None).expect("scene loads")
    }

    /// The check PropagatePoses relies on: a spawned World passes it; hands
    /// whose skeletons list the same joint do not, and the error names the
    /// entity and both hands.
    #[test]
    fn hands_that_share_an_entity_are_refused() {
        let mut sim = Simulation::new(&scene("two_hands.ron"));
        assert_eq!(check_skeletons(&sim.world, &sim.hands), Ok(()));
        let (a, b) = (sim.hands[0], sim.hands[1]);
        let skel = sim.world.get::<Skeleton>(a).unwrap();
        let shared = Skeleton::new(
            skel.model.clone(),
            skel.joints().to_vec(),
            skel.segments().to_vec(),
            sim.world.id(),
        );
        let first_joint = skel.joints()[0];
        sim.world.entity_mut(b).insert(shared);
        let err = check_skeletons(&sim.world, &sim.hands).unwrap_err();
        assert_eq!(
            err,
            SharedEntity {
                entity: first_joint,
                first: a,
                second: b
            }
        );
        assert!(err.to_string().contains(&format!("hand {a} and hand {b}")), "{err}");
    }

    /// A skeleton taken out of one World and put into another, whose
    /// entities have the same ids, is not used there: PropagatePoses leaves
    /// that World's joints where they are.
    #[test]
    fn a_skeleton_from_another_world_writes_nothing() {
        let mut from = Simulation::new(&scene("lift_steel_cylinder.ron"));
        let mut into = Simulation::new(&scene("lift_steel_cylinder.ron"));
        let skel = from.world.entity_mut(from.hands[0]).take::<Skeleton>().unwrap();
        let hand = into.hands[0];
        let elbow = into.world.get::<Skeleton>(hand).unwrap().joints()[1];
        assert_eq!(skel.joints()[1], elbow, "the two Worlds' entities have the same ids");
        let before = *into.world.get::<GlobalPose>(elbow).unwrap();
        into.world.entity_mut(hand).insert(skel);
        into.world.get_mut::<HandState>(hand).unwrap().0[0] += 0.5;
        let mut schedule = Schedule::default();
        schedule.add_systems(propagate_poses);
        schedule.run(&mut into.world);
        assert_eq!(*into.world.get::<GlobalPose>(elbow).unwrap(), before);
    }
}
