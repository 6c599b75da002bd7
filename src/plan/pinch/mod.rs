//! The precision grasp algorithm (thesis section 4.2.3) and side opposition.
//! The pinch line runs from VF1 (the thumb pad) to VF2 (the centroid of the
//! VF2 fingers' pads, or the radial side of the index's middle phalanx for a
//! lateral pinch). Its length is measured as the widest slab that fits between
//! the digits across the line. An array of lengths from the initial posture to
//! the library posture is binary-searched for the opposition vector's
//! magnitude; the hand is then turned by quaternion so the pinch line lies
//! along the opposition vector, with the pinch line's midpoint at the object.

mod geometry;
mod search;
mod table;

use crate::geometry::contact::{height_above_table, signed_distance};
use crate::geometry::pose::Pose;
use crate::geometry::shapes::OpposablePair;
use crate::knowledge::postures::Posture;
use crate::model::skeleton::Digit;
use crate::motion::preshape::NON_CONTACT_CLEARANCE_M;
use crate::motion::wrap::WrapMode;
use crate::plan::setting::{GraspSetting, ReachCheck, Refusal, SearchFailure, Tally};
use crate::plan::{Found, PinchPlan, preshape_from};
use glam::Vec3;

pub use geometry::{
    ContactSite, ContactSurface, PINCH_SAMPLES, Pinch, PinchFailure, PinchGeometry, PinchTable, contact_surface,
    hand_depth, pinch_alignment_deg, state_between,
};
use search::PinchSearch;
pub use table::{CLOSED_MARGIN_M, LEVEL_AXIS_Y, TABLE_LIFT_WEIGHT, TABLE_ROLL_STEPS, TABLE_ROLLS_KEPT};

/// How much wider than the object the hand opens while reaching (maximum grip
/// aperture; Jeannerod 1984), metres: the widest of these that keeps the open
/// hand clear of the object and the table at the grasp pose.
pub const APERTURE_MARGINS_M: [f32; 4] = [0.02, 0.014, 0.008, 0.004];
/// Roll steps about the opposition vector tried besides the face-aligned rolls.
pub const ROLL_STEPS: usize = 24;
/// Pinch lines further than this from the opposition vector after closing rank below the rest, degrees.
pub const ALIGNMENT_GOAL_DEG: f32 = 5.0;
/// Turns of the hand that bring the closed pinch line onto the opposition vector.
pub const ALIGN_ITERATIONS: usize = 6;
/// Least height of any segment above the table at the grasp pose, metres.
pub const TABLE_CLEARANCE_M: f32 = 0.0008;
/// When the hand is moved out along its back to clear the object or the table,
/// how far every contact segment must still reach past the object's near face,
/// metres, or this fraction of the object's thickness there when it is thinner.
pub const LIFT_OVERLAP_M: f32 = 0.001;
pub const LIFT_OVERLAP_OF_THICKNESS: f32 = 0.3;

/// How far the contact segments must reach past the near face of an object
/// `half` thick (half its extent) along the lift, metres.
pub(crate) fn lift_overlap(half: f32) -> f32 {
    LIFT_OVERLAP_M.min(LIFT_OVERLAP_OF_THICKNESS * 2.0 * half)
}
/// Steps of that move, metres, and their number.
pub const LIFT_STEP_M: f32 = 0.0025;
pub const LIFT_STEPS: usize = 40;
/// Step of the fine lifts just above the table, metres, and their number.
pub const FINE_LIFT_STEP_M: f32 = 0.0003;
pub const FINE_LIFTS: usize = 4;

/// Inputs of the pinch placement search.
pub struct PinchInput<'a> {
    pub setting: GraspSetting<'a>,
    /// Full state where the pinch path starts (the posture's open form).
    pub start_state: &'a [f32],
    /// Full state with the library posture's digit angles.
    pub posture_state: &'a [f32],
    /// VF1's digit (the thumb) and VF2's fingers.
    pub vf1: Digit,
    pub vf2: &'a [Digit],
    pub site: ContactSite,
}

/// A planned pinch.
#[derive(Clone, Debug, PartialEq)]
pub struct PinchGrasp {
    pub pair: OpposablePair,
    /// Opposition vector's unit direction (VF1 toward VF2), world.
    pub axis: Vec3,
    /// Dorsal direction of the hand at the grasp (the hand approaches along its opposite), world.
    pub dorsal: Vec3,
    pub preferred: bool,
    pub wrist: Pose,
    /// Fraction of the posture path whose pinch equals the object's width (+ contact gaps).
    pub s_contact: f32,
    /// Fraction the hand shapes to while reaching (wider by the aperture margin).
    pub s_open: f32,
    pub contact_state: Vec<f32>,
    pub open_state: Vec<f32>,
    /// The dry run's closed state at the grasp pose.
    pub closed_state: Vec<f32>,
    /// Pinch line midpoint's depth below the palm's surface, metres.
    pub depth_m: f32,
    /// Length of the straight approach, metres.
    pub approach_m: f32,
    pub cost: f32,
}

/// Whether a hand in state `q` at `wrist` keeps the palm and the fingers
/// outside the virtual fingers at least NON_CONTACT_CLEARANCE_M off the
/// object, the virtual fingers' segments other than their contact segments
/// out of it, and every segment TABLE_CLEARANCE_M above the table.
pub(super) fn is_clear(
    input: &PinchInput,
    geom: &PinchGeometry,
    contact_digits: &[Digit],
    wrist: &Pose,
    q: &[f32],
    poses: &mut [Pose],
) -> bool {
    let m = input.setting.model;
    m.hand_poses_from_wrist(wrist, q, poses);
    m.segments.iter().enumerate().all(|(s, seg)| {
        let sp = m.segment_pose(s, poses);
        if height_above_table(&seg.shape, &sp) < TABLE_CLEARANCE_M {
            return false;
        }
        if s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s) {
            return true;
        }
        let d = signed_distance(&seg.shape, &sp, input.setting.shape, &input.setting.pose);
        match seg.kind {
            crate::model::skeleton::SegmentKind::Phalanx(dg, _) if contact_digits.contains(&dg) => d >= 0.0,
            _ => d >= NON_CONTACT_CLEARANCE_M,
        }
    })
}

/// Finds the pinch posture for the best opposable pair and the wrist pose that
/// aligns its pinch line with the pair's opposition vector. Candidates are
/// ranked by the faces the task prefers, then cost; each is placed clear of
/// the object and the table, closed in a dry run and turned until the closed
/// pinch line is aligned, and tested by `arm_can_reach` (the wrist pose, its
/// approach direction and length, and the open shape). The first candidate
/// whose every digit stops on the object, aligned, is taken; else the best
/// tested.
pub fn search_pinch_grasp(
    input: &PinchInput,
    mut arm_can_reach: impl FnMut(&Pose, Vec3, f32, &[f32]) -> Result<(), Refusal>,
) -> Result<PinchGrasp, SearchFailure> {
    let search = PinchSearch::new(input);
    let m = input.setting.model;
    let (reach, shoulder) = (input.setting.arm_reach(), input.setting.shoulder());
    let mut tally = Tally::default();
    let mut candidates = search.candidates(&mut tally);
    candidates.sort_by(|a, b| b.preferred.cmp(&a.preferred).then(a.cost.total_cmp(&b.cost)));
    let mut fallback: Option<(u8, PinchGrasp)> = None;
    for c in &candidates {
        let contact_state = search.table.state(m, c.s_contact);
        let Some((wrist, s_open)) = search.place(c, &contact_state) else {
            tally.blocked += 1;
            continue;
        };
        let open_state = search.open_at(s_open, &contact_state);
        let dist = (wrist.translation - shoulder).length();
        if dist > reach {
            tally.notes.push(format!(
                "{}: wrist target {dist:.3} m from the shoulder, arm reach {reach:.3} m",
                c.pair.id
            ));
            continue;
        }
        tally.reaches = true;
        let (wrist, closed, all_touch) = search.align_closed(c, wrist, &contact_state, &open_state);
        let aligned = pinch_alignment_deg(m, &search.geom, &wrist, &closed, c.axis) <= ALIGNMENT_GOAL_DEG;
        let quality = u8::from(all_touch) + u8::from(all_touch && aligned);
        if fallback.as_ref().is_some_and(|(q, _)| *q >= quality) {
            continue;
        }
        let approach = pinch_approach_distance(input, &wrist, &open_state);
        if let Err(why) = arm_can_reach(&wrist, -(wrist.rotation * Vec3::Y), approach, &open_state) {
            tally.refuse(&c.pair, why);
            continue;
        }
        let grasp = PinchGrasp {
            pair: c.pair,
            axis: c.axis,
            dorsal: wrist.rotation * Vec3::Y,
            preferred: c.preferred,
            wrist,
            s_contact: c.s_contact,
            s_open,
            contact_state,
            open_state,
            closed_state: closed,
            depth_m: c.depth,
            approach_m: approach,
            cost: c.cost,
        };
        if quality == 2 {
            return Ok(grasp);
        }
        fallback = Some((quality, grasp));
    }
    if let Some((_, g)) = fallback {
        return Ok(g);
    }
    if tally.blocked > 0 {
        tally.notes.push(format!(
            "{} hand orientations would touch the object with the palm or a finger outside the virtual fingers, or the table",
            tally.blocked
        ));
    }
    Err(tally.failure(candidates.len()))
}

/// The pad- or side-opposition plan: the pinch path from the posture's
/// open form to the library posture, the search with each candidate tested
/// as it will run (the arm's IK, the reach path with the hand opening from
/// the start state), and the accepted pinch.
pub(crate) fn plan_pinch(
    reach: &ReachCheck,
    posture: &Posture,
    thumb: Digit,
    vf2: &[Digit],
    site: ContactSite,
) -> Result<Found, SearchFailure> {
    let (m, q) = (reach.setting.model, reach.start_state);
    let posture_state = posture.state(m, q);
    let open_state = posture.open_state(m, q);
    let input = PinchInput {
        setting: reach.setting,
        start_state: &open_state,
        posture_state: &posture_state,
        vf1: thumb,
        vf2,
        site,
    };
    let opening = |open: &[f32]| preshape_from(q, m.digit_dof_range().map(|i| (i, open[i])));
    let g = search_pinch_grasp(&input, |t, d, a, open| reach.check(&opening(open), t, d, a))?;
    Ok(Found {
        pair: g.pair,
        face_normal: g.dorsal,
        preferred: g.preferred,
        wrist: g.wrist,
        preshape: opening(&g.open_state),
        approach_m: g.approach_m,
        pinch: Some(PinchPlan {
            geometry: PinchGeometry::new(m, thumb, vf2, site),
            axis: g.axis,
            s_contact: g.s_contact,
            s_open: g.s_open,
            depth_m: g.depth_m,
            posture_state,
            closed_state: g.closed_state,
        }),
    })
}

/// Clearance between the open hand and the object where the approach starts, metres.
pub const APPROACH_CLEARANCE_M: f32 = 0.01;
/// Shortest straight approach of a pinch, metres.
pub const MIN_PINCH_APPROACH_M: f32 = 0.03;

/// Length of a pinch's straight approach along the palm normal: far enough
/// back that the whole open hand starts clear of the object.
pub fn pinch_approach_distance(input: &PinchInput, wrist: &Pose, open: &[f32]) -> f32 {
    let m = input.setting.model;
    let down = -(wrist.rotation * Vec3::Y);
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    m.hand_poses_from_wrist(wrist, open, &mut poses);
    let deepest = m.reach_along(&poses, 0..m.segments.len(), down);
    let shallowest = input.setting.shape.support_point(&input.setting.pose, -down).dot(down);
    (deepest - shallowest + APPROACH_CLEARANCE_M).max(MIN_PINCH_APPROACH_M)
}

/// Samples along the straight final approach, one every this many metres.
pub const APPROACH_SAMPLE_M: f32 = 0.005;

/// Whether the hand, opened to `open`, slides in along `-dorsal` to `wrist`
/// over the approach distance without entering the object. Checked for
/// lateral pinches, whose hand is fully shaped before the approach; a pad
/// grasp goes on opening while it approaches.
pub(super) fn approach_is_clear(input: &PinchInput, wrist: &Pose, dorsal: Vec3, open: &[f32]) -> bool {
    let m = input.setting.model;
    let dist = pinch_approach_distance(input, &Pose::new(wrist.translation, wrist.rotation), open);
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

/// How a digit of a pad or side grasp closes: all move toward the posture,
/// except the index of a lateral pinch, which holds still as the anvil.
pub fn closing_mode(digit: Digit, site: ContactSite) -> WrapMode {
    if site == ContactSite::Side && digit != Digit::Thumb {
        WrapMode::Hold
    } else {
        WrapMode::TowardPosture
    }
}
