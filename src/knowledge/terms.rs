//! The terms a grasp is described in: task levels, opposition types, grasp
//! algorithms, thumb postures, virtual-finger mappings, face preferences and
//! task attributes. Knowledge-base files, rules and reports use these.

use crate::model::skeleton::Digit;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A three-step vocabulary for task requirements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Level {
    Low,
    Medium,
    High,
}

/// Iberall's opposition types. Files write `Palm`, `Pad`, `Side`; reports
/// the serialised names `palm`, `pad`, `side` (both are read).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum Opposition {
    #[serde(alias = "palm")]
    Palm,
    #[serde(alias = "pad")]
    Pad,
    #[serde(alias = "side")]
    Side,
}

/// Grasp algorithms (thesis section 4.2.3). Files write `PowerThumbAbducted`,
/// ...; reports `power_thumb_abducted`, ... (both are read).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum GraspKind {
    /// Napier's coal-hammer grip: thumb abducted and wrapped like the fingers.
    #[serde(alias = "power_thumb_abducted")]
    PowerThumbAbducted,
    /// Napier's power grip: thumb MCP and IP extended, CMC flexed to contact.
    #[serde(alias = "power_thumb_adducted")]
    PowerThumbAdducted,
    /// Pad opposition: the precision algorithm (pinch line, posture library).
    #[serde(alias = "precision")]
    Precision,
    /// Side opposition: thumb pad against the radial side of the index.
    #[serde(alias = "lateral_pinch")]
    LateralPinch,
}

/// Thumb posture of a grasp. Files write `Abducted`, `Adducted`; reports
/// `abducted`, `adducted` (both are read).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum ThumbPosture {
    #[serde(alias = "abducted")]
    Abducted,
    #[serde(alias = "adducted")]
    Adducted,
}

crate::names::display_by_serde_name!(Opposition, GraspKind, ThumbPosture, FacePreference);

impl GraspKind {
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
/// side the back of the hand faces. Files write `Any`, `Side`, `Top`;
/// reports `any`, `side`, `top` (both are read).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all(serialize = "snake_case"))]
pub enum FacePreference {
    /// No preference: least translation + rotation decides.
    #[default]
    #[serde(alias = "any")]
    Any,
    /// A side face (normal within 30 degrees of horizontal): the hand wraps a
    /// roughly vertical axis, as when lifting.
    #[serde(alias = "side")]
    Side,
    /// The top face (normal within 45 degrees of up): the hand comes from above.
    #[serde(alias = "top")]
    Top,
}

impl FacePreference {
    /// Whether a face with outward unit normal `n` (world) is of the preferred kind.
    pub fn admits(self, n: Vec3) -> bool {
        match self {
            FacePreference::Any => true,
            FacePreference::Side => n.y.abs() < SIDE_FACE_MAX_Y,
            FacePreference::Top => n.y > TOP_FACE_MIN_Y,
        }
    }
}

/// A side face's outward normal is within 30 degrees of horizontal: its
/// `y` below sin 30 degrees.
const SIDE_FACE_MAX_Y: f32 = 0.5;
/// The top face's outward normal is within 45 degrees of up.
const TOP_FACE_MIN_Y: f32 = std::f32::consts::FRAC_1_SQRT_2;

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

/// A hand surface that belongs to a virtual finger: `palm`, a digit's pad
/// (`index`), or a finger's radial side (`index_side`), as reports write it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VfMember {
    Palm,
    /// A digit's pad (or, for palm opposition, its palmar surface).
    Digit(Digit),
    /// The radial side of a finger (side opposition).
    DigitSide(Digit),
}

impl VfMember {
    pub fn digit(self) -> Option<Digit> {
        match self {
            VfMember::Palm => None,
            VfMember::Digit(d) | VfMember::DigitSide(d) => Some(d),
        }
    }
}

/// The name of [`VfMember::Palm`].
const PALM: &str = "palm";
/// The suffix of a finger's side in a [`VfMember`]'s name.
const SIDE_SUFFIX: &str = "_side";

impl std::fmt::Display for VfMember {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            VfMember::Palm => f.write_str(PALM),
            VfMember::Digit(d) => write!(f, "{d}"),
            VfMember::DigitSide(d) => write!(f, "{d}{SIDE_SUFFIX}"),
        }
    }
}

impl Serialize for VfMember {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for VfMember {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        if name == PALM {
            return Ok(VfMember::Palm);
        }
        let (digit, side) = match name.strip_suffix(SIDE_SUFFIX) {
            Some(digit) => (digit, true),
            None => (name.as_str(), false),
        };
        let digit = crate::names::as_name::parse(digit)?;
        Ok(if side {
            VfMember::DigitSide(digit)
        } else {
            VfMember::Digit(digit)
        })
    }
}
