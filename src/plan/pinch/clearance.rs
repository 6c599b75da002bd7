//! What a placed pinch candidate must keep clear of: the palm and the digits
//! outside the virtual fingers off the object, every segment off the table,
//! and, for a lateral pinch, the straight approach clear of the object.

use super::geometry::PinchGeometry;
use super::input::PinchInput;
use crate::geometry::contact::{SeparatingAxis, farther_than, height_above_table, signed_distance};
use crate::geometry::pose::Pose;
use crate::model::skeleton::Digit;
use crate::motion::preshape::NON_CONTACT_CLEARANCE_M;
use crate::motion::wrap::CONTACT_GAP_M;
use glam::Vec3;

/// Whether a hand in state `q` at `wrist` keeps the palm and the fingers
/// outside the virtual fingers more than NON_CONTACT_CLEARANCE_M off the
/// object, the virtual fingers' segments other than their contact segments
/// out of it, and every segment `table_clearance` above the table. An
/// opening (`opening`) keeps every segment of the virtual fingers, the
/// contact segments too, [`CONTACT_GAP_M`] off the object: Preshape will
/// not bring a closing digit nearer (its berth), so a shape that does
/// would not be the one the hand arrives in.
pub(super) fn is_clear(
    input: &PinchInput,
    geom: &PinchGeometry,
    contact_digits: &[Digit],
    wrist: &Pose,
    q: &[f32],
    (opening, table_clearance): (bool, f32),
    poses: &mut [Pose],
) -> bool {
    let m = input.setting.model;
    m.hand_poses_from_wrist(wrist, q, poses);
    m.segments.iter().enumerate().all(|(s, seg)| {
        let sp = m.segment_pose(s, poses);
        if height_above_table(&seg.shape, &sp) < table_clearance {
            return false;
        }
        let contact = s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s);
        if contact && !opening {
            return true;
        }
        let gap = match seg.kind {
            crate::model::skeleton::SegmentKind::Phalanx(dg, _) if contact_digits.contains(&dg) => {
                if opening {
                    CONTACT_GAP_M
                } else {
                    0.0
                }
            }
            _ => NON_CONTACT_CLEARANCE_M,
        };
        // A threshold query: most segments are proven clear by their
        // bounding spheres or a separating axis, without a distance.
        let (shape, pose) = (input.setting.shape, &input.setting.pose);
        let spheres = sp.translation.distance(pose.translation) - seg.shape.bounding_radius() - shape.bounding_radius();
        spheres > gap || farther_than(&seg.shape, &sp, shape, pose, gap, &mut SeparatingAxis::default())
    })
}
/// Clearance between the open hand and the object where the approach starts, metres.
pub(crate) const APPROACH_CLEARANCE_M: f32 = 0.01;
/// Shortest straight approach of a pinch, metres.
pub(crate) const MIN_PINCH_APPROACH_M: f32 = 0.03;

/// Length of a pinch's straight approach along the palm normal: far enough
/// back that the whole open hand starts clear of the object.
pub(super) fn pinch_approach_distance(input: &PinchInput, wrist: &Pose, open: &[f32]) -> f32 {
    let m = input.setting.model;
    let down = -(wrist.rotation * Vec3::Y);
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    m.hand_poses_from_wrist(wrist, open, &mut poses);
    let deepest = m.reach_along(&poses, 0..m.segments.len(), down);
    let shallowest = input.setting.shape.support_point(&input.setting.pose, -down).dot(down);
    (deepest - shallowest + APPROACH_CLEARANCE_M).max(MIN_PINCH_APPROACH_M)
}

/// Samples along the straight final approach, one every this many metres.
pub(crate) const APPROACH_SAMPLE_M: f32 = 0.005;

/// Whether the hand, opened to `open`, slides in along `-dorsal` to `wrist`
/// over the approach distance without entering the object. Checked for
/// lateral pinches, whose hand is fully shaped before the approach; a pad
/// grasp goes on opening while it approaches (unless its opening tips would
/// sweep into the table: then it too is in shape before the approach, and
/// its reach path's replay checks the approach).
pub(super) fn approach_is_clear(input: &PinchInput, wrist: &Pose, dorsal: Vec3, open: &[f32]) -> bool {
    let m = input.setting.model;
    let dist = pinch_approach_distance(input, wrist, open);
    let n = (dist / APPROACH_SAMPLE_M).ceil() as usize;
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    (1..=n).all(|k| {
        let w = Pose::new(
            wrist.translation + dorsal * (dist * k as f32 / n as f32),
            wrist.rotation,
        );
        m.hand_poses_from_wrist(&w, open, &mut poses);
        (0..m.segments.len()).all(|s| {
            signed_distance(
                &m.segments[s].shape,
                &m.segment_pose(s, &poses),
                input.setting.shape,
                &input.setting.pose,
            ) > 0.0
        })
    })
}
