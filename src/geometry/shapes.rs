//! The object shapes a scene names (thesis section 3.3), in one place: the
//! authored form in metres ([`ShapeSpec`], also what a batch population draws,
//! [`ShapeDraw`]), what is derived from it (its [`ShapeKind`] for the rules, its
//! dimensions and volume, its [`ContactShape`] for every distance query), and
//! its pairs of opposable surfaces ([`opposable_pairs`], with a typed
//! [`PairId`]) for the grasp searches.
//!
//! A new primitive is a variant of [`ShapeSpec`] and [`ShapeDraw`] here, with
//! its arms in this file's matches; and, when it needs a contact shape of its
//! own, a [`ContactShape`] variant (contact), a mesh (`io/export/mesh.rs`) and an
//! outline (`io/render.rs`).

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Primitive object shapes (thesis section 3.3): what a rule's `shapes`
/// condition names. Derived from the shape ([`ShapeSpec::kind`]), never stored
/// beside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ShapeKind {
    Cylinder,
    Cuboid,
}

/// An object's shape as written in a scene or the knowledge base's catalogue:
/// dimensions in metres, in the object's own frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeSpec {
    /// Circular cylinder; its axis is the object's local +y.
    Cylinder { radius_m: f32, height_m: f32 },
    /// Rectangular box: full sizes along the object's local x, y, z.
    Cuboid { size_m: (f32, f32, f32) },
}

/// An object whose lowest point is less than this above the table rests
/// on it, metres.
pub(crate) const RESTING_HEIGHT_M: f32 = 0.001;

impl ShapeSpec {
    pub fn kind(&self) -> ShapeKind {
        match self {
            ShapeSpec::Cylinder { .. } => ShapeKind::Cylinder,
            ShapeSpec::Cuboid { .. } => ShapeKind::Cuboid,
        }
    }

    /// Each dimension with its field's path below `shape` (`radius_m`,
    /// `size_m.x`, ...), metres: what validation checks and names.
    pub fn dimensions(&self) -> Vec<(&'static str, f32)> {
        match *self {
            ShapeSpec::Cylinder { radius_m, height_m } => vec![("radius_m", radius_m), ("height_m", height_m)],
            ShapeSpec::Cuboid { size_m: (x, y, z) } => vec![("size_m.x", x), ("size_m.y", y), ("size_m.z", z)],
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

    /// Half the extent along the object's local y, metres: the height of its
    /// centre when it stands on the table unturned.
    pub fn standing_half_height_m(&self) -> f32 {
        match *self {
            ShapeSpec::Cylinder { height_m, .. } => 0.5 * height_m,
            ShapeSpec::Cuboid { size_m, .. } => 0.5 * size_m.1,
        }
    }

    /// Half its height turned a quarter about x (lying on its side: a
    /// cylinder on its round side, a box on its x-y face), metres.
    pub fn lying_half_height_m(&self) -> f32 {
        match *self {
            ShapeSpec::Cylinder { radius_m, .. } => radius_m,
            ShapeSpec::Cuboid { size_m, .. } => 0.5 * size_m.2,
        }
    }

    /// Whether the shape, turned by `rotation` with its lowest point
    /// `bottom_m` above the table, lies flat on it: resting there (within
    /// 1 mm) with its smallest dimension within 45 degrees of vertical (a
    /// box's thinnest axis, any of them for a cube; a cylinder's axis when
    /// it is shorter than it is across). A key or a coin lying on the table
    /// does; a pencil, whose thinnest dimension is across it, does not.
    pub fn lies_flat(&self, rotation: Quat, bottom_m: f32) -> bool {
        let axes: &[(Vec3, f32)] = match *self {
            ShapeSpec::Cylinder { radius_m, height_m } if height_m < 2.0 * radius_m => &[(Vec3::Y, height_m)],
            ShapeSpec::Cylinder { .. } => &[],
            ShapeSpec::Cuboid { size_m: (x, y, z) } => &[(Vec3::X, x), (Vec3::Y, y), (Vec3::Z, z)],
        };
        let thinnest = axes.iter().map(|a| a.1).fold(f32::INFINITY, f32::min);
        bottom_m < RESTING_HEIGHT_M
            && axes.iter().any(|&(a, size)| {
                size <= thinnest * (1.0 + 1e-4) && (rotation * a).y.abs() > std::f32::consts::FRAC_1_SQRT_2
            })
    }

    /// The shape every distance query uses, centred at the object's origin.
    pub fn contact_shape(&self) -> ContactShape {
        match *self {
            ShapeSpec::Cylinder { radius_m, height_m } => ContactShape::Cylinder {
                radius: radius_m,
                half_height: 0.5 * height_m,
            },
            ShapeSpec::Cuboid { size_m: (x, y, z) } => ContactShape::Cuboid {
                half_extents: Vec3::new(x, y, z) * 0.5,
            },
        }
    }
}

/// A shape whose dimensions are drawn (a batch population): the primitives
/// of [`ShapeSpec`], each dimension a `D` (a fixed number, a range, a list).
/// A box's sizes are written `x_m`, `y_m`, `z_m` here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeDraw<D> {
    Cylinder { radius_m: D, height_m: D },
    Cuboid { x_m: D, y_m: D, z_m: D },
}

impl<D> ShapeDraw<D> {
    /// Each drawn dimension with its field name, in drawing order.
    pub fn fields(&self) -> Vec<(&'static str, &D)> {
        match self {
            ShapeDraw::Cylinder { radius_m, height_m } => vec![("radius_m", radius_m), ("height_m", height_m)],
            ShapeDraw::Cuboid { x_m, y_m, z_m } => vec![("x_m", x_m), ("y_m", y_m), ("z_m", z_m)],
        }
    }

    /// The shape with each dimension drawn by `draw`, in [`ShapeDraw::fields`] order.
    pub fn draw(&self, mut draw: impl FnMut(&D) -> f32) -> ShapeSpec {
        match self {
            ShapeDraw::Cylinder { radius_m, height_m } => ShapeSpec::Cylinder {
                radius_m: draw(radius_m),
                height_m: draw(height_m),
            },
            ShapeDraw::Cuboid { x_m, y_m, z_m } => ShapeSpec::Cuboid {
                size_m: (draw(x_m), draw(y_m), draw(z_m)),
            },
        }
    }
}

/// Which pair of opposable surfaces (thesis 4.2.2), as reports name it: a
/// box's faces across its local `x`, `y`, `z`; a cylinder's ends (`axial`),
/// and its round side across the direction toward the hand
/// (`radial_facing`) and square to it (`radial_across`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairId {
    X,
    Y,
    Z,
    Axial,
    RadialFacing,
    RadialAcross,
}

crate::names::display_by_serde_name!(PairId);

/// A pair of parallel opposable surfaces, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpposablePair {
    pub id: PairId,
    /// Unit axis between the two surfaces, world.
    pub axis: Vec3,
    /// Distance between the surfaces (the opposition vector's magnitude), metres.
    pub width: f32,
    /// The two unit directions the faces extend in, world: a box face's
    /// other two axes (x, y, z order); a cylinder's end, its local x and z;
    /// its round side, its axis and then the tangent.
    pub along: [Vec3; 2],
    /// Whether the faces are round across `along[1]`, straight only along
    /// `along[0]` (a cylinder's round side).
    pub curved: bool,
}

/// Turns of a round pair's axis about the cylinder's axis: from the facing
/// and the across pair together, every diameter in 22.5-degree steps.
pub(crate) const ROUND_AZIMUTHS_DEG: [f32; 4] = [0.0, 22.5, -22.5, 45.0];

impl OpposablePair {
    /// A round pair turned `deg` about the cylinder's axis (another
    /// diameter, as wide); a flat pair as it is.
    pub(crate) fn turned(&self, deg: f32) -> OpposablePair {
        if !self.curved {
            return *self;
        }
        let turn = Quat::from_axis_angle(self.along[0], deg.to_radians());
        OpposablePair {
            axis: turn * self.axis,
            along: [self.along[0], turn * self.along[1]],
            ..*self
        }
    }

    /// The pair at each of [`ROUND_AZIMUTHS_DEG`] when round; a flat pair alone.
    pub(crate) fn azimuths(&self) -> Vec<OpposablePair> {
        if !self.curved {
            return vec![*self];
        }
        ROUND_AZIMUTHS_DEG.iter().map(|&a| self.turned(a)).collect()
    }
}

/// Half extent of the object along a world direction, metres.
pub(crate) fn half_extent(shape: &ContactShape, pose: &Pose, dir: Vec3) -> f32 {
    (shape.support_point(pose, dir) - pose.translation).dot(dir)
}

/// A cylinder whose axis has at most this vertical component lies on its side.
pub(crate) const LYING_AXIS_Y: f32 = 0.3;

/// Below this squared length (m^2) the direction toward the hand lies along
/// a cylinder's axis and gives its round side no facing direction.
const FACING_UNDEFINED_M2: f32 = 1e-10;

/// The opposable pairs of an object of `shape` at `pose`: a cylinder's
/// (ends, and its round side oriented so one pair faces `toward`, the hand's
/// start, since a round side has no faces of its own), or for any other
/// shape the three pairs of a box along its local axes (thesis 4.1: what is
/// not a box is treated as one).
pub fn opposable_pairs(shape: &ContactShape, pose: &Pose, toward: Vec3) -> Vec<OpposablePair> {
    let axes = [
        pose.rotation * Vec3::X,
        pose.rotation * Vec3::Y,
        pose.rotation * Vec3::Z,
    ];
    let width = |a: Vec3| 2.0 * half_extent(shape, pose, a);
    let flat = |id: PairId, axis: Vec3, along: [Vec3; 2]| OpposablePair {
        id,
        axis,
        width: width(axis),
        along,
        curved: false,
    };
    if !matches!(shape, ContactShape::Cylinder { .. }) {
        return vec![
            flat(PairId::X, axes[0], [axes[1], axes[2]]),
            flat(PairId::Y, axes[1], [axes[0], axes[2]]),
            flat(PairId::Z, axes[2], [axes[0], axes[1]]),
        ];
    }
    let axial = axes[1];
    let mut to = toward - pose.translation;
    if axial.y.abs() < LYING_AXIS_Y {
        // A lying cylinder: the facing pair is level, the other one
        // upright (it rests on the table), whatever the hand's height.
        to.y = 0.0;
    }
    let mut facing = to - axial * to.dot(axial);
    if facing.length_squared() < FACING_UNDEFINED_M2 {
        facing = axes[0];
    }
    let facing = facing.normalize();
    let across = axial.cross(facing).normalize();
    let round = |id: PairId, axis: Vec3| OpposablePair {
        id,
        axis,
        width: width(axis),
        along: [axial, axial.cross(axis).normalize()],
        curved: true,
    };
    vec![
        flat(PairId::Axial, axial, [axes[0], axes[2]]),
        round(PairId::RadialFacing, facing),
        round(PairId::RadialAcross, across),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A round pair's azimuths are diameters: as wide, across the axis, and
    /// with the other round pair's the whole half turn in 22.5-degree steps;
    /// a flat pair has one.
    #[test]
    fn round_pairs_turn_to_every_diameter() {
        let pose = Pose::new(Vec3::new(0.3, 0.05, 0.1), Quat::from_rotation_z(0.4));
        let glass = ContactShape::Cylinder {
            radius: 0.03,
            half_height: 0.05,
        };
        let pairs = opposable_pairs(&glass, &pose, Vec3::new(0.0, 0.1, 0.3));
        let axis = pairs[0].axis;
        let mut angles = Vec::new();
        for p in &pairs[1..] {
            for t in p.azimuths() {
                assert!((t.width - p.width).abs() < 1e-5, "{} against {}", t.width, p.width);
                assert!(t.axis.dot(axis).abs() < 1e-5 && t.along[1].dot(t.axis).abs() < 1e-5);
                assert!((2.0 * half_extent(&glass, &pose, t.axis) - t.width).abs() < 1e-5);
                let a = t.axis.dot(pairs[1].axis).clamp(-1.0, 1.0).acos().to_degrees();
                let s = t.axis.dot(pairs[1].along[1]).signum();
                // Tenths of a degree, a half turn being none.
                angles.push((10.0 * (s * a).rem_euclid(180.0)).round() as i32 % 1800);
            }
        }
        angles.sort();
        assert_eq!(angles, [0, 225, 450, 675, 900, 1125, 1350, 1575]);
        assert_eq!(pairs[0].azimuths(), vec![pairs[0]]);
    }

    /// A key lying on the table (its 3 mm axis turned upright) lies flat;
    /// standing on its edge, or held 12 cm up in a lock, it does not; a coin
    /// flat does, a pencil on its side does not (its thinnest dimension is
    /// across it), a cube on any face does, a box tilted 60 degrees does not.
    #[test]
    fn lies_flat_when_the_thinnest_dimension_is_upright_on_the_table() {
        let key = ShapeSpec::Cuboid {
            size_m: (0.05, 0.025, 0.003),
        };
        let quarter = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let yawed = Quat::from_rotation_y(1.1) * quarter;
        assert!(key.lies_flat(quarter, 0.0) && key.lies_flat(yawed, 0.0));
        assert!(!key.lies_flat(Quat::IDENTITY, 0.0), "on its edge");
        assert!(!key.lies_flat(quarter, 0.12), "in the air");
        let coin = ShapeSpec::Cylinder {
            radius_m: 0.0095,
            height_m: 0.0025,
        };
        assert!(coin.lies_flat(Quat::IDENTITY, 0.0) && !coin.lies_flat(quarter, 0.0));
        let pencil = ShapeSpec::Cylinder {
            radius_m: 0.0035,
            height_m: 0.175,
        };
        assert!(!pencil.lies_flat(quarter, 0.0) && !pencil.lies_flat(Quat::IDENTITY, 0.0));
        let cube = ShapeSpec::Cuboid {
            size_m: (0.025, 0.025, 0.025),
        };
        assert!(cube.lies_flat(Quat::IDENTITY, 0.0) && cube.lies_flat(yawed, 0.0));
        assert!(!key.lies_flat(
            Quat::from_rotation_x(60f32.to_radians() - std::f32::consts::FRAC_PI_2),
            0.0
        ));
    }

    /// The authored dimensions, the contact shape and the pairs agree: a box's
    /// pair widths are its sizes and its faces extend along its other axes;
    /// a cylinder's round pairs are its diameter, the facing one toward the
    /// hand, and run straight along its axis.
    #[test]
    fn pairs_follow_the_authored_shape() {
        let pose = Pose::new(Vec3::new(0.4, 0.1, 0.0), Quat::from_rotation_y(0.3));
        let cuboid = ShapeSpec::Cuboid {
            size_m: (0.05, 0.2, 0.03),
        };
        let pairs = opposable_pairs(&cuboid.contact_shape(), &pose, Vec3::ZERO);
        let ids: Vec<PairId> = pairs.iter().map(|p| p.id).collect();
        assert_eq!(ids, [PairId::X, PairId::Y, PairId::Z]);
        for (p, size) in pairs.iter().zip([0.05, 0.2, 0.03]) {
            assert!((p.width - size).abs() < 1e-6, "{:?}: {} vs {size}", p.id, p.width);
            assert!(p.along.iter().all(|a| a.dot(p.axis).abs() < 1e-6), "{:?}", p.id);
            assert!(!p.curved);
        }
        let cylinder = ShapeSpec::Cylinder {
            radius_m: 0.02,
            height_m: 0.3,
        };
        assert_eq!(cylinder.kind(), ShapeKind::Cylinder);
        let toward = Vec3::new(0.1, 0.1, 0.3);
        let pairs = opposable_pairs(&cylinder.contact_shape(), &pose, toward);
        assert_eq!(pairs[0].id, PairId::Axial);
        assert!((pairs[0].width - 0.3).abs() < 1e-6);
        let to_hand = (toward - pose.translation).normalize();
        assert!(pairs[1].axis.dot(to_hand) > 0.99, "radial_facing faces the hand");
        for p in &pairs[1..] {
            assert!((p.width - 0.04).abs() < 1e-6 && p.curved, "{:?}", p.id);
            assert!((p.along[0] - pose.rotation * Vec3::Y).length() < 1e-6);
        }
        assert_eq!(cylinder.sorted_dimensions(), [0.04, 0.04, 0.3]);
    }

    /// A drawn shape draws its dimensions in field order.
    #[test]
    fn a_drawn_shape_draws_each_field_in_order() {
        let draw = ShapeDraw::Cuboid {
            x_m: 1.0,
            y_m: 2.0,
            z_m: 3.0,
        };
        let mut order = Vec::new();
        let spec = draw.draw(|v| {
            order.push(*v);
            *v * 0.01
        });
        assert_eq!(order, [1.0, 2.0, 3.0]);
        assert_eq!(
            spec,
            ShapeSpec::Cuboid {
                size_m: (0.01, 0.02, 0.03)
            }
        );
        let names: Vec<&str> = draw.fields().iter().map(|(n, _)| *n).collect();
        assert_eq!(names, ["x_m", "y_m", "z_m"]);
    }
}
