//! Signed distances between hand segments and grasped objects, and shape heights above the table.
//! The public API is in metres; every parry (GJK/EPA) query runs in millimetres, in shape A's frame.

use glam::Vec3;
use parry3d::math::Pose as ParryPose;
use parry3d::query::epa::EPA;
use parry3d::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d::shape::SupportMap;
use serde::{Deserialize, Serialize};

use crate::geometry::pose::Pose;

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

    /// Radius of a sphere about the shape's centre that holds all of it, metres.
    pub fn bounding_radius(&self) -> f32 {
        match *self {
            ContactShape::Ellipsoid { semi_axes } => semi_axes.abs().max_element(),
            ContactShape::RoundBox { half_extents, radius } => half_extents.length() + radius.abs(),
            ContactShape::Cylinder { radius, half_height } => radius.hypot(half_height),
            ContactShape::Cuboid { half_extents } => half_extents.length(),
            ContactShape::Sphere { radius } => radius.abs(),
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
    let Some(pair) = ScaledPair::new(a, pose_a, b, pose_b) else {
        return Proximity {
            distance: f32::NAN,
            point_a: Vec3::NAN,
            point_b: Vec3::NAN,
        };
    };
    let local = pair.closest_points(POLISH_TOL_M);
    Proximity {
        distance: local.distance / pair.scale,
        point_a: pose_a.transform_point(local.point_a / pair.scale),
        point_b: pose_a.transform_point(local.point_b / pair.scale),
    }
}

/// A separating axis of a pair remembered from one query to the next (world
/// frame, from the first shape towards the second; zero when there is none). A
/// pair that moves little between queries (a closing digit, a hand on its
/// way) is usually proven apart by its old axis alone, for two support points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeparatingAxis(pub Vec3);

/// Whether the shapes are more than `gap` metres apart, i.e. whether
/// [`signed_distance`] exceeds `gap`, decided with as little work as it takes:
/// the separation along `axis` (updated when a new axis proves the pair
/// apart) and along the centre line, then one GJK run that stops as soon as a
/// separating axis proves the gap wider or a pair of surface points proves it
/// narrower. A pair GJK cannot classify (within its tolerance of `gap`, or
/// overlapping when `gap` is below [`GJK_TOUCHING_M`]) is decided by
/// [`approximate_distance`], so the answer is exact outside a band of twice
/// [`APPROXIMATE_TOL_M`] about `gap`. False for non-finite input.
pub(crate) fn farther_than(
    a: &ContactShape,
    pose_a: &Pose,
    b: &ContactShape,
    pose_b: &Pose,
    gap: f32,
    axis: &mut SeparatingAxis,
) -> bool {
    match decide_farther(a, pose_a, b, pose_b, gap, axis) {
        Some(farther) => farther,
        None => approximate_distance(a, pose_a, b, pose_b) > gap,
    }
}

/// How deep the shapes overlap, metres (0 when apart): minus [`signed_distance`]
/// when they overlap; a pair apart costs the proof of a separating axis
/// (`axis` first, as in [`farther_than`]).
pub(crate) fn penetration_depth(
    a: &ContactShape,
    pose_a: &Pose,
    b: &ContactShape,
    pose_b: &Pose,
    axis: &mut SeparatingAxis,
) -> f32 {
    match decide_farther(a, pose_a, b, pose_b, 0.0, axis) {
        Some(true) => 0.0,
        _ => (-signed_distance(a, pose_a, b, pose_b)).max(0.0),
    }
}

/// Below this gap (metres) parry's GJK may call separated shapes intersecting
/// (it reports gaps under about 0.05 mm as touching).
pub(crate) const GJK_TOUCHING_M: f32 = 1.0e-4;

/// The certified part of [`farther_than`]: `Some(answer)` when a separating
/// axis or one GJK run proves it, `None` when it takes a distance query.
fn decide_farther(
    a: &ContactShape,
    pose_a: &Pose,
    b: &ContactShape,
    pose_b: &Pose,
    gap: f32,
    axis: &mut SeparatingAxis,
) -> Option<bool> {
    let pair = ScaledPair::new(a, pose_a, b, pose_b)?;
    let (pos12, ga, gb) = (&pair.pos12, &pair.a, &pair.b);
    let t = gap * pair.scale;
    // Any axis's separation is a lower bound on the distance: the remembered
    // axis, then the centre line.
    let to_a = pose_a.rotation.conjugate();
    let remembered = (to_a * axis.0).try_normalize();
    let init_dir = pos12.translation.try_normalize().unwrap_or(Vec3::X);
    for u in remembered.into_iter().chain([init_dir]) {
        if separation(pos12, ga, gb, u).0 > t {
            axis.0 = pose_a.rotation * u;
            return Some(true);
        }
    }
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(pos12, ga, gb, init_dir));
    match gjk::closest_points(pos12, ga, gb, t.max(0.0), false, &mut simplex) {
        // GJK's lower bound along `dir` is that axis's separation; it is
        // re-checked because GJK also returns this after its iteration cap.
        GJKResult::NoIntersection(dir) => {
            let proven = separation(pos12, ga, gb, dir).0 > t;
            if proven {
                axis.0 = pose_a.rotation * dir;
            }
            proven.then_some(true)
        }
        GJKResult::Intersection => (gap >= GJK_TOUCHING_M).then_some(false),
        // Either converged near `gap` or proven within it: the simplex's pair
        // of points (one in each shape) bounds the distance from above.
        GJKResult::Proximity(_) | GJKResult::ClosestPoints(..) => {
            let (pa, pb) = (simplex.dimension() < 3).then(|| simplex_witnesses(&simplex))?;
            ((pb - pa).length() <= t).then_some(false)
        }
    }
}

/// The signed distance to within twice [`APPROXIMATE_TOL_M`] (see
/// [`distance_within`]).
pub(crate) fn approximate_distance(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose) -> f32 {
    distance_within(a, pose_a, b, pose_b, APPROXIMATE_TOL_M)
}

/// The signed distance of a pair apart to within twice `tol_m` metres (and
/// as [`signed_distance`] in overlap), for less work the coarser `tol_m` is:
/// the same GJK and polishing passes, stopped once the certified interval
/// around the distance is that narrow, so close pairs seldom need the final
/// local search. NaN for non-finite input.
pub(crate) fn distance_within(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose, tol_m: f32) -> f32 {
    match ScaledPair::new(a, pose_a, b, pose_b) {
        Some(pair) => pair.closest_points(tol_m.max(POLISH_TOL_M)).distance / pair.scale,
        None => f32::NAN,
    }
}

/// Polishing tolerance of [`approximate_distance`], metres: its answer on a
/// pair apart is within twice this of the distance.
pub(crate) const APPROXIMATE_TOL_M: f32 = 1e-6;

/// Two shapes in parry's units: B's pose in A's frame, both scaled by `scale`
/// parry units per metre (millimetres unless the input is huge).
struct ScaledPair {
    pos12: ParryPose,
    a: ScaledShape,
    b: ScaledShape,
    scale: f32,
}

impl ScaledPair {
    /// [`closest_points_scaled`] polished to `tol_m` metres.
    fn closest_points(&self, tol_m: f32) -> ScaledResult {
        closest_points_scaled(&self.pos12, &self.a, &self.b, self.scale, tol_m * self.scale)
    }

    /// None when a dimension or the relative pose is not finite.
    fn new(a: &ContactShape, pose_a: &Pose, b: &ContactShape, pose_b: &Pose) -> Option<ScaledPair> {
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        // Relative pose of b in a's frame, metres.
        let rel = pose_a.inverse().mul(pose_b);
        if !(rel.translation.is_finite() && rel.rotation.is_finite()) {
            return None;
        }
        let extent = a
            .max_dimension()
            .max(b.max_dimension())
            .max(rel.translation.abs().max_element());
        if !extent.is_finite() {
            return None;
        }
        let scale = if extent * MM_PER_M > MAX_SCALED {
            MAX_SCALED / extent
        } else {
            MM_PER_M
        };
        Some(ScaledPair {
            pos12: ParryPose::from_parts(rel.translation * scale, rel.rotation),
            a: ScaledShape::new(a, scale),
            b: ScaledShape::new(b, scale),
            scale,
        })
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
/// B in shape A's frame (same units), `scale` the parry units per metre, `tol` the polishing
/// tolerance in parry units ([`POLISH_TOL_M`] for [`signed_distance`]). Witnesses in A's frame.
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
fn closest_points_scaled<A: SupportMap, B: SupportMap>(
    pos12: &ParryPose,
    ga: &A,
    gb: &B,
    scale: f32,
    tol: f32,
) -> ScaledResult {
    let margin = POLISH_MARGIN_M * scale;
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
    let (sep, spa, spb) = separation(pos12, ga, gb, axis);
    let mut bounds = Bounds {
        upper,
        sep,
        axis,
        witnesses: witnesses.unwrap_or((spa, spb)),
    };
    polish(pos12, ga, gb, margin, tol, &mut bounds, &mut simplex);
    let far = bounds.sep >= margin && bounds.upper.is_some();
    if !far && !bounds.solved(tol) {
        bounds.sep = climb_separation(pos12, ga, gb, bounds.axis, bounds.sep);
    }
    let Bounds {
        upper,
        sep: best_sep,
        witnesses: (best_pa, best_pb),
        ..
    } = bounds;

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

/// What a distance query knows so far, in parry units, frame of shape A: the
/// best upper bound with its witness pair (distance, on A, on B), the best
/// lower bound (the separation along `axis`), and the witnesses of the run
/// that found it.
struct Bounds {
    upper: Option<(f32, Vec3, Vec3)>,
    sep: f32,
    axis: Vec3,
    witnesses: (Vec3, Vec3),
}

impl Bounds {
    /// Whether the distance is pinned to within twice `tol`.
    fn solved(&self, tol: f32) -> bool {
        self.upper.is_some_and(|(d, _, _)| d - self.sep <= 2.0 * tol)
    }
}

/// The polishing passes of [`closest_points_scaled`] (its step 2), each one
/// GJK run on an auxiliary configuration whose gap along the best axis is
/// `margin`, tightening `bounds` until they are `tol` apart or stop improving.
fn polish<A: SupportMap, B: SupportMap>(
    pos12: &ParryPose,
    ga: &A,
    gb: &B,
    margin: f32,
    tol: f32,
    bounds: &mut Bounds,
    simplex: &mut VoronoiSimplex,
) {
    for _ in 0..POLISH_ITERS {
        if bounds.solved(tol) {
            break;
        }
        let (best_sep, axis) = (bounds.sep, bounds.axis);
        // Far apart, keep the auxiliary gap at 1% of the distance: parry's GJK also calls a gap
        // "touching" below ~1.1e-3 of the support magnitudes, which grow with the inflation.
        let rho = (best_sep - margin.max(0.01 * best_sep)).max(0.0);
        let push = (margin - best_sep).max(0.0);
        let shifted = ParryPose::from_parts(pos12.translation + axis * push, pos12.rotation);
        let inflated = Inflated { inner: ga, margin: rho };
        let Some((pa, pb)) = gjk_witnesses(&shifted, &inflated, gb, axis, simplex) else {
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
        if bounds.upper.is_none_or(|(d, _, _)| up < d) {
            bounds.upper = Some((up, pa, pb));
        }
        let (sep, _, _) = separation(pos12, ga, gb, m);
        if sep >= best_sep - tol {
            // This pass's pair sits on both surfaces near the contact: the better witnesses.
            bounds.witnesses = (pa, pb);
        }
        let improved = sep > best_sep + tol;
        if sep > best_sep {
            (bounds.sep, bounds.axis) = (sep, m);
        }
        if !improved {
            break;
        }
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

/// A [`ContactShape`] scaled to parry units (millimetres normally), absolute dimensions.
#[derive(Clone, Copy, Debug)]
struct ScaledShape(ContactShape);

impl ScaledShape {
    /// Scales a metre shape by `scale` (1000 = millimetres), taking absolute dimensions.
    fn new(shape: &ContactShape, scale: f32) -> Self {
        ScaledShape(match *shape {
            ContactShape::Ellipsoid { semi_axes } => ContactShape::Ellipsoid {
                semi_axes: semi_axes.abs() * scale,
            },
            ContactShape::RoundBox { half_extents, radius } => ContactShape::RoundBox {
                half_extents: half_extents.abs() * scale,
                radius: radius.abs() * scale,
            },
            ContactShape::Cylinder { radius, half_height } => ContactShape::Cylinder {
                radius: radius.abs() * scale,
                half_height: half_height.abs() * scale,
            },
            ContactShape::Cuboid { half_extents } => ContactShape::Cuboid {
                half_extents: half_extents.abs() * scale,
            },
            ContactShape::Sphere { radius } => ContactShape::Sphere {
                radius: radius.abs() * scale,
            },
        })
    }
}

impl SupportMap for ScaledShape {
    fn local_support_point(&self, dir: Vec3) -> Vec3 {
        self.0.local_support_point(dir)
    }
}

#[cfg(test)]
mod tests;
