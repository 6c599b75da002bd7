//! The precision grasp algorithm (thesis section 4.2.3) and side opposition.
//! The pinch line runs from VF1 (the thumb pad) to VF2 (the centroid of the
//! VF2 fingers' pads, or the radial side of the index's middle phalanx for a
//! lateral pinch). Its length is measured as the widest slab that fits between
//! the digits across the line. An array of lengths from the initial posture to
//! the library posture is binary-searched for the opposition vector's
//! magnitude; the hand is then turned by quaternion so the pinch line lies
//! along the opposition vector, with the pinch line's midpoint at the object.

use crate::geometry::contact::{ContactShape, height_above_table, signed_distance};
use crate::geometry::pose::{Pose, rotation_angle_between};
use crate::geometry::shapes::{OpposablePair, half_extent};
use crate::knowledge::Opposition;
use crate::knowledge::postures::{PadContact, Posture};
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::motion::preshape::NON_CONTACT_CLEARANCE_M;
use crate::motion::wrap::{DigitWrap, StopCause, TARGET_GAP_M, WrapMode, WrapScene, close_until_stopped};
use crate::plan::setting::{GraspSetting, ROTATION_COST_M_PER_RAD, ReachCheck, Refusal, SearchFailure, Tally};
use crate::plan::{Found, PinchPlan, preshape_from};
use glam::{Quat, Vec3};

/// Samples in the array of pinch-line lengths (thesis: "an array of pinch line magnitudes").
pub const PINCH_SAMPLES: usize = 65;
/// How much wider than the object the hand opens while reaching (maximum grip
/// aperture; Jeannerod 1984), metres: the widest of these that keeps the open
/// hand clear of the object and the table at the grasp pose.
pub const APERTURE_MARGINS_M: [f32; 4] = [0.02, 0.014, 0.008, 0.004];
/// Roll steps about the opposition vector tried besides the face-aligned rolls.
pub const ROLL_STEPS: usize = 24;
/// Pinch lines further than this from the opposition vector after closing rank below the rest, degrees.
pub const ALIGNMENT_GOAL_DEG: f32 = 5.0;
/// Turns of the hand that bring the closed pinch line onto the opposition vector.
pub const ALIGN_ITERATIONS: usize = 6;
/// Least height of any segment above the table at the grasp pose, metres.
pub const TABLE_CLEARANCE_M: f32 = 0.0008;
/// When the hand is moved out along its back to clear the object or the table,
/// how far every contact segment must still reach past the object's near face,
/// metres, or this fraction of the object's thickness there when it is thinner.
pub const LIFT_OVERLAP_M: f32 = 0.001;
pub const LIFT_OVERLAP_OF_THICKNESS: f32 = 0.3;

/// How far the contact segments must reach past the near face of an object
/// `half` thick (half its extent) along the lift, metres.
fn lift_overlap(half: f32) -> f32 {
    LIFT_OVERLAP_M.min(LIFT_OVERLAP_OF_THICKNESS * 2.0 * half)
}
/// Steps of that move, metres, and their number.
pub const LIFT_STEP_M: f32 = 0.0025;
pub const LIFT_STEPS: usize = 40;
/// Step of the fine lifts just above the table, metres, and their number.
pub const FINE_LIFT_STEP_M: f32 = 0.0003;
pub const FINE_LIFTS: usize = 4;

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
pub const PAD_AXIAL: f32 = 0.5;
pub const TIP_AXIAL: f32 = 0.9;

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

/// Surface point of an ellipsoid segment `axial` of the way from its centre to
/// its tip, on the side facing `dir` (a segment-frame axis).
fn surface_point(model: &SkeletonModel, segment: usize, dir: Vec3, axial: f32) -> Vec3 {
    let s = match model.segments[segment].shape {
        ContactShape::Ellipsoid { semi_axes } => semi_axes,
        _ => Vec3::splat(0.005),
    };
    let r = (dir * s).length();
    Vec3::new(axial * s.x, 0.0, 0.0) + dir * r * (1.0 - axial * axial).sqrt()
}

/// The contact surface of `digit` for a grasp at `site`: the distal pad (the
/// side flexion moves toward), or the index middle phalanx's radial side.
pub fn contact_surface(model: &SkeletonModel, digit: Digit, site: ContactSite) -> ContactSurface {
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

/// Digit angles a fraction `s` of the way from `from` to `to` (arm DOFs from `from`).
pub fn state_between(model: &SkeletonModel, from: &[f32], to: &[f32], s: f32, out: &mut [f32]) {
    out.copy_from_slice(from);
    for i in model.digit_dof_range() {
        out[i] = from[i] + (to[i] - from[i]) * s;
    }
}

/// Why no pinch length matches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PinchFailure {
    /// Wider than the initial posture's pinch: the hand cannot open so far.
    TooWide { width: f32, max: f32 },
    /// Narrower than the library posture's pinch: it closes no tighter.
    TooNarrow { width: f32, min: f32 },
}

/// The array of pinch-line lengths from the initial posture (s = 0) to the
/// library posture (s = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct PinchTable {
    pub s: Vec<f32>,
    pub lengths: Vec<f32>,
    from: Vec<f32>,
    to: Vec<f32>,
}

impl PinchTable {
    pub fn build(model: &SkeletonModel, geom: &PinchGeometry, from: &[f32], to: &[f32]) -> PinchTable {
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut q = from.to_vec();
        let s: Vec<f32> = (0..PINCH_SAMPLES)
            .map(|i| i as f32 / (PINCH_SAMPLES - 1) as f32)
            .collect();
        let lengths = s
            .iter()
            .map(|&si| {
                state_between(model, from, to, si, &mut q);
                geom.measure(model, &Pose::IDENTITY, &q, &mut poses).length
            })
            .collect();
        PinchTable {
            s,
            lengths,
            from: from.to_vec(),
            to: to.to_vec(),
        }
    }

    /// The state at fraction `s`.
    pub fn state(&self, model: &SkeletonModel, s: f32) -> Vec<f32> {
        let mut q = self.from.clone();
        state_between(model, &self.from, &self.to, s, &mut q);
        q
    }

    /// Fraction s whose pinch length is `width`: a binary search of the array
    /// for the bracketing samples, then bisection between them.
    pub fn find(&self, model: &SkeletonModel, geom: &PinchGeometry, width: f32) -> Result<f32, PinchFailure> {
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

/// Inputs of the pinch placement search.
pub struct PinchInput<'a> {
    pub setting: GraspSetting<'a>,
    /// Full state where the pinch path starts (the posture's open form).
    pub start_state: &'a [f32],
    /// Full state with the library posture's digit angles.
    pub posture_state: &'a [f32],
    /// VF1's digit (the thumb) and VF2's fingers.
    pub vf1: Digit,
    pub vf2: &'a [Digit],
    pub site: ContactSite,
}

/// A planned pinch.
#[derive(Clone, Debug, PartialEq)]
pub struct PinchGrasp {
    pub pair: OpposablePair,
    /// Opposition vector's unit direction (VF1 toward VF2), world.
    pub axis: Vec3,
    /// Dorsal direction of the hand at the grasp (the hand approaches along its opposite), world.
    pub dorsal: Vec3,
    pub preferred: bool,
    pub wrist: Pose,
    /// Fraction of the posture path whose pinch equals the object's width (+ contact gaps).
    pub s_contact: f32,
    /// Fraction the hand shapes to while reaching (wider by the aperture margin).
    pub s_open: f32,
    pub contact_state: Vec<f32>,
    pub open_state: Vec<f32>,
    /// The dry run's closed state at the grasp pose.
    pub closed_state: Vec<f32>,
    /// Pinch line midpoint's depth below the palm's surface, metres.
    pub depth_m: f32,
    /// Length of the straight approach, metres.
    pub approach_m: f32,
    pub cost: f32,
}

/// How far the fingers reach from the palm: the depth of the hand (middle finger length), metres.
pub fn hand_depth(model: &SkeletonModel) -> f32 {
    let chain = &model.digits[Digit::Middle.row()];
    chain.joints[1..]
        .iter()
        .map(|&j| model.joints[j].offset.length())
        .sum::<f32>()
        + chain.tip.length()
}

/// Whether a hand in state `q` at `wrist` keeps the palm and the fingers
/// outside the virtual fingers at least NON_CONTACT_CLEARANCE_M off the
/// object, the virtual fingers' segments other than their contact segments
/// out of it, and every segment TABLE_CLEARANCE_M above the table.
fn is_clear(
    input: &PinchInput,
    geom: &PinchGeometry,
    contact_digits: &[Digit],
    wrist: &Pose,
    q: &[f32],
    poses: &mut [Pose],
) -> bool {
    let m = input.setting.model;
    m.hand_poses_from_wrist(wrist, q, poses);
    m.segments.iter().enumerate().all(|(s, seg)| {
        let sp = m.segment_pose(s, poses);
        if height_above_table(&seg.shape, &sp) < TABLE_CLEARANCE_M {
            return false;
        }
        if s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s) {
            return true;
        }
        let d = signed_distance(&seg.shape, &sp, input.setting.shape, &input.setting.pose);
        match seg.kind {
            crate::model::skeleton::SegmentKind::Phalanx(dg, _) if contact_digits.contains(&dg) => d >= 0.0,
            _ => d >= NON_CONTACT_CLEARANCE_M,
        }
    })
}

/// Unit directions along which a face of `pair` extends (a box's other two
/// axes, a cylinder's axis and the tangent of its round side), then the same
/// negated.
fn face_axes(pair: &OpposablePair) -> [Vec3; 4] {
    let [a, b] = pair.along;
    [a, b, -a, -b]
}

/// The rotation taking hand direction `u` to `a` and (the part of) hand `z`
/// perpendicular to `u` to the part of `b` perpendicular to `a`.
fn frame_rotation(u: Vec3, z: Vec3, a: Vec3, b: Vec3) -> Quat {
    let frame = |x: Vec3, y: Vec3| {
        let y = (y - x * y.dot(x)).normalize();
        glam::Mat3::from_cols(x, y, x.cross(y))
    };
    let h = frame(u.normalize(), z);
    let w = frame(a.normalize(), b);
    Quat::from_mat3(&(w * h.transpose())).normalize()
}

/// Roll steps of the scan for table-top pinches.
pub const TABLE_ROLL_STEPS: usize = 360;
/// How much narrower than the object the table-top roll scan looks, metres.
pub const CLOSED_MARGIN_M: f32 = 0.003;
/// An opposition axis with at most this vertical component is level enough
/// for a pinch off the table.
pub const LEVEL_AXIS_Y: f32 = 0.3;
/// How many of the best table-top rolls become candidates.
pub const TABLE_ROLLS_KEPT: usize = 3;

/// Weight of lifting the pinch line above the object's centre in the
/// table-top roll score (the tips then meet the object further from the
/// points the pinch was planned for).
pub const TABLE_LIFT_WEIGHT: f32 = 0.3;

/// For an object resting on the table, `half` its half height: the rolls of
/// the hand about the (horizontal) opposition `axis`, applied after `align`,
/// best first, for a hand in `shapes` (hand-frame poses) whose pinch centre is
/// `centre` (hand frame). A roll is good when, lifted just enough for every
/// segment to clear the table, the contact segments still reach past the
/// object's top and the other segments stay above it; least lift first.
/// Picking a thin object off the table needs the tips to be the only part of
/// the hand that gets that low.
fn table_rolls(
    m: &SkeletonModel,
    geom: &PinchGeometry,
    shapes: &[Vec<Pose>],
    centre: Vec3,
    half: f32,
    align: Quat,
    axis: Vec3,
) -> Vec<Quat> {
    if axis.y.abs() > LEVEL_AXIS_Y {
        return Vec::new();
    }
    let overlap = lift_overlap(half);
    let contact = |s: usize| s == geom.vf1.segment || geom.vf2.iter().any(|c| c.segment == s);
    let mut scored: Vec<(f32, Quat)> = (0..TABLE_ROLL_STEPS)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / TABLE_ROLL_STEPS as f32;
            let rotation = (Quat::from_axis_angle(axis, a) * align).normalize();
            let up = rotation.conjugate() * Vec3::Y;
            // Heights above the pinch centre, which sits at the object's centre.
            let (mut reach, mut lowest, mut others) = (f32::NEG_INFINITY, f32::INFINITY, f32::INFINITY);
            for (s, seg) in m.segments.iter().enumerate() {
                for poses in shapes {
                    let low = (seg.shape.support_point(&m.segment_pose(s, poses), -up) - centre).dot(up);
                    lowest = lowest.min(low);
                    if contact(s) {
                        reach = reach.max(low);
                    } else {
                        others = others.min(low);
                    }
                }
            }
            let lift = (TABLE_CLEARANCE_M - half - lowest).max(0.0);
            let score = (reach + lift - (half - overlap)).max(0.0)
                + (half + NON_CONTACT_CLEARANCE_M - others - lift).max(0.0)
                + TABLE_LIFT_WEIGHT * lift;
            (score, rotation)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored.into_iter().take(TABLE_ROLLS_KEPT).map(|(_, r)| r).collect()
}

/// A face whose outward normal is at least this near vertical (in its `y`)
/// lies on the table when its object rests there.
pub const RESTING_FACE_Y: f32 = 0.7;
/// Widths this close count as the same (the thinnest pair of side opposition), metres.
const SAME_WIDTH_M: f32 = 1e-6;
/// The back of the hand never faces further down than this (its `y`): the
/// hand comes from the side or above, not from below.
const LOWEST_DORSAL_Y: f32 = -0.3;
/// A lift with at least this upward component (its `y`) is also tried just
/// clear of the table, in fine steps.
const LIFT_UP_Y: f32 = 0.1;
/// The closed pinch line is aligned well enough to stop turning the hand, degrees.
const ALIGNED_DEG: f32 = 0.2;
/// Fractions of the turn onto the opposition vector tried, the whole first.
const TURN_FRACTIONS: [f32; 2] = [1.0, 0.5];
/// Most ticks of a dry-run closing (a digit stops long before).
const DRY_RUN_TICKS: usize = 400;

/// A hand orientation for an opposable pair, before it is placed.
struct Candidate {
    pair: OpposablePair,
    axis: Vec3,
    rotation: Quat,
    s_contact: f32,
    s_open: Vec<f32>,
    centre: Vec3,
    depth: f32,
    preferred: bool,
    /// Direction the hand moves out from the object's centre to clear it.
    lift: Vec3,
    cost: f32,
}

/// What one pinch search works with, built once: its input, the pinch
/// geometry and the table of pinch lengths along the posture path.
struct PinchSearch<'a> {
    input: &'a PinchInput<'a>,
    geom: PinchGeometry,
    table: PinchTable,
    /// VF1's digit, then VF2's fingers.
    contact_digits: Vec<Digit>,
}

/// Finds the pinch posture for the best opposable pair and the wrist pose that
/// aligns its pinch line with the pair's opposition vector. Candidates are
/// ranked by the faces the task prefers, then cost; each is placed clear of
/// the object and the table, closed in a dry run and turned until the closed
/// pinch line is aligned, and tested by `arm_can_reach` (the wrist pose, its
/// approach direction and length, and the open shape). The first candidate
/// whose every digit stops on the object, aligned, is taken; else the best
/// tested.
pub fn search_pinch_grasp(
    input: &PinchInput,
    mut arm_can_reach: impl FnMut(&Pose, Vec3, f32, &[f32]) -> Result<(), Refusal>,
) -> Result<PinchGrasp, SearchFailure> {
    let search = PinchSearch::new(input);
    let m = input.setting.model;
    let (reach, shoulder) = (input.setting.arm_reach(), input.setting.shoulder());
    let mut tally = Tally::default();
    let mut candidates = search.candidates(&mut tally);
    candidates.sort_by(|a, b| b.preferred.cmp(&a.preferred).then(a.cost.total_cmp(&b.cost)));
    let mut fallback: Option<(u8, PinchGrasp)> = None;
    for c in &candidates {
        let contact_state = search.table.state(m, c.s_contact);
        let Some((wrist, s_open)) = search.place(c, &contact_state) else {
            tally.blocked += 1;
            continue;
        };
        let open_state = search.open_at(s_open, &contact_state);
        let dist = (wrist.translation - shoulder).length();
        if dist > reach {
            tally.notes.push(format!(
                "{}: wrist target {dist:.3} m from the shoulder, arm reach {reach:.3} m",
                c.pair.id
            ));
            continue;
        }
        tally.reaches = true;
        let (wrist, closed, all_touch) = search.align_closed(c, wrist, &contact_state, &open_state);
        let aligned = pinch_alignment_deg(m, &search.geom, &wrist, &closed, c.axis) <= ALIGNMENT_GOAL_DEG;
        let quality = u8::from(all_touch) + u8::from(all_touch && aligned);
        if fallback.as_ref().is_some_and(|(q, _)| *q >= quality) {
            continue;
        }
        let approach = pinch_approach_distance(input, &wrist, &open_state);
        if let Err(why) = arm_can_reach(&wrist, -(wrist.rotation * Vec3::Y), approach, &open_state) {
            tally.refuse(&c.pair, why);
            continue;
        }
        let grasp = PinchGrasp {
            pair: c.pair,
            axis: c.axis,
            dorsal: wrist.rotation * Vec3::Y,
            preferred: c.preferred,
            wrist,
            s_contact: c.s_contact,
            s_open,
            contact_state,
            open_state,
            closed_state: closed,
            depth_m: c.depth,
            approach_m: approach,
            cost: c.cost,
        };
        if quality == 2 {
            return Ok(grasp);
        }
        fallback = Some((quality, grasp));
    }
    if let Some((_, g)) = fallback {
        return Ok(g);
    }
    if tally.blocked > 0 {
        tally.notes.push(format!(
            "{} hand orientations would touch the object with the palm or a finger outside the virtual fingers, or the table",
            tally.blocked
        ));
    }
    Err(tally.failure(candidates.len()))
}

impl<'a> PinchSearch<'a> {
    fn new(input: &'a PinchInput<'a>) -> PinchSearch<'a> {
        let m = input.setting.model;
        let geom = PinchGeometry::new(m, input.vf1, input.vf2, input.site);
        let table = PinchTable::build(m, &geom, input.start_state, input.posture_state);
        let mut contact_digits = vec![input.vf1];
        contact_digits.extend_from_slice(input.vf2);
        PinchSearch {
            input,
            geom,
            table,
            contact_digits,
        }
    }

    /// The candidate orientations of every opposable pair the posture can
    /// pinch (side opposition: the thinnest pair only; not a pair with a
    /// face on the table), each pair noted in `tally` as it fits or not.
    fn candidates(&self, tally: &mut Tally) -> Vec<Candidate> {
        let setting = &self.input.setting;
        let pairs = setting.pairs();
        let resting = setting.resting();
        let mut candidates = Vec::new();
        // Side opposition holds a flat object by its broad faces: the thinnest pair only.
        let thinnest = pairs.iter().map(|p| p.width).fold(f32::INFINITY, f32::min);
        for pair in pairs {
            if self.input.site == ContactSite::Side && pair.width > thinnest + SAME_WIDTH_M {
                continue;
            }
            if resting && pair.axis.y.abs() > RESTING_FACE_Y {
                tally
                    .notes
                    .push(format!("{}: one of its faces rests on the table", pair.id));
                continue;
            }
            self.pair_candidates(pair, tally, &mut candidates);
        }
        candidates
    }

    /// Where along the posture path the pinch matches `pair`'s width (plus
    /// the contact gaps), noting in `tally` a pair too wide or too narrow.
    fn contact_fraction(&self, pair: &OpposablePair, tally: &mut Tally) -> Option<f32> {
        let width = pair.width + 2.0 * TARGET_GAP_M;
        match self.table.find(self.input.setting.model, &self.geom, width) {
            Ok(s) => Some(s),
            Err(PinchFailure::TooWide { max, .. }) => {
                tally.too_wide = true;
                tally.notes.push(format!(
                    "{}: width {:.4} m exceeds the posture's widest pinch {max:.4} m",
                    pair.id, pair.width
                ));
                None
            }
            Err(PinchFailure::TooNarrow { min, .. }) => {
                tally.too_narrow = true;
                tally.notes.push(format!(
                    "{}: width {:.4} m is below the posture's narrowest pinch {min:.4} m",
                    pair.id, pair.width
                ));
                None
            }
        }
    }

    /// The candidates of one pair: its pinch shape (contact, the openings
    /// tried while reaching, widest first, and a little narrower than the
    /// object) if the posture spans it within the hand's depth, then each
    /// hand orientation that lays the pinch line along either direction of
    /// the pair's axis.
    fn pair_candidates(&self, pair: OpposablePair, tally: &mut Tally, out: &mut Vec<Candidate>) {
        let m = self.input.setting.model;
        let table = &self.table;
        let Some(s_contact) = self.contact_fraction(&pair, tally) else {
            return;
        };
        tally.fits = true;
        let width = pair.width + 2.0 * TARGET_GAP_M;
        // Openings to try while reaching, widest first (maximum grip aperture).
        let s_open: Vec<f32> = APERTURE_MARGINS_M
            .iter()
            .map(|mg| {
                table
                    .find(m, &self.geom, (width + mg).min(table.lengths[0]))
                    .unwrap_or(0.0)
            })
            .collect();
        let narrowest = table.lengths[table.lengths.len() - 1];
        let s_closed = table
            .find(m, &self.geom, (width - CLOSED_MARGIN_M).max(narrowest))
            .unwrap_or(1.0);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let pinch = self
            .geom
            .measure(m, &Pose::IDENTITY, &table.state(m, s_contact), &mut poses);
        let depth = -pinch.centre.y - m.palm_extent(-Vec3::Y);
        let depth_limit = hand_depth(m);
        if depth > depth_limit {
            tally.notes.push(format!(
                "{}: pinch midpoint {depth:.3} m from the palm, deeper than the hand {depth_limit:.3} m",
                pair.id
            ));
            return;
        }
        // For the table-top rolls: the contact shape, the least open one and
        // one a little narrower than the object, so the tips stay low all the way.
        let shapes: Vec<Vec<Pose>> = if self.input.setting.resting() {
            [s_contact, s_open[s_open.len() - 1], s_closed]
                .iter()
                .map(|&s| {
                    let mut p = vec![Pose::IDENTITY; m.joints.len()];
                    m.hand_poses_from_wrist(&Pose::IDENTITY, &table.state(m, s), &mut p);
                    p
                })
                .collect()
        } else {
            Vec::new()
        };
        let shape = PairShape {
            pair,
            s_contact,
            s_open,
            pinch,
            depth,
            shapes,
        };
        for sign in [1.0, -1.0] {
            self.orientations(&shape, pair.axis * sign, out);
        }
    }

    /// The hand orientations that lay the pinch line along `axis`: for an
    /// object on the table the best table-top rolls first, then the finger
    /// row (hand z) along each of the face's directions, then rolls in
    /// [`ROLL_STEPS`] steps; each that comes from the side or above, with its cost.
    fn orientations(&self, shape: &PairShape, axis: Vec3, out: &mut Vec<Candidate>) {
        let setting = &self.input.setting;
        let start = setting.start_wrist;
        let pinch = &shape.pinch;
        let align = Quat::from_rotation_arc(pinch.dir, axis);
        let rolls = (0..ROLL_STEPS).map(|k| {
            let a = k as f32 * std::f32::consts::TAU / ROLL_STEPS as f32;
            (Quat::from_axis_angle(axis, a) * align).normalize()
        });
        let along_faces = face_axes(&shape.pair)
            .into_iter()
            .map(|z| frame_rotation(pinch.dir, Vec3::Z, axis, z));
        let low = if setting.resting() {
            let resting_half = half_extent(setting.shape, &setting.pose, Vec3::Y);
            table_rolls(
                setting.model,
                &self.geom,
                &shape.shapes,
                pinch.centre,
                resting_half,
                align,
                axis,
            )
        } else {
            Vec::new()
        };
        let lows = low.len();
        for (n, rotation) in low.into_iter().chain(along_faces).chain(rolls).enumerate() {
            let dorsal = rotation * Vec3::Y;
            // The hand comes from the side or above, never from below or round the far side.
            if dorsal.y < LOWEST_DORSAL_Y || !setting.from_near_side(dorsal) {
                continue;
            }
            let wrist_t = setting.pose.translation - rotation * pinch.centre;
            let translation = (wrist_t - start.translation).length();
            let rot = rotation_angle_between(start.rotation, rotation);
            out.push(Candidate {
                pair: shape.pair,
                axis,
                rotation,
                s_contact: shape.s_contact,
                s_open: shape.s_open.clone(),
                centre: pinch.centre,
                depth: shape.depth,
                preferred: setting.prefer.admits(dorsal),
                // Table-top rolls rise straight up off the table.
                lift: if n < lows { Vec3::Y } else { dorsal },
                cost: translation + ROTATION_COST_M_PER_RAD * rot,
            });
        }
    }

    /// The state a fraction `s` along the posture path: the hand opens while
    /// reaching; in a lateral pinch the index, the anvil, already takes its
    /// contact shape (`contact_state`) and only the thumb opens.
    fn open_at(&self, s: f32, contact_state: &[f32]) -> Vec<f32> {
        let m = self.input.setting.model;
        let mut q = self.table.state(m, s);
        if self.input.site == ContactSite::Side {
            for d in self.input.vf2 {
                for i in m.digit_dofs(*d) {
                    q[i] = contact_state[i];
                }
            }
        }
        q
    }

    /// How far out along `up` the wrist of candidate `c`, centred at
    /// `centred`, is tried: a ladder of steps and, lifting off the table,
    /// the lifts that just clear it (for a thin object the window between
    /// clearing the table and still reaching past the near face is narrower
    /// than a step; both the contact shape and the least open shape must
    /// clear it), nearest first.
    fn lifts(&self, c: &Candidate, centred: &Pose, contact_state: &[f32]) -> Vec<f32> {
        let m = self.input.setting.model;
        let up = c.lift;
        let mut lifts: Vec<f32> = (0..=LIFT_STEPS).map(|k| k as f32 * LIFT_STEP_M).collect();
        if up.y > LIFT_UP_Y {
            let mut poses = vec![Pose::IDENTITY; m.joints.len()];
            let least_open = self.open_at(c.s_open[c.s_open.len() - 1], contact_state);
            for q in [contact_state, &least_open] {
                m.hand_poses_from_wrist(centred, q, &mut poses);
                let lowest = (0..m.segments.len())
                    .map(|s| height_above_table(&m.segments[s].shape, &m.segment_pose(s, &poses)))
                    .fold(f32::INFINITY, f32::min);
                if lowest < TABLE_CLEARANCE_M {
                    let clear = (TABLE_CLEARANCE_M - lowest) / up.y;
                    lifts.extend((0..FINE_LIFTS).map(|j| clear + j as f32 * FINE_LIFT_STEP_M));
                }
            }
            lifts.sort_by(f32::total_cmp);
        }
        lifts
    }

    /// Where candidate `c`'s wrist goes, and the opening it reaches with:
    /// the pinch line through the object's centre, or moved out along the
    /// lift (toward the object's near face) until the palm, the fingers
    /// outside the virtual fingers and the table are clear in the contact
    /// shape and an opening, as long as the contact segments still reach
    /// past that face. None when no lift places it.
    fn place(&self, c: &Candidate, contact_state: &[f32]) -> Option<(Pose, f32)> {
        let (input, m) = (self.input, self.input.setting.model);
        let centred = Pose::new(input.setting.pose.translation - c.rotation * c.centre, c.rotation);
        let dorsal = c.rotation * Vec3::Y;
        let up = c.lift;
        let half = half_extent(input.setting.shape, &input.setting.pose, up);
        let near_face = input.setting.pose.translation.dot(up) + half;
        let overlap = lift_overlap(half);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        for lift in self.lifts(c, &centred, contact_state) {
            let wrist = Pose::new(centred.translation + up * lift, c.rotation);
            m.hand_poses_from_wrist(&wrist, contact_state, &mut poses);
            let reach = std::iter::once(&self.geom.vf1)
                .chain(&self.geom.vf2)
                .map(|s| {
                    m.segments[s.segment]
                        .shape
                        .support_point(&m.segment_pose(s.segment, &poses), -up)
                        .dot(up)
                })
                .fold(f32::NEG_INFINITY, f32::max);
            if reach > near_face - overlap {
                break;
            }
            let mut clear = |q: &[f32]| is_clear(input, &self.geom, &self.contact_digits, &wrist, q, &mut poses);
            if !clear(contact_state) {
                continue;
            }
            let open_ok = |s: f32, clear: &mut dyn FnMut(&[f32]) -> bool| {
                let q = self.open_at(s, contact_state);
                clear(&q) && (input.site != ContactSite::Side || approach_is_clear(input, &wrist, dorsal, &q))
            };
            if let Some(&s) = c.s_open.iter().find(|&&s| open_ok(s, &mut clear)) {
                return Some((wrist, s));
            }
        }
        None
    }

    /// Closes the virtual fingers from `open_state` at `wrist` as WrapContact
    /// will, to see that every one touches, and turns the hand about the
    /// object so the closed pinch line, not only the planned one, lies along
    /// the opposition vector: the whole turn or half of it, while that keeps
    /// the hand clear and no contact is lost. Returns the wrist, the closed
    /// state and whether every digit stopped on the object.
    fn align_closed(
        &self,
        c: &Candidate,
        wrist: Pose,
        contact_state: &[f32],
        open_state: &[f32],
    ) -> (Pose, Vec<f32>, bool) {
        let (input, m) = (self.input, self.input.setting.model);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let (closed, all_touch) = self.dry_run(&wrist, open_state);
        let (mut wrist, mut closed, mut all_touch) = (wrist, closed, all_touch);
        for _ in 0..ALIGN_ITERATIONS {
            let p = self.geom.measure(m, &wrist, &closed, &mut poses);
            let off = p.dir.angle_between(c.axis);
            if off < ALIGNED_DEG.to_radians() {
                break;
            }
            let full = Quat::from_rotation_arc(p.dir, c.axis);
            let pivot = input.setting.pose.translation;
            let step = TURN_FRACTIONS.iter().find_map(|&f| {
                let turn = Quat::IDENTITY.slerp(full, f);
                let turned = Pose::new(
                    pivot + turn * (wrist.translation - pivot),
                    (turn * wrist.rotation).normalize(),
                );
                let clear = [contact_state, open_state]
                    .iter()
                    .all(|q| is_clear(input, &self.geom, &self.contact_digits, &turned, q, &mut poses));
                let swept = input.site != ContactSite::Side
                    || approach_is_clear(input, &turned, turned.rotation * Vec3::Y, open_state);
                if !clear || !swept {
                    return None;
                }
                let (q, t) = self.dry_run(&turned, open_state);
                let better = self.geom.measure(m, &turned, &q, &mut poses).dir.angle_between(c.axis) < off;
                (better && (t || !all_touch)).then_some((turned, q, t))
            });
            match step {
                Some(s) => (wrist, closed, all_touch) = s,
                None => break,
            }
        }
        (wrist, closed, all_touch)
    }

    /// Closes the digits from `open` at the grasp pose as WrapContact does
    /// (the same step, [`close_until_stopped`]); the closed state and
    /// whether every digit stopped on the object.
    fn dry_run(&self, wrist: &Pose, open: &[f32]) -> (Vec<f32>, bool) {
        let input = self.input;
        let scene = WrapScene {
            model: input.setting.model,
            wrist: *wrist,
            object: input.setting.shape,
            object_pose: input.setting.pose,
            posture: input.posture_state,
        };
        let mut q = open.to_vec();
        let mut wraps: Vec<DigitWrap> = self
            .contact_digits
            .iter()
            .map(|&d| DigitWrap::new(d, closing_mode(d, input.site)))
            .collect();
        close_until_stopped(&scene, &mut q, &mut wraps, input.setting.close_step, DRY_RUN_TICKS);
        let all = wraps.iter().all(|w| w.stopped_by == Some(StopCause::Object));
        (q, all)
    }
}

/// One pair's pinch shape, shared by its candidate orientations.
struct PairShape {
    pair: OpposablePair,
    s_contact: f32,
    s_open: Vec<f32>,
    /// The pinch line at contact, hand frame.
    pinch: Pinch,
    depth: f32,
    /// Hand-frame joint poses of the shapes the table-top rolls test.
    shapes: Vec<Vec<Pose>>,
}

/// The pad- or side-opposition plan: the pinch path from the posture's
/// open form to the library posture, the search with each candidate tested
/// as it will run (the arm's IK, the reach path with the hand opening from
/// the start state), and the accepted pinch.
pub(crate) fn plan_pinch(
    reach: &ReachCheck,
    posture: &Posture,
    thumb: Digit,
    vf2: &[Digit],
    site: ContactSite,
) -> Result<Found, SearchFailure> {
    let (m, q) = (reach.setting.model, reach.start_state);
    let posture_state = posture.state(m, q);
    let open_state = posture.open_state(m, q);
    let input = PinchInput {
        setting: reach.setting,
        start_state: &open_state,
        posture_state: &posture_state,
        vf1: thumb,
        vf2,
        site,
    };
    let opening = |open: &[f32]| preshape_from(q, m.digit_dof_range().map(|i| (i, open[i])));
    let g = search_pinch_grasp(&input, |t, d, a, open| reach.check(&opening(open), t, d, a))?;
    Ok(Found {
        pair: g.pair,
        face_normal: g.dorsal,
        preferred: g.preferred,
        wrist: g.wrist,
        preshape: opening(&g.open_state),
        approach_m: g.approach_m,
        pinch: Some(PinchPlan {
            geometry: PinchGeometry::new(m, thumb, vf2, site),
            axis: g.axis,
            s_contact: g.s_contact,
            s_open: g.s_open,
            depth_m: g.depth_m,
            posture_state,
            closed_state: g.closed_state,
        }),
    })
}

/// Clearance between the open hand and the object where the approach starts, metres.
pub const APPROACH_CLEARANCE_M: f32 = 0.01;
/// Shortest straight approach of a pinch, metres.
pub const MIN_PINCH_APPROACH_M: f32 = 0.03;

/// Length of a pinch's straight approach along the palm normal: far enough
/// back that the whole open hand starts clear of the object.
pub fn pinch_approach_distance(input: &PinchInput, wrist: &Pose, open: &[f32]) -> f32 {
    let m = input.setting.model;
    let down = -(wrist.rotation * Vec3::Y);
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    m.hand_poses_from_wrist(wrist, open, &mut poses);
    let deepest = m.reach_along(&poses, 0..m.segments.len(), down);
    let shallowest = input.setting.shape.support_point(&input.setting.pose, -down).dot(down);
    (deepest - shallowest + APPROACH_CLEARANCE_M).max(MIN_PINCH_APPROACH_M)
}

/// Samples along the straight final approach, one every this many metres.
pub const APPROACH_SAMPLE_M: f32 = 0.005;

/// Whether the hand, opened to `open`, slides in along `-dorsal` to `wrist`
/// over the approach distance without entering the object. Checked for
/// lateral pinches, whose hand is fully shaped before the approach; a pad
/// grasp goes on opening while it approaches.
fn approach_is_clear(input: &PinchInput, wrist: &Pose, dorsal: Vec3, open: &[f32]) -> bool {
    let m = input.setting.model;
    let dist = pinch_approach_distance(input, &Pose::new(wrist.translation, wrist.rotation), open);
    let n = (dist / APPROACH_SAMPLE_M).ceil() as usize;
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    (1..=n).all(|k| {
        let w = Pose::new(
            wrist.translation + dorsal * (dist * k as f32 / n as f32),
            wrist.rotation,
        );
        m.hand_poses_from_wrist(&w, open, &mut poses);
        (0..m.segments.len()).all(|s| {
            signed_distance(
                &m.segments[s].shape,
                &m.segment_pose(s, &poses),
                input.setting.shape,
                &input.setting.pose,
            ) > 0.0
        })
    })
}

/// How a digit of a pad or side grasp closes: all move toward the posture,
/// except the index of a lateral pinch, which holds still as the anvil.
pub fn closing_mode(digit: Digit, site: ContactSite) -> WrapMode {
    if site == ContactSite::Side && digit != Digit::Thumb {
        WrapMode::Hold
    } else {
        WrapMode::TowardPosture
    }
}

/// Angle between the pinch line of state `q` and the opposition vector `axis`, degrees.
pub fn pinch_alignment_deg(model: &SkeletonModel, geom: &PinchGeometry, wrist: &Pose, q: &[f32], axis: Vec3) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let p = geom.measure(model, wrist, q, &mut poses);
    p.dir.angle_between(axis).to_degrees()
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
                let (first, last) = (table.lengths[0], table.lengths[PINCH_SAMPLES - 1]);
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
