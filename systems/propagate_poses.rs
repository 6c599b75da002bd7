//! Stage 7, PropagatePoses: global poses of joints and segments, walked down the
//! ChildOf/Children hierarchy from each hand's root (the shoulder's base frame).
//! A hand none of whose joints changed since the last tick (a hand holding
//! still) keeps the poses it has.

use crate::components::{GlobalPose, Hand, Joint, Segment, Skeleton};
use bevy_ecs::prelude::*;

type Node<'a> = (
    Option<&'a Joint>,
    Option<&'a Segment>,
    &'a mut GlobalPose,
    Option<&'a Children>,
);

pub fn propagate_poses(
    hands: Query<(Ref<Hand>, &Skeleton, &Children)>,
    joints: Query<Ref<Joint>>,
    nodes: Query<Node, Without<Hand>>,
) {
    hands
        .par_iter()
        .for_each_init(Vec::new, |stack, (hand, skel, children)| {
            let moved = |&e: &Entity| joints.get(e).is_ok_and(|j| j.is_changed());
            if !hand.is_changed() && !skel.joints.iter().any(moved) {
                return;
            }
            stack.extend(children.iter().map(|c| (c, hand.base)));
            while let Some((e, parent)) = stack.pop() {
                // SAFETY: the nodes under a hand are its own (one ChildOf tree per
                // hand) and each hand is visited once, so no other thread touches them.
                let Ok((joint, segment, mut global, kids)) = (unsafe { nodes.get_unchecked(e) }) else {
                    continue;
                };
                let pose = match (joint, segment) {
                    (Some(j), _) => parent.mul(&j.def.local_pose(&j.angles[..j.def.dofs.len()])),
                    (None, Some(s)) => parent.mul(&s.def.local),
                    (None, None) => continue,
                };
                if global.0 != pose {
                    global.0 = pose;
                }
                if let Some(kids) = kids {
                    stack.extend(kids.iter().map(|c| (c, pose)));
                }
            }
        });
}
