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
/// The scan's coarse pass takes every this many roll steps, the fine pass
/// every step within one coarse step of the best few: a quarter of the
/// work. A best region narrower than a coarse step whose coarse neighbours
/// all score worse than three others could be missed; on the coverage
/// study none is (its reports are byte-identical) nor on the test's coins.
const COARSE_STEP: usize = 5;
/// How much narrower than the object the table-top roll scan looks, metres.
pub(crate) const CLOSED_MARGIN_M: f32 = 0.003;
/// An opposition axis with at most this vertical component is level enough
/// for a pinch off the table.
pub(crate) const LEVEL_AXIS_Y: f32 = 0.3;
/// The most a table-top pinch is tilted out of level to bring its tips
/// level ([`level_tilt`]), degrees: within the pinch line's 5 degrees.
pub(crate) const MAX_LEVEL_TILT_DEG: f32 = 4.0;
/// A levelling tilt smaller than this makes no candidate of its own, degrees.
const MIN_LEVEL_TILT_DEG: f32 = 0.5;
/// Tips nearer than this along the pinch line are not levelled, metres.
const MIN_LEVEL_SPAN_M: f32 = 1e-3;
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
/// (each diameter of a round pair). Each "up" comes with its levelling
/// tilt ([`level_tilt`]). The scan is coarse to fine ([`COARSE_STEP`]).
pub(super) fn table_ups(
    m: &SkeletonModel,
    geom: &PinchGeometry,
    shapes: &[Vec<Pose>],
    centre: Vec3,
    half: f32,
    dir: Vec3,
    from: Vec3,
) -> Vec<(Vec3, f32)> {
    scan_table_ups(m, geom, shapes, (centre, half), dir, from, COARSE_STEP)
}

/// [`table_ups`], its coarse pass every `coarse` roll steps (1: every step).
fn scan_table_ups(
    m: &SkeletonModel,
    geom: &PinchGeometry,
    shapes: &[Vec<Pose>],
    (centre, half): (Vec3, f32),
    dir: Vec3,
    from: Vec3,
    coarse: usize,
) -> Vec<(Vec3, f32)> {
    let overlap = lift_overlap(half);
    let contact = |s: usize| s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s);
    let e1 = (from - dir * from.dot(dir))
        .try_normalize()
        .unwrap_or(dir.any_orthonormal_vector());
    let e2 = e1.cross(dir);
    let score = |k: usize| {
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
        (score, k, up)
    };
    // Coarse to fine: every `coarse`-th roll, then every roll within a
    // coarse step of the best few of those.
    let mut scored: Vec<(f32, usize, Vec3)> = (0..TABLE_ROLL_STEPS).step_by(coarse).map(score).collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut fine: Vec<usize> = scored
        .iter()
        .take(TABLE_ROLLS_KEPT)
        .flat_map(|&(_, k, _)| (1..coarse).flat_map(move |d| [k + d, k + TABLE_ROLL_STEPS - d]))
        .map(|k| k % TABLE_ROLL_STEPS)
        .collect();
    fine.sort_unstable();
    fine.dedup();
    scored.extend(fine.into_iter().map(score));
    scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    scored
        .into_iter()
        .take(TABLE_ROLLS_KEPT)
        .flat_map(|(_, _, u)| {
            let tilt = level_tilt(m, geom, &shapes[0], u, dir);
            std::iter::once((u, 0.0)).chain((tilt.abs() >= MIN_LEVEL_TILT_DEG.to_radians()).then_some((u, tilt)))
        })
        .collect()
}

/// The tilt of the hand about `dir x up` (hand frame, radians, at most
/// [`MAX_LEVEL_TILT_DEG`]) that brings the lowest points of VF1's contact
/// segment and of the highest-sitting VF2 contact segment level, in the
/// hand-frame poses `poses`: the thumb's tip and a finger's differ in
/// shape, so a level pinch line leaves one of them lower, and a coin's
/// edge is thinner than the difference.
fn level_tilt(m: &SkeletonModel, geom: &PinchGeometry, poses: &[Pose], up: Vec3, dir: Vec3) -> f32 {
    let low = |s: usize| {
        let p = m.segments[s].shape.support_point(&m.segment_pose(s, poses), -up);
        (p.dot(up), p.dot(dir))
    };
    let (h1, x1) = low(geom.vf1.segment);
    let Some((h2, x2)) = geom
        .vf2
        .iter()
        .map(|c| low(c.segment))
        .max_by(|a, b| a.0.total_cmp(&b.0))
    else {
        return 0.0;
    };
    if x2 - x1 < MIN_LEVEL_SPAN_M {
        return 0.0;
    }
    let max = MAX_LEVEL_TILT_DEG.to_radians();
    ((h1 - h2) / (x2 - x1)).atan().clamp(-max, max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knowledge::postures::PostureLibrary;
    use crate::model::hand::{ArmDimensions, HandDimensions, build_skeleton};
    use crate::model::skeleton::{Digit, Side};
    use crate::plan::pinch::ContactSite;
    use crate::plan::pinch::geometry::PinchTable;
    use glam::Quat;

    /// The tip pinch's geometry and table of a hand `length` by `breadth`.
    fn tip_pinch(length: f32, breadth: f32, side: Side) -> (SkeletonModel, PinchGeometry, PinchTable) {
        let tip = PostureLibrary::default_library().get("tip_pinch").unwrap().clone();
        let m = build_skeleton(&HandDimensions { length, breadth }, &ArmDimensions::TYPICAL_ADULT, side);
        let q0 = m.neutral_state();
        let geom = PinchGeometry::new(&m, Digit::Thumb, &tip.vf2, ContactSite::Tip);
        let table = PinchTable::build(&m, &geom, &tip.open_state(&m, &q0), &tip.state(&m, &q0));
        (m, geom, table)
    }

    /// A tip pinch of a coin 19 mm across and 2 mm thick, on the 5th and the
    /// 95th percentile hands, both sides: every table-top roll comes level
    /// and, where its tips lie at different heights (a tilt of half a
    /// degree or more levels them), tilted too; tilted by
    /// its levelling tilt about `dir x up`, the thumb's and the index's
    /// lowest points lie level to 0.05 mm (or the tilt is the most, 4
    /// degrees, and the difference less than level's); and some roll's tips
    /// differ by 0.25 mm or more (on a coin 1.25 mm thick, the window
    /// between clearing the table and reaching its edge is about as narrow).
    #[test]
    fn a_table_top_pinch_is_tilted_to_bring_its_tips_level() {
        let mut uneven = 0;
        for (length, breadth) in [(0.165, 0.071), (0.205, 0.097)] {
            for side in [Side::Right, Side::Left] {
                let (m, geom, table) = tip_pinch(length, breadth, side);
                // As the search scans: the contact shape, the least open and
                // one a little narrower than the coin.
                let shapes: Vec<Vec<Pose>> = [0.001, 0.001 + 0.004, 0.001 - CLOSED_MARGIN_M]
                    .map(|gap| {
                        let s = table.find(&m, &geom, 0.019 + gap).unwrap();
                        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
                        m.hand_poses_from_wrist(&Pose::IDENTITY, &table.state(&m, s), &mut poses);
                        poses
                    })
                    .into();
                let poses = shapes[0].clone();
                let s = table.find(&m, &geom, 0.019 + 0.001).unwrap();
                let pinch = geom.measure(
                    &m,
                    &Pose::IDENTITY,
                    &table.state(&m, s),
                    &mut vec![Pose::IDENTITY; m.joints.len()],
                );
                let from = pinch.dir.any_orthonormal_vector();
                let ups = table_ups(&m, &geom, &shapes, pinch.centre, 0.001, pinch.dir, from);
                assert!(ups.iter().filter(|u| u.1 == 0.0).count() >= TABLE_ROLLS_KEPT, "{ups:?}");
                let low = |s: usize, rot: Quat, up: Vec3| {
                    let pose = Pose::from_rotation(rot).mul(&m.segment_pose(s, &poses));
                    m.segments[s].shape.support_point(&pose, -up).dot(up)
                };
                for &(up, tilt) in &ups {
                    let gap = |rot: Quat| low(geom.vf1.segment, rot, up) - low(geom.vf2[0].segment, rot, up);
                    let level = gap(Quat::IDENTITY);
                    if tilt == 0.0 {
                        continue;
                    }
                    uneven += usize::from(level.abs() > 2.5e-4);
                    let tilted = gap(Quat::from_axis_angle(pinch.dir.cross(up).normalize(), tilt));
                    let most = (tilt.abs() - MAX_LEVEL_TILT_DEG.to_radians()).abs() < 1e-6;
                    assert!(
                        tilted.abs() < 5e-5 || (most && tilted.abs() < level.abs()),
                        "HL {length} {side:?}: {level} -> {tilted} at {tilt} rad"
                    );
                }
            }
        }
        assert!(uneven > 0, "some roll's tips lie 0.25 mm or more apart in height");
    }

    /// The coarse-to-fine scan keeps the rolls the scan of every step
    /// keeps (and their tilts, exactly): tip pinches of coins 10, 19 and
    /// 28 mm across, 1.25 and 3.75 mm thick, on the 5th and the 95th
    /// percentile hands, both sides, the scan started from 8 rolls.
    #[test]
    fn the_coarse_to_fine_scan_keeps_the_rolls_of_every_step() {
        for (length, breadth) in [(0.165, 0.071), (0.205, 0.097)] {
            for side in [Side::Right, Side::Left] {
                let (m, geom, table) = tip_pinch(length, breadth, side);
                for width in [0.010, 0.019, 0.028] {
                    let shapes: Vec<Vec<Pose>> = [0.001, 0.005, 0.001 - CLOSED_MARGIN_M]
                        .map(|gap| {
                            let s = table.find(&m, &geom, width + gap).unwrap();
                            let mut poses = vec![Pose::IDENTITY; m.joints.len()];
                            m.hand_poses_from_wrist(&Pose::IDENTITY, &table.state(&m, s), &mut poses);
                            poses
                        })
                        .into();
                    let pinch = geom.measure(
                        &m,
                        &Pose::IDENTITY,
                        &table.state(&m, table.find(&m, &geom, width + 0.001).unwrap()),
                        &mut vec![Pose::IDENTITY; m.joints.len()],
                    );
                    for half in [0.000625, 0.001875] {
                        for k in 0..8 {
                            let turn = Quat::from_axis_angle(pinch.dir, k as f32 * 0.785);
                            let from = turn * pinch.dir.any_orthonormal_vector();
                            let at = (pinch.centre, half);
                            let every = scan_table_ups(&m, &geom, &shapes, at, pinch.dir, from, 1);
                            let coarse = scan_table_ups(&m, &geom, &shapes, at, pinch.dir, from, COARSE_STEP);
                            assert_eq!(every, coarse, "HL {length} {side:?} {width} m, {half} m, from {k}");
                        }
                    }
                }
            }
        }
    }
}
