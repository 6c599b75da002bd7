//! Stage 7, PropagatePoses: global poses of each hand's joints and segments,
//! down its ChildOf tree from the hand's root (the shoulder's base frame). The
//! skeleton model lists joints parents first, so one pass in that order walks
//! the tree without visiting the entities' Children lists. A hand none of
//! whose joints changed since the last tick (a hand holding still) keeps the
//! poses it has.

use crate::components::{GlobalPose, Hand, Joint, Skeleton};
use bevy_ecs::prelude::*;

pub fn propagate_poses(
    hands: Query<(Ref<Hand>, &Skeleton)>,
    joints: Query<Ref<Joint>>,
    poses: Query<&mut GlobalPose, Without<Hand>>,
) {
    hands.par_iter().for_each_init(
        || (Vec::new(), Vec::new()),
        |(q, world), (hand, skel)| {
            let moved = |&e: &Entity| joints.get(e).is_ok_and(|j| j.is_changed());
            if !hand.is_changed() && !skel.joints.iter().any(moved) {
                return;
            }
            q.clear();
            for &e in &skel.joints {
                if let Ok(j) = joints.get(e) {
                    q.extend_from_slice(j.angles());
                }
            }
            skel.model.joint_poses(&hand.base, q, world);
            let segments = (0..skel.model.segments.len()).map(|s| skel.model.segment_pose(s, world));
            let entities = skel.joints.iter().chain(&skel.segments);
            for (&e, pose) in entities.zip(world.iter().copied().chain(segments)) {
                // SAFETY: a joint or segment entity belongs to one hand and each
                // hand is visited once, so no other thread touches its pose.
                if let Ok(mut global) = unsafe { poses.get_unchecked(e) }
                    && global.0 != pose
                {
                    global.0 = pose;
                }
            }
        },
    );
}
