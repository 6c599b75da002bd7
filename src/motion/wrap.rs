//! Closing a digit until it touches (thesis section 4.2.3, power grasp after
//! Buchholz): joints flex proximal to distal, contact is tested on every segment
//! the moving joint carries, and a segment that touches stops the joints
//! proximal to it ("proximal stiffening"). Pure functions over a state vector.

use crate::geometry::contact::{ContactShape, SeparatingAxis, approximate_distance, farther_than, height_above_table};
use crate::geometry::pose::Pose;
use crate::model::anthropometry::DIP_PER_PIP;
use crate::model::skeleton::{Digit, PackedSegment, SkeletonModel};
use serde::{Deserialize, Serialize};

/// A contact is declared when a moving segment comes this close, metres.
pub const CONTACT_GAP_M: f32 = 0.0005;
/// The table top is a contact this close, metres: nearer than an object's
/// [`CONTACT_GAP_M`], so fingertips closing on a thin thing lying there may
/// move along just above the table. It caps every gap `digit_clear_of`
/// tests against the table, Preshape's berths too (2 mm from the object
/// for digits that must not touch it, this from the table).
pub(crate) const TABLE_GAP_M: f32 = 0.00025;
/// Bisection aims the final gap of a touching segment at this, metres.
pub(crate) const TARGET_GAP_M: f32 = 0.00025;
/// A bisection stops early at the first probe whose gap lies between
/// TARGET_GAP_M and this, metres.
pub(crate) const SETTLE_GAP_M: f32 = 0.00035;
/// Most halvings of a closing step when a digit meets something: 0.1 rad / 2^14
/// is 6 microradians, well under a micrometre at a fingertip.
pub(crate) const BISECTION_STEPS: usize = 14;
/// A joint this close to an angle (its posture's, its limit) has reached it, radians.
const REACHED_RAD: f32 = 1e-6;
/// Longest state vector a digit step copies on the stack.
const MAX_STATE: usize = 64;

/// How a digit closes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    /// Fingers: MCP, then PIP with DIP = 2/3 PIP, then DIP alone after stiffening.
    Finger,
    /// Thumb abducted, wrapped like a finger: CMC, MCP, IP in turn.
    ThumbWrapped,
    /// Thumb adducted: MCP and IP extended, CMC flexes until the thumb touches.
    ThumbCmcOnly,
    /// Precision and side grasps: all the digit's joints move together in a
    /// straight line toward the library posture until a segment touches.
    TowardPosture,
    /// The digit keeps its shape (the index as the anvil of a lateral pinch);
    /// it is done at once, stopped by the object if it touches it.
    Hold,
}

/// What stopped a digit's last moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopCause {
    Object,
    Table,
    Limit,
    /// A digit that holds still (a lateral pinch's anvil) and touches nothing.
    Nothing,
}

crate::names::display_by_serde_name!(StopCause);

/// Progress of one digit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DigitWrap {
    pub digit: Digit,
    #[serde(skip)]
    pub mode: WrapMode,
    /// Joint of the chain now flexing (0, 1, 2); 3 when done.
    pub stage: u8,
    /// What stopped the digit, once done.
    pub stopped_by: Option<StopCause>,
    /// Whether a segment touched before the one the moving joint drives (stiffening).
    pub stiffened: bool,
    /// Whether the DIP moved alone, breaking DIP = 2/3 PIP.
    pub coupling_broken: bool,
    /// Each segment's last separating axis from the object, for the next query.
    #[serde(skip)]
    pub axes: [SeparatingAxis; 3],
    /// The wrist and object poses at which the digit's present shape was found
    /// clear by CONTACT_GAP_M (only WrapContact moves a closing digit).
    #[serde(skip)]
    pub clear_at: Option<(Pose, Pose)>,
}

impl DigitWrap {
    pub fn new(digit: Digit, mode: WrapMode) -> Self {
        DigitWrap {
            digit,
            mode,
            stage: 0,
            stopped_by: None,
            stiffened: false,
            coupling_broken: false,
            axes: [SeparatingAxis::default(); 3],
            clear_at: None,
        }
    }
    pub fn done(&self) -> bool {
        self.stage >= 3
    }
}

/// The surroundings a digit closes against.
pub(crate) struct WrapScene<'a> {
    pub model: &'a SkeletonModel,
    /// World pose of the wrist joint.
    pub wrist: Pose,
    pub object: &'a ContactShape,
    pub object_pose: Pose,
    /// Full state of the posture `TowardPosture` digits close toward (empty otherwise).
    pub posture: &'a [f32],
}

impl<'a> WrapScene<'a> {
    /// The scene of a hand in state `q` (arm DOFs give the wrist) against an object.
    pub(crate) fn new(
        model: &'a SkeletonModel,
        base: &Pose,
        q: &[f32],
        object: &'a ContactShape,
        object_pose: Pose,
    ) -> Self {
        WrapScene {
            model,
            wrist: crate::model::arm_ik::wrist_pose(model, base, q),
            object,
            object_pose,
            posture: &[],
        }
    }

    /// The same scene with digits closing toward `posture`.
    pub(crate) fn closing_toward(self, posture: &'a [f32]) -> Self {
        WrapScene { posture, ..self }
    }
}

/// Moves a digit a fraction `f` of the way from `from` toward the scene's posture.
fn toward(scene: &WrapScene, digit: Digit, from: &[f32], f: f32, out: &mut [f32]) {
    out.copy_from_slice(from);
    for i in scene.model.digit_dofs(digit) {
        out[i] = from[i] + (scene.posture[i] - from[i]) * f;
    }
}

/// One closing step of a `TowardPosture` digit: at most `step` radians on any
/// joint; on a contact, bisection for the fraction where the gap is TARGET_GAP_M.
fn toward_posture_tick(scene: &WrapScene, q: &mut [f32], w: &mut DigitWrap, step: f32) {
    if !still_clear(scene, w, q, 0) {
        w.stage = 3;
        w.stopped_by = Some(digit_clearance(scene, w.digit, q, 0).2);
        return;
    }
    let dofs = scene.model.digit_dofs(w.digit);
    let remaining = dofs.map(|i| (scene.posture[i] - q[i]).abs()).fold(0.0, f32::max);
    if remaining < REACHED_RAD {
        // The posture is reached without a touch: go on closing joint by joint
        // (fingers MCP -> PIP -> DIP, the thumb wrapped) until it touches.
        w.mode = if w.digit == Digit::Thumb {
            WrapMode::ThumbWrapped
        } else {
            WrapMode::Finger
        };
        w.stage = 0;
        return;
    }
    let f_hi = (step / remaining).min(1.0);
    let digit = w.digit;
    if let Some((_, _, cause)) = close_by(scene, w, q, 0, (0.0, f_hi), |f, from, trial| {
        toward(scene, digit, from, f, trial)
    }) {
        w.stage = 3;
        w.stopped_by = Some(cause);
    }
}

/// Whether the digit's segments from `from` on are clear of everything by
/// CONTACT_GAP_M in state `q`: known without a query when the last step was
/// found clear with the same wrist and object.
fn still_clear(scene: &WrapScene, w: &mut DigitWrap, q: &[f32], from: usize) -> bool {
    w.clear_at == Some((scene.wrist, scene.object_pose))
        || digit_clear_of(scene, w.digit, q, from, CONTACT_GAP_M, &mut w.axes)
}

/// One closing move of a digit over the parameter range (a, b), `place(x, q,
/// trial)` writing the digit at parameter x into `trial` (a copy of `q`). When
/// the digit stays clear by CONTACT_GAP_M at `b`, `q` takes that step and the
/// result is None. Otherwise bisection finds where its nearest segment (from
/// `from` on) is between TARGET_GAP_M and SETTLE_GAP_M away (or, after
/// BISECTION_STEPS halvings, just over TARGET_GAP_M); `q` stops there and the
/// result is the [`digit_clearance`] it stopped at.
fn close_by(
    scene: &WrapScene,
    w: &mut DigitWrap,
    q: &mut [f32],
    from: usize,
    (mut a, mut b): (f32, f32),
    place: impl Fn(f32, &[f32], &mut [f32]),
) -> Option<(f32, usize, StopCause)> {
    let mut buf = [0f32; MAX_STATE];
    let trial = &mut buf[..q.len()];
    trial.copy_from_slice(q);
    place(b, q, trial);
    if digit_clear_of(scene, w.digit, trial, from, CONTACT_GAP_M, &mut w.axes) {
        q.copy_from_slice(trial);
        w.clear_at = Some((scene.wrist, scene.object_pose));
        return None;
    }
    w.clear_at = None;
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (a + b);
        trial.copy_from_slice(q);
        place(mid, q, trial);
        if !digit_clear_of(scene, w.digit, trial, from, TARGET_GAP_M, &mut w.axes) {
            b = mid;
        } else if digit_clear_of(scene, w.digit, trial, from, SETTLE_GAP_M, &mut w.axes) {
            a = mid;
        } else {
            a = mid;
            break;
        }
    }
    trial.copy_from_slice(q);
    place(a, q, trial);
    q.copy_from_slice(trial);
    Some(digit_clearance(scene, w.digit, q, from))
}

/// World poses of segments `from..3` of a digit in state `q`, with their
/// chain index and the gap between their bounding sphere and the object's (a
/// lower bound on their distance to the object).
fn digit_segments<'s>(
    scene: &'s WrapScene,
    digit: Digit,
    q: &'s [f32],
    from: usize,
) -> impl Iterator<Item = (usize, &'s PackedSegment, Pose, f32)> + 's {
    let m = scene.model;
    let chain = &m.digits[digit.row()];
    let mut pose = scene.wrist;
    (0..3).filter_map(move |k| {
        let j = chain.joints[k];
        pose = pose.mul(&m.local_pose(j, q));
        if k < from {
            return None;
        }
        let seg = m.packed_segment(chain.segments[k]);
        let sp = pose.mul(&seg.local);
        let spheres_gap = (sp.translation - scene.object_pose.translation).length()
            - seg.shape.bounding_radius()
            - scene.object.bounding_radius();
        Some((k, seg, sp, spheres_gap))
    })
}

/// Nearest obstacle of segments k..3 of a digit: (clearance m, segment 0..2,
/// cause). The clearance is [`approximate_distance`]'s: within 0.2% (a
/// micrometre at the contact gap).
pub(crate) fn digit_clearance(scene: &WrapScene, digit: Digit, q: &[f32], from: usize) -> (f32, usize, StopCause) {
    let mut best = (f32::INFINITY, from, StopCause::Object);
    for (k, seg, sp, spheres_gap) in digit_segments(scene, digit, q, from) {
        // A segment that cannot come nearer than the best so far needs no query.
        if spheres_gap < best.0 {
            let d_obj = approximate_distance(&seg.shape, &sp, scene.object, &scene.object_pose);
            if d_obj < best.0 {
                best = (d_obj, k, StopCause::Object);
            }
        }
        let d_tab = height_above_table(&seg.shape, &sp);
        if d_tab < best.0 {
            best = (d_tab, k, StopCause::Table);
        }
    }
    best
}

/// Whether segments k..3 of a digit are all more than `gap` metres from the
/// object and the table: [`digit_clearance`] > `gap`, decided by threshold
/// queries ([`farther_than`]) that stop as soon as the answer is certain,
/// starting from each segment's last separating axis in `axes`.
pub(crate) fn digit_clear_of(
    scene: &WrapScene,
    digit: Digit,
    q: &[f32],
    from: usize,
    gap: f32,
    axes: &mut [SeparatingAxis; 3],
) -> bool {
    digit_segments(scene, digit, q, from).all(|(k, seg, sp, spheres_gap)| {
        height_above_table(&seg.shape, &sp) > gap.min(TABLE_GAP_M)
            && (spheres_gap > gap || farther_than(&seg.shape, &sp, scene.object, &scene.object_pose, gap, &mut axes[k]))
    })
}

/// Sets the flexion of stage `k` to `angle`, moving a coupled DIP along.
fn set_stage_angle(model: &SkeletonModel, w: &DigitWrap, q: &mut [f32], k: usize, angle: f32) {
    let i = model.flexion_dof(w.digit, k);
    let delta = angle - q[i];
    q[i] = angle;
    if w.mode == WrapMode::Finger && k == 1 && !w.coupling_broken {
        let d = model.flexion_dof(w.digit, 2);
        q[d] = model.dof(d).clamp(q[d] + DIP_PER_PIP * delta);
    }
}

fn on_contact(w: &mut DigitWrap, touched: usize, cause: StopCause) {
    let k = w.stage as usize;
    if touched > k {
        w.stiffened = true;
    }
    if w.mode == WrapMode::ThumbCmcOnly || touched == 2 {
        w.stage = 3;
        w.stopped_by = Some(cause);
        return;
    }
    w.stage = touched as u8 + 1;
    if w.mode == WrapMode::Finger && w.stage == 2 {
        // The middle phalanx touched: the PIP stiffens and the DIP goes on alone.
        w.coupling_broken = true;
    }
}

/// Advances one digit by at most `step` radians of its moving joint.
pub(crate) fn wrap_tick(scene: &WrapScene, q: &mut [f32], w: &mut DigitWrap, step: f32) {
    if w.done() {
        return;
    }
    match w.mode {
        WrapMode::TowardPosture => return toward_posture_tick(scene, q, w, step),
        WrapMode::Hold => {
            w.stage = 3;
            w.stopped_by = Some(if digit_clear_of(scene, w.digit, q, 0, CONTACT_GAP_M, &mut w.axes) {
                StopCause::Nothing
            } else {
                digit_clearance(scene, w.digit, q, 0).2
            });
            return;
        }
        _ => {}
    }
    let m = scene.model;
    let k = w.stage as usize;
    if !still_clear(scene, w, q, k) {
        let (_, touched, cause) = digit_clearance(scene, w.digit, q, k);
        on_contact(w, touched, cause);
        return;
    }
    let i = m.flexion_dof(w.digit, k);
    let dof = m.dof(i);
    let lo = q[i];
    if lo >= dof.max - REACHED_RAD {
        w.stage = if w.mode == WrapMode::ThumbCmcOnly {
            3
        } else {
            w.stage + 1
        };
        if w.done() {
            w.stopped_by = Some(StopCause::Limit);
        }
        return;
    }
    let hi = (lo + step).min(dof.max);
    let shape = w.clone();
    if let Some((_, touched, cause)) = close_by(scene, w, q, k, (lo, hi), |angle, _, trial| {
        set_stage_angle(m, &shape, trial, k, angle)
    }) {
        on_contact(w, touched, cause);
    }
}

/// Largest closing step of a digit's moving joint in one tick, radians (the
/// thesis's 0.1 rad increments).
pub const MAX_CLOSE_STEP_RAD: f32 = 0.1;

/// The closing step of one tick of `dt` seconds at `close_speed` radians per
/// second, at most [`MAX_CLOSE_STEP_RAD`].
pub fn close_step(close_speed: f32, dt: f32) -> f32 {
    (close_speed * dt).min(MAX_CLOSE_STEP_RAD)
}

/// One tick of closing: each digit of `wraps` takes its step of at most
/// `step` radians ([`wrap_tick`]), in order. WrapContact runs this each tick.
pub(crate) fn close_tick(scene: &WrapScene, q: &mut [f32], wraps: &mut [DigitWrap], step: f32) {
    for w in wraps.iter_mut() {
        wrap_tick(scene, q, w, step);
    }
}

/// Closes the digits as WrapContact does, tick after tick, until every one
/// has stopped or `max_ticks` have run (planning's dry run of a grasp).
pub(crate) fn close_until_stopped(
    scene: &WrapScene,
    q: &mut [f32],
    wraps: &mut [DigitWrap],
    step: f32,
    max_ticks: usize,
) {
    for _ in 0..max_ticks {
        if wraps.iter().all(DigitWrap::done) {
            break;
        }
        close_tick(scene, q, wraps, step);
    }
}

/// A segment this close to the object at the end counts as a contact, and
/// every virtual finger's member of a `grasped` hand is, metres.
pub const CONTACT_REPORT_M: f32 = 0.001;

/// The gap between the object and a virtual finger's member (`None`: the
/// palm; a digit: the nearest of its segments), the joints at world
/// `poses`, metres: what a `grasped` hand needs within
/// [`CONTACT_REPORT_M`] of every member.
pub(crate) fn member_gap(
    model: &SkeletonModel,
    poses: &[Pose],
    digit: Option<Digit>,
    object: &ContactShape,
    object_pose: &Pose,
) -> f32 {
    let gap = |k: usize| {
        approximate_distance(
            &model.segments[k].shape,
            &model.segment_pose(k, poses),
            object,
            object_pose,
        )
    };
    match digit {
        None => gap(model.palm),
        Some(d) => model.digits[d.row()]
            .segments
            .iter()
            .map(|&k| gap(k))
            .fold(f32::INFINITY, f32::min),
    }
}

/// Most travel of a digit DOF in a dry-run closing, radians (a digit stops
/// long before): 400 ticks at the default 0.1 rad step.
const DRY_RUN_TRAVEL_RAD: f32 = 40.0;

/// The ticks a dry-run closing at `step` radians a tick may take
/// ([`close_until_stopped`]'s bound).
pub(crate) fn dry_run_ticks(step: f32) -> usize {
    (DRY_RUN_TRAVEL_RAD / step).ceil().clamp(1.0, 1.0e6) as usize
}

/// Whether stopped digit `d` is on the object: the object stopped it, or
/// the table or a joint limit did while it touches the object too
/// (`touches`: within the report's contact distance; a finger wrapped
/// round a thin box whose tip curls past the far edge to its limit, its
/// proximal segments on the box, holds).
pub(crate) fn on_the_object(d: &DigitWrap, touches: impl Fn(Digit) -> bool) -> bool {
    match d.stopped_by {
        Some(StopCause::Object) => true,
        Some(StopCause::Table | StopCause::Limit) => touches(d.digit),
        _ => false,
    }
}

/// Whether the stopped digits `wraps` hold the object in opposition: a VF2
/// finger on it and, when `thumb_opposes` (pad and side grasps), the thumb
/// too. A digit is on it when the object stopped it, or the table or a
/// joint limit did with the digit touching the object too (`touches`: the
/// fingertips of a palm grasp from above meet the table behind a bar lying
/// there; [`on_the_object`]). Else, in
/// words, what each digit stopped on.
pub(crate) fn opposition_held(
    wraps: &[DigitWrap],
    thumb_opposes: bool,
    touches: impl Fn(Digit) -> bool,
) -> Result<(), String> {
    let on = |d: &DigitWrap| on_the_object(d, &touches);
    let vf2 = wraps.iter().any(|d| d.digit != Digit::Thumb && on(d));
    let thumb = !thumb_opposes || wraps.iter().any(|d| d.digit == Digit::Thumb && on(d));
    if vf2 && thumb {
        return Ok(());
    }
    let stops: Vec<String> = wraps
        .iter()
        .map(|d| {
            let by = d.stopped_by.map_or("nothing".to_string(), |c| c.to_string());
            format!("{} by {by}", d.digit)
        })
        .collect();
    Err(format!(
        "the digits closed without opposing each other on the object: {}",
        stops.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;
    use glam::Vec3;

    /// Opposition: a finger the object stopped holds; one the table or a
    /// joint limit stopped (its tip curled past a thin box's far edge, its
    /// proximal segments on the box) holds only while it touches the object
    /// too; pad and side grasps need the thumb on it as well.
    #[test]
    fn a_finger_on_the_table_or_at_a_limit_holds_only_touching_the_object() {
        let stopped = |digit, cause| DigitWrap {
            stopped_by: Some(cause),
            ..DigitWrap::new(digit, WrapMode::Finger)
        };
        let palm = [
            stopped(Digit::Index, StopCause::Table),
            stopped(Digit::Thumb, StopCause::Object),
        ];
        assert!(opposition_held(&palm, false, |d| d == Digit::Index).is_ok());
        let off = opposition_held(&palm, false, |_| false).unwrap_err();
        assert!(off.contains("index by table, thumb by object"), "{off}");
        let limit = [
            stopped(Digit::Index, StopCause::Limit),
            stopped(Digit::Thumb, StopCause::Object),
        ];
        assert!(opposition_held(&limit, false, |_| true).is_ok());
        let off = opposition_held(&limit, false, |d| d == Digit::Thumb).unwrap_err();
        assert!(off.contains("index by limit, thumb by object"), "{off}");
        let pinch = [
            stopped(Digit::Thumb, StopCause::Table),
            stopped(Digit::Index, StopCause::Object),
        ];
        assert!(opposition_held(&pinch, true, |_| false).is_err());
        assert!(opposition_held(&pinch, true, |d| d == Digit::Thumb).is_ok());
    }

    /// A flat hand resting palm down on the table closes its index with nothing
    /// to hold: the finger stops on the table, 0.25 to 0.35 mm above its top.
    #[test]
    fn a_finger_that_meets_the_table_stops_there() {
        let model = typical_adult(Side::Right);
        let wrist = crate::model::hand::start_pose(&model, (0.3, 0.2), 0.0);
        let far_object = ContactShape::Sphere { radius: 0.01 };
        let scene = WrapScene {
            model: &model,
            wrist,
            object: &far_object,
            object_pose: Pose::from_translation(Vec3::new(5.0, 1.0, 5.0)),
            posture: &[],
        };
        let mut q = model.neutral_state();
        let mut w = DigitWrap::new(Digit::Index, WrapMode::Finger);
        for _ in 0..200 {
            wrap_tick(&scene, &mut q, &mut w, 0.05);
        }
        assert!(w.done());
        assert_eq!(w.stopped_by, Some(StopCause::Table));
        let (gap, _, cause) = digit_clearance(&scene, Digit::Index, &q, 0);
        assert_eq!(cause, StopCause::Table);
        // The bisection settles between the target gap and the settling gap.
        assert!(
            (TARGET_GAP_M..=SETTLE_GAP_M).contains(&gap),
            "clearance to the table {gap} m"
        );
        assert!(model.limit_violations(&q, 1e-6) == 0);
    }
}
