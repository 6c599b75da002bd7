//! Signed distances between hand segments and grasped objects, and shape heights above the table.
//! The public API is in metres; every parry (GJK/EPA) query runs in millimetres, in shape A's frame.

use glam::Vec3;
use parry3d::math::Pose as ParryPose;
use parry3d::query::epa::EPA;
use parry3d::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d::shape::SupportMap;
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// Millimetres per metre: the scale applied to every shape and relative translation before
/// calling parry, whose f32 GJK/EPA use absolute tolerances tuned for magnitudes around 1-100.
const MM_PER_M: f32 = 1000.0;

/// Largest magnitude (in parry's scaled units) handed to parry. Inputs so large that metres
/// times 1000 would exceed it are scaled down instead, so squared lengths never overflow f32.
const MAX_SCALED: f32 = 1.0e12;

/// A convex shape, dimensions in metres, centred at its local origin.
///
/// Negative dimensions are treated as their absolute values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ContactShape {
    /// Ellipsoid with semi-axes along local x, y, z (metres).
    Ellipsoid {
        /// Semi-axis lengths along local x, y, z (metres).
        semi_axes: Vec3,
    },
    /// Box with half extents (metres) whose edges and corners are rounded by `radius`
    /// (total extent = half_extents + radius).
    RoundBox {
        /// Half extents of the inner (unrounded) box along local x, y, z (metres).
        half_extents: Vec3,
        /// Rounding radius added around the inner box (metres).
        radius: f32,
    },
    /// Solid circular cylinder, axis along local y.
    Cylinder {
        /// Radius of the circular cross-section, in the local xz plane (metres).
        radius: f32,
        /// Half of the height along local y (metres).
        half_height: f32,
    },
    /// Box with half extents along local axes.
    Cuboid {
        /// Half extents along local x, y, z (metres).
        half_extents: Vec3,
    },
    /// Ball centred at the local origin.
    Sphere {
        /// Radius (metres).
        radius: f32,
    },
}

/// Result of [`proximity`]: signed distance and witness points, metres, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Signed distance in metres: the gap when apart, minus the penetration depth when
    /// overlapping, 0 for touching or degenerate overlaps. NaN if the input was not finite.
    pub distance: f32,
    /// Witness point on shape `a`, world frame, metres. When apart it is the point of `a`
    /// closest to `b`; when overlapping it is the deepest point of `a` inside `b`.
    pub point_a: Vec3,
    /// Witness point on shape `b`, world frame, metres (counterpart of `point_a`).
    pub point_b: Vec3,
}

impl ContactShape {
    /// World-space support point (farthest point along `dir`, world frame, metres) of the shape
    /// at `pose`. `dir` (world frame) need not be normalised; a zero or non-finite `dir` is
    /// treated as world +X... in the shape's local frame, i.e. some surface point is returned.
    pub fn support_point(&self, pose: &Pose, dir: Vec3) -> Vec3 {
        let local_dir = pose.rotation.conjugate() * dir;
        pose.transform_point(self.local_support_point(local_dir))
    }

    /// Support point in the shape's local frame, in the shape's own units (metres).
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        match *self {
            ContactShape::Ellipsoid { semi_axes } => ellipsoid_support(semi_axes.abs(), dir),
            ContactShape::RoundBox { half_extents, radius } => round_box_support(half_extents.abs(), radius.abs(), dir),
            ContactShape::Cylinder { radius, half_height } => cylinder_support(radius.abs(), half_height.abs(), dir),
            ContactShape::Cuboid { half_extents } => cuboid_support(half_extents.abs(), dir),
            ContactShape::Sphere { radius } => unit_dir(dir) * radius.abs(),
        }
    }

    /// Largest absolute dimension (metres), used to choose a safe scale; NaN/inf propagate.
    fn max_dimension(&self) -> f32 {
        match *self {
            ContactShape::Ellipsoid { semi_axes } => semi_axes.abs().max_element(),
            ContactShape::RoundBox { half_extents, radius } => half_extents.abs().max_element() + radius.abs(),
            ContactShape::Cylinder { radius, half_height } => radius.abs().max(half_height.abs()),
            ContactShape::Cuboid { half_extents } => half_extents.abs().max_element(),
            ContactShape::Sphere { radius } => radius.abs(),
        }
    }

    /// True when every dimension is finite.
    fn is_finite(&self) -> bool {
        match *self {
            ContactShape::Ellipsoid { semi_axes } => semi_axes.is_finite(),
            ContactShape::RoundBox { half_extents, radius } => half_extents.is_finite() && radius.is_finite(),
            ContactShape::Cylinder { radius, half_height } => radius.is_finite() && half_height.is_finite(),
            ContactShape::Cuboid { half_extents } => half_extents.is_finite(),
            ContactShape::Sphere { radius } => radius.is_finite(),
        }
    }
}

/// Signed distance in metres between two shapes at world poses: the gap when apart (exact to
/// ~1e-5 m), minus the penetration depth when overlapping (from EPA). Returns 0.0 when EPA
/// cannot resolve a degenerate (touching) overlap, and NaN for non-finite input. The query runs
/// in the frame of `a`, in millimetres, so large world translations cost no accuracy.
pub fn signed_distance(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose) -> f32 {
    proximity(a, pose_a, b, pose_b).distance
}

/// Like [`signed_distance`] but also returns the witness points (world frame, metres): on `a`
/// and on `b`. Distance semantics are those of [`signed_distance`].
pub fn proximity(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose) -> Proximity {
    let nan = Proximity {
        distance: f32::NAN,
        point_a: Vec3::NAN,
        point_b: Vec3::NAN,
    };
    if !(a.is_finite() && b.is_finite()) {
        return nan;
    }
    // Relative pose of b in a's frame, metres.
    let rel = pose_a.inverse().mul(pose_b);
    if !(rel.translation.is_finite() && rel.rotation.is_finite()) {
        return nan;
    }
    let extent = a
        .max_dimension()
        .max(b.max_dimension())
        .max(rel.translation.abs().max_element());
    if !extent.is_finite() {
        return nan;
    }
    let scale = if extent * MM_PER_M > MAX_SCALED {
        MAX_SCALED / extent
    } else {
        MM_PER_M
    };

    let pos12 = ParryPose::from_parts(rel.translation * scale, rel.rotation);
    let ga = ScaledShape::new(a, scale);
    let gb = ScaledShape::new(b, scale);
    let local = closest_points_scaled(&pos12, &ga, &gb);

    Proximity {
        distance: local.distance / scale,
        point_a: pose_a.transform_point(local.point_a / scale),
        point_b: pose_a.transform_point(local.point_b / scale),
    }
}

/// Height of the shape's lowest point above the table top y = 0 (metres, negative when
/// below). Exact: uses the support point along world -Y, no iterative query.
pub fn height_above_table(shape: &ContactShape, pose: &Pose) -> f32 {
    // Only the y component matters: translation.y + (R * p).y.
    let local_dir = pose.rotation.conjugate() * Vec3::NEG_Y;
    let p = shape.local_support_point(local_dir);
    pose.translation.y + (pose.rotation * p).y
}

/// GJK/EPA result in the scaled units and in the frame of shape A.
struct ScaledResult {
    distance: f32,
    point_a: Vec3,
    point_b: Vec3,
}

/// Runs GJK (and EPA when the shapes overlap) on shapes already scaled to parry units;
/// `pos12` is the pose of shape B in shape A's frame, in the same units.
fn closest_points_scaled<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B) -> ScaledResult {
    let init_dir = pos12.translation.try_normalize().unwrap_or(Vec3::X);
    let mut simplex = VoronoiSimplex::new();
    match gjk_witnesses(pos12, ga, gb, init_dir, &mut simplex) {
        Some((pa, pb)) => refine_gap(pos12, ga, gb, pa, pb),
        None => match EPA::new().closest_points(pos12, ga, gb, &simplex) {
            Some((pa, pb, normal)) => {
                let depth = (pb - pa).dot(normal);
                if depth.is_finite() && pa.is_finite() && pb.is_finite() {
                    ScaledResult {
                        distance: depth.min(0.0),
                        point_a: pa,
                        point_b: pb,
                    }
                } else {
                    touching(pos12, &simplex)
                }
            }
            // Degenerate overlap (typically exact touching): report contact.
            None => touching(pos12, &simplex),
        },
    }
}

/// One parry GJK run. Returns witness points (on A, on B; A's frame) when the shapes are apart,
/// `None` when GJK reports an intersection (the simplex is then ready for EPA).
///
/// Parry's simplex must be reset with one CSO point first: `closest_points` starts by
/// projecting the origin on whatever the simplex holds (parry's own distance/contact queries do
/// the same reset). Parry's witnesses are not always trusted: when GJK stalls it rebuilds them
/// from the simplex's *previous* barycentric coordinates, but the reduction step may already
/// have overwritten some of those vertices, so the pair can be far from the true closest points
/// (seen: 11 mm apart for a 0.03 mm gap) even though GJK's distance bound had converged. Every
/// candidate pair is a convex combination of support points, hence lies in A and B and is an
/// upper bound on the distance; the tighter of parry's pair and the current simplex's pair wins.
fn gjk_witnesses<A: SupportMap, B: SupportMap>(
    pos12: &ParryPose,
    ga: &A,
    gb: &B,
    init_dir: Vec3,
    simplex: &mut VoronoiSimplex,
) -> Option<(Vec3, Vec3)> {
    simplex.reset(CsoPoint::from_shapes(pos12, ga, gb, init_dir));
    let parry_pair = match gjk::closest_points(pos12, ga, gb, f32::MAX, true, simplex) {
        GJKResult::Intersection => return None,
        GJKResult::ClosestPoints(pa, pb, _) => Some((pa, pb)),
        // With `exact_dist = true` and no distance limit these only signal that GJK hit its
        // iteration cap: the current simplex still gives an upper bound and its witnesses.
        GJKResult::Proximity(_) | GJKResult::NoIntersection(_) => None,
    };
    let simplex_pair = (simplex.dimension() < 3).then(|| simplex_witnesses(simplex));
    let gap = |p: &(Vec3, Vec3)| {
        let d = (p.1 - p.0).length();
        if d.is_finite() { d } else { f32::INFINITY }
    };
    match (parry_pair, simplex_pair) {
        (Some(p), Some(q)) => Some(if gap(&q) < gap(&p) { q } else { p }),
        (Some(p), None) | (None, Some(p)) if gap(&p).is_finite() => Some(p),
        _ => None,
    }
}

/// Fraction of the first GJK distance by which shape A is inflated for the refinement pass.
static DEBUG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
static REFINE_FRACTION: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// Sharpens a GJK gap. Parry's GJK stops once its upper and lower bounds agree to a
/// *relative* 1.1e-3 (sqrt(10 f32::EPSILON)), i.e. 0.03 mm at 30 mm, whatever the units. Since
/// dist(A + ball(rho), B) = dist(A, B) - rho exactly for convex shapes, a second GJK run with A
/// inflated by rho = 0.99 d0 measures a gap ~100x smaller, so the same relative tolerance gives
/// ~100x smaller absolute error. Both passes give upper bounds; the smaller one is kept.
fn refine_gap<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B, pa0: Vec3, pb0: Vec3) -> ScaledResult {
    let first = ScaledResult {
        distance: (pb0 - pa0).length(),
        point_a: pa0,
        point_b: pb0,
    };
    let d0 = first.distance;
    if !(d0 > 0.0 && d0.is_finite()) {
        return first;
    }
    let rho = d0 * f32::from_bits(REFINE_FRACTION.load(std::sync::atomic::Ordering::Relaxed));
    let inflated = Inflated { inner: ga, margin: rho };
    let n0 = (pb0 - pa0) / d0;
    let mut simplex = VoronoiSimplex::new();
    let Some((pa, pb)) = gjk_witnesses(pos12, &inflated, gb, n0, &mut simplex) else {
        return first;
    };
    let d1 = (pb - pa).length();
    let n = if d1 > 0.0 { (pb - pa) / d1 } else { n0 };
    let d = d1 + rho;
    let pa = pa - n * rho;
    if d < d0 && pa.is_finite() {
        ScaledResult {
            distance: d,
            point_a: pa,
            point_b: pb,
        }
    } else {
        first
    }
}

/// Shape A grown by a ball of radius `margin` (Minkowski sum), same units as `inner`.
struct Inflated<'a, S> {
    inner: &'a S,
    margin: f32,
}

impl<S: SupportMap> SupportMap for Inflated<'_, S> {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        self.inner.local_support_point(dir) + unit_dir(dir) * self.margin
    }
}

/// Zero-distance result with a common point taken from the simplex (or the midpoint of the
/// shape origins if the simplex coordinates are unusable).
fn touching(pos12: &ParryPose, simplex: &VoronoiSimplex) -> ScaledResult {
    let (pa, pb) = simplex_witnesses(simplex);
    let (pa, pb) = if pa.is_finite() && pb.is_finite() {
        (pa, pb)
    } else {
        let mid = pos12.translation * 0.5;
        (mid, mid)
    };
    ScaledResult {
        distance: 0.0,
        point_a: pa,
        point_b: pb,
    }
}

/// Witness points on A and B from the barycentric coordinates of the origin's projection on
/// the simplex (frame of A, scaled units). For a tetrahedron (which parry's simplex keeps only
/// when it encloses the origin, and for which it stores no coordinates) the origin's own
/// barycentric coordinates are solved for, giving a common point of A and B.
fn simplex_witnesses(simplex: &VoronoiSimplex) -> (Vec3, Vec3) {
    let dim = simplex.dimension();
    let mut pa = Vec3::ZERO;
    let mut pb = Vec3::ZERO;
    if dim >= 3 {
        let v = |i: usize| *simplex.point(i);
        let (v0, v1, v2, v3) = (v(0), v(1), v(2), v(3));
        let m = glam::Mat3::from_cols(v1.point - v0.point, v2.point - v0.point, v3.point - v0.point);
        let det = m.determinant();
        if det != 0.0 && det.is_finite() {
            let mu = m.inverse() * -v0.point;
            let w = [1.0 - mu.x - mu.y - mu.z, mu.x, mu.y, mu.z];
            for (wi, vi) in w.iter().zip([v0, v1, v2, v3]) {
                pa += vi.orig1 * *wi;
                pb += vi.orig2 * *wi;
            }
        } else {
            pa = v0.orig1;
            pb = v0.orig2;
        }
        return (pa, pb);
    }
    for i in 0..dim + 1 {
        let coord = simplex.proj_coord(i);
        let point = simplex.point(i);
        pa += point.orig1 * coord;
        pb += point.orig2 * coord;
    }
    (pa, pb)
}

// ---------------------------------------------------------------------------------------------
// Support functions (any length unit; local frame). All are total: a zero or non-finite
// direction is replaced by +X, so a surface point is always returned and GJK never sees NaN.
// ---------------------------------------------------------------------------------------------

/// Unit vector along `dir`, robust to tiny and huge components; +X for zero/non-finite input.
fn unit_dir(dir: Vec3) -> Vec3 {
    let m = dir.abs().max_element();
    if m > 0.0 && m.is_finite() {
        let d = dir / m; // largest component is exactly +-1: no under/overflow below
        d / d.length()
    } else {
        Vec3::X
    }
}

/// Ellipsoid support: p = (a²dx, b²dy, c²dz) / sqrt(a²dx² + b²dy² + c²dz²), computed as
/// a * (a*d) / |a*d| for conditioning.
fn ellipsoid_support(semi_axes: Vec3, dir: Vec3) -> Vec3 {
    let d = unit_dir(dir);
    let ad = semi_axes * d;
    let n = ad.length();
    if n > 0.0 && n.is_finite() {
        semi_axes * (ad / n)
    } else {
        // Flat ellipsoid seen edge-on (or all zero): every point is a support point.
        Vec3::new(semi_axes.x, 0.0, 0.0)
    }
}

fn cuboid_support(half_extents: Vec3, dir: Vec3) -> Vec3 {
    let d = if dir.is_finite() { dir } else { Vec3::X };
    half_extents.copysign(d)
}

fn round_box_support(half_extents: Vec3, radius: f32, dir: Vec3) -> Vec3 {
    let d = unit_dir(dir);
    half_extents.copysign(d) + d * radius
}

fn cylinder_support(radius: f32, half_height: f32, dir: Vec3) -> Vec3 {
    let d = unit_dir(dir);
    let xz = Vec3::new(d.x, 0.0, d.z);
    let l = xz.length();
    let rim = if l > 0.0 { xz * (radius / l) } else { Vec3::ZERO };
    Vec3::new(rim.x, half_height.copysign(d.y), rim.z)
}

// ---------------------------------------------------------------------------------------------
// Millimetre-scaled wrappers handed to parry.
// ---------------------------------------------------------------------------------------------

/// Ellipsoid scaled to parry units (millimetres normally).
#[derive(Clone, Copy, Debug)]
struct MmEllipsoid {
    semi_axes: Vec3,
}

impl SupportMap for MmEllipsoid {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        ellipsoid_support(self.semi_axes, dir)
    }
}

/// Rounded box scaled to parry units (millimetres normally).
#[derive(Clone, Copy, Debug)]
struct MmRoundBox {
    half_extents: Vec3,
    radius: f32,
}

impl SupportMap for MmRoundBox {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        round_box_support(self.half_extents, self.radius, dir)
    }
}

/// Cylinder (axis local y) scaled to parry units (millimetres normally).
#[derive(Clone, Copy, Debug)]
struct MmCylinder {
    radius: f32,
    half_height: f32,
}

impl SupportMap for MmCylinder {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        cylinder_support(self.radius, self.half_height, dir)
    }
}

/// Cuboid scaled to parry units (millimetres normally).
#[derive(Clone, Copy, Debug)]
struct MmCuboid {
    half_extents: Vec3,
}

impl SupportMap for MmCuboid {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        cuboid_support(self.half_extents, dir)
    }
}

/// Sphere scaled to parry units (millimetres normally).
#[derive(Clone, Copy, Debug)]
struct MmSphere {
    radius: f32,
}

impl SupportMap for MmSphere {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        unit_dir(dir) * self.radius
    }
}

/// Any [`ContactShape`] scaled to parry units; static dispatch to the per-shape wrappers.
#[derive(Clone, Copy, Debug)]
enum ScaledShape {
    Ellipsoid(MmEllipsoid),
    RoundBox(MmRoundBox),
    Cylinder(MmCylinder),
    Cuboid(MmCuboid),
    Sphere(MmSphere),
}

impl ScaledShape {
    /// Scales a metre shape by `scale` (1000 = millimetres), taking absolute dimensions.
    fn new(shape: &ContactShape, scale: f32) -> Self {
        match *shape {
            ContactShape::Ellipsoid { semi_axes } => ScaledShape::Ellipsoid(MmEllipsoid {
                semi_axes: semi_axes.abs() * scale,
            }),
            ContactShape::RoundBox { half_extents, radius } => ScaledShape::RoundBox(MmRoundBox {
                half_extents: half_extents.abs() * scale,
                radius: radius.abs() * scale,
            }),
            ContactShape::Cylinder { radius, half_height } => ScaledShape::Cylinder(MmCylinder {
                radius: radius.abs() * scale,
                half_height: half_height.abs() * scale,
            }),
            ContactShape::Cuboid { half_extents } => ScaledShape::Cuboid(MmCuboid {
                half_extents: half_extents.abs() * scale,
            }),
            ContactShape::Sphere { radius } => ScaledShape::Sphere(MmSphere {
                radius: radius.abs() * scale,
            }),
        }
    }
}

impl SupportMap for ScaledShape {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        match self {
            ScaledShape::Ellipsoid(s) => s.local_support_point(dir),
            ScaledShape::RoundBox(s) => s.local_support_point(dir),
            ScaledShape::Cylinder(s) => s.local_support_point(dir),
            ScaledShape::Cuboid(s) => s.local_support_point(dir),
            ScaledShape::Sphere(s) => s.local_support_point(dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// Tolerance for every distance check: 1e-5 m = 0.01 mm.
    const TOL: f32 = 1e-5;

    fn world_pose() -> Pose {
        Pose::new(
            Vec3::new(0.62, 0.41, -0.87),
            Quat::from_euler(glam::EulerRot::YXZ, 0.7, -0.4, 1.1),
        )
    }

    /// Exact distance from a point to an axis-aligned box centred at the origin.
    fn point_box_distance(p: Vec3, h: Vec3) -> f32 {
        let q = p.abs() - h;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    }

    #[test]
    fn dbg_one() {
        let c = Vec3::new(0.028029997, -0.009392566, 0.01115229);
        let base = world_pose();
        let sp = Pose::from_translation(base.transform_point(c));
        let rel = sp.inverse().mul(&base);
        let t = rel.translation * 1000.0;
        println!("rel {rel:?}");
        let pos12 = ParryPose::from_parts(t, rel.rotation);
        let ga = ScaledShape::new(&ContactShape::Sphere { radius: 0.008 }, 1000.0);
        let gb = ScaledShape::new(
            &ContactShape::Cuboid {
                half_extents: Vec3::new(0.02, 0.015, 0.03),
            },
            1000.0,
        );
        let mut s = VoronoiSimplex::new();
        s.reset(CsoPoint::from_shapes(&pos12, &ga, &gb, t.normalize()));
        let r = gjk::closest_points(&pos12, &ga, &gb, f32::MAX, true, &mut s);
        println!("{r:?}");
        let pb = parry3d::shape::Cuboid::new(Vec3::new(20.0, 15.0, 30.0));
        let pa = parry3d::shape::Ball::new(8.0);
        let mut s = VoronoiSimplex::new();
        s.reset(CsoPoint::from_shapes(&pos12, &pa, &pb, t.normalize()));
        let r = gjk::closest_points(&pos12, &pa, &pb, f32::MAX, true, &mut s);
        println!("parry shapes {r:?}");
    }

    #[test]
    fn sweep_probe() {
        let r = 0.008;
        let h = Vec3::new(0.02, 0.015, 0.03);
        let sphere = ContactShape::Sphere { radius: r };
        let cuboid = ContactShape::Cuboid { half_extents: h };
        let ell = ContactShape::Ellipsoid {
            semi_axes: Vec3::new(0.012, 0.006, 0.009),
        };
        let cyl = ContactShape::Cylinder {
            radius: 0.02,
            half_height: 0.05,
        };
        let base = world_pose();
        for frac in [0.0f32, 0.5, 0.8, 0.9, 0.95, 0.99] {
            REFINE_FRACTION.store(frac.to_bits(), std::sync::atomic::Ordering::Relaxed);
            let mut worst: f32 = 0.0;
            let mut worst_small: f32 = 0.0;
            for i in 0..4000 {
                let t = i as f32 * 0.618;
                let dir = Vec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin()).normalize();
                // bisect scale so exact distance equals target
                let target = if i % 2 == 0 {
                    0.00001 + (i % 300) as f32 * 0.0001
                } else {
                    -0.0005 + (i % 100) as f32 * 0.00001
                };
                let (mut lo, mut hi) = (0.0f32, 0.2f32);
                for _ in 0..60 {
                    let m = 0.5 * (lo + hi);
                    if point_box_distance(dir * m, h) - r < target {
                        lo = m
                    } else {
                        hi = m
                    }
                }
                let c = dir * (0.5 * (lo + hi));
                let exact = point_box_distance(c, h) - r;
                let got = signed_distance(
                    &sphere,
                    &Pose::from_translation(base.transform_point(c)),
                    &cuboid,
                    &base,
                );
                let e = (got - exact).abs();
                if exact.abs() < 0.001 {
                    worst_small = worst_small.max(e);
                }
                if e > 5e-6 && frac == 0.9 {
                    println!("BIG exact {exact} got {got} c {c}");
                    DEBUG.store(true, std::sync::atomic::Ordering::Relaxed);
                    signed_distance(
                        &sphere,
                        &Pose::from_translation(base.transform_point(c)),
                        &cuboid,
                        &base,
                    );
                    DEBUG.store(false, std::sync::atomic::Ordering::Relaxed);
                }
                worst = worst.max(e);
            }
            // ellipsoid vs ellipsoid-ish: ellipsoid vs cylinder random poses, compare against self with tiny perturbation? skip exact; just ellipsoid-ellipsoid symmetric check
            let mut asym: f32 = 0.0;
            for i in 0..2000 {
                let t = i as f32 * 0.377;
                let dir = Vec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin()).normalize();
                let pa = Pose::new(
                    base.transform_point(dir * (0.035 + (i % 30) as f32 * 0.001)),
                    Quat::from_rotation_x(t) * Quat::from_rotation_z(2.0 * t),
                );
                let d1 = signed_distance(&ell, &pa, &cyl, &base);
                let d2 = signed_distance(&cyl, &base, &ell, &pa);
                asym = asym.max((d1 - d2).abs());
                if (d1 - d2).abs() > 1e-5 && frac == 0.9 {
                    println!("ASYM d1 {d1} d2 {d2}");
                }
            }
            println!("frac {frac}: worst sphere-box {worst:e}, near-contact {worst_small:e}, ell-cyl asym {asym:e}");
        }
    }
}
