//! Stage 7, PropagatePoses: the global poses of each hand's joints and
//! segments, from its state vector, down its ChildOf tree from the hand's root
//! (the shoulder's base frame). The skeleton model lists joints parents
//! first, so one pass in that order walks the tree without visiting the
//! entities' Children lists. A hand whose state and base did not change since
//! this system last ran over its tile (a hand holding still) keeps what it
//! has.

use crate::ecs::components::{GlobalPose, Hand, HandState, Skeleton};
use crate::ecs::tiles::HandTiles;
use bevy_ecs::change_detection::Tick;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemChangeTick;
use bevy_ecs::world::WorldId;

#[expect(
    unsafe_code,
    reason = "hands are visited in parallel, each writing its own joints' and segments' poses through one query"
)]
pub fn propagate_poses(
    mut tiles: ResMut<HandTiles>,
    ticks: SystemChangeTick,
    world: WorldId,
    hands: Query<(Ref<Hand>, &Skeleton, Ref<HandState>)>,
    poses: Query<&mut GlobalPose, Without<Hand>>,
) {
    let this_run = ticks.this_run();
    let since = tiles.swap_propagated(this_run);
    let changed = move |t: Tick| since.is_none_or(|s| t.is_newer_than(s, this_run));
    hands
        .par_iter_many_unique(tiles.current())
        .for_each_init(Vec::new, |joint_poses, item| {
            let Ok((hand, skel, state)) = item else {
                return;
            };
            // A skeleton moved in from another World lists that World's entities.
            if skel.world() != world || (!changed(hand.last_changed()) && !changed(state.last_changed())) {
                return;
            }
            skel.model.joint_poses(&hand.base, &state.0, joint_poses);
            let segments = (0..skel.model.segments.len()).map(|s| skel.model.segment_pose(s, joint_poses));
            let entities = skel.joints().iter().chain(skel.segments());
            for (&e, pose) in entities.zip(joint_poses.iter().copied().chain(segments)) {
                // SAFETY: the entities of a hand's skeleton belong to it alone
                // (only the crate makes a Skeleton, each with entities spawned
                // for it, checked when the World is built; it cannot be cloned
                // or its lists changed, and one from another World was skipped
                // above), each hand of the tile is visited once
                // (`par_iter_many_unique`), and `poses` (Without<Hand>) shares
                // no component with `hands`: no other task holds `e`'s pose.
                if let Ok(mut global) = unsafe { poses.get_unchecked(e) }
                    && global.0 != pose
                {
                    global.0 = pose;
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::components::{Joint, Segment};
    use crate::geometry::pose::Pose;
    use crate::systems::stage_test::{run, simulation};

    /// PropagatePoses alone, bevy_transform's way: after one hand's state
    /// changes, each of its joints and segments has exactly the global pose
    /// forward kinematics gives (its ChildOf parent's pose times its local
    /// one); the other hand, whose state did not change, is not visited (a
    /// pose put on its elbow by hand stays, its other entities are not written).
    #[test]
    fn propagate_poses_writes_the_changed_hand_s_poses_down_its_tree() {
        let mut sim = simulation("two_hands.ron");
        let (moved, still) = (sim.hands[0], sim.hands[1]);
        run(&mut sim.world, propagate_poses);
        sim.world.clear_trackers();
        let still_elbow = sim.world.get::<Skeleton>(still).unwrap().joints()[1];
        sim.world.get_mut::<GlobalPose>(still_elbow).unwrap().0 = Pose::IDENTITY;
        sim.world.clear_trackers();
        let before: Vec<GlobalPose> = {
            let skel = sim.world.get::<Skeleton>(still).unwrap();
            let all = skel.joints().iter().chain(skel.segments());
            all.map(|&e| *sim.world.get::<GlobalPose>(e).unwrap()).collect()
        };
        {
            let mut state = sim.world.get_mut::<HandState>(moved).unwrap();
            state.0[0] += 0.3;
            state.0[3] -= 0.4;
        }
        run(&mut sim.world, propagate_poses);
        let w = &sim.world;
        let (hand, skel) = (w.get::<Hand>(moved).unwrap(), w.get::<Skeleton>(moved).unwrap());
        let q = &w.get::<HandState>(moved).unwrap().0;
        let m = &skel.model;
        let mut want = Vec::new();
        m.joint_poses(&hand.base, q, &mut want);
        for &e in skel.joints() {
            let j = w.get::<Joint>(e).unwrap().index;
            assert_eq!(w.get::<GlobalPose>(e).unwrap().0, want[j], "joint {}", m.joints[j].name);
            let parent = w.get::<ChildOf>(e).unwrap().parent();
            let parent_pose = match m.joints[j].parent {
                Some(_) => w.get::<GlobalPose>(parent).unwrap().0,
                None => hand.base,
            };
            assert_eq!(parent_pose.mul(&m.local_pose(j, q)), want[j]);
        }
        for &e in skel.segments() {
            let s = w.get::<Segment>(e).unwrap().index;
            let joint = w.get::<GlobalPose>(w.get::<ChildOf>(e).unwrap().parent()).unwrap().0;
            assert_eq!(w.get::<GlobalPose>(e).unwrap().0, joint.mul(&m.segments[s].local));
        }
        assert_ne!(w.get::<GlobalPose>(skel.joints()[1]).unwrap().0, Pose::IDENTITY);
        let skel = w.get::<Skeleton>(still).unwrap();
        for (k, &e) in skel.joints().iter().chain(skel.segments()).enumerate() {
            let pose = w.entity(e).get_ref::<GlobalPose>().unwrap();
            assert!(!pose.is_changed(), "the still hand's entity {k} was written");
            assert_eq!(*pose, before[k]);
        }
        assert_eq!(w.get::<GlobalPose>(still_elbow).unwrap().0, Pose::IDENTITY);
    }
}
