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
    let local = closest_points_scaled(&pos12, &ga, &gb, scale);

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

/// Margin (metres) by which the polishing passes keep the shapes apart: GJK is run on a
/// configuration whose gap is about this size, where its relative 1.1e-3 stopping tolerance
/// amounts to ~1e-6 m.
const POLISH_MARGIN_M: f32 = 1.0e-3;
/// Improvement (metres) below which polishing stops.
const POLISH_TOL_M: f32 = 1.0e-8;
/// Maximum number of polishing passes (each is one GJK run).
const POLISH_ITERS: usize = 4;

/// Signed-distance query on shapes already scaled to parry units; `pos12` is the pose of shape
/// B in shape A's frame (same units), `scale` the parry units per metre.
///
/// 1. Parry's GJK gives the gap and an axis, or reports an intersection, in which case parry's
///    EPA gives the penetration axis.
/// 2. That result is polished. For any unit axis `u` (A towards B),
///    `sep(u) = min_B(u.x) - max_A(u.x)` is a lower bound on the signed distance, with
///    equality at the optimal axis, and needs only two support points. Each polishing pass
///    builds a configuration whose gap along `u` is exactly `POLISH_MARGIN`: A inflated by a ball
///    of radius `rho = sep(u) - margin` when far apart (dist(A + ball(rho), B) = dist(A, B) - rho
///    exactly), or B pushed out along `u` by `margin - sep(u)` when close or overlapping. GJK on
///    that well-conditioned configuration gives a better axis `m`; `sep(m)` is evaluated on the
///    original shapes. This is needed because parry's GJK stops at a *relative* tolerance of
///    1.1e-3 (0.03 mm at 30 mm, whatever the units), misclassifies gaps below ~0.05 mm as
///    touching or overlapping, and its EPA (absolute tolerance ~1e-5 here) stalls early on curved
///    shapes.
/// 3. When some axis proves separation the result is the tightest GJK witness pair (an upper
///    bound, consistent with the lower bound to ~1e-6 m); otherwise it is `-min overlap`.
fn closest_points_scaled<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B, scale: f32) -> ScaledResult {
    let margin = POLISH_MARGIN_M * scale;
    let tol = POLISH_TOL_M * scale;
    let init_dir = pos12.translation.try_normalize().unwrap_or(Vec3::X);
    let mut simplex = VoronoiSimplex::new();

    // Best upper bound (witness pair: distance, on A, on B) and initial axis.
    let mut upper: Option<(f32, Vec3, Vec3)> = None;
    let mut axis = init_dir;
    match gjk_witnesses(pos12, ga, gb, init_dir, &mut simplex) {
        Some((pa, pb)) => {
            let d = (pb - pa).length();
            upper = Some((d, pa, pb));
            if d > 0.0 {
                axis = (pb - pa) / d;
            }
        }
        None => {
            if let Some((_, _, normal)) = EPA::new().closest_points(pos12, ga, gb, &simplex) {
                // EPA's normal points out of A, towards B. If EPA gave up (degenerate,
                // touching), the polishing starts from the centre-to-centre axis instead.
                if let Some(n) = normal.try_normalize() {
                    axis = n;
                }
            }
        }
    }

    // Best lower bound (sep along `axis`) with the witness pair of the run that found it.
    let (mut best_sep, spa, spb) = separation(pos12, ga, gb, axis);
    let (mut best_pa, mut best_pb) = match upper {
        Some((_, pa, pb)) => (pa, pb),
        None => (spa, spb),
    };
    for _ in 0..POLISH_ITERS {
        if let Some((d, _, _)) = upper
            && d - best_sep <= tol
        {
            break;
        }
        let rho = (best_sep - margin).max(0.0);
        let push = (margin - best_sep).max(0.0);
        let shifted = ParryPose::from_parts(pos12.translation + axis * push, pos12.rotation);
        let inflated = Inflated { inner: ga, margin: rho };
        let Some((pa, pb)) = gjk_witnesses(&shifted, &inflated, gb, axis, &mut simplex) else {
            break;
        };
        let gap = (pb - pa).length();
        if !(gap > 0.0 && gap.is_finite()) {
            break;
        }
        let m = (pb - pa) / gap;
        // Back to the original configuration: B moves back by `push`, and the inflated witness
        // lies within `rho` of A, so `|pb - pa| + rho` still bounds the distance from above.
        let pb = pb - axis * push;
        let up = (pb - pa).length() + rho;
        let pa = pa - m * rho;
        if upper.is_none_or(|(d, _, _)| up < d) {
            upper = Some((up, pa, pb));
        }
        let (sep, _, _) = separation(pos12, ga, gb, m);
        let improved = sep > best_sep + tol;
        if sep > best_sep {
            (best_sep, best_pa, best_pb, axis) = (sep, pa, pb, m);
        }
        if !improved {
            break;
        }
    }

    match upper {
        Some((d, pa, pb)) if best_sep > 0.0 && d.is_finite() => ScaledResult {
            distance: d.max(best_sep),
            point_a: pa,
            point_b: pb,
        },
        _ => ScaledResult {
            distance: best_sep.min(0.0),
            point_a: best_pa,
            point_b: best_pb,
        },
    }
}

/// Separation of the shapes along the unit axis `u` (A's frame, pointing from A towards B):
/// `min over B of u.x - max over A of u.x`, with the two support points (on A, on B). It is a
/// lower bound on the signed distance for every `u`, and equals it at the optimal axis.
fn separation<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B, u: Vec3) -> (f32, Vec3, Vec3) {
    let pa = ga.local_support_point(u);
    let pb = gb.support_point(pos12, -u);
    ((pb - pa).dot(u), pa, pb)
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
    // Parry stores barycentric coordinates only for simplices of dimension < 3.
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

/// Witness points on A and B from the barycentric coordinates of the simplex's last projection
/// of the origin (frame of A, scaled units). Only for simplices of dimension < 3.
fn simplex_witnesses(simplex: &VoronoiSimplex) -> (Vec3, Vec3) {
    let mut pa = Vec3::ZERO;
    let mut pb = Vec3::ZERO;
    for i in 0..simplex.dimension().min(2) + 1 {
        let coord = simplex.proj_coord(i);
        let point = simplex.point(i);
        pa += point.orig1 * coord;
        pb += point.orig2 * coord;
    }
    (pa, pb)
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
        for frac in [0u32] {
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
                if e > 2.5e-6 && frac == 0 {
                    println!("BIG exact {exact} got {got} c {c}");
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
                if (d1 - d2).abs() > 1e-5 && frac == 0 {
                    println!("ASYM d1 {d1} d2 {d2}");
                }
            }
            println!("frac {frac}: worst sphere-box {worst:e}, near-contact {worst_small:e}, ell-cyl asym {asym:e}");
        }
    }
}
