//! The seated trunk, as far as the arm needs it: a person who cannot reach
//! an object with the shoulder where it sits leans toward it, the trunk
//! flexing at the hip and carrying the shoulder forward and down. The lean
//! moves the arm's base (the skeleton root) by a translation only: the
//! shoulder frame keeps its orientation, as if the shoulder girdle turned
//! back what the trunk turned (a simplification; the sequence format keeps
//! one base orientation and a root translation per keyframe, which the
//! exports already carry).
//!
//! Trunk length from the hip joint to the shoulder joint, in proportion to
//! the upper arm: Drillis & Contini (1966) segment lengths as fractions of
//! stature H, greater trochanter 0.530 H and acromion 0.818 H above the
//! floor, upper arm 0.186 H (Winter, "Biomechanics and Motor Control of
//! Human Movement", 4th ed., fig. 4.1).

use glam::Vec3;

/// Hip joint to shoulder joint over shoulder to elbow (0.288 H / 0.186 H).
pub const TRUNK_PER_UPPER_ARM: f32 = (0.818 - 0.530) / 0.186;
/// The most a seated person leans the trunk toward an object by default,
/// degrees: within the trunk's flexion (70-90 degrees, hip and spine) and
/// lateral flexion (about 35 degrees each way, AAOS "Joint Motion", 1965)
/// and what seated reaching uses beyond arm's length.
pub const DEFAULT_MAX_LEAN_DEG: f32 = 30.0;
/// The most any scene may let a trunk lean, degrees.
pub const MAX_LEAN_DEG: f32 = 60.0;
/// The lean angles tried, in steps of this much, degrees.
pub const LEAN_STEP_DEG: f32 = 10.0;

/// The rule a scene's or a batch's `max_lean_deg` breaks, if it breaks it.
pub(crate) fn max_lean_rule(deg: f32) -> Option<String> {
    (!(0.0..=MAX_LEAN_DEG).contains(&deg))
        .then(|| format!("must be a number of degrees from 0 (a fixed trunk) to {MAX_LEAN_DEG}, got {deg}"))
}

/// How far, and how, the trunk may lean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trunk {
    /// Hip joint to shoulder joint, metres.
    pub length_m: f32,
    /// The most the trunk leans from upright, radians (0: a fixed trunk,
    /// the thesis's shoulder).
    pub max_lean_rad: f32,
}

impl Trunk {
    /// The trunk of a person whose upper arm is `upper_arm_m` long, leaning
    /// at most `max_lean_deg`.
    pub fn of(upper_arm_m: f32, max_lean_deg: f32) -> Trunk {
        Trunk {
            length_m: TRUNK_PER_UPPER_ARM * upper_arm_m,
            max_lean_rad: max_lean_deg.to_radians(),
        }
    }

    /// A trunk that never leans.
    pub const FIXED: Trunk = Trunk {
        length_m: 0.0,
        max_lean_rad: 0.0,
    };

    /// Where the shoulder moves when the trunk leans by `lean` radians
    /// toward the horizontal unit direction `toward`: forward by
    /// `length sin(lean)` and down by `length (1 - cos(lean))`, metres.
    pub fn shift(&self, lean: f32, toward: Vec3) -> Vec3 {
        let (sin, cos) = lean.sin_cos();
        self.length_m * (sin * toward - (1.0 - cos) * Vec3::Y)
    }

    /// The lean angles tried after none, least first: every
    /// [`LEAN_STEP_DEG`] up to the most, which is always one.
    pub fn leans(&self) -> impl Iterator<Item = f32> + use<> {
        let step = LEAN_STEP_DEG.to_radians();
        let max = if self.length_m > 0.0 { self.max_lean_rad } else { 0.0 };
        // Whole steps within rounding of the most are the most.
        let n = (max / step - 1e-3).ceil() as usize;
        (1..=n).map(move |k| (k as f32 * step).min(max))
    }

    /// The lean, radians, that moved the shoulder by `shift` (one of
    /// [`Trunk::shift`]'s): the angle at the hip between upright and the
    /// leaned shoulder, `atan2(forward, length - down)`.
    pub fn lean_of(&self, shift: Vec3) -> f32 {
        let forward = Vec3::new(shift.x, 0.0, shift.z).length();
        forward.atan2(self.length_m + shift.y)
    }
}

/// The horizontal direction a trunk leans toward to bring the shoulder
/// nearer `target` (world), for a person facing `forward` (horizontal
/// unit): toward the target in plan view, or None where it lies behind the
/// shoulder's frontal plane or straight below it.
pub fn lean_toward(shoulder: Vec3, target: Vec3, forward: Vec3) -> Option<Vec3> {
    let d = Vec3::new(target.x - shoulder.x, 0.0, target.z - shoulder.z);
    let d = d.try_normalize()?;
    (d.dot(forward) > 0.0).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trunk of 0.5 m leaning 30 degrees carries the shoulder 0.25 m
    /// forward and 67 mm down; the lean read back from the shift is the
    /// lean; the leans tried climb in 10-degree steps to the most, which a
    /// fixed trunk never has.
    #[test]
    fn a_lean_carries_the_shoulder_forward_and_down() {
        let trunk = Trunk {
            length_m: 0.5,
            max_lean_rad: 32f32.to_radians(),
        };
        let shift = trunk.shift(30f32.to_radians(), Vec3::X);
        assert!((shift - Vec3::new(0.25, -0.5 * (1.0 - 30f32.to_radians().cos()), 0.0)).length() < 1e-6);
        assert!((shift.y + 0.0670).abs() < 1e-4, "{shift}");
        assert!((trunk.lean_of(shift) - 30f32.to_radians()).abs() < 1e-6);
        assert!((trunk.lean_of(trunk.shift(10f32.to_radians(), Vec3::Z)).to_degrees() - 10.0).abs() < 1e-4);
        assert_eq!(trunk.lean_of(Vec3::ZERO), 0.0);
        let leans: Vec<f32> = trunk.leans().map(f32::to_degrees).collect();
        assert_eq!(leans.len(), 4);
        assert!(
            (leans[0] - 10.0).abs() < 1e-4 && (leans[3] - 32.0).abs() < 1e-4,
            "{leans:?}"
        );
        let whole: Vec<f32> = Trunk::of(0.3, 30.0).leans().map(f32::to_degrees).collect();
        assert_eq!(whole.len(), 3, "{whole:?}");
        assert!((whole[2] - 30.0).abs() < 1e-4, "{whole:?}");
        assert_eq!(Trunk::FIXED.leans().count(), 0);
        assert_eq!(Trunk::of(0.3, 0.0).leans().count(), 0);
        assert!((Trunk::of(0.30, 30.0).length_m - 0.4645).abs() < 1e-3);
    }

    /// The trunk leans toward what lies in front of the shoulder, never
    /// back, nor toward a point straight below.
    #[test]
    fn the_trunk_leans_only_forward() {
        let s = Vec3::new(0.0, 0.4, 0.18);
        let d = lean_toward(s, Vec3::new(0.4, 0.0, 0.0), Vec3::X).unwrap();
        assert!((d.length() - 1.0).abs() < 1e-6 && d.y == 0.0 && d.z < 0.0);
        assert!(lean_toward(s, Vec3::new(-0.1, 0.0, 0.3), Vec3::X).is_none());
        assert!(lean_toward(s, Vec3::new(0.0, 0.0, 0.18), Vec3::X).is_none());
    }
}
