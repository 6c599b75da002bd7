//! The pinch itself (thesis 4.2.3): where each digit meets the object (its
//! contact surface), the pinch line of a posture and its length, and the
//! array of lengths along the path from the open posture to the library
//! posture, searched for the width to pinch.

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::geometry::shapes::OpposablePair;
use crate::knowledge::Opposition;
use crate::knowledge::postures::PadContact;
use crate::model::skeleton::{Digit, SkeletonModel};
use glam::{Mat3, Vec3};

/// Samples in the array of pinch-line lengths (thesis: "an array of pinch line magnitudes").
pub(crate) const PINCH_SAMPLES: usize = 65;
/// Which surface of VF2 meets the object.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactSite {
    /// Finger pads (pad opposition).
    Pad,
    /// Fingertips (pad opposition, tip pinch).
    Tip,
    /// Radial side of the index's middle phalanx (side opposition, lateral pinch).
    Side,
}

impl ContactSite {
    pub fn of(opposition: Opposition, contact: PadContact) -> ContactSite {
        match (opposition, contact) {
            (Opposition::Side, _) => ContactSite::Side,
            (_, PadContact::Tip) => ContactSite::Tip,
            _ => ContactSite::Pad,
        }
    }
}

/// Where on the distal segment a pad and a tip meet the object: the fraction
/// of the way from the segment's centre to its end.
pub(crate) const PAD_AXIAL: f32 = 0.5;
pub(crate) const TIP_AXIAL: f32 = 0.9;

/// A digit's contact surface: its segment and a reference point on it (segment frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSurface {
    pub digit: Digit,
    pub segment: usize,
    /// Point on the surface, segment frame.
    pub point: Vec3,
}

/// Unit direction, in joint `j`'s frame, in which its DOF `k` moves a point on the x axis.
fn motion_direction(model: &SkeletonModel, j: usize, k: usize) -> Vec3 {
    model.joints[j].dofs[k].axis.cross(Vec3::X).normalize()
}

/// Semi-axes assumed for a digit segment that is not an ellipsoid, metres.
const NON_ELLIPSOID_SEMI_AXIS_M: f32 = 0.005;

/// Surface point of an ellipsoid segment `axial` of the way from its centre to
/// its tip, on the side facing `dir` (a segment-frame axis).
fn surface_point(model: &SkeletonModel, segment: usize, dir: Vec3, axial: f32) -> Vec3 {
    let s = match model.segments[segment].shape {
        ContactShape::Ellipsoid { semi_axes } => semi_axes,
        _ => Vec3::splat(NON_ELLIPSOID_SEMI_AXIS_M),
    };
    let r = (dir * s).length();
    Vec3::new(axial * s.x, 0.0, 0.0) + dir * r * (1.0 - axial * axial).sqrt()
}

/// The contact surface of `digit` for a grasp at `site`: the distal pad (the
/// side flexion moves toward), or the index middle phalanx's radial side.
pub(crate) fn contact_surface(model: &SkeletonModel, digit: Digit, site: ContactSite) -> ContactSurface {
    let chain = &model.digits[digit.row()];
    if site == ContactSite::Side && digit != Digit::Thumb {
        // Abduction of the index (first MCP DOF) moves it radially.
        let segment = chain.segments[1];
        let dir = motion_direction(model, chain.joints[0], 0);
        return ContactSurface {
            digit,
            segment,
            point: surface_point(model, segment, dir, 0.0),
        };
    }
    let j = chain.joints[2];
    let segment = chain.segments[2];
    let dir = motion_direction(model, j, model.joints[j].dofs.len() - 1);
    ContactSurface {
        digit,
        segment,
        point: surface_point(
            model,
            segment,
            dir,
            if site == ContactSite::Tip { TIP_AXIAL } else { PAD_AXIAL },
        ),
    }
}

/// The pinch line in one posture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinch {
    /// VF1's reference point (thumb pad).
    pub vf1: Vec3,
    /// VF2's reference point (centroid of its contact points).
    pub vf2: Vec3,
    /// Unit direction from VF1 to VF2.
    pub dir: Vec3,
    /// Width of the widest slab across `dir` that fits between VF1 and VF2, metres.
    pub length: f32,
    /// Middle of that slab on the pinch line.
    pub centre: Vec3,
}

/// VF1 and VF2 contact surfaces of a hand for a pinch posture.
#[derive(Clone, Debug, PartialEq)]
pub struct PinchGeometry {
    pub vf1: ContactSurface,
    pub vf2: Vec<ContactSurface>,
    pub site: ContactSite,
}

impl PinchGeometry {
    pub fn new(model: &SkeletonModel, vf1: Digit, vf2: &[Digit], site: ContactSite) -> PinchGeometry {
        PinchGeometry {
            vf1: contact_surface(model, vf1, site),
            vf2: vf2.iter().map(|&d| contact_surface(model, d, site)).collect(),
            site,
        }
    }

    /// The pinch line of state `q` with the wrist at `wrist`; `poses` is scratch.
    pub fn measure(&self, model: &SkeletonModel, wrist: &Pose, q: &[f32], poses: &mut [Pose]) -> Pinch {
        model.hand_poses_from_wrist(wrist, q, poses);
        let seg_pose = |c: &ContactSurface| model.segment_pose(c.segment, poses);
        let p1 = seg_pose(&self.vf1).transform_point(self.vf1.point);
        let p2 = self
            .vf2
            .iter()
            .map(|c| seg_pose(c).transform_point(c.point))
            .sum::<Vec3>()
            / self.vf2.len() as f32;
        let dir = (p2 - p1).normalize_or(Vec3::X);
        let support = |c: &ContactSurface, d: Vec3| model.segments[c.segment].shape.support_point(&seg_pose(c), d);
        let a = support(&self.vf1, dir).dot(dir);
        let b = self
            .vf2
            .iter()
            .map(|c| support(c, -dir).dot(dir))
            .fold(f32::INFINITY, f32::min);
        let mid = 0.5 * (p1 + p2);
        if self.site == ContactSite::Tip {
            // Tips meet a small object with their ends, narrower than the
            // segments' widest parts: the pinch is the gap between the points.
            return Pinch {
                vf1: p1,
                vf2: p2,
                dir,
                length: (p2 - p1).length(),
                centre: mid,
            };
        }
        Pinch {
            vf1: p1,
            vf2: p2,
            dir,
            length: b - a,
            centre: mid + dir * (0.5 * (a + b) - mid.dot(dir)),
        }
    }
}

/// Damped Gauss-Newton steps of a pinch's fit to the hand ([`PinchGeometry::fitted_posture`]).
const TIP_FIT_ITERATIONS: usize = 10;
/// The fit stops once the thumb's and VF2's contact points are this close, metres.
const TIP_FIT_TOL_M: f32 = 1e-4;
/// Finite-difference step of the fit's Jacobian, radians.
const TIP_FIT_STEP_RAD: f32 = 1e-3;
/// Damping of the fit's least squares, metres.
const TIP_FIT_DAMPING_M: f32 = 2e-3;

impl PinchGeometry {
    /// The library posture fitted to this hand: for a tip or pad pinch, the
    /// joints of the thumb and of VF2's fingers moved, within their limits,
    /// until the thumb's contact point meets VF2's (the library's angles
    /// bring them to the same place only on the hand they were drawn for: on
    /// the coverage study's hands the tips pass 4.6 to 9.4 mm apart, and a
    /// pencil thinner than that cannot be pinched; and the library posture
    /// is where a pinch closes, not how far it can), the joints held at a
    /// limit the step would push past left out of it; the state with the
    /// least gap is kept, the library's unless the fit narrows it. Pads
    /// whose points meet are pressed through each other: the fitted posture
    /// is a direction to close in, and the array of pinch lengths toward it
    /// ends where the pinch closes to nothing ([`PinchTable::build`]). A
    /// lateral pinch as given.
    pub(crate) fn fitted_posture(&self, model: &SkeletonModel, posture: &[f32]) -> Vec<f32> {
        let mut q = posture.to_vec();
        if self.site == ContactSite::Side {
            return q;
        }
        let dofs: Vec<usize> = std::iter::once(self.vf1.digit)
            .chain(self.vf2.iter().map(|c| c.digit))
            .flat_map(|d| model.digit_dofs(d))
            .collect();
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut gap = |q: &[f32]| {
            let p = self.measure(model, &Pose::IDENTITY, q, &mut poses);
            p.vf2 - p.vf1
        };
        let mut best = (gap(&q).length(), q.clone());
        for _ in 0..TIP_FIT_ITERATIONS {
            let r = gap(&q);
            if r.length() < best.0 {
                best = (r.length(), q.clone());
            }
            if r.length() < TIP_FIT_TOL_M {
                break;
            }
            // Columns: how each DOF of the thumb and VF2 moves the gap.
            let mut columns: Vec<(usize, Vec3)> = dofs
                .iter()
                .map(|&i| {
                    let mut moved = q.clone();
                    moved[i] += TIP_FIT_STEP_RAD;
                    (i, (gap(&moved) - r) / TIP_FIT_STEP_RAD)
                })
                .collect();
            // dq = J^T (J J^T + d^2 I)^-1 (-r), the least move closing the
            // gap, over the DOFs not held at a limit the move pushes past.
            let step = loop {
                let jjt = (columns.iter()).fold(
                    Mat3::from_diagonal(Vec3::splat(TIP_FIT_DAMPING_M.powi(2))),
                    |m, (_, c)| m + Mat3::from_cols(*c * c.x, *c * c.y, *c * c.z),
                );
                let y = jjt.inverse() * -r;
                let held = |&(i, c): &(usize, Vec3)| {
                    let (d, v) = (model.dof(i), c.dot(y));
                    (q[i] >= d.max && v > 0.0) || (q[i] <= d.min && v < 0.0)
                };
                let before = columns.len();
                columns.retain(|c| !held(c));
                if columns.len() == before {
                    break y;
                }
            };
            for (i, c) in &columns {
                q[*i] = model.dof(*i).clamp(q[*i] + c.dot(step));
            }
        }
        if gap(&q).length() < best.0 {
            best.1 = q;
        }
        best.1
    }
}

/// Digit angles a fraction `s` of the way from `from` to `to` (arm DOFs from `from`).
pub(crate) fn state_between(model: &SkeletonModel, from: &[f32], to: &[f32], s: f32, out: &mut [f32]) {
    out.copy_from_slice(from);
    for i in model.digit_dof_range() {
        out[i] = from[i] + (to[i] - from[i]) * s;
    }
}

/// Why no pinch length matches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PinchFailure {
    /// Wider than the initial posture's pinch: the hand cannot open so far.
    TooWide { width: f32, max: f32 },
    /// Narrower than the library posture's pinch: it closes no tighter.
    TooNarrow { width: f32, min: f32 },
}

/// The array of pinch-line lengths from the initial posture (s = 0) to the
/// library posture (s = 1), or as far toward it as the pinch has a length
/// (a fitted posture, [`PinchGeometry::fitted_posture`], closes past nothing).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PinchTable {
    pub s: Vec<f32>,
    pub lengths: Vec<f32>,
    from: Vec<f32>,
    to: Vec<f32>,
}

impl PinchTable {
    pub(crate) fn build(model: &SkeletonModel, geom: &PinchGeometry, from: &[f32], to: &[f32]) -> PinchTable {
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut q = from.to_vec();
        let s: Vec<f32> = (0..PINCH_SAMPLES)
            .map(|i| i as f32 / (PINCH_SAMPLES - 1) as f32)
            .collect();
        let mut lengths: Vec<f32> = s
            .iter()
            .map(|&si| {
                state_between(model, from, to, si, &mut q);
                geom.measure(model, &Pose::IDENTITY, &q, &mut poses).length
            })
            .collect();
        // Past where the pinch closes to nothing (a fitted posture may press
        // the pads through each other) the line has no direction: the array
        // ends there, the closing still heading for `to`.
        let closed = lengths.iter().position(|&l| l <= 0.0).map_or(lengths.len(), |i| i + 1);
        lengths.truncate(closed);
        let mut s = s;
        s.truncate(closed);
        PinchTable {
            s,
            lengths,
            from: from.to_vec(),
            to: to.to_vec(),
        }
    }

    /// The state at fraction `s`.
    pub(crate) fn state(&self, model: &SkeletonModel, s: f32) -> Vec<f32> {
        let mut q = self.from.clone();
        state_between(model, &self.from, &self.to, s, &mut q);
        q
    }

    /// Fraction s whose pinch length is `width`: a binary search of the array
    /// for the bracketing samples, then bisection between them.
    pub(crate) fn find(&self, model: &SkeletonModel, geom: &PinchGeometry, width: f32) -> Result<f32, PinchFailure> {
        let n = self.lengths.len();
        let (first, last) = (self.lengths[0], self.lengths[n - 1]);
        if width > first {
            return Err(PinchFailure::TooWide { width, max: first });
        }
        if width < last {
            return Err(PinchFailure::TooNarrow { width, min: last });
        }
        // Invariant: lengths[lo] >= width >= lengths[hi].
        let (mut lo, mut hi) = (0, n - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.lengths[mid] >= width {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut q = self.from.clone();
        let (mut a, mut b) = (self.s[lo], self.s[hi]);
        for _ in 0..30 {
            let m = 0.5 * (a + b);
            state_between(model, &self.from, &self.to, m, &mut q);
            if geom.measure(model, &Pose::IDENTITY, &q, &mut poses).length >= width {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(0.5 * (a + b))
    }
}
/// How far the fingers reach from the palm: the depth of the hand (middle finger length), metres.
pub(crate) fn hand_depth(model: &SkeletonModel) -> f32 {
    let chain = &model.digits[Digit::Middle.row()];
    chain.joints[1..]
        .iter()
        .map(|&j| model.joints[j].offset.length())
        .sum::<f32>()
        + chain.tip.length()
}
/// What a pinch line is measured against: a flat pair's opposition vector,
/// or a round face's diameters, any of which is one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OppositionLine {
    /// The unit opposition vector, VF1 toward VF2, world.
    Along(Vec3),
    /// A cylinder's round side: its unit axis, world.
    Round { axis: Vec3 },
}

impl OppositionLine {
    /// The line of a candidate of `pair` whose pinch runs along `axis`.
    pub(crate) fn of(pair: &OpposablePair, axis: Vec3) -> OppositionLine {
        if pair.curved {
            OppositionLine::Round { axis: pair.along[0] }
        } else {
            OppositionLine::Along(axis)
        }
    }

    /// How far a pinch line along unit `dir` is from this, radians: its
    /// angle to the opposition vector; on a round face, to the nearest
    /// diameter's direction (its tilt out of the cross-section). Where on
    /// the face the line runs (a chord off the axis meets the surface
    /// normals obliquely) is not this measure's: the grasp's wrench-space
    /// quality judges it.
    pub(crate) fn misalignment(&self, dir: Vec3) -> f32 {
        match *self {
            OppositionLine::Along(axis) => dir.angle_between(axis),
            OppositionLine::Round { axis, .. } => dir.dot(axis).abs().min(1.0).asin(),
        }
    }

    /// Where a pinch line along `dir` is turned to: the opposition vector;
    /// on a round face the diameter nearest `dir`.
    pub(crate) fn target(&self, dir: Vec3) -> Vec3 {
        match *self {
            OppositionLine::Along(axis) => axis,
            OppositionLine::Round { axis } => (dir - axis * dir.dot(axis)).normalize_or(dir),
        }
    }
}

/// How far the pinch line of state `q` is from `line`, degrees
/// ([`OppositionLine::misalignment`]).
pub(crate) fn pinch_alignment_deg(
    model: &SkeletonModel,
    geom: &PinchGeometry,
    wrist: &Pose,
    q: &[f32],
    line: &OppositionLine,
) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let p = geom.measure(model, wrist, q, &mut poses);
    line.misalignment(p.dir).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knowledge::postures::PostureLibrary;
    use crate::model::hand::{ArmDimensions, HandDimensions, build_skeleton};
    use crate::model::skeleton::Side;

    fn model(side: Side, hand: HandDimensions) -> SkeletonModel {
        build_skeleton(&hand, &ArmDimensions::TYPICAL_ADULT, side)
    }

    /// For every pad and side posture, on a typical right hand and a small left
    /// hand: the binary search finds the width within 0.5 mm across the
    /// posture's range, and reports too_wide (too_narrow) beyond its ends.
    #[test]
    fn the_binary_search_finds_the_pinch_length_across_the_postures_range() {
        let lib = PostureLibrary::default_library();
        let small = HandDimensions {
            length: 0.17,
            breadth: 0.075,
        };
        for (side, hand) in [(Side::Right, HandDimensions::TYPICAL_ADULT), (Side::Left, small)] {
            let m = model(side, hand);
            let q0 = m.neutral_state();
            let mut poses = vec![Pose::IDENTITY; m.joints.len()];
            for p in lib.postures.values().filter(|p| p.opposition != Opposition::Palm) {
                let geom = PinchGeometry::new(&m, Digit::Thumb, &p.vf2, ContactSite::of(p.opposition, p.contact));
                let table = PinchTable::build(&m, &geom, &p.open_state(&m, &q0), &p.state(&m, &q0));
                let (first, last) = (table.lengths[0], *table.lengths.last().unwrap());
                assert!(
                    first > last + 0.03,
                    "{}: the path closes the pinch ({first} -> {last})",
                    p.name
                );
                let lo = last.max(0.0) + 0.001;
                for k in 0..=10 {
                    let w = lo + (first - 0.001 - lo) * k as f32 / 10.0;
                    let s = table
                        .find(&m, &geom, w)
                        .unwrap_or_else(|e| panic!("{}: {w}: {e:?}", p.name));
                    let got = geom
                        .measure(&m, &Pose::IDENTITY, &table.state(&m, s), &mut poses)
                        .length;
                    assert!(
                        (got - w).abs() <= 0.0005,
                        "{} {side:?}: width {w} -> pinch {got}",
                        p.name
                    );
                }
                assert!(
                    matches!(table.find(&m, &geom, first + 0.001), Err(PinchFailure::TooWide { .. })),
                    "{}",
                    p.name
                );
                if last > 0.001 {
                    assert!(
                        matches!(table.find(&m, &geom, last - 0.001), Err(PinchFailure::TooNarrow { .. })),
                        "{}",
                        p.name
                    );
                }
            }
        }
    }

    /// The tip pinch fitted to hands from the 5th percentile female to the
    /// 95th percentile male, both sides: the library posture leaves the tip
    /// points 3-10 mm apart; fitted, they meet within 0.5 mm, every angle
    /// within its limits and only the thumb and the index moved; the path to
    /// the fitted posture pinches 2 mm (the thinnest pencil is 3.5 mm). Every
    /// pad pinch is fitted too, its thumb and VF2 fingers only, within their
    /// limits: its path closes to 0.5 mm, and its array of lengths ends where
    /// the pinch closes to nothing (the pads would pass through each other
    /// past it), every length shorter than the one before. The lateral pinch
    /// is as the library has it. On a child's hand (HL 0.13) and a very large
    /// one (HL 0.23) the fit brings the tips within 2 mm.
    #[test]
    fn a_pinch_is_fitted_so_its_digits_meet() {
        let lib = PostureLibrary::default_library();
        let tip = lib.get("tip_pinch").unwrap();
        for (length, breadth) in [(0.165, 0.071), (0.185, 0.084), (0.205, 0.097)] {
            for side in [Side::Right, Side::Left] {
                let m = model(side, HandDimensions { length, breadth });
                let q0 = m.neutral_state();
                let geom = PinchGeometry::new(&m, Digit::Thumb, &tip.vf2, ContactSite::Tip);
                let library = tip.state(&m, &q0);
                let fitted = geom.fitted_posture(&m, &library);
                let mut poses = vec![Pose::IDENTITY; m.joints.len()];
                let before = geom.measure(&m, &Pose::IDENTITY, &library, &mut poses).length;
                let after = geom.measure(&m, &Pose::IDENTITY, &fitted, &mut poses).length;
                assert!((0.003..=0.010).contains(&before), "HL {length} {side:?}: {before}");
                assert!(after <= 0.0005, "HL {length} {side:?}: {after}");
                assert_moved_only(&m, &library, &fitted, &[Digit::Thumb, Digit::Index]);
                let table = PinchTable::build(&m, &geom, &tip.open_state(&m, &q0), &fitted);
                assert!(table.find(&m, &geom, 0.002).is_ok(), "HL {length} {side:?}");
                for p in lib.postures.values().filter(|p| p.contact != PadContact::Tip) {
                    let site = ContactSite::of(p.opposition, p.contact);
                    let geom = PinchGeometry::new(&m, Digit::Thumb, &p.vf2, site);
                    let library = p.state(&m, &q0);
                    let fitted = geom.fitted_posture(&m, &library);
                    if site == ContactSite::Side {
                        assert_eq!(fitted, library, "{}", p.name);
                        continue;
                    }
                    let digits: Vec<Digit> = std::iter::once(Digit::Thumb).chain(p.vf2.iter().copied()).collect();
                    assert_moved_only(&m, &library, &fitted, &digits);
                    let table = PinchTable::build(&m, &geom, &p.open_state(&m, &q0), &fitted);
                    let n = table.lengths.len();
                    assert!(
                        table.lengths[n - 1] <= 0.0005,
                        "{} HL {length} {side:?}: {:?}",
                        p.name,
                        table.lengths
                    );
                    assert!(
                        table.lengths.windows(2).all(|w| w[1] < w[0]),
                        "{}: {:?}",
                        p.name,
                        table.lengths
                    );
                }
            }
        }
        // Hands outside the study's range: the fit never widens the gap.
        for (length, breadth) in [(0.13, 0.059), (0.23, 0.11)] {
            let m = model(Side::Right, HandDimensions { length, breadth });
            let q0 = m.neutral_state();
            let geom = PinchGeometry::new(&m, Digit::Thumb, &tip.vf2, ContactSite::Tip);
            let library = tip.state(&m, &q0);
            let mut poses = vec![Pose::IDENTITY; m.joints.len()];
            let before = geom.measure(&m, &Pose::IDENTITY, &library, &mut poses).length;
            let fitted = geom.fitted_posture(&m, &library);
            let after = geom.measure(&m, &Pose::IDENTITY, &fitted, &mut poses).length;
            assert!(after <= before && after <= 0.002, "HL {length}: {before} -> {after}");
        }
    }

    /// Every digit angle of `fitted` within its limits, and those of the
    /// digits outside `moved` as in `library`.
    fn assert_moved_only(m: &SkeletonModel, library: &[f32], fitted: &[f32], moved: &[Digit]) {
        for i in m.digit_dof_range() {
            let d = m.dof(i);
            assert!(fitted[i] >= d.min && fitted[i] <= d.max, "{}", d.name);
            if !moved.iter().any(|&g| m.digit_dofs(g).any(|k| k == i)) {
                assert_eq!(fitted[i], library[i], "{} moved", d.name);
            }
        }
    }

    /// A round face's pinch line is measured against its nearest diameter:
    /// any level line across an upright glass is aligned, either way; one
    /// tilted 10 degrees is 10 off, and turned to its diameter it is level.
    /// A flat pair's line is measured against its own vector, directed.
    #[test]
    fn a_round_face_is_pinched_along_its_nearest_diameter() {
        let round = OppositionLine::Round { axis: Vec3::Y };
        for yaw in [0.0f32, 0.4, 1.3, 2.9, -2.0] {
            let level = Vec3::new(yaw.cos(), 0.0, yaw.sin());
            assert!(round.misalignment(level) < 1e-5 && round.misalignment(-level) < 1e-5);
            let tilted = (level * 10f32.to_radians().cos() + Vec3::Y * 10f32.to_radians().sin()).normalize();
            assert!((round.misalignment(tilted).to_degrees() - 10.0).abs() < 1e-3);
            assert!(round.target(tilted).angle_between(level) < 1e-5);
        }
        let flat = OppositionLine::Along(Vec3::X);
        let off = Vec3::new(1.0, 0.0, 0.1).normalize();
        assert!((flat.misalignment(off) - 0.1f32.atan()).abs() < 1e-5);
        assert!((flat.misalignment(-Vec3::X).to_degrees() - 180.0).abs() < 1e-3);
        assert_eq!(flat.target(off), Vec3::X);
    }

    #[test]
    fn contact_surfaces_face_the_way_the_digit_closes() {
        for side in [Side::Right, Side::Left] {
            let m = model(side, HandDimensions::TYPICAL_ADULT);
            // Finger pads face palmar (-y of the phalanx frame); the index side faces the thumb.
            let pad = contact_surface(&m, Digit::Index, ContactSite::Pad);
            assert!(pad.point.y < -0.004, "{side:?} pad {:?}", pad.point);
            let radial = contact_surface(&m, Digit::Index, ContactSite::Side);
            let thumb_side = if side == Side::Right { -1.0 } else { 1.0 };
            assert!(radial.point.z * thumb_side > 0.005, "{side:?} side {:?}", radial.point);
            assert_eq!(
                radial.segment,
                m.digits[Digit::Index.row()].segments[1],
                "middle phalanx"
            );
        }
    }
}
