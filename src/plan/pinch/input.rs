//! The pinch search's input and output, its tuning, and how each digit of
//! a pad or side grasp closes.

use super::geometry::ContactSite;
use crate::geometry::pose::Pose;
use crate::geometry::shapes::OpposablePair;
use crate::model::skeleton::Digit;
use crate::motion::wrap::WrapMode;
use crate::plan::setting::GraspSetting;
use glam::Vec3;

/// How much wider than the object the hand opens while reaching (maximum grip
/// aperture; Jeannerod 1984), metres: the widest of these that keeps the open
/// hand clear of the object and the table at the grasp pose.
pub(crate) const APERTURE_MARGINS_M: [f32; 4] = [0.02, 0.014, 0.008, 0.004];
/// Roll steps about the opposition vector tried besides the face-aligned rolls.
pub(crate) const ROLL_STEPS: usize = 24;
/// A pinch whose closed line lies further than this from its opposition
/// vector, even turned onto it, is refused (issue 15, point 3), degrees.
pub(crate) const ALIGNMENT_GOAL_DEG: f32 = 5.0;
/// Turns of the hand that bring the closed pinch line onto the opposition vector.
pub(crate) const ALIGN_ITERATIONS: usize = 6;
/// Least height of any segment above the table at the grasp pose, metres
/// (but see [`NEAR_TABLE_CLEARANCE_M`]).
pub(crate) const TABLE_CLEARANCE_M: f32 = 0.0008;
/// The least height for a candidate lifting straight off an object resting
/// on the table that no lift places [`TABLE_CLEARANCE_M`] off it with the
/// tips still past the object's near face, metres: just over
/// the table's contact gap ([`crate::motion::wrap::TABLE_GAP_M`]), so the
/// tips close along the table (a coin 1.3 mm thick leaves a window of a
/// few tenths of a millimetre above 0.8 mm).
pub(crate) const NEAR_TABLE_CLEARANCE_M: f32 = 0.0003;
/// When the hand is moved out along its back to clear the object or the table,
/// how far every contact segment must still reach past the object's near face,
/// metres, or this fraction of the object's thickness there when it is thinner.
pub(crate) const LIFT_OVERLAP_M: f32 = 0.001;
pub(crate) const LIFT_OVERLAP_OF_THICKNESS: f32 = 0.3;

/// How far the contact segments must reach past the near face of an object
/// `half` thick (half its extent) along the lift, metres.
pub(crate) fn lift_overlap(half: f32) -> f32 {
    LIFT_OVERLAP_M.min(LIFT_OVERLAP_OF_THICKNESS * 2.0 * half)
}
/// Steps of that move, metres, and their number.
pub(crate) const LIFT_STEP_M: f32 = 0.0025;
pub(crate) const LIFT_STEPS: usize = 40;
/// Step of the fine lifts just above the table, metres, and their number.
pub(crate) const FINE_LIFT_STEP_M: f32 = 0.0003;
pub(crate) const FINE_LIFTS: usize = 4;

/// Inputs of the pinch placement search.
pub(crate) struct PinchInput<'a> {
    pub setting: GraspSetting<'a>,
    /// Full state where the pinch path starts (the posture's open form).
    pub start_state: &'a [f32],
    /// Full state with the library posture's digit angles (or those of
    /// the posture fitted to the hand: `PinchGeometry::fitted_posture`).
    pub posture_state: &'a [f32],
    /// VF1's digit (the thumb) and VF2's fingers.
    pub vf1: Digit,
    pub vf2: &'a [Digit],
    pub site: ContactSite,
}

/// A planned pinch.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PinchGrasp {
    pub pair: OpposablePair,
    /// Opposition vector's unit direction (VF1 toward VF2), world.
    pub axis: Vec3,
    /// What the closed pinch line is measured against.
    pub line: super::geometry::OppositionLine,
    /// Dorsal direction of the hand at the grasp (the hand approaches along its opposite), world.
    pub dorsal: Vec3,
    pub preferred: bool,
    pub wrist: Pose,
    /// Fraction of the posture path whose pinch equals the object's width (+ contact gaps).
    pub s_contact: f32,
    /// Fraction the hand shapes to while reaching (wider by the aperture margin).
    pub s_open: f32,
    pub open_state: Vec<f32>,
    /// Pinch line midpoint's depth below the palm's surface, metres.
    pub depth_m: f32,
    /// Length of the straight approach, metres.
    pub approach_m: f32,
    /// The default reach path the arm's check passed (None for an edited path).
    pub path: Option<crate::motion::trajectory::Trajectory>,
    /// Whether the check passed it with the hand in shape before the
    /// straight approach.
    pub shaped_before_approach: bool,
}
/// How a digit of a pad or side grasp closes: all move toward the posture,
/// except the index of a lateral pinch, which holds still as the anvil.
pub(crate) fn closing_mode(digit: Digit, site: ContactSite) -> WrapMode {
    if site == ContactSite::Side && digit != Digit::Thumb {
        WrapMode::Hold
    } else {
        WrapMode::TowardPosture
    }
}
