//! Stage 7, PropagatePoses: each hand's state vector out to its joint
//! entities' angles, and the global poses of its joints and segments down its
//! ChildOf tree from the hand's root (the shoulder's base frame). The skeleton
//! model lists joints parents first, so one pass in that order walks the tree
//! without visiting the entities' Children lists. A hand whose state and
//! base did not change since this system last ran over its tile (a hand
//! holding still) keeps what it has.

use crate::ecs::components::{GlobalPose, Hand, HandState, Joint, Skeleton};
use crate::ecs::tiles::HandTiles;
use bevy_ecs::change_detection::Tick;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemChangeTick;

pub fn propagate_poses(
    mut tiles: ResMut<HandTiles>,
    ticks: SystemChangeTick,
    hands: Query<(Ref<Hand>, &Skeleton, Ref<HandState>)>,
    joints: Query<&mut Joint>,
    poses: Query<&mut GlobalPose, Without<Hand>>,
) {
    let this_run = ticks.this_run();
    let since = tiles.swap_propagated(this_run);
    let changed = move |t: Tick| since.is_none_or(|s| t.is_newer_than(s, this_run));
    hands
        .par_iter_many_unique(tiles.current())
        .for_each_init(Vec::new, |world, item| {
            let Ok((hand, skel, state)) = item else {
                return;
            };
            if !changed(hand.last_changed()) && !changed(state.last_changed()) {
                return;
            }
            let q = &state.0;
            for &e in &skel.joints {
                // SAFETY: a joint entity belongs to one hand and each hand is
                // visited once, so no other thread touches this joint.
                if let Ok(mut j) = unsafe { joints.get_unchecked(e) } {
                    let new = &q[j.first_dof..j.first_dof + j.dofs];
                    if j.angles() != new {
                        let n = j.dofs;
                        j.angles[..n].copy_from_slice(new);
                    }
                }
            }
            skel.model.joint_poses(&hand.base, q, world);
            let segments = (0..skel.model.segments.len()).map(|s| skel.model.segment_pose(s, world));
            let entities = skel.joints.iter().chain(&skel.segments);
            for (&e, pose) in entities.zip(world.iter().copied().chain(segments)) {
                // SAFETY: as for the joints, the pose belongs to this hand alone.
                if let Ok(mut global) = unsafe { poses.get_unchecked(e) }
                    && global.0 != pose
                {
                    global.0 = pose;
                }
            }
        });
}
