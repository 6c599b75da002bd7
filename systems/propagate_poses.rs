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
