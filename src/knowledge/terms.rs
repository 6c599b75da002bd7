//! The terms a grasp is described in: task levels, opposition types, grasp
//! algorithms, thumb postures, virtual-finger mappings, face preferences and
//! task attributes. Knowledge-base files, rules and reports use these.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A three-step vocabulary for task requirements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Level {
    Low,
    Medium,
    High,
}

/// Iberall's opposition types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Opposition {
    Palm,
    Pad,
    Side,
}

/// Grasp algorithms (thesis section 4.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GraspKind {
    /// Napier's coal-hammer grip: thumb abducted and wrapped like the fingers.
    PowerThumbAbducted,
    /// Napier's power grip: thumb MCP and IP extended, CMC flexed to contact.
    PowerThumbAdducted,
    /// Pad opposition: the precision algorithm (pinch line, posture library).
    Precision,
    /// Side opposition: thumb pad against the radial side of the index.
    LateralPinch,
}

/// Thumb posture of a grasp.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ThumbPosture {
    Abducted,
    Adducted,
}

impl Opposition {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Opposition::Palm => "palm",
            Opposition::Pad => "pad",
            Opposition::Side => "side",
        }
    }
}

impl ThumbPosture {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            ThumbPosture::Abducted => "abducted",
            ThumbPosture::Adducted => "adducted",
        }
    }
}

impl GraspKind {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            GraspKind::PowerThumbAbducted => "power_thumb_abducted",
            GraspKind::PowerThumbAdducted => "power_thumb_adducted",
            GraspKind::Precision => "precision",
            GraspKind::LateralPinch => "lateral_pinch",
        }
    }
    /// Thumb posture (Feix et al. 2016's classification of each type).
    pub fn thumb(self) -> ThumbPosture {
        match self {
            GraspKind::PowerThumbAbducted | GraspKind::Precision => ThumbPosture::Abducted,
            GraspKind::PowerThumbAdducted | GraspKind::LateralPinch => ThumbPosture::Adducted,
        }
    }
    /// The opposition this algorithm implements.
    pub fn opposition(self) -> Opposition {
        match self {
            GraspKind::PowerThumbAbducted | GraspKind::PowerThumbAdducted => Opposition::Palm,
            GraspKind::Precision => Opposition::Pad,
            GraspKind::LateralPinch => Opposition::Side,
        }
    }
}

/// Which real fingers form VF2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VfMapping {
    /// All four fingers (palm opposition).
    AllFingers,
    /// By the object's size d against palm width W: d < W/4 -> 1 finger,
    /// < W/2 -> 2, < 3W/4 -> 3, else 4; fingers nearest the thumb first (appendix A).
    PalmWidthQuarters,
    /// The radial side of the index (side opposition).
    IndexSide,
    /// The index alone, whatever the size (a tip pinch).
    Index,
}

/// Which opposable faces a task favours (thesis 4.2.2: "some of the opposition
/// surfaces may be preferred due to the nature of the task"). For palm
/// opposition it is the face under the palm; for pad and side opposition the
/// side the back of the hand faces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FacePreference {
    /// No preference: least translation + rotation decides.
    #[default]
    Any,
    /// A side face (normal within 30 degrees of horizontal): the hand wraps a
    /// roughly vertical axis, as when lifting.
    Side,
    /// The top face (normal within 45 degrees of up): the hand comes from above.
    Top,
}

impl FacePreference {
    /// Whether a face with outward unit normal `n` (world) is of the preferred kind.
    pub fn admits(self, n: Vec3) -> bool {
        match self {
            FacePreference::Any => true,
            FacePreference::Side => n.y.abs() < 0.5,
            FacePreference::Top => n.y > std::f32::consts::FRAC_1_SQRT_2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            FacePreference::Any => "any",
            FacePreference::Side => "side",
            FacePreference::Top => "top",
        }
    }
}

/// Task requirements: force and precision (thesis table 2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskAttributes {
    pub force: Level,
    pub precision: Level,
}

/// Task requirements as given; either may be missing and is then inferred.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskQuery {
    pub force: Option<Level>,
    pub precision: Option<Level>,
}
