//! The posture library (thesis section 3.3, appendix B): named hand postures in
//! degrees, loaded from RON (`postures/postures.ron` is embedded as the default)
//! and validated against the joint limits at load. A posture gives the digit
//! angles the precision algorithm shapes toward, and the power preshapes.

use crate::error::{GraspError, parse_ron};
use crate::knowledge::terms::Opposition;
use crate::model::hand::typical_adult;
use crate::model::skeleton::{Digit, Side, SkeletonModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The default posture library, embedded from `postures/postures.ron`.
pub const DEFAULT_POSTURES: &str = include_str!("../../postures/postures.ron");
pub const DEFAULT_POSTURES_NAME: &str = "postures/postures.ron";

/// Tolerance on joint limits when validating a posture, degrees.
pub(crate) const LIMIT_TOLERANCE_DEG: f32 = 1e-3;

/// One posture as written: angles in degrees by DOF name; DOFs left out keep
/// the initial posture's value (0: fingers extended, thumb extended and abducted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    pub description: String,
    /// Where the posture comes from (taxonomy type, thesis figure).
    pub source: String,
    pub opposition: Opposition,
    /// The real fingers of VF2 in this posture (VF1 is the thumb for pad and
    /// side opposition, the palm for palm opposition).
    pub vf2: Vec<Digit>,
    /// Which part of the fingers meets the object in pad opposition.
    #[serde(default)]
    pub contact: PadContact,
    #[serde(default)]
    pub degrees: BTreeMap<String, f32>,
    /// Where the precision algorithm's path of pinch lengths starts (degrees by
    /// DOF name; others 0): the initial posture with, typically, the thumb
    /// already swung into opposition. Empty: the initial posture itself.
    #[serde(default)]
    pub open_degrees: BTreeMap<String, f32>,
}

/// The part of the thumb and fingers that meets the object in pad opposition.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PadContact {
    /// The distal pads (palmar pinch, prismatic grasps).
    #[default]
    Pad,
    /// The fingertips, just short of the nail (tip pinch): small, thin things
    /// picked off a table, where only the tips get low enough.
    Tip,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PostureFile {
    version: u32,
    postures: BTreeMap<String, PostureSpec>,
}

/// A validated posture: angles in radians by state index. The names of the
/// file are resolved once, at load: every skeleton `build_skeleton` makes
/// has the same state layout, whatever its size or side.
#[derive(Clone, Debug, PartialEq)]
pub struct Posture {
    pub name: String,
    pub description: String,
    pub source: String,
    pub opposition: Opposition,
    pub vf2: Vec<Digit>,
    pub contact: PadContact,
    /// (state index, radians), in the order of the DOFs' names.
    pub angles: Vec<(usize, f32)>,
    /// Start of the pinch path: (state index, radians), as `angles`.
    pub open: Vec<(usize, f32)>,
}

impl Posture {
    /// The full state vector of `model` with this posture's hand angles
    /// written over `base` (arm DOFs keep `base`'s values).
    pub fn state(&self, model: &SkeletonModel, base: &[f32]) -> Vec<f32> {
        with_angles(model, base, &self.angles)
    }

    /// The state the pinch path starts from: `base` with the open angles.
    pub fn open_state(&self, model: &SkeletonModel, base: &[f32]) -> Vec<f32> {
        with_angles(model, base, &self.open)
    }
}

fn with_angles(model: &SkeletonModel, base: &[f32], angles: &[(usize, f32)]) -> Vec<f32> {
    let mut q = base.to_vec();
    for &(i, a) in angles {
        q[i] = model.dof(i).clamp(a);
    }
    q
}

/// The named postures.
#[derive(Clone, Debug, PartialEq)]
pub struct PostureLibrary {
    pub postures: BTreeMap<String, Posture>,
}

impl PostureLibrary {
    /// Parses and validates a library: every DOF must be a digit DOF of the
    /// hand model, every angle within that joint's limits; `origin` names the file.
    pub fn from_ron(text: &str, origin: &str) -> Result<PostureLibrary, GraspError> {
        let file: PostureFile = parse_ron(text, origin)?;
        if file.version != 1 {
            return Err(GraspError::invalid(
                origin,
                "version",
                format!("must be 1, got {}", file.version),
            ));
        }
        // Joint limits do not depend on hand size or side.
        let model = typical_adult(Side::Right);
        let mut postures = BTreeMap::new();
        for (name, spec) in file.postures {
            let field = |f: &str| format!("postures.{name}.{f}");
            if spec.vf2.is_empty() || spec.vf2.contains(&Digit::Thumb) {
                return Err(GraspError::invalid(
                    origin,
                    field("vf2"),
                    "must list one or more fingers (index, middle, ring, little); the thumb is VF1",
                ));
            }
            if spec.contact == PadContact::Tip && spec.opposition != Opposition::Pad {
                return Err(GraspError::invalid(
                    origin,
                    field("contact"),
                    "Tip needs opposition Pad (the fingertips oppose the thumb tip)",
                ));
            }
            let check = |map: &BTreeMap<String, f32>, key: &str| -> Result<Vec<(usize, f32)>, GraspError> {
                let mut angles = Vec::with_capacity(map.len());
                for (dof_name, &deg) in map {
                    let f = field(&format!("{key}.{dof_name}"));
                    let Some(i) = model
                        .dof_index(dof_name)
                        .filter(|i| model.digit_dof_range().contains(i))
                    else {
                        return Err(GraspError::invalid(
                            origin,
                            f,
                            "names no digit joint DOF (e.g. index_pip_flex, thumb_cmc_abd)",
                        ));
                    };
                    let dof = model.dof(i);
                    let (lo, hi) = (dof.min.to_degrees(), dof.max.to_degrees());
                    if !deg.is_finite() {
                        return Err(GraspError::invalid(
                            origin,
                            f,
                            format!("must be a finite number of degrees, got {deg}"),
                        ));
                    }
                    if deg < lo - LIMIT_TOLERANCE_DEG || deg > hi + LIMIT_TOLERANCE_DEG {
                        return Err(GraspError::invalid(
                            origin,
                            f,
                            format!("{deg} degrees is outside the joint's limits [{lo:.0}, {hi:.0}] degrees"),
                        ));
                    }
                    angles.push((i, deg.to_radians()));
                }
                Ok(angles)
            };
            let angles = check(&spec.degrees, "degrees")?;
            let open = check(&spec.open_degrees, "open_degrees")?;
            postures.insert(
                name.clone(),
                Posture {
                    name,
                    description: spec.description,
                    source: spec.source,
                    opposition: spec.opposition,
                    vf2: spec.vf2,
                    contact: spec.contact,
                    angles,
                    open,
                },
            );
        }
        Ok(PostureLibrary { postures })
    }

    /// The embedded library, parsed once per process.
    pub fn default_library() -> PostureLibrary {
        static PARSED: std::sync::OnceLock<PostureLibrary> = std::sync::OnceLock::new();
        PARSED
            .get_or_init(|| {
                PostureLibrary::from_ron(DEFAULT_POSTURES, DEFAULT_POSTURES_NAME)
                    .expect("embedded posture library is valid")
            })
            .clone()
    }

    pub fn get(&self, name: &str) -> Option<&Posture> {
        self.postures.get(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_library_has_the_taxonomy_postures() {
        let lib = PostureLibrary::default_library();
        for name in [
            "prismatic_2",
            "prismatic_3",
            "prismatic_4",
            "prismatic_5",
            "tip_pinch",
            "tripod",
            "precision_disk",
            "precision_sphere",
            "lateral_pinch",
            "power_thumb_abducted",
            "power_thumb_adducted",
        ] {
            assert!(lib.get(name).is_some(), "{name} missing");
        }
        assert_eq!(lib.get("prismatic_4").unwrap().vf2.len(), 3);
        assert_eq!(lib.get("lateral_pinch").unwrap().opposition, Opposition::Side);
        assert_eq!(lib.get("tip_pinch").unwrap().contact, PadContact::Tip);
        assert_eq!(lib.get("prismatic_2").unwrap().contact, PadContact::Pad);
    }

    #[test]
    fn a_tip_contact_outside_pad_opposition_is_rejected_with_its_field() {
        let text = "(version: 1, postures: { \"fist\": (description: \"\", source: \"\", opposition: Side, \
                    vf2: [index], contact: Tip) })";
        let err = PostureLibrary::from_ron(text, "p.ron").unwrap_err().to_string();
        assert!(err.contains("postures.fist.contact") && err.contains("Pad"), "{err}");
    }

    #[test]
    fn a_posture_beyond_a_joint_limit_is_rejected_with_its_name_and_joint() {
        let text = "(version: 1, postures: { \"claw\": (description: \"\", source: \"\", opposition: Pad, \
                    vf2: [index], degrees: { \"index_pip_flex\": 120 }) })";
        let err = PostureLibrary::from_ron(text, "p.ron").unwrap_err().to_string();
        assert!(err.contains("postures.claw.degrees.index_pip_flex"), "{err}");
        assert!(err.contains("[0, 100]"), "{err}");
        let text = text.replace("index_pip_flex", "index_knuckle");
        let err = PostureLibrary::from_ron(&text, "p.ron").unwrap_err().to_string();
        assert!(
            err.contains("index_knuckle") && err.contains("names no digit joint"),
            "{err}"
        );
    }

    #[test]
    fn a_posture_angle_that_is_not_a_finite_number_is_rejected_with_its_field() {
        for v in ["inf", "-inf", "NaN"] {
            let text = format!(
                "(version: 1, postures: {{ \"claw\": (description: \"\", source: \"\", opposition: Pad, \
                 vf2: [index], open_degrees: {{ \"index_mcp_flex\": {v} }}) }})"
            );
            let err = PostureLibrary::from_ron(&text, "p.ron").unwrap_err().to_string();
            assert!(
                err.starts_with("p.ron: postures.claw.open_degrees.index_mcp_flex: ")
                    && err.contains("finite number of degrees"),
                "{v}: {err}"
            );
        }
    }

    #[test]
    fn a_malformed_posture_file_names_line_and_column() {
        let err = PostureLibrary::from_ron("(version: 1,\n postures: { \"a\": (vf2: [pinky]) })", "p.ron")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("p.ron:2:"), "{err}");
    }
}
