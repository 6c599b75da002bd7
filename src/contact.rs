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
    /// overlapping, 0 for degenerate touching contacts. NaN if the input was not finite.
    pub distance: f32,
    /// Witness point on shape `a`, world frame, metres: the point of `a` closest to `b` when
    /// apart; when overlapping, the point of `a`'s surface where `b` pushed out of it along the
    /// penetration normal would touch.
    pub point_a: Vec3,
    /// Witness point on shape `b`, world frame, metres (counterpart of `point_a`).
    pub point_b: Vec3,
}

impl ContactShape {
    /// World-space support point (farthest point along `dir`, world frame, metres) of the shape
    /// at `pose`. `dir` (world frame) need not be normalised; for a zero or non-finite `dir` some
    /// point of the surface is returned (the support along the shape's local +X).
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
/// ~1e-5 m; the tests measure at most 2.5e-6 m at hand scale), minus the penetration depth when
/// overlapping (from EPA, then polished to the same accuracy), 0.0 for a degenerate touching
/// contact, NaN for non-finite input. The query runs in the frame of `a`, in millimetres, so
/// large world translations cost no accuracy. Never panics. Symmetric in (a, b) to ~1e-6 m.
pub fn signed_distance(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose) -> f32 {
    proximity(a, pose_a, b, pose_b).distance
}

/// Like [`signed_distance`] but also returns the witness points (world frame, metres): on `a`
/// and on `b`. When apart they are the closest points (`|point_b - point_a|` equals the distance
/// to ~1e-5 m); when overlapping they are the contact points on each surface along the
/// penetration normal, `point_b - point_a` being about minus the depth times that normal.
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

/// Gap (metres) of the auxiliary configurations GJK is re-run on while polishing: big enough for
/// parry's GJK to classify it reliably, small enough that its relative 1.1e-3 stopping tolerance
/// amounts to ~1e-6 m.
const POLISH_MARGIN_M: f32 = 1.0e-3;
/// Improvement (metres) below which polishing stops; a separated pair whose certified interval
/// [lower, upper] is narrower than twice this is solved.
const POLISH_TOL_M: f32 = 1.0e-7;
/// Maximum number of polishing passes (each is one GJK run).
const POLISH_ITERS: usize = 4;

/// Signed-distance query on shapes already scaled to parry units; `pos12` is the pose of shape
/// B in shape A's frame (same units), `scale` the parry units per metre. Witnesses in A's frame.
///
/// Parry alone is not accurate enough: its GJK stops at a *relative* tolerance of 1.1e-3
/// (0.03 mm at a 30 mm gap, in any units), calls gaps below ~0.05 mm touching or overlapping,
/// and its EPA stalls early on curved shapes (errors up to ~0.03 mm). So:
///
/// 1. Parry's GJK gives the gap, its witness pair (an upper bound) and an axis; or it reports an
///    intersection and parry's EPA gives the penetration axis.
/// 2. Polishing. For any unit axis `u` (A towards B), `sep(u) = min_B(u.x) - max_A(u.x)` is a
///    lower bound on the signed distance, equal to it at the optimal axis, and costs two support
///    points. Each pass builds an auxiliary configuration whose gap along `u` is exactly
///    `margin`: A inflated by a ball of radius `sep(u) - margin` when far apart (exact, since
///    dist(A + ball(rho), B) = dist(A, B) - rho for convex shapes), or B pushed out along `u` by
///    `margin - sep(u)` when close or overlapping. GJK there is well conditioned; it gives a new
///    upper bound and a better axis `m`, whose `sep(m)` is evaluated on the original shapes.
/// 3. Close or overlapping pairs then refine the axis by a local search on `sep`, because GJK's
///    witness directions are only good to a few 0.01 rad.
/// 4. Far apart (lower bound >= margin): the tightest upper bound. Close but proven apart
///    (lower bound > 0): the middle of [lower, upper]. Otherwise the best lower bound, i.e.
///    minus the smallest overlap found.
fn closest_points_scaled<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B, scale: f32) -> ScaledResult {
    let margin = POLISH_MARGIN_M * scale;
    let tol = POLISH_TOL_M * scale;
    let init_dir = pos12.translation.try_normalize().unwrap_or(Vec3::X);
    let mut simplex = VoronoiSimplex::new();

    // Best upper bound (witness pair: distance, on A, on B), initial axis and witnesses.
    let mut upper: Option<(f32, Vec3, Vec3)> = None;
    let mut axis = init_dir;
    let mut witnesses = None;
    match gjk_witnesses(pos12, ga, gb, init_dir, &mut simplex) {
        Some((pa, pb)) => {
            let d = (pb - pa).length();
            upper = Some((d, pa, pb));
            witnesses = Some((pa, pb));
            if d > 0.0 {
                axis = (pb - pa) / d;
            }
        }
        None => {
            // EPA's normal points out of A, towards B. If EPA gives up (degenerate, touching),
            // polishing starts from the centre-to-centre axis instead.
            if let Some((pa, pb, normal)) = EPA::new().closest_points(pos12, ga, gb, &simplex)
                && let Some(n) = normal.try_normalize()
                && pa.is_finite()
                && pb.is_finite()
            {
                axis = n;
                witnesses = Some((pa, pb));
            }
        }
    }

    // Best lower bound (separation along `axis`) and the witness pair of the run that found it.
    let (mut best_sep, spa, spb) = separation(pos12, ga, gb, axis);
    let (mut best_pa, mut best_pb) = witnesses.unwrap_or((spa, spb));
    let solved = |upper: Option<(f32, Vec3, Vec3)>, lower: f32| upper.is_some_and(|(d, _, _)| d - lower <= 2.0 * tol);
    for _ in 0..POLISH_ITERS {
        if solved(upper, best_sep) {
            break;
        }
        // Far apart, keep the auxiliary gap at 1% of the distance: parry's GJK also calls a gap
        // "touching" below ~1.1e-3 of the support magnitudes, which grow with the inflation.
        let rho = (best_sep - margin.max(0.01 * best_sep)).max(0.0);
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
        if sep >= best_sep - tol {
            // This pass's pair sits on both surfaces near the contact: the better witnesses.
            (best_pa, best_pb) = (pa, pb);
        }
        let improved = sep > best_sep + tol;
        if sep > best_sep {
            (best_sep, axis) = (sep, m);
        }
        if !improved {
            break;
        }
    }

    let far = best_sep >= margin && upper.is_some();
    if !far && !solved(upper, best_sep) {
        best_sep = climb_separation(pos12, ga, gb, axis, best_sep);
    }

    match upper {
        Some((d, pa, pb)) if best_sep > 0.0 && d.is_finite() => ScaledResult {
            // The distance lies in [best_sep, d] (up to rounding).
            distance: if far {
                d.max(best_sep)
            } else {
                0.5 * (d.max(best_sep) + best_sep)
            },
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

/// Initial angular step (radians) of [`climb_separation`].
const CLIMB_START: f32 = 0.05;
/// Finest angular step (radians) of [`climb_separation`]; leaves < 1e-8 m of `sep` unclaimed.
const CLIMB_END: f32 = 1.0e-4;
/// Evaluation budget of [`climb_separation`] (each evaluation is two support points).
const CLIMB_EVALS: usize = 150;

/// Pattern search maximising `sep(u)` over unit axes near `axis` (where it is `value`): six
/// directions per round in the tangent plane, halving the step after a round without progress.
/// Returns the best value found, never less than `value`.
fn climb_separation<A: SupportMap, B: SupportMap>(pos12: &ParryPose, ga: &A, gb: &B, axis: Vec3, value: f32) -> f32 {
    let (mut best, mut u) = (value, axis);
    let mut step = CLIMB_START;
    let mut evals = 0;
    while step > CLIMB_END && evals < CLIMB_EVALS {
        let (t1, t2) = u.any_orthonormal_pair();
        let mut moved = false;
        for k in 0..6 {
            let (s, c) = (k as f32 * std::f32::consts::FRAC_PI_3).sin_cos();
            let Some(cand) = (u + (t1 * c + t2 * s) * step).try_normalize() else {
                continue;
            };
            evals += 1;
            let (v, _, _) = separation(pos12, ga, gb, cand);
            if v > best {
                (best, u, moved) = (v, cand, true);
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    best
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
    use glam::{DQuat, DVec3, EulerRot, Quat};

    /// Distance tolerance used by every accuracy test: 1e-5 m = 0.01 mm.
    const TOL: f32 = 1e-5;

    /// A world pose ~1 m from the origin with a non-trivial rotation, so that any computation
    /// done in world coordinates (instead of A's frame) would show up as error.
    fn world_pose() -> Pose {
        Pose::new(
            Vec3::new(0.62, 0.41, -0.87),
            Quat::from_euler(EulerRot::YXZ, 0.7, -0.4, 1.1),
        )
    }

    /// Places a configuration given in a local "scene" frame into the world by `base`.
    fn place(base: &Pose, local: Pose) -> Pose {
        base.mul(&local)
    }

    /// Exact signed distance from a point to an axis-aligned box centred at the origin.
    fn point_box_distance(p: Vec3, h: Vec3) -> f32 {
        let q = p.abs() - h;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    }

    fn assert_close(got: f32, want: f32, tol: f32, what: &str) {
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got:e}, want {want:e}, err {:e} > {tol:e}",
            (got - want).abs()
        );
    }

    /// Deterministic pseudo-random numbers in [0, 1) (xorshift), no external crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }
        fn unit(&mut self) -> Vec3 {
            loop {
                let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
                if (0.01..=1.0).contains(&v.length_squared()) {
                    return v.normalize();
                }
            }
        }
        fn rotation(&mut self) -> Quat {
            Quat::from_axis_angle(self.unit(), self.range(0.0, std::f32::consts::TAU))
        }
    }

    // ----- f64 reference: signed distance = max over unit axes u of the separation along u ----

    fn support64(shape: &ContactShape, d: DVec3) -> DVec3 {
        let d = d.normalize();
        match *shape {
            ContactShape::Ellipsoid { semi_axes } => {
                let a = semi_axes.as_dvec3();
                a * (a * d) / (a * d).length()
            }
            ContactShape::RoundBox { half_extents, radius } => half_extents.as_dvec3().copysign(d) + d * radius as f64,
            ContactShape::Cylinder { radius, half_height } => {
                let xz = DVec3::new(d.x, 0.0, d.z);
                let rim = if xz.length() > 0.0 {
                    xz / xz.length() * radius as f64
                } else {
                    DVec3::ZERO
                };
                DVec3::new(rim.x, (half_height as f64).copysign(d.y), rim.z)
            }
            ContactShape::Cuboid { half_extents } => half_extents.as_dvec3().copysign(d),
            ContactShape::Sphere { radius } => d * radius as f64,
        }
    }

    fn world_support64(shape: &ContactShape, pose: &Pose, d: DVec3) -> DVec3 {
        let r = DQuat::from_xyzw(
            pose.rotation.x as f64,
            pose.rotation.y as f64,
            pose.rotation.z as f64,
            pose.rotation.w as f64,
        )
        .normalize();
        pose.translation.as_dvec3() + r * support64(shape, r.conjugate() * d)
    }

    fn separation64(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose, u: DVec3) -> f64 {
        (world_support64(b, pb, -u) - world_support64(a, pa, u)).dot(u)
    }

    /// Point of minimum norm of the convex hull of `pts` (at most 5 points), by enumerating the
    /// affine hulls of all subsets; returns it with the subset (bit mask) that supports it.
    fn min_norm_hull(pts: &[DVec3]) -> (DVec3, u32) {
        let mut best = (pts[0], 1u32);
        for mask in 1u32..(1 << pts.len()) {
            let idx: Vec<usize> = (0..pts.len()).filter(|i| mask & (1 << i) != 0).collect();
            let p0 = pts[idx[0]];
            let e: Vec<DVec3> = idx[1..].iter().map(|&i| pts[i] - p0).collect();
            let k = e.len();
            if k > 3 {
                continue;
            }
            // Solve G lambda = -E^T p0 (Gram system), k <= 3.
            let mut g = [[0.0f64; 3]; 3];
            let mut rhs = [0.0f64; 3];
            for i in 0..k {
                for j in 0..k {
                    g[i][j] = e[i].dot(e[j]);
                }
                rhs[i] = -e[i].dot(p0);
            }
            let lambda = match k {
                0 => [0.0; 3],
                _ => {
                    let m = glam::DMat3::from_cols_array_2d(&[
                        [g[0][0], g[1][0], g[2][0]],
                        [g[0][1], g[1][1], g[2][1]],
                        [g[0][2], g[1][2], g[2][2]],
                    ]);
                    let m = match k {
                        1 => glam::DMat3::from_diagonal(DVec3::new(g[0][0], 1.0, 1.0)),
                        2 => glam::DMat3::from_cols(
                            DVec3::new(g[0][0], g[1][0], 0.0),
                            DVec3::new(g[0][1], g[1][1], 0.0),
                            DVec3::Z,
                        ),
                        _ => m,
                    };
                    // Degenerate (affinely dependent) subset: relative Gram determinant.
                    let diag: f64 = (0..k).map(|i| g[i][i]).product();
                    if m.determinant().abs() <= 1e-14 * diag {
                        continue;
                    }
                    let l = m.inverse() * DVec3::from_array(rhs);
                    [l.x, l.y, l.z]
                }
            };
            let l0 = 1.0 - lambda[..k].iter().sum::<f64>();
            if l0 < -1e-12 || lambda[..k].iter().any(|&l| l < -1e-12) {
                continue;
            }
            let mut p = p0;
            for i in 0..k {
                p += e[i] * lambda[i];
            }
            if p.length_squared() < best.0.length_squared() || mask == 1 {
                best = (p, mask);
            }
        }
        best
    }

    /// Reference gap in f64 for separated shapes: a plain GJK on the Minkowski difference with
    /// brute-force sub-simplex projection, certified by upper and lower bounds 1e-9 m apart. None
    /// when the shapes overlap or GJK does not converge (nearly touching).
    fn reference_gap(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose) -> Option<f64> {
        let cso = |u: DVec3| world_support64(a, pa, u) - world_support64(b, pb, -u);
        let mut w = vec![cso(DVec3::X)];
        let mut v = w[0];
        // Upper bound: the norm of a point of the CSO; lower bound: the CSO's extent along -v.
        let (mut upper, mut lower) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..2000 {
            if v.length() < 1e-12 {
                return None;
            }
            let s = cso(-v);
            upper = upper.min(v.length());
            lower = lower.max(v.dot(s) / v.length());
            if upper - lower <= 1e-9 {
                return (lower > 0.0).then_some(upper);
            }
            w.push(s);
            let (p, mask) = min_norm_hull(&w);
            w = (0..w.len()).filter(|i| mask & (1 << i) != 0).map(|i| w[i]).collect();
            v = p;
        }
        None // not converged (origin within rounding of the boundary): no certified answer
    }

    /// Reference signed distance in f64: the exact GJK gap when apart; when overlapping, the
    /// maximum over axes of the separation (minus the minimum overlap), found by global sampling
    /// then multi-start pattern search on the sphere (reliable for shallow overlaps).
    fn reference_distance(a: &ContactShape, pa: &Pose, b: &ContactShape, pb: &Pose) -> f64 {
        if let Some(d) = reference_gap(a, pa, b, pb) {
            return d;
        }
        let f = |u: DVec3| separation64(a, pa, b, pb, u.normalize());
        let n = 4000;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut samples: Vec<(f64, DVec3)> = (0..n)
            .map(|i| {
                let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - y * y).sqrt();
                let u = DVec3::new(r * (golden * i as f64).cos(), y, r * (golden * i as f64).sin());
                (f(u), u)
            })
            .collect();
        samples.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut overall = f64::NEG_INFINITY;
        for &(v0, u0) in samples.iter().take(4) {
            let (mut best, mut best_u) = (v0, u0);
            let mut step = 0.05;
            while step > 1e-11 {
                let (t1, t2) = best_u.any_orthonormal_pair();
                let mut moved = false;
                for k in 0..32 {
                    let ang = k as f64 * std::f64::consts::TAU / 32.0;
                    let u = (best_u + (t1 * ang.cos() + t2 * ang.sin()) * step).normalize();
                    let v = f(u);
                    if v > best {
                        (best, best_u, moved) = (v, u, true);
                    }
                }
                if !moved {
                    step *= 0.5;
                }
            }
            overall = overall.max(best);
        }
        overall
    }

    // ----- accuracy tests --------------------------------------------------------------------

    /// Sphere (r = 8 mm) vs cuboid (40 x 30 x 60 mm), apart, in face, edge and corner regions,
    /// with the box at a rotated world pose ~1 m away and once more rotated in the scene.
    /// Analytic: point-to-box distance minus radius. Tolerance 1e-5 m.
    #[test]
    fn sphere_cuboid_apart_matches_analytic() {
        let r = 0.008;
        let h = Vec3::new(0.02, 0.015, 0.03);
        let sphere = ContactShape::Sphere { radius: r };
        let cuboid = ContactShape::Cuboid { half_extents: h };
        let centres = [
            Vec3::new(0.02 + r + 0.0001, 0.003, -0.01),  // face +x, 0.1 mm gap
            Vec3::new(0.0, -(0.015 + r + 0.0007), 0.02), // face -y, 0.7 mm
            Vec3::new(0.004, 0.002, 0.03 + r + 0.012),   // face +z, 12 mm
            Vec3::new(0.0262, 0.0212, 0.0),              // edge x/y, ~0.8 mm
            Vec3::new(-0.034, 0.0, -0.046),              // edge x/z, ~12 mm
            Vec3::new(0.0255, 0.0205, 0.0355),           // corner, ~1.5 mm
            Vec3::new(-0.035, -0.03, 0.048),             // corner, ~30 mm
            Vec3::new(0.02 + r + 0.03, 0.01, 0.025),     // face +x, 30 mm
        ];
        let box_rotations = [Quat::IDENTITY, Quat::from_euler(EulerRot::XYZ, 0.3, -1.2, 0.5)];
        let base = world_pose();
        let mut worst: f32 = 0.0;
        for rot in box_rotations {
            let box_pose = place(&base, Pose::from_rotation(rot));
            for c in centres {
                let want = point_box_distance(c, h) - r;
                assert!(want > 0.0);
                let sphere_pose = Pose::new(box_pose.transform_point(c), Quat::from_rotation_z(0.9));
                let got = signed_distance(&sphere, &sphere_pose, &cuboid, &box_pose);
                assert_close(got, want, TOL, &format!("sphere at {c} vs box"));
                let back = signed_distance(&cuboid, &box_pose, &sphere, &sphere_pose);
                assert_close(back, want, TOL, &format!("box vs sphere at {c}"));
                worst = worst.max((got - want).abs()).max((back - want).abs());
            }
        }
        println!("sphere-cuboid apart: worst error {worst:e} m");
    }

    /// Sphere overlapping a cuboid face by 0.3 mm: -0.0003 m within 1e-5 m.
    #[test]
    fn sphere_cuboid_face_overlap() {
        let r = 0.01;
        let h = Vec3::new(0.03, 0.02, 0.025);
        let base = world_pose();
        let box_pose = place(&base, Pose::from_rotation(Quat::from_rotation_y(0.4)));
        let c = Vec3::new(0.005, 0.02 + r - 0.0003, -0.004);
        let sphere_pose = Pose::from_translation(box_pose.transform_point(c));
        let p = proximity(
            &ContactShape::Sphere { radius: r },
            &sphere_pose,
            &ContactShape::Cuboid { half_extents: h },
            &box_pose,
        );
        assert_close(p.distance, -0.0003, TOL, "0.3 mm face overlap");
        // Witnesses: the sphere's lowest point and the face point below the centre.
        let wa = box_pose.inverse_transform_point(p.point_a);
        let wb = box_pose.inverse_transform_point(p.point_b);
        assert!((wa - (c - Vec3::Y * r)).length() < 1e-4, "point_a {wa}");
        assert!((wb - Vec3::new(c.x, h.y, c.z)).length() < 1e-4, "point_b {wb}");
        println!(
            "sphere-cuboid 0.3 mm overlap: error {:e} m",
            (p.distance + 0.0003).abs()
        );
    }

    /// Sphere vs cuboid across contact and far: 0.01..30 mm apart and 0..0.5 mm overlapping,
    /// 4000 directions around a rotated box at a world pose. Tolerance 1e-5 m.
    #[test]
    fn sphere_cuboid_sweep_across_contact() {
        let r = 0.008;
        let h = Vec3::new(0.02, 0.015, 0.03);
        let sphere = ContactShape::Sphere { radius: r };
        let cuboid = ContactShape::Cuboid { half_extents: h };
        let base = world_pose();
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut worst_far, mut worst_near): (f32, f32) = (0.0, 0.0);
        for i in 0..4000 {
            let dir = rng.unit();
            let target = if i % 2 == 0 {
                rng.range(0.00001, 0.03)
            } else {
                rng.range(-0.0005, 0.0005)
            };
            // Put the sphere centre along `dir` at the radius giving signed distance `target`.
            let (mut lo, mut hi) = (0.0f32, 0.2f32);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if point_box_distance(dir * m, h) - r < target {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let c = dir * (0.5 * (lo + hi));
            let want = point_box_distance(c, h) - r;
            let got = signed_distance(
                &sphere,
                &Pose::from_translation(base.transform_point(c)),
                &cuboid,
                &base,
            );
            assert_close(got, want, TOL, &format!("sphere at {c}"));
            let e = (got - want).abs();
            if want.abs() < 0.001 {
                worst_near = worst_near.max(e);
            } else {
                worst_far = worst_far.max(e);
            }
        }
        println!("sphere-cuboid sweep: worst error {worst_far:e} m (1-30 mm), {worst_near:e} m (|d| < 1 mm)");
    }

    /// Rotated ellipsoid above the table: analytic lowest point
    /// centre.y - sqrt(sum_i (R^T e_y)_i^2 a_i^2). Tolerance 1e-5 m (error is ~1e-7).
    #[test]
    fn ellipsoid_height_above_table() {
        let a = Vec3::new(0.021, 0.008, 0.012);
        let shape = ContactShape::Ellipsoid { semi_axes: a };
        let mut worst: f32 = 0.0;
        for (i, rot) in [
            Quat::IDENTITY,
            Quat::from_euler(EulerRot::XYZ, 0.4, 1.1, -0.3),
            Quat::from_euler(EulerRot::ZXY, 2.0, -0.7, 0.9),
        ]
        .into_iter()
        .enumerate()
        {
            let pose = Pose::new(Vec3::new(0.45, 0.03 + 0.01 * i as f32, -0.62), rot);
            let ly = rot.conjugate() * Vec3::Y;
            let want = pose.translation.y - (ly * a).length();
            let got = height_above_table(&shape, &pose);
            assert_close(got, want, TOL, "ellipsoid height");
            worst = worst.max((got - want).abs());
            // Below the table: negative.
            let sunk = Pose::new(Vec3::new(0.45, 0.001, -0.62), rot);
            assert!(height_above_table(&shape, &sunk) < 0.0);
        }
        println!("ellipsoid height above table: worst error {worst:e} m");
    }

    /// Rotated ellipsoid over a big thin cuboid standing in for a plane (top face y = 0.01 in
    /// world), via signed_distance: the analytic height of the lowest point above the top face,
    /// from 0.2 mm to 25 mm and 0.4 mm overlapping. Tolerance 1e-5 m.
    #[test]
    fn ellipsoid_vs_thin_cuboid_plane() {
        let a = Vec3::new(0.02, 0.009, 0.013);
        let ell = ContactShape::Ellipsoid { semi_axes: a };
        let slab_h = Vec3::new(0.25, 0.002, 0.25);
        let slab = ContactShape::Cuboid { half_extents: slab_h };
        let slab_pose = Pose::from_translation(Vec3::new(0.5, 0.008, -0.4));
        let top = slab_pose.translation.y + slab_h.y;
        let rot = Quat::from_euler(EulerRot::YXZ, 0.8, 0.5, -1.3);
        let reach = (rot.conjugate() * Vec3::Y * a).length();
        let mut worst: f32 = 0.0;
        for gap in [0.0002, 0.001, 0.005, 0.025, -0.0004] {
            let pose = Pose::new(Vec3::new(0.53, top + reach + gap, -0.37), rot);
            let got = signed_distance(&ell, &pose, &slab, &slab_pose);
            assert_close(got, gap, TOL, &format!("ellipsoid over slab, gap {gap}"));
            let back = signed_distance(&slab, &slab_pose, &ell, &pose);
            assert_close(back, gap, TOL, &format!("slab under ellipsoid, gap {gap}"));
            worst = worst.max((got - gap).abs()).max((back - gap).abs());
        }
        println!("ellipsoid vs thin cuboid: worst error {worst:e} m");
    }

    /// Axis-aligned ellipsoid beside a vertical cylinder (r = 30 mm): the ellipsoid's +x tip and
    /// the cylinder side have antiparallel normals, so the gap is -R - (cx + a) exactly. Whole
    /// scene placed at a rotated world pose. Tolerance 1e-5 m.
    #[test]
    fn ellipsoid_vs_cylinder_side_on() {
        let semi = Vec3::new(0.018, 0.008, 0.01);
        let ell = ContactShape::Ellipsoid { semi_axes: semi };
        let (cr, hh) = (0.03, 0.06);
        let cyl = ContactShape::Cylinder {
            radius: cr,
            half_height: hh,
        };
        let base = world_pose();
        let cyl_pose = place(&base, Pose::IDENTITY);
        let mut worst: f32 = 0.0;
        for gap in [0.0001, 0.0008, 0.003, 0.012, 0.03] {
            let local = Pose::from_translation(Vec3::new(-(cr + gap + semi.x), 0.015, 0.0));
            let ell_pose = place(&base, local);
            let got = signed_distance(&ell, &ell_pose, &cyl, &cyl_pose);
            assert_close(got, gap, TOL, &format!("ellipsoid beside cylinder, gap {gap}"));
            let p = proximity(&cyl, &cyl_pose, &ell, &ell_pose);
            assert_close(p.distance, gap, TOL, "cylinder vs ellipsoid");
            assert!((p.point_b - p.point_a).length() - gap < TOL);
            let tip = base.transform_point(Vec3::new(-cr - gap, 0.015, 0.0));
            assert!(
                (p.point_b - tip).length() < 1e-3,
                "witness on ellipsoid {} vs tip {tip}",
                p.point_b
            );
            worst = worst.max((got - gap).abs()).max((p.distance - gap).abs());
        }
        println!("ellipsoid vs cylinder side-on: worst error {worst:e} m");
    }

    /// Spheres, and ellipsoids whose semi-axes are all equal (spheres in disguise):
    /// |c1 - c2| - r1 - r2 apart and overlapping. Tolerance 1e-5 m.
    #[test]
    fn sphere_sphere_and_round_ellipsoids() {
        let base = world_pose();
        let mut worst: f32 = 0.0;
        for (r1, r2, d) in [
            (0.01, 0.006, 0.0003),
            (0.005, 0.02, 0.02),
            (0.012, 0.012, -0.0015),
            (0.008, 0.009, 0.0),
        ] {
            let offset = Vec3::new(0.3, -0.5, 0.81).normalize() * (r1 + r2 + d);
            let p1 = place(&base, Pose::from_rotation(Quat::from_rotation_x(0.3)));
            let p2 = place(&base, Pose::new(offset, Quat::from_rotation_z(1.7)));
            let spheres = signed_distance(
                &ContactShape::Sphere { radius: r1 },
                &p1,
                &ContactShape::Sphere { radius: r2 },
                &p2,
            );
            let e1 = ContactShape::Ellipsoid {
                semi_axes: Vec3::splat(r1),
            };
            let e2 = ContactShape::Ellipsoid {
                semi_axes: Vec3::splat(r2),
            };
            let ellipsoids = proximity(&e1, &p1, &e2, &p2);
            assert_close(spheres, d, TOL, "spheres");
            assert_close(ellipsoids.distance, d, TOL, "round ellipsoids");
            // Witnesses lie on the segment between the centres.
            let dir = (p2.translation - p1.translation).normalize();
            assert!((ellipsoids.point_a - (p1.translation + dir * r1)).length() < 1e-4);
            assert!((ellipsoids.point_b - (p2.translation - dir * r2)).length() < 1e-4);
            worst = worst.max((spheres - d).abs()).max((ellipsoids.distance - d).abs());
        }
        println!("sphere-sphere / round ellipsoids: worst error {worst:e} m");
    }

    /// Round box (the palm: 40 x 8 x 45 mm core + 5 mm rounding) face to face with a cuboid,
    /// rotated together at a world pose: gap = offset - total half extents. Tolerance 1e-5 m.
    #[test]
    fn round_box_vs_cuboid_face_to_face() {
        let (h, rr) = (Vec3::new(0.02, 0.004, 0.0225), 0.005);
        let palm = ContactShape::RoundBox {
            half_extents: h,
            radius: rr,
        };
        let hc = Vec3::new(0.03, 0.05, 0.03);
        let cuboid = ContactShape::Cuboid { half_extents: hc };
        let base = world_pose();
        let mut worst: f32 = 0.0;
        for gap in [0.0001, 0.0005, 0.002, 0.01, 0.028, -0.0006] {
            let palm_pose = place(&base, Pose::new(Vec3::new(0.003, 0.0, -0.002), Quat::IDENTITY));
            let box_pose = place(
                &base,
                Pose::from_translation(Vec3::new(0.0, h.y + rr + gap + hc.y, 0.0)),
            );
            let got = signed_distance(&palm, &palm_pose, &cuboid, &box_pose);
            assert_close(got, gap, TOL, &format!("palm vs box, gap {gap}"));
            let back = signed_distance(&cuboid, &box_pose, &palm, &palm_pose);
            assert_close(back, gap, TOL, &format!("box vs palm, gap {gap}"));
            worst = worst.max((got - gap).abs()).max((back - gap).abs());
        }
        println!("round box vs cuboid face to face: worst error {worst:e} m");
    }

    /// Random hand-scale shape (5-50 mm) of kind `k % 5`.
    fn random_shape(rng: &mut Rng, k: usize) -> ContactShape {
        match k % 5 {
            0 => ContactShape::Ellipsoid {
                semi_axes: Vec3::new(
                    rng.range(0.005, 0.025),
                    rng.range(0.004, 0.012),
                    rng.range(0.004, 0.015),
                ),
            },
            1 => ContactShape::RoundBox {
                half_extents: Vec3::new(rng.range(0.01, 0.025), rng.range(0.002, 0.006), rng.range(0.01, 0.025)),
                radius: rng.range(0.002, 0.006),
            },
            2 => ContactShape::Cylinder {
                radius: rng.range(0.01, 0.04),
                half_height: rng.range(0.02, 0.06),
            },
            3 => ContactShape::Cuboid {
                half_extents: Vec3::new(rng.range(0.01, 0.05), rng.range(0.005, 0.05), rng.range(0.01, 0.05)),
            },
            _ => ContactShape::Sphere {
                radius: rng.range(0.005, 0.02),
            },
        }
    }

    /// Exact signed distance (f64) from a local point to a shape other than an ellipsoid.
    fn point_sdf64(shape: &ContactShape, p: DVec3) -> Option<f64> {
        let box_sdf = |p: DVec3, h: DVec3| {
            let q = p.abs() - h;
            q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
        };
        match *shape {
            ContactShape::Ellipsoid { .. } => None,
            ContactShape::RoundBox { half_extents, radius } => {
                Some(box_sdf(p, half_extents.as_dvec3()) - radius as f64)
            }
            ContactShape::Cylinder { radius, half_height } => {
                let q = glam::DVec2::new(
                    DVec3::new(p.x, 0.0, p.z).length() - radius as f64,
                    p.y.abs() - half_height as f64,
                );
                Some(q.max(glam::DVec2::ZERO).length() + q.max_element().min(0.0))
            }
            ContactShape::Cuboid { half_extents } => Some(box_sdf(p, half_extents.as_dvec3())),
            ContactShape::Sphere { radius } => Some(p.length() - radius as f64),
        }
    }

    /// Random pose about 0.1-1 m from the world origin.
    fn random_world_pose(rng: &mut Rng) -> Pose {
        Pose::new(
            Vec3::new(rng.range(0.1, 1.0), rng.range(0.1, 1.0), rng.range(-1.0, -0.1)),
            rng.rotation(),
        )
    }

    /// Slides `b` from `a`'s centre along a random direction until our signed distance is about
    /// `target`; returns b's pose (the accuracy check is then against an f64 reference).
    fn pose_at_distance(rng: &mut Rng, a: &ContactShape, pa: &Pose, b: &ContactShape, target: f32) -> Pose {
        let rb = rng.rotation();
        let dir = rng.unit();
        let at = |t: f32| Pose::new(pa.translation + dir * t, rb);
        let (mut lo, mut hi) = (0.0f32, 0.3f32);
        for _ in 0..30 {
            let m = 0.5 * (lo + hi);
            if signed_distance(a, pa, b, &at(m)) < target {
                lo = m;
            } else {
                hi = m;
            }
        }
        at(0.5 * (lo + hi))
    }

    /// Random hand-scale pairs of every kind (ellipsoid, round box, cylinder, cuboid, sphere;
    /// 5-50 mm) at rotated world poses 0.1-1 m out, 0.1-30 mm apart, against an independent
    /// f64 GJK (brute-force simplex projection, certified to 1e-9 m), both argument
    /// orders. Tolerance 1e-5 m.
    #[test]
    fn random_pairs_apart_match_f64_gjk() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut worst: f32 = 0.0;
        for i in 0..250 {
            let a = random_shape(&mut rng, i / 5);
            let b = random_shape(&mut rng, i);
            let pa = random_world_pose(&mut rng);
            let target = rng.range(0.0001, 0.03);
            let pb = pose_at_distance(&mut rng, &a, &pa, &b, target);
            let Some(want) = reference_gap(&a, &pa, &b, &pb) else {
                panic!("no ref {i} {a:?} {b:?} ours {}", signed_distance(&a, &pa, &b, &pb))
            };
            let want = want as f32;
            let got = signed_distance(&a, &pa, &b, &pb);
            assert_close(got, want, TOL, &format!("pair {i}: {a:?} vs {b:?}"));
            let back = proximity(&b, &pb, &a, &pa);
            assert_close(back.distance, want, TOL, &format!("pair {i} reversed"));
            assert_close((back.point_b - back.point_a).length(), want, TOL, "witness distance");
            worst = worst.max((got - want).abs()).max((back.distance - want).abs());
        }
        println!("random pairs apart vs f64 GJK: worst error {worst:e} m");
    }

    /// Centres 5 cm to 2 m apart (beyond hand scale): against the f64 GJK within 1e-5 of the
    /// distance (at least 1e-6 m).
    #[test]
    fn far_pairs_relative_accuracy() {
        let mut rng = Rng(0x005e_ed0f_fa12);
        let mut worst: f32 = 0.0;
        for i in 0..100 {
            let a = random_shape(&mut rng, i / 5);
            let b = random_shape(&mut rng, i);
            let pa = random_world_pose(&mut rng);
            let pb = Pose::new(pa.translation + rng.unit() * rng.range(0.05, 2.0), rng.rotation());
            let want = reference_gap(&a, &pa, &b, &pb).expect("apart") as f32;
            let got = signed_distance(&a, &pa, &b, &pb);
            assert_close(got, want, (1e-5 * want).max(1e-6), &format!("far pair {i}"));
            worst = worst.max((got - want).abs() / want);
        }
        println!("far pairs: worst relative error {worst:e}");
    }

    /// Random overlapping pairs (up to 1 mm deep, and touching), both argument orders:
    /// a sphere against every kind, with the exact answer sdf(centre) - r, and ellipsoid against
    /// ellipsoid, with an f64 maximisation of the separation over axes (smooth for ellipsoids).
    /// Tolerance 1e-5 m.
    #[test]
    fn random_overlaps_match_reference() {
        let mut rng = Rng(0x0bad_cafe_1234_5678);
        let (mut worst_sphere, mut worst_ell): (f32, f32) = (0.0, 0.0);
        for i in 0..200 {
            let sphere_case = i % 2 == 0;
            let a = if sphere_case {
                random_shape(&mut rng, i / 2)
            } else {
                random_shape(&mut rng, 0)
            };
            let b = if sphere_case {
                random_shape(&mut rng, 4)
            } else {
                random_shape(&mut rng, 0)
            };
            let a = if sphere_case && matches!(a, ContactShape::Ellipsoid { .. }) {
                random_shape(&mut rng, 2)
            } else {
                a
            };
            let pa = random_world_pose(&mut rng);
            let target = if i % 10 == 1 { 0.0 } else { rng.range(-0.001, 0.0) };
            let pb = pose_at_distance(&mut rng, &a, &pa, &b, target);
            let want = if sphere_case {
                let ContactShape::Sphere { radius } = b else {
                    unreachable!()
                };
                let local = pa.inverse_transform_point(pb.translation).as_dvec3();
                (point_sdf64(&a, local).unwrap() - radius as f64) as f32
            } else {
                reference_distance(&a, &pa, &b, &pb) as f32
            };
            let got = signed_distance(&a, &pa, &b, &pb);
            assert_close(got, want, TOL, &format!("overlap {i}: {a:?} vs {b:?}"));
            let back = signed_distance(&b, &pb, &a, &pa);
            assert_close(back, want, TOL, &format!("overlap {i} reversed"));
            let e = (got - want).abs().max((back - want).abs());
            if sphere_case {
                worst_sphere = worst_sphere.max(e);
            } else {
                worst_ell = worst_ell.max(e);
            }
        }
        println!("random overlaps: worst error {worst_sphere:e} m (sphere vs any), {worst_ell:e} m (ellipsoid pairs)");
    }

    /// Why the module scales to millimetres (documentation test). The same cylinder-vs-ellipsoid
    /// and cylinder-vs-cuboid queries (GJK pairs in parry) are run three ways against the f64
    /// reference: parry's own `query::distance` in metres at the world poses, parry's GJK in
    /// millimetres in A's frame without polishing, and `signed_distance`. Prints the three worst
    /// errors; checks ours meets 1e-5 m and is the most accurate.
    #[test]
    fn millimetre_scaling_beats_naive_metres() {
        use parry3d::shape::{Cuboid, Cylinder};
        let to_parry = |p: &Pose| ParryPose::from_parts(p.translation, p.rotation);
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let (mut naive_worst, mut mm_worst, mut ours_worst): (f32, f32, f32) = (0.0, 0.0, 0.0);
        for i in 0..200 {
            let (cr, hh) = (rng.range(0.01, 0.04), rng.range(0.02, 0.06));
            let cyl = ContactShape::Cylinder {
                radius: cr,
                half_height: hh,
            };
            let h = Vec3::new(rng.range(0.005, 0.03), rng.range(0.005, 0.03), rng.range(0.005, 0.03));
            let other = if i % 2 == 0 {
                ContactShape::Ellipsoid { semi_axes: h }
            } else {
                ContactShape::Cuboid { half_extents: h }
            };
            let pa = random_world_pose(&mut rng);
            let target = rng.range(0.0001, 0.01);
            let pb = pose_at_distance(&mut rng, &cyl, &pa, &other, target);
            let Some(want) = reference_gap(&cyl, &pa, &other, &pb) else {
                continue;
            };
            let want = want as f32;
            let naive = if i % 2 == 0 {
                // Parry has no ellipsoid; run its GJK on our support map, in metres, world poses.
                let pos12 = to_parry(&pa).inv_mul(&to_parry(&pb));
                parry3d::query::details::distance_support_map_support_map(
                    &pos12,
                    &Cylinder::new(hh, cr),
                    &MmEllipsoid { semi_axes: h },
                )
            } else {
                parry3d::query::distance(&to_parry(&pa), &Cylinder::new(hh, cr), &to_parry(&pb), &Cuboid::new(h))
                    .map_or(f32::NAN, |d| d.distance)
            };
            let rel = pa.inverse().mul(&pb);
            let pos12_mm = ParryPose::from_parts(rel.translation * MM_PER_M, rel.rotation);
            let mm = parry3d::query::details::distance_support_map_support_map(
                &pos12_mm,
                &ScaledShape::new(&cyl, MM_PER_M),
                &ScaledShape::new(&other, MM_PER_M),
            ) / MM_PER_M;
            let ours = signed_distance(&cyl, &pa, &other, &pb);
            naive_worst = naive_worst.max((naive - want).abs());
            mm_worst = mm_worst.max((mm - want).abs());
            ours_worst = ours_worst.max((ours - want).abs());
        }
        println!(
            "0.1-10 mm gaps, worst error: parry in metres {naive_worst:e} m, parry GJK in mm {mm_worst:e} m, ours {ours_worst:e} m"
        );
        assert!(ours_worst <= TOL);
        assert!(ours_worst < naive_worst && ours_worst < mm_worst);
    }

    // ----- robustness and API ----------------------------------------------------------------

    #[test]
    fn support_point_is_world_frame_and_total() {
        let pose = world_pose();
        let cyl = ContactShape::Cylinder {
            radius: 0.02,
            half_height: 0.05,
        };
        let up = pose.rotation * Vec3::Y;
        let p = cyl.support_point(&pose, up * 3.0);
        assert!((pose.inverse_transform_point(p).y - 0.05).abs() < 1e-6);
        let ell = ContactShape::Ellipsoid {
            semi_axes: Vec3::new(0.01, 0.02, 0.03),
        };
        for shape in [
            ell,
            cyl,
            ContactShape::Sphere { radius: 0.01 },
            ContactShape::RoundBox {
                half_extents: Vec3::splat(0.01),
                radius: 0.002,
            },
        ] {
            for dir in [Vec3::ZERO, Vec3::NAN, Vec3::splat(1e-30), Vec3::splat(1e30)] {
                assert!(shape.support_point(&pose, dir).is_finite(), "{shape:?} {dir}");
            }
        }
        // Ellipsoid support formula against a direct evaluation.
        let d = Vec3::new(0.3, -0.5, 0.8);
        let a = Vec3::new(0.01, 0.02, 0.03);
        let want = a * a * d / (a * d).length();
        let got = ell.support_point(&Pose::IDENTITY, d);
        assert!((got - want).length() < 1e-7);
    }

    #[test]
    fn degenerate_and_extreme_inputs_never_panic() {
        let shapes = [
            ContactShape::Ellipsoid { semi_axes: Vec3::ZERO },
            ContactShape::Ellipsoid {
                semi_axes: Vec3::new(0.01, 0.0, 0.02),
            },
            ContactShape::RoundBox {
                half_extents: Vec3::ZERO,
                radius: 0.0,
            },
            ContactShape::Cylinder {
                radius: 0.0,
                half_height: 0.01,
            },
            ContactShape::Cuboid {
                half_extents: Vec3::new(0.01, 0.0, 0.0),
            },
            ContactShape::Sphere { radius: 0.0 },
            ContactShape::Sphere { radius: -0.01 },
            ContactShape::Cuboid {
                half_extents: Vec3::splat(1e30),
            },
            ContactShape::Ellipsoid {
                semi_axes: Vec3::splat(1e-30),
            },
        ];
        let poses = [
            Pose::IDENTITY,
            world_pose(),
            Pose::from_translation(Vec3::new(0.0, 0.005, 0.0)),
            Pose::from_translation(Vec3::splat(1e30)),
            Pose::new(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
            Pose::new(Vec3::ZERO, Quat::from_xyzw(3.0, 0.0, 0.0, 1.0)),
        ];
        for a in &shapes {
            for b in &shapes {
                for pa in &poses {
                    for pb in &poses {
                        let p = proximity(a, pa, b, pb);
                        let _ = height_above_table(a, pa);
                        if p.distance.is_finite() {
                            assert!(p.point_a.is_finite() && p.point_b.is_finite());
                        }
                    }
                }
            }
        }
        // Identical shapes at the same pose: deep overlap, finite.
        let s = ContactShape::Ellipsoid {
            semi_axes: Vec3::new(0.02, 0.01, 0.015),
        };
        let d = signed_distance(&s, &world_pose(), &s, &world_pose());
        assert!(d < -0.015 && d > -0.045, "{d}");
        // Non-finite input gives NaN rather than a panic.
        assert!(
            signed_distance(
                &ContactShape::Sphere { radius: f32::NAN },
                &Pose::IDENTITY,
                &s,
                &Pose::IDENTITY
            )
            .is_nan()
        );
        let bad = Pose::from_translation(Vec3::new(f32::INFINITY, 0.0, 0.0));
        assert!(signed_distance(&s, &bad, &s, &Pose::IDENTITY).is_nan());
    }

    #[test]
    fn contact_shape_serde_round_trip() {
        let s = ContactShape::RoundBox {
            half_extents: Vec3::new(0.02, 0.004, 0.0225),
            radius: 0.005,
        };
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<ContactShape>(&json).unwrap(), s);
    }
}
