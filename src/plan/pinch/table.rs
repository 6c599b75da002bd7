//! Table-top pinches: for an object resting on the table, the rolls of the
//! hand about the opposition axis that let only the contact segments get
//! as low as the object (picking a coin or a pencil off the table).

use super::geometry::PinchGeometry;
use super::input::{TABLE_CLEARANCE_M, lift_overlap};
use crate::geometry::pose::Pose;
use crate::model::skeleton::SkeletonModel;
use crate::motion::preshape::NON_CONTACT_CLEARANCE_M;
use glam::Vec3;

/// Roll steps of the scan for table-top pinches.
pub(crate) const TABLE_ROLL_STEPS: usize = 360;
/// How much narrower than the object the table-top roll scan looks, metres.
pub(crate) const CLOSED_MARGIN_M: f32 = 0.003;
/// An opposition axis with at most this vertical component is level enough
/// for a pinch off the table.
pub(crate) const LEVEL_AXIS_Y: f32 = 0.3;
/// How many of the best table-top rolls become candidates.
pub(crate) const TABLE_ROLLS_KEPT: usize = 3;

/// Weight of lifting the pinch line above the object's centre in the
/// table-top roll score (the tips then meet the object further from the
/// points the pinch was planned for).
pub(crate) const TABLE_LIFT_WEIGHT: f32 = 0.3;

/// For an object resting on the table, `half` its half height: the
/// directions of "up" in the hand frame (perpendicular to the pinch line
/// `dir`, a roll of the hand about a level opposition axis each), best
/// first, for a hand in `shapes` (hand-frame poses) whose pinch centre is
/// `centre` (hand frame). A roll is good when, lifted just enough for every
/// segment to clear the table, the contact segments still reach past the
/// object's top and the other segments stay above it; least lift first.
/// Picking a thin object off the table needs the tips to be the only part of
/// the hand that gets that low. The scan turns from `from` (the roll that
/// the pinch line's shortest turn onto the axis leaves) as a roll about the
/// axis turns the hand; it is the hand's own, so it serves every level axis
/// (each diameter of a round pair).
pub(super) fn table_ups(
    m: &SkeletonModel,
    geom: &PinchGeometry,
    shapes: &[Vec<Pose>],
    centre: Vec3,
    half: f32,
    dir: Vec3,
    from: Vec3,
) -> Vec<Vec3> {
    let overlap = lift_overlap(half);
    let contact = |s: usize| s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s);
    let e1 = (from - dir * from.dot(dir))
        .try_normalize()
        .unwrap_or(dir.any_orthonormal_vector());
    let e2 = e1.cross(dir);
    let mut scored: Vec<(f32, Vec3)> = (0..TABLE_ROLL_STEPS)
        .map(|k| {
            let (sin, cos) = (k as f32 * std::f32::consts::TAU / TABLE_ROLL_STEPS as f32).sin_cos();
            let up = e1 * cos + e2 * sin;
            // Heights above the pinch centre, which sits at the object's centre.
            let (mut reach, mut lowest, mut others) = (f32::NEG_INFINITY, f32::INFINITY, f32::INFINITY);
            for (s, seg) in m.segments.iter().enumerate() {
                for poses in shapes {
                    let low = (seg.shape.support_point(&m.segment_pose(s, poses), -up) - centre).dot(up);
                    lowest = lowest.min(low);
                    if contact(s) {
                        reach = reach.max(low);
                    } else {
                        others = others.min(low);
                    }
                }
            }
            let lift = (TABLE_CLEARANCE_M - half - lowest).max(0.0);
            let score = (reach + lift - (half - overlap)).max(0.0)
                + (half + NON_CONTACT_CLEARANCE_M - others - lift).max(0.0)
                + TABLE_LIFT_WEIGHT * lift;
            (score, up)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored.into_iter().take(TABLE_ROLLS_KEPT).map(|(_, u)| u).collect()
}
