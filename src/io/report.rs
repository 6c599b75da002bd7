//! The run report: per hand, what was chosen, what touched, and what was
//! measured (penetration, joint limits, IK residual). Written as RON and JSON.

use serde::{Deserialize, Serialize};

/// A segment's distance to the object at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// e.g. "thumb_distal", "index_middle", "palm".
    pub segment: String,
    /// Gap to the object surface, metres; negative when penetrating.
    pub distance_m: f32,
}

/// How one digit closed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DigitReport {
    pub digit: String,
    /// "object", "table" or "limit".
    pub stopped_by: Option<String>,
    pub stiffened: bool,
    /// False when the DIP moved alone after the middle phalanx touched.
    pub coupling_kept: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandReport {
    pub name: String,
    pub object: String,
    /// "grasped" or a failure: "unreachable", "too_wide", "no_rule", "not_closed".
    pub outcome: String,
    pub reason: String,
    /// Task goal name, when the task was named.
    pub goal: String,
    /// Task force and precision after inference ("Low", "Medium", "High").
    pub force: String,
    pub precision: String,
    /// Object mass the rules used (given or inferred), kg.
    pub mass_kg: f32,
    /// What the rules assumed for missing attributes.
    pub assumptions: Vec<String>,
    /// "palm", "pad", "side" (empty when no rule fired).
    pub opposition: String,
    /// "power_thumb_abducted", "power_thumb_adducted", "precision", "lateral_pinch".
    pub grasp: String,
    /// "abducted" or "adducted".
    pub thumb: String,
    /// Library posture the hand shaped toward.
    pub posture: String,
    /// Members of the virtual fingers: "palm", "thumb", "index", "index_side", ...
    pub vf1: Vec<String>,
    pub vf2: Vec<String>,
    /// The thumb in palm opposition; empty for pad and side.
    pub vf3: Vec<String>,
    /// For an edited reach path: the farthest any control point was from the
    /// wrist's closest pass, metres (None for the default parabola).
    pub path_miss_m: Option<f32>,
    pub rule: String,
    /// Why the rules ranked before `rule` did not fire.
    pub rule_trace: Vec<String>,
    /// The opposable pair used, e.g. "radial_facing".
    pub opposition_pair: String,
    /// Faces the fired rule prefers: "any", "side" or "top".
    pub face_preference: String,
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

    /// A short table: hand, object, grasp, contacts, max penetration.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<12} {:<16} {:<22} {:>8} {:>14}\n",
            "hand", "object", "grasp", "contacts", "max_pen_mm"
        );
        for h in &self.hands {
            let grasp = if h.outcome == "grasped" {
                h.grasp.clone()
            } else {
                format!("FAILED {}", h.outcome)
            };
            s += &format!(
                "{:<12} {:<16} {:<22} {:>8} {:>14.3}\n",
                h.name,
                h.object,
                grasp,
                h.contacts.len(),
                h.max_penetration_m * 1000.0
            );
        }
        s
    }
}
