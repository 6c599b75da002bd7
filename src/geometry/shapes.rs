//! The object shapes a scene names (thesis section 3.3): the authored form in
//! metres, and what the rules and the searches derive from it.

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Primitive object shapes (thesis section 3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ShapeKind {
    Cylinder,
    Cuboid,
}

/// Object shape as written: dimensions in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeSpec {
    /// Circular cylinder; its axis is the object's local +y.
    Cylinder { radius_m: f32, height_m: f32 },
    /// Rectangular box: full sizes along the object's local x, y, z.
    Cuboid { size_m: (f32, f32, f32) },
}

impl ShapeSpec {
    pub fn kind(&self) -> ShapeKind {
        match self {
            ShapeSpec::Cylinder { .. } => ShapeKind::Cylinder,
            ShapeSpec::Cuboid { .. } => ShapeKind::Cuboid,
        }
    }
    /// Full extents, smallest first, metres.
    pub fn sorted_dimensions(&self) -> [f32; 3] {
        let mut d = match *self {
            ShapeSpec::Cylinder { radius_m, height_m } => [2.0 * radius_m, 2.0 * radius_m, height_m],
            ShapeSpec::Cuboid { size_m: (x, y, z) } => [x, y, z],
        };
        d.sort_by(f32::total_cmp);
        d
    }
    pub fn volume_m3(&self) -> f32 {
        match *self {
            ShapeSpec::Cylinder { radius_m, height_m } => std::f32::consts::PI * radius_m * radius_m * height_m,
            ShapeSpec::Cuboid { size_m: (x, y, z) } => x * y * z,
        }
    }
}
/// A pair of opposable surfaces in the object's own frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SurfacePair {
    /// "x", "y", "z" of a box; "axial", "radial_facing", "radial_across" of a
    /// cylinder (the names the opposition search and the report use).
    pub label: &'static str,
    pub width_m: f32,
}

impl ShapeSpec {
    /// The three opposable pairs and their widths.
    pub fn surface_pairs(&self) -> [SurfacePair; 3] {
        match *self {
            ShapeSpec::Cylinder { radius_m, height_m } => [
                SurfacePair {
                    label: "axial",
                    width_m: height_m,
                },
                SurfacePair {
                    label: "radial_facing",
                    width_m: 2.0 * radius_m,
                },
                SurfacePair {
                    label: "radial_across",
                    width_m: 2.0 * radius_m,
                },
            ],
            ShapeSpec::Cuboid { size_m: (x, y, z) } => {
                [("x", x), ("y", y), ("z", z)].map(|(label, width_m)| SurfacePair { label, width_m })
            }
        }
    }
}

/// A pair of parallel opposable surfaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpposablePair {
    /// Unit axis between the two surfaces, world.
    pub axis: Vec3,
    /// Distance between the surfaces (the opposition vector's magnitude), metres.
    pub width: f32,
    /// Which pair: "x", "y", "z" of a box; "axial", "radial_facing", "radial_across" of a cylinder.
    pub label: &'static str,
}

/// Half extent of the object along a world direction, metres.
pub fn half_extent(shape: &ContactShape, pose: &Pose, dir: Vec3) -> f32 {
    (shape.support_point(pose, dir) - pose.translation).dot(dir)
}

/// A cylinder whose axis has at most this vertical component lies on its side.
pub const LYING_AXIS_Y: f32 = 0.3;

/// The three pairs. For a cylinder the two radial pairs are oriented so one
/// faces `toward` (the hand's start), since its round side has no faces of its own.
pub fn opposable_pairs(kind: ShapeKind, shape: &ContactShape, pose: &Pose, toward: Vec3) -> [OpposablePair; 3] {
    let axes = [
        pose.rotation * Vec3::X,
        pose.rotation * Vec3::Y,
        pose.rotation * Vec3::Z,
    ];
    let width = |a: Vec3| 2.0 * half_extent(shape, pose, a);
    match kind {
        ShapeKind::Cuboid => {
            let l = ["x", "y", "z"];
            std::array::from_fn(|i| OpposablePair {
                axis: axes[i],
                width: width(axes[i]),
                label: l[i],
            })
        }
        ShapeKind::Cylinder => {
            let axial = axes[1];
            let mut to = toward - pose.translation;
            if axial.y.abs() < LYING_AXIS_Y {
                // A lying cylinder: the facing pair is level, the other one
                // upright (it rests on the table), whatever the hand's height.
                to.y = 0.0;
            }
            let mut facing = to - axial * to.dot(axial);
            if facing.length_squared() < 1e-10 {
                facing = axes[0];
            }
            let facing = facing.normalize();
            let across = axial.cross(facing).normalize();
            [
                OpposablePair {
                    axis: axial,
                    width: width(axial),
                    label: "axial",
                },
                OpposablePair {
                    axis: facing,
                    width: width(facing),
                    label: "radial_facing",
                },
                OpposablePair {
                    axis: across,
                    width: width(across),
                    label: "radial_across",
                },
            ]
        }
    }
}
