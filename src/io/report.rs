//! The run report: per hand, what was chosen, what touched, and what was
//! measured (penetration, joint limits, IK residual). Written as RON and JSON.

use crate::geometry::shapes::PairId;
use crate::knowledge::{FacePreference, GraspKind, Level, Opposition, ThumbPosture, VfMember};
use crate::model::skeleton::Digit;
use crate::motion::wrap::StopCause;
use crate::names::{as_name, as_name_or_empty, as_optional_name};
use serde::{Deserialize, Serialize};

/// Why a hand failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    NoRule,
    Unreachable,
    TooWide,
    TooNarrow,
    Blocked,
    NotClosed,
    NotHeld,
    /// The digits touched, but some segment went more than
    /// [`GRASP_PENETRATION_LIMIT_M`] into the object or below the table top
    /// at some tick: no clean grasp.
    Penetrated,
}

/// How far a segment may go into the object or below the table top at any
/// tick of a `grasped` hand, metres.
pub const GRASP_PENETRATION_LIMIT_M: f32 = 5e-4;

pub use crate::motion::wrap::CONTACT_REPORT_M;

/// How a hand ended: `grasped`, or the failure's kind; or, in a report taken
/// before the scene's end, the phase it is in (`planning`, `reaching`,
/// `enclosing`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Grasped,
    Planning,
    Reaching,
    Enclosing,
    #[serde(untagged)]
    Failed(FailureKind),
}

crate::names::display_by_serde_name!(FailureKind, Outcome);

/// A segment's distance to the object at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// The skeleton's segment name, e.g. "thumb_distal", "index_middle", "palm".
    pub segment: String,
    /// Gap to the object surface, metres; negative when penetrating.
    pub distance_m: f32,
}

/// How one digit closed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DigitReport {
    #[serde(with = "as_name")]
    pub digit: Digit,
    /// What stopped its last moving joint: "object", "table", "limit", or
    /// "nothing" for a lateral pinch's anvil that touches nothing.
    #[serde(with = "as_optional_name")]
    pub stopped_by: Option<StopCause>,
    pub stiffened: bool,
    /// False when the DIP moved alone after the middle phalanx touched.
    pub coupling_kept: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandReport {
    pub name: String,
    pub object: String,
    /// "grasped" or a failure: "unreachable", "too_wide", "no_rule", "not_closed", ...
    #[serde(with = "as_name")]
    pub outcome: Outcome,
    pub reason: String,
    /// Task goal name, when the task was named.
    pub goal: String,
    /// Task force and precision after inference ("Low", "Medium", "High").
    #[serde(with = "as_name_or_empty")]
    pub force: Option<Level>,
    #[serde(with = "as_name_or_empty")]
    pub precision: Option<Level>,
    /// Object mass the rules used (given or inferred), kg.
    pub mass_kg: f32,
    /// What the rules assumed for missing attributes.
    pub assumptions: Vec<String>,
    /// "palm", "pad", "side" (empty when no rule fired, as the next two).
    #[serde(with = "as_name_or_empty")]
    pub opposition: Option<Opposition>,
    /// "power_thumb_abducted", "power_thumb_adducted", "precision", "lateral_pinch".
    #[serde(with = "as_name_or_empty")]
    pub grasp: Option<GraspKind>,
    /// "abducted" or "adducted".
    #[serde(with = "as_name_or_empty")]
    pub thumb: Option<ThumbPosture>,
    /// Library posture the hand shaped toward.
    pub posture: String,
    /// Members of the virtual fingers: "palm", "thumb", "index", "index_side", ...
    pub vf1: Vec<VfMember>,
    pub vf2: Vec<VfMember>,
    /// The thumb in palm opposition; empty for pad and side.
    pub vf3: Vec<VfMember>,
    /// The rules' VF2 when the plan took fewer fingers because the outer
    /// ones did not reach the object (`vf2` and `posture` are then the
    /// narrower VF2's); empty otherwise.
    #[serde(default)]
    pub vf2_of_rule: Vec<VfMember>,
    /// For an edited reach path: the farthest any control point was from the
    /// wrist's closest pass, metres (None for the default parabola).
    pub path_miss_m: Option<f32>,
    /// The reach path's apex above the table, metres: the scene's
    /// `apex_height_m`, or higher where the path's ends needed it; an edited
    /// path's highest point (None without a plan).
    pub apex_height_m: Option<f32>,
    /// How far the trunk leaned toward the object to reach it, degrees (0:
    /// upright; None without a plan), and where the lean carried the
    /// shoulder, world metres.
    #[serde(default)]
    pub trunk_lean_deg: Option<f32>,
    #[serde(default)]
    pub shoulder_shift_m: Option<[f32; 3]>,
    pub rule: String,
    /// Why the rules ranked before `rule` did not fire.
    pub rule_trace: Vec<String>,
    /// The opposable pair used, e.g. "radial_facing" (empty without a plan).
    #[serde(with = "as_name_or_empty")]
    pub opposition_pair: Option<PairId>,
    /// Faces the fired rule prefers: "any", "side" or "top".
    #[serde(with = "as_name_or_empty")]
    pub face_preference: Option<FacePreference>,
    /// Whether the palm's face is of the preferred kind.
    pub preferred_face: bool,
    /// Pad and side grasps: angle between the final pinch line and the opposition vector, degrees.
    pub pinch_alignment_deg: Option<f32>,
    /// Pad and side grasps: the pinch line midpoint's depth below the palm at contact, metres.
    pub pinch_depth_m: Option<f32>,
    /// Pad and side grasps: fraction of the posture path where the pinch matched the object.
    pub pinch_path_fraction: Option<f32>,
    /// Segments within 1 mm of the object at the end.
    pub contacts: Vec<ContactReport>,
    pub digits: Vec<DigitReport>,
    /// Deepest penetration into the object or below the table over all keyframes, metres.
    pub max_penetration_m: f32,
    /// Lowest point of any segment above the table over all keyframes, metres.
    pub min_table_clearance_m: f32,
    /// DOF values outside their limits, counted over all keyframes.
    pub joint_limit_violations: usize,
    /// IK residual when the wrist arrived, metres.
    pub wrist_position_error_m: f32,
    /// IK residual when the wrist arrived, degrees.
    pub wrist_angle_error_deg: f32,
    /// The first tick the arm could not meet its wrist target: the reach's
    /// time and why (the arm held its last posture); None when it met
    /// every target.
    pub arm_miss: Option<String>,
    pub keyframes: usize,
    /// Time of the last keyframe, seconds.
    pub duration_s: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scene: String,
    pub ticks: u64,
    pub hands: Vec<HandReport>,
}

impl Report {
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new()).expect("report serialises")
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serialises")
    }

    /// A short table: hand, object, grasp, contacts, max penetration; an
    /// object's name with its non-printing characters escaped.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<12} {:<16} {:<22} {:>8} {:>14}\n",
            "hand", "object", "grasp", "contacts", "max_pen_mm"
        );
        for h in &self.hands {
            let grasp = if h.outcome == Outcome::Grasped {
                h.grasp.map(|g| g.to_string()).unwrap_or_default()
            } else {
                format!("FAILED {}", h.outcome)
            };
            s += &format!(
                "{:<12} {:<16} {:<22} {:>8} {:>14.3}\n",
                h.name,
                crate::error::Printable(&h.object).to_string(),
                grasp,
                h.contacts.len(),
                h.max_penetration_m * 1000.0
            );
        }
        s
    }
}
