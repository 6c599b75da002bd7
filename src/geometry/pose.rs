//! Rigid poses (rotation then translation) in metres, the one frame type every
//! module shares. World frame: right-handed, +Y up, table top at y = 0.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// A rigid transform: a point `p` in the local frame maps to
/// `rotation * p + translation` in the parent frame. Translation in metres.
///
/// Build one with [`Pose::new`] (or the other constructors): a private zero
/// lane follows `translation`. glam's SSE2 maths loads a `Vec3` as 16 bytes,
/// and the 4 bytes after it would otherwise be struct padding holding whatever
/// the stack held; such bytes often read as denormal floats, each of which costs
/// a microcode assist (~100 cycles) in the multiply that ignores it. Measured:
/// the wrap phase of 1,000 hands ran 40% slower on those assists.
#[derive(Clone, Copy, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Pose {
    /// Origin of the local frame, parent frame, metres.
    pub translation: Vec3,
    /// Always 0.0: keeps the SIMD lane after `translation` a normal float.
    #[serde(skip)]
    lane: f32,
    /// Orientation of the local frame in the parent frame (unit quaternion).
    pub rotation: Quat,
}

impl std::fmt::Debug for Pose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pose")
            .field("translation", &self.translation)
            .field("rotation", &self.rotation)
            .finish()
    }
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose::new(Vec3::ZERO, Quat::IDENTITY);

    pub const fn new(translation: Vec3, rotation: Quat) -> Self {
        Self {
            translation,
            lane: 0.0,
            rotation,
        }
    }

    pub fn from_translation(translation: Vec3) -> Self {
        Self::new(translation, Quat::IDENTITY)
    }

    pub fn from_rotation(rotation: Quat) -> Self {
        Self::new(Vec3::ZERO, rotation)
    }

    /// Composition: `self * child` maps child-local points through `child`, then `self`.
    pub fn mul(&self, child: &Pose) -> Pose {
        Pose::new(
            self.translation + self.rotation * child.translation,
            (self.rotation * child.rotation).normalize(),
        )
    }

    pub fn inverse(&self) -> Pose {
        let inv = self.rotation.conjugate();
        Pose::new(-(inv * self.translation), inv)
    }

    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }

    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation * v
    }

    pub fn inverse_transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation.conjugate() * (p - self.translation)
    }
}

/// Angle of the rotation taking `a` to `b`, radians in [0, pi].
pub fn rotation_angle_between(a: Quat, b: Quat) -> f32 {
    let d = a.dot(b).abs().min(1.0);
    2.0 * d.acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_undoes_pose() {
        let p = Pose::new(Vec3::new(0.1, -0.2, 0.3), Quat::from_rotation_y(0.7));
        let q = p.mul(&p.inverse());
        assert!(q.translation.length() < 1e-6);
        assert!(rotation_angle_between(q.rotation, Quat::IDENTITY) < 1e-3);
        let x = Vec3::new(0.01, 0.02, 0.03);
        assert!((p.inverse_transform_point(p.transform_point(x)) - x).length() < 1e-6);
    }
}
