//! What every grasp search shares: the hand, arm and object it works on
//! (`GraspSetting`), the checks a candidate must pass before it is accepted
//! (`ReachCheck`: the arm's IK at the grasp pose, the reach path clear of
//! the object), why candidates are refused and why a search fails (`Tally`),
//! and the ranking's cost of rotation.

use crate::geometry::contact::{ContactShape, SeparatingAxis, farther_than, height_above_table};
use crate::geometry::pose::Pose;
use crate::geometry::shapes::{OpposablePair, RESTING_HEIGHT_M, opposable_pairs};
use crate::knowledge::FacePreference;
use crate::model::arm_solver::{ArmMiss, ArmSolver, Tracked};
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::model::trunk::{Trunk, lean_toward};
use crate::motion::preshape::{PreshapeDof, preshape_progress, preshape_tick};
use crate::motion::trajectory::{ReachSpec, TIMING_SAMPLES, TURN_ENDS, Trajectory, via_rotations};
use crate::motion::wrap::WrapScene;
use crate::plan::output::{PinchPlan, SwivelPlan};
use glam::Vec3;

/// Metres of wrist travel one radian of hand rotation costs in the ranking.
pub(crate) const ROTATION_COST_M_PER_RAD: f32 = 0.1;
/// Metres of wrist travel a unit of arm comfort is worth in the ranking
/// (comfort 1: every arm DOF mid-range; 0: one at a limit).
pub(crate) const COMFORT_COST_M: f32 = 0.1;

/// A direction with at most this horizontal component is up or down: a hand
/// whose back faces so comes from above (or below), not round a side.
const FROM_ABOVE_XZ: f32 = 0.5;
/// How far past square to the direction toward the hand a back may face and
/// still count as on the near side (a cosine).
const FAR_SIDE_TOLERANCE: f32 = 1e-3;

/// A face whose outward normal is at least this near vertical (its `y`, up
/// or down) lies on the table when its object rests there: the searches
/// never put the hand there.
pub(crate) const RESTING_FACE_Y: f32 = 0.7;

/// Why no pair can be grasped, with the search's notes on each candidate.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SearchFailure {
    /// No candidate's wrist pose is within the arm's reach.
    #[error("{0}")]
    Unreachable(String),
    /// Wider than the hand spans.
    #[error("{0}")]
    TooWide(String),
    /// Narrower than the posture can pinch.
    #[error("{0}")]
    TooNarrow(String),
    /// Every pose would touch the object with a part that must not, or the
    /// table; or at some pose the arm can take the hand failed (its reach
    /// path enters the object or the table, its grasp would not hold).
    #[error("{0}")]
    Blocked(String),
    /// Within reach, but the arm's IK meets none of the candidates.
    #[error("{0}")]
    NoArmPosture(String),
}

/// What a search met among its candidates, to name its failure when none is
/// accepted.
#[derive(Debug, Default)]
pub(crate) struct Tally {
    /// Why candidates or pairs were passed over, in the order first met,
    /// each with how many it held back.
    pub notes: Vec<(String, usize)>,
    /// Some pair's width fits the hand (its spread, the pinch's range).
    pub fits: bool,
    /// Of the pairs that did not fit, one was too wide for the hand; and one
    /// too narrow for the posture.
    pub too_wide: bool,
    pub too_narrow: bool,
    /// Some candidate's wrist pose was within the arm's reach.
    pub reaches: bool,
    /// Candidates no pose of the hand placed clear of the object and the table.
    pub blocked: usize,
    /// Candidates refused by the reach check or by their dry run; and of
    /// those, for their path, a grasp pose in the table, or the dry run's
    /// closing (a digit or the palm off the object, a pinch line off): what
    /// the hand could not do there, not where the arm could not go.
    pub refused: usize,
    pub hand_refused: usize,
}

impl Tally {
    /// Counts a candidate the reach check refused, and notes why.
    pub(crate) fn refuse(&mut self, pair: &OpposablePair, why: Refusal) {
        self.refused += 1;
        self.hand_refused += usize::from(matches!(
            why,
            Refusal::PathThroughObject
                | Refusal::PathThroughTable
                | Refusal::PoseInTable
                | Refusal::NotHeld { .. }
                | Refusal::PinchLineOff { .. }
        ));
        self.note(format!("{}: {why}", pair.id));
    }

    /// Notes why a candidate or pair was passed over; the same reason
    /// again counts once more.
    pub(crate) fn note(&mut self, why: String) {
        match self.notes.iter_mut().find(|(n, _)| *n == why) {
            Some((_, count)) => *count += 1,
            None => self.notes.push((why, 1)),
        }
    }

    /// The search's failure after `candidates` candidates were ranked and
    /// none accepted: too wide or too narrow when no pair fits (blocked when
    /// none got as far as a width), blocked when no candidate could be placed
    /// or some candidate the arm can take there enters the object or the
    /// table on its way or would not hold (the hand failed where the arm
    /// can bring it, whatever the arm refused elsewhere), unreachable when
    /// no wrist pose is within reach, else no arm posture (the arm refused
    /// every candidate it was asked).
    pub(crate) fn failure(self, candidates: usize) -> SearchFailure {
        let why = self
            .notes
            .iter()
            .map(|(n, count)| match count {
                1 => n.clone(),
                _ => format!("{n} ({count} times)"),
            })
            .collect::<Vec<_>>()
            .join("; ");
        if !self.fits {
            if self.too_narrow {
                SearchFailure::TooNarrow(why)
            } else if self.too_wide {
                SearchFailure::TooWide(why)
            } else {
                SearchFailure::Blocked(why)
            }
        } else if candidates == 0 || (!self.reaches && self.blocked == candidates) {
            SearchFailure::Blocked(why)
        } else if !self.reaches {
            SearchFailure::Unreachable(why)
        } else if self.hand_refused > 0 {
            SearchFailure::Blocked(why)
        } else {
            SearchFailure::NoArmPosture(why)
        }
    }
}

/// The hand, arm and object a grasp search works on.
#[derive(Clone, Copy)]
pub(crate) struct GraspSetting<'a> {
    pub model: &'a SkeletonModel,
    /// Shoulder base frame, world, with the trunk upright.
    pub base: Pose,
    /// How far the trunk may lean toward the object, carrying the base.
    pub trunk: Trunk,
    pub start_wrist: Pose,
    pub shape: &'a ContactShape,
    pub pose: Pose,
    /// Which faces the task favours.
    pub prefer: FacePreference,
    /// A digit's closing step per tick, radians: the dry runs close as
    /// WrapContact will.
    pub close_step: f32,
    /// The digits that close (Preshape keeps them [`crate::motion::wrap::CONTACT_GAP_M`]
    /// off the object and the table while shaping, the others
    /// [`crate::motion::preshape::NON_CONTACT_CLEARANCE_M`]).
    pub closing: &'a [Digit],
}

/// Why a search skipped a candidate it found otherwise graspable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub(crate) enum Refusal {
    /// No arm posture within the limits meets the wrist pose.
    #[error("no arm posture: {0}")]
    NoArmPosture(ArmMiss),
    /// The arm, tracking the reach path from the start posture, cannot
    /// follow it within its limits without a swing.
    #[error("the arm cannot follow the reach path: {0}")]
    ArmPath(ArmMiss),
    /// The reach path to it carries the hand through the object.
    #[error("the reach path takes the hand through the object")]
    PathThroughObject,
    /// The reach path to it sweeps a segment through the table top.
    #[error("the reach path takes the hand through the table")]
    PathThroughTable,
    /// At the grasp pose itself the shaped hand is in the table (a finger
    /// pointing down into it): the candidate's own geometry, found without
    /// a reach path.
    #[error("the hand at the grasp pose is in the table")]
    PoseInTable,
    /// The pinch closes with every digit on the object, but its closed
    /// pinch line is further than the 5 degrees a pinch may be from its
    /// opposition vector, even turned onto it.
    #[error("the closed pinch line lies {off_deg:.0} degrees off the opposition vector")]
    PinchLineOff { off_deg: f32 },
    /// Closed at the grasp pose, not every digit (or the palm) ends on the
    /// object.
    #[error("the grasp would not hold: {reason}")]
    NotHeld {
        reason: String,
        /// A digit short of the object stopped on the table.
        on_table: bool,
    },
}

impl Refusal {
    /// Whether the arm, on its way, cannot hold the orientations the
    /// reach path turns the hand through (a limit or a swing), which
    /// another turn may mend.
    pub(crate) fn is_arm_turn(&self) -> bool {
        matches!(self, Refusal::ArmPath(ArmMiss::Limits { .. } | ArmMiss::Swing { .. }))
    }
}

/// How far below the table top planning lets a segment go on the reach
/// path, and into the object on the final approach, metres: a touch, well
/// inside the 0.5 mm a `grasped` hand may reach.
pub(crate) const PLAN_TOLERANCE_M: f32 = 2e-4;

/// What the reach check of a candidate gives: the default reach path to it
/// (None for an edited path) and the hand's state when it arrives there
/// ([`ReachCheck::arrival_state`]; None for an edited path taken as given).
pub(crate) type Reached = (Option<Trajectory>, Option<Vec<f32>>);

/// What each degree of the trunk's lean costs a candidate's comfort (whose
/// scale runs from 1, every DOF mid-range, to 0, one at a limit): the least
/// lean, 10 degrees, ten times as much as a DOF moved from mid-range to its
/// limit (1 m of ranking cost), so a candidate that needs a lean ranks
/// after nearly every upright one of its face kind (the task's preferred
/// faces still rank first), the least lean first: a seated person leans
/// only where the arm alone does not reach.
pub(crate) const LEAN_DISCOMFORT_PER_DEG: f32 = 1.0;

impl GraspSetting<'_> {
    /// Whether the hand stays out of the object and above the table along
    /// the reach `path`: on every tick (`tick_s`) the wrist moves on and the
    /// digits move from `start` (the start state) toward the planned shape
    /// by Preshape's own tick ([`preshape_tick`]: 0.1 rad steps toward their
    /// share of the shape, due over the whole reach or,
    /// `shaped_before_approach` (a palm grasp, a lateral pinch), over the
    /// path before the approach, in shape a tick early; a step that would
    /// bring a digit within its berth of the object or the table refused,
    /// digit by digit), and the hand must be clear as each tick shows it.
    ///
    /// The object, over the whole path: the path fails where the wrist's
    /// move takes the hand into the object (on the final straight approach,
    /// which ends at the object, more than [`PLAN_TOLERANCE_M`] into it: a
    /// pad grasp's thumb, still opening as the hand comes in, would
    /// otherwise sweep into a glass's near side). Ticks where
    /// the whole hand is out of the object's bounding sphere cost one
    /// distance; segments out of it, one each.
    ///
    /// The table, over the whole path, approach included: no segment more
    /// than [`PLAN_TOLERANCE_M`] below the top (an opening hand that
    /// descends onto a low object would sweep its fingertips through it).
    /// Ticks where the wrist is higher than the hand reaches cost nothing.
    ///
    /// The hand's state when the reach ends, as Preshape leaves it (a step
    /// it refused short of the shape stays refused), or why the path fails.
    pub(crate) fn reach_clearance(
        &self,
        path: &Trajectory,
        tick_s: f32,
        shaped_before_approach: bool,
        start: &[f32],
        preshape: &[PreshapeDof],
    ) -> Result<Vec<f32>, Refusal> {
        let m = self.model;
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let mut q = start.to_vec();
        let mut axes = vec![SeparatingAxis::default(); m.segments.len()];
        let object_radius = self.shape.bounding_radius();
        let reach = m.hand_reach();
        let clear_above = reach + object_radius;
        let radii: Vec<f32> = m.segments.iter().map(|s| s.shape.bounding_radius()).collect();
        let ticks = (path.duration / tick_s).ceil() as usize;
        for k in 1..ticks {
            let t = k as f32 * tick_s;
            let progress = preshape_progress(path, t + tick_s, shaped_before_approach);
            let wrist = path.pose_at(t);
            let scene = WrapScene {
                model: m,
                wrist,
                object: self.shape,
                object_pose: self.pose,
                posture: &[],
            };
            preshape_tick(&scene, &mut q, preshape, progress, self.closing);
            let near_object = wrist.translation.distance(self.pose.translation) <= clear_above;
            // The final approach ends at the object: there a touch is no step in.
            let gap = if path.s_at(t) < path.approach_s {
                0.0
            } else {
                -PLAN_TOLERANCE_M
            };
            let near_table = wrist.translation.y <= reach;
            // One pass over the segments at one forward kinematics: the
            // object first (its refusal wins), then the table.
            let mut clear = |q: &[f32]| {
                if !(near_object || near_table) {
                    return Ok(());
                }
                m.hand_poses_from_wrist(&wrist, q, &mut poses);
                let mut below = false;
                for (s, (axis, radius)) in axes.iter_mut().zip(&radii).enumerate() {
                    let pose = m.segment_pose(s, &poses);
                    let shape = &m.segments[s].shape;
                    if near_object
                        && pose.translation.distance(self.pose.translation) <= radius + object_radius
                        && !farther_than(shape, &pose, self.shape, &self.pose, gap, axis)
                    {
                        return Err(Refusal::PathThroughObject);
                    }
                    below |= near_table && height_above_table(shape, &pose) < -PLAN_TOLERANCE_M;
                }
                if below { Err(Refusal::PathThroughTable) } else { Ok(()) }
            };
            // What the tick shows is the hand after Preshape's steps.
            clear(&q)?;
        }
        Ok(q)
    }

    /// How far the wrist reaches from where the shoulder sits upright:
    /// shoulder to wrist with the elbow straight, and as far as the trunk's
    /// lean carries the shoulder, metres.
    pub(crate) fn arm_reach(&self) -> f32 {
        let m = self.model;
        let arm = m.joints[m.arm_joints[1]].offset.length() + m.joints[m.arm_joints[2]].offset.length();
        arm + self.trunk.shift(self.trunk.max_lean_rad, Vec3::X).length()
    }
    /// The shoulder joint's centre, world.
    pub(crate) fn shoulder(&self) -> Vec3 {
        self.base
            .transform_point(self.model.joints[self.model.arm_joints[0]].offset)
    }
    /// The object's three opposable pairs (cylinder radial pairs face the hand's start).
    pub(crate) fn pairs(&self) -> Vec<OpposablePair> {
        opposable_pairs(self.shape, &self.pose, self.start_wrist.translation)
    }
    /// Whether the object rests on the table.
    pub(crate) fn resting(&self) -> bool {
        crate::geometry::contact::height_above_table(self.shape, &self.pose) < RESTING_HEIGHT_M
    }
    /// Whether a hand whose back faces `n` comes from the hand's side or from
    /// above, not round the object's far side.
    pub(crate) fn approaches_from_near_side(&self, n: Vec3) -> bool {
        let horizontal = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        let to_hand = horizontal(self.start_wrist.translation - self.pose.translation);
        horizontal(n).length() <= FROM_ABOVE_XZ || horizontal(n).dot(to_hand) >= -FAR_SIDE_TOLERANCE * to_hand.length()
    }
}

/// The test every candidate of a search must pass, as it will run: some arm
/// posture within the limits meets its wrist pose (the closed-form solver),
/// and on the default reach path to it the arm tracks every tick from the
/// start posture (with look-ahead where it must) and the hand, shaping from
/// the start state toward the candidate's preshape, stays out of the object
/// and the table. An edited path is the scene's own: its arm is taken as
/// given, and its hand's clearance checked only when `clear_edited_path`.
pub(crate) struct ReachCheck<'a> {
    pub setting: GraspSetting<'a>,
    /// The arm's closed-form solver.
    pub solver: &'a ArmSolver,
    /// The hand's state at the start pose.
    pub start_state: &'a [f32],
    /// The scene's control points (empty: the default parabola).
    pub path: &'a [Vec3],
    pub timing: PlanTiming,
    /// Whether the hand is shaped before the approach (a palm grasp, a
    /// lateral pinch; a pad pinch whose tips, opening while it moves in,
    /// would sweep through the table), else over the whole reach.
    pub shaped_before_approach: bool,
    /// Whether an edited path must carry the hand clear of the object and
    /// the table (else it is taken as given).
    pub clear_edited_path: bool,
}

impl ReachCheck<'_> {
    /// The arm's comfort at the wrist pose `wrist` (world): its natural
    /// posture's ([`ArmSolver::solve_natural_scored`]), or why no posture
    /// meets it. One solve: the cheap first test of a candidate.
    ///
    /// A pose the arm meets only with the trunk leaned ([`ReachCheck::lean_for`])
    /// is met there, its comfort less [`LEAN_DISCOMFORT_PER_DEG`] for each
    /// degree of lean.
    pub(crate) fn arm_comfort(&self, wrist: &Pose) -> Result<f32, Refusal> {
        let natural = |shift: Vec3| {
            self.solver
                .solve_natural_scored(&self.to_shoulder_at_grasp(shift).mul(wrist))
                .map(|(_, comfort)| comfort)
        };
        natural(Vec3::ZERO).or_else(|miss| {
            let shift = self.lean_for(wrist);
            if shift == Vec3::ZERO {
                return Err(Refusal::NoArmPosture(miss));
            }
            let lean_deg = self.setting.trunk.lean_of(shift).to_degrees();
            natural(shift)
                .map(|comfort| comfort - LEAN_DISCOMFORT_PER_DEG * lean_deg)
                .map_err(Refusal::NoArmPosture)
        })
    }

    /// Where the trunk's lean carries the shoulder for the arm to meet the
    /// grasp pose `wrist` (world): nowhere where the arm meets it upright;
    /// else the least of [`Trunk::leans`] toward it (in plan view, from in
    /// front of the shoulder) at which the arm does; else nowhere (the arm
    /// does not meet it, and says why upright). A function of the pose
    /// alone, so the reach path built for a pose and every check of it lean
    /// alike (a candidate's comfort is scored before the search lifts it
    /// clear of the object, so its placed pose may lean where its first did
    /// not).
    pub(crate) fn lean_for(&self, wrist: &Pose) -> Vec3 {
        if self.meets(wrist, Vec3::ZERO) {
            return Vec3::ZERO;
        }
        self.least_lean(wrist)
    }

    /// Whether some arm posture meets `wrist` with the shoulder carried by `shift`.
    fn meets(&self, wrist: &Pose, shift: Vec3) -> bool {
        self.solver
            .reaches(&self.to_shoulder_at_grasp(shift).mul(wrist))
            .is_ok()
    }

    /// [`ReachCheck::lean_for`] of a pose the arm does not meet upright: the
    /// least lean at which it does, else nowhere.
    fn least_lean(&self, wrist: &Pose) -> Vec3 {
        let (base, trunk) = (&self.setting.base, &self.setting.trunk);
        let forward = base.rotation * Vec3::X;
        let Some(toward) = lean_toward(self.setting.shoulder(), wrist.translation, forward) else {
            return Vec3::ZERO;
        };
        trunk
            .leans()
            .map(|lean| trunk.shift(lean, toward))
            .find(|&shift| self.meets(wrist, shift))
            .unwrap_or(Vec3::ZERO)
    }

    /// The default reach path's inputs for a grasp at `end`, approached
    /// along `approach_dir` over `approach_distance` metres.
    pub(crate) fn spec(&self, end: &Pose, approach_dir: Vec3, approach_distance: f32) -> ReachSpec {
        ReachSpec {
            start: self.setting.start_wrist,
            end: *end,
            apex_height: self.timing.apex_height_m,
            approach_distance,
            approach_dir,
            duration: self.timing.reach_s,
            lift_off: false,
            shoulder_shift: self.lean_for(end),
        }
    }

    /// World to the shoulder's frame with the trunk leaned to carry the
    /// shoulder by `shift`.
    fn to_shoulder_at_grasp(&self, shift: Vec3) -> Pose {
        let base = &self.setting.base;
        let leaned = Pose::new(base.translation + shift, base.rotation);
        self.solver.shoulder_frame(&leaned).inverse()
    }

    /// Whether a candidate wrist pose `target`, approached along
    /// `approach_dir` over `approach_distance`, with the hand shaping into
    /// `preshape`, is reached cleanly, with the default reach path that
    /// does it (None for an edited path, the scene's own) and the hand's
    /// state on arrival there ([`ReachCheck::arrival_state`]; None for an
    /// edited path taken as given); else why not.
    pub(crate) fn check(
        &self,
        preshape: &[PreshapeDof],
        target: &Pose,
        approach_dir: Vec3,
        approach_distance: f32,
    ) -> Result<Reached, Refusal> {
        self.solver
            .reaches(&self.to_shoulder_at_grasp(self.lean_for(target)).mul(target))
            .map_err(Refusal::NoArmPosture)?;
        if !self.path.is_empty() {
            if !self.clear_edited_path {
                return Ok((None, None));
            }
            let tick = self.timing.tick_s;
            let path = Trajectory::edited(&self.spec(target, approach_dir, approach_distance), self.path, tick);
            return self.arrival_state(&path, preshape).map(|q| (None, Some(q)));
        }
        self.default_path(target, approach_dir, approach_distance, Some(preshape), true)
            .map(|(path, arrival)| (Some(path), arrival))
    }

    /// The default reach path to `target` that the arm follows and, given
    /// the `preshape`, that carries the shaping hand clear: the parabola
    /// with the shortest turn or, where the arm cannot hold the
    /// orientations that turn passes through (a limit or a swing on the
    /// way) and `bend`, the first turn bent toward one of
    /// [`via_rotations`] that passes; else why the first bent turn the arm
    /// follows fails (its hand's path), or why the shortest does. With the
    /// path, the hand's state on arrival (given a `preshape`).
    pub(crate) fn default_path(
        &self,
        target: &Pose,
        approach_dir: Vec3,
        approach_distance: f32,
        preshape: Option<&[PreshapeDof]>,
        bend: bool,
    ) -> Result<(Trajectory, Option<Vec<f32>>), Refusal> {
        let passes = |path: &Trajectory| {
            self.arm_follows(path, target)?;
            preshape.map(|p| self.arrival_state(path, p)).transpose()
        };
        let spec = self.spec(target, approach_dir, approach_distance);
        let mut path = Trajectory::reach(&spec);
        match passes(&path) {
            // A hand that starts beside the object or low on the table: it
            // lifts straight off first.
            Err(why @ (Refusal::PathThroughObject | Refusal::PathThroughTable)) => {
                let lifted = Trajectory::reach(&ReachSpec { lift_off: true, ..spec });
                passes(&lifted).map(|arrival| (lifted, arrival)).map_err(|_| why)
            }
            Err(why) if bend && why.is_arm_turn() => {
                // Why the first bent turn the arm follows fails, else the shortest's.
                let mut refused = None;
                for via in via_rotations(path.start_rotation, path.end_rotation) {
                    path.via_rotation = Some(via);
                    match passes(&path) {
                        Ok(arrival) => return Ok((path, arrival)),
                        Err(e) if !e.is_arm_turn() => refused = refused.or(Some(e)),
                        Err(_) => {}
                    }
                }
                Err(refused.unwrap_or(why))
            }
            passed => passed.map(|arrival| (path, arrival)),
        }
    }

    /// Whether the arm follows the default reach path to `target` (its
    /// turn bent where it must, when `bend`): the arm's part of
    /// [`ReachCheck::check`]'s path checks alone, a cheap first test of a
    /// candidate.
    pub(crate) fn arm_follows_default(
        &self,
        target: &Pose,
        approach_dir: Vec3,
        approach_distance: f32,
        bend: bool,
    ) -> Result<(), Refusal> {
        if !self.path.is_empty() {
            // An edited path's arm is taken as given.
            return Ok(());
        }
        self.default_path(target, approach_dir, approach_distance, None, bend)
            .map(|_| ())
    }

    /// The default reach `path` (ending at `end`) timed for the arm: for
    /// each of [`TURN_ENDS`] (where the hand has turned), the arm tracked
    /// from the start posture over even steps of s gives each step's
    /// largest DOF change, and [`Trajectory::retime_for`] the time law whose
    /// fastest DOF turns slowest. Of these, the one with the slowest fastest
    /// DOF that passes the tick-by-tick checks again (the arm, and the hand's
    /// clearance as it shapes) wins; the path as planned (its own turn and
    /// timing, already checked) is one of them.
    pub(crate) fn timed_for_the_arm(&self, path: &Trajectory, end: &Pose, preshape: &[PreshapeDof]) -> Trajectory {
        let Ok(planned) = self.arrival_state(path, preshape) else {
            return path.clone();
        };
        let mut timings: Vec<(f32, Trajectory)> = Vec::with_capacity(TURN_ENDS.len());
        for turned_by in TURN_ENDS {
            let mut timed = path.clone();
            timed.rotation_done_s = timed.approach_s * turned_by;
            let even = (1..=TIMING_SAMPLES).map(|i| {
                let s = i as f32 / TIMING_SAMPLES as f32;
                let wrist = if i == TIMING_SAMPLES { *end } else { timed.pose_at_s(s) };
                self.in_shoulder_frame(&timed.base_at_s(&self.setting.base, s), &wrist)
            });
            let Ok((steps, _)) = self.track(even) else {
                continue;
            };
            if let Some(peak) = timed.retime_for(&steps) {
                timings.push((peak, timed));
            }
        }
        timings.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, timed) in timings {
            // Retimed, the hand must still pass and arrive in the state the
            // candidate was judged in (its closing starts there).
            if timed == *path || self.tick_checks(&timed, end, preshape).as_ref() == Ok(&planned) {
                return timed;
            }
        }
        path.clone()
    }

    /// Whether the arm, from the start posture, tracks the reach `path`
    /// (ending at `end`) tick by tick exactly as SolveIk will: from the
    /// planning tick on (time 0), each tick's wrist target as
    /// FollowTrajectory sets it, [`ArmSolver::solve_near`] from the last
    /// tick's angles, or where that would miss, the look-ahead
    /// ([`ArmSolver::track_path`]); every tick within the limits without a swing.
    fn arm_follows(&self, path: &Trajectory, end: &Pose) -> Result<(), Refusal> {
        self.track_ticks(path, end).map(|_| ())
    }

    /// The arm tracked over every tick of `path` (ending at `end`), as
    /// [`ReachCheck::arm_follows`] tracks it: each tick's wrist target in
    /// the frame of the shoulder where the lean has carried it then, as
    /// FollowTrajectory moves the base.
    fn track_ticks(&self, path: &Trajectory, end: &Pose) -> Result<Tracked, Refusal> {
        let tick = self.timing.tick_s;
        let ticks = (path.duration / tick).ceil() as usize;
        let targets = (0..=ticks).map(|k| {
            let t = k as f32 * tick;
            let wrist = if t >= path.duration { *end } else { path.pose_at(t) };
            self.in_shoulder_frame(&path.base_at(&self.setting.base, t), &wrist)
        });
        self.track(targets)
            .map(|(_, tracked)| tracked)
            .map_err(Refusal::ArmPath)
    }

    /// The elbow's swivels over the ticks of the chosen `path` (ending at
    /// `end`) where the arm follows it only with look-ahead, for SolveIk to
    /// take (None where its tracking alone follows the path, or nothing does).
    pub(crate) fn swivel_plan(&self, path: &Trajectory, end: &Pose) -> Option<SwivelPlan> {
        let tracked = self.track_ticks(path, end).ok()?;
        tracked.planned.then(|| SwivelPlan {
            tick_s: self.timing.tick_s,
            swivels: tracked.postures.iter().map(|p| p.swivel).collect(),
            branch: self.solver.posture(&self.solver.read(self.start_state)).branch,
        })
    }

    /// The wrist pose `wrist` (world) in the frame of the shoulder of the
    /// skeleton's `base`, as SolveIk takes it.
    fn in_shoulder_frame(&self, base: &Pose, wrist: &Pose) -> Pose {
        self.solver.shoulder_frame(base).inverse().mul(wrist)
    }

    /// The arm tracked from the start posture through the wrist poses
    /// `targets` (each in its tick's shoulder frame), with look-ahead where
    /// the tick-by-tick tracking would miss ([`ArmSolver::track_path`]):
    /// each step's largest DOF change (radians) and the postures, or the
    /// first miss.
    fn track(&self, targets: impl Iterator<Item = Pose>) -> Result<(Vec<f32>, Tracked), ArmMiss> {
        let targets: Vec<Pose> = targets.collect();
        let start = self.solver.read(self.start_state);
        let tracked = self.solver.track_path(&targets, &start).map_err(|(_, miss)| miss)?;
        let mut last = start;
        let steps = tracked
            .postures
            .iter()
            .map(|p| {
                let step = p
                    .angles
                    .iter()
                    .zip(&last)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f32::max);
                last = p.angles;
                step
            })
            .collect();
        Ok((steps, tracked))
    }

    /// The tick-by-tick checks of a reach `path` ending at `end`: the arm
    /// follows it ([`ReachCheck::arm_follows`]) and the hand, shaping into
    /// `preshape`, stays clear ([`GraspSetting::reach_clearance`]); the
    /// hand's state on arrival.
    fn tick_checks(&self, path: &Trajectory, end: &Pose, preshape: &[PreshapeDof]) -> Result<Vec<f32>, Refusal> {
        self.arm_follows(path, end)?;
        self.arrival_state(path, preshape)
    }

    /// The hand's state when the reach `path` ends with the hand shaping
    /// into `preshape` as Preshape shapes it (short of the shape where a
    /// step would have entered the object or the table), or why the path
    /// fails ([`GraspSetting::reach_clearance`]). The closing starts there.
    pub(crate) fn arrival_state(&self, path: &Trajectory, preshape: &[PreshapeDof]) -> Result<Vec<f32>, Refusal> {
        self.setting.reach_clearance(
            path,
            self.timing.tick_s,
            self.shaped_before_approach,
            self.start_state,
            preshape,
        )
    }
}

/// The scene's timing, as planning needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanTiming {
    /// Reach movement time, seconds.
    pub reach_s: f32,
    /// Least apex height of the default reach path above the table, metres
    /// (a path rises higher over ends that need it).
    pub apex_height_m: f32,
    /// Seconds per tick.
    pub tick_s: f32,
    /// A digit's closing step per tick, radians (as WrapContact closes).
    pub close_step_rad: f32,
}

/// What either search found, in the terms the plan needs.
pub(crate) struct Found {
    pub pair: OpposablePair,
    /// Outward normal of the palm's face (palm), or the hand's dorsal direction (pinch).
    pub face_normal: Vec3,
    pub preferred: bool,
    pub wrist: Pose,
    pub preshape: Vec<PreshapeDof>,
    /// Length of the straight final approach, metres.
    pub approach_m: f32,
    /// The default reach path the check passed (None for an edited path).
    pub path: Option<Trajectory>,
    pub pinch: Option<PinchPlan>,
    /// Whether the hand is shaped before the straight approach
    /// ([`ReachCheck::shaped_before_approach`]; the check passed so).
    pub shaped_before_approach: bool,
}

/// The preshape of `goals` (state index, angle), each DOF from its angle in `start`.
pub(crate) fn preshape_from(start: &[f32], goals: impl IntoIterator<Item = (usize, f32)>) -> Vec<PreshapeDof> {
    goals
        .into_iter()
        .map(|(index, goal)| PreshapeDof {
            index,
            from: start[index],
            goal,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;
    use glam::Quat;

    /// What a search's failure is called: candidates the arm refused and
    /// one refused for the hand's own reason (a path through the table, a
    /// grasp that would not hold) is `Blocked`, in either order; every one
    /// refused by the arm is `NoArmPosture`; none within reach,
    /// `Unreachable`; none placed clear, `Blocked`. The notes name every
    /// reason, counted.
    #[test]
    fn a_failure_is_the_hands_where_the_arm_reached_one_candidate() {
        use crate::geometry::shapes::PairId;
        let pair = OpposablePair {
            id: PairId::X,
            axis: Vec3::X,
            width: 0.03,
            along: [Vec3::Y, Vec3::Z],
            curved: false,
        };
        let arm = || {
            Refusal::NoArmPosture(ArmMiss::Limits {
                joint: "wrist_deviation",
            })
        };
        let hand = || Refusal::NotHeld {
            reason: "the thumb 3.0 mm from the object".into(),
            on_table: false,
        };
        let tally = |refusals: Vec<Refusal>| {
            let mut t = Tally {
                fits: true,
                reaches: true,
                ..Tally::default()
            };
            let n = refusals.len();
            for r in refusals {
                t.refuse(&pair, r);
            }
            (t, n)
        };
        for refusals in [
            vec![arm(), arm(), hand()],
            vec![hand(), arm()],
            vec![Refusal::PathThroughTable, arm()],
        ] {
            let (t, n) = tally(refusals);
            let failure = t.failure(n);
            assert!(matches!(failure, SearchFailure::Blocked(_)), "{failure:?}");
            assert!(failure.to_string().contains("no arm posture"), "{failure}");
        }
        let (t, n) = tally(vec![arm(), arm()]);
        let failure = t.failure(n);
        assert!(
            matches!(failure, SearchFailure::NoArmPosture(ref w) if w.contains("(2 times)")),
            "{failure:?}"
        );
        let (mut t, n) = tally(vec![]);
        t.reaches = false;
        assert!(matches!(t.failure(n + 3), SearchFailure::Unreachable(_)));
        let (mut t, _) = tally(vec![]);
        (t.blocked, t.reaches) = (3, false);
        assert!(matches!(t.failure(3), SearchFailure::Blocked(_)));
    }

    /// The reach-path check: a 4 cm cube on the path, where the hand passes
    /// mid-reach, makes it fail; the same cube 40 cm aside does not; on the
    /// final approach (which ends at the object by design) a cube whose top
    /// lies 0.1 mm under the hand's lowest point at the end does not, nor
    /// one 0.1 mm into it (a touch), one 0.4 mm into the hand there does.
    #[test]
    fn a_reach_path_through_the_object_is_refused() {
        use crate::motion::trajectory::{ReachSpec, Trajectory};
        let model = typical_adult(Side::Right);
        // Raised off the table, so a hand curled from the start clears it.
        let mut start = crate::model::hand::start_pose(&model, (0.25, 0.25), 0.0);
        start.translation.y += 0.05;
        let end = Pose::new(Vec3::new(0.45, 0.12, 0.0), Quat::from_rotation_z(-0.5));
        let spec = ReachSpec {
            start,
            end,
            apex_height: 0.3,
            approach_distance: 0.05,
            approach_dir: -Vec3::Y,
            duration: 1.2,
            lift_off: false,
            shoulder_shift: Vec3::ZERO,
        };
        let path = Trajectory::reach(&spec);
        let shape = ContactShape::Cuboid {
            half_extents: Vec3::splat(0.02),
        };
        let setting = |centre: Vec3| GraspSetting {
            model: &model,
            base: Pose::from_translation(Vec3::new(0.0, 0.4, 0.18)),
            trunk: Trunk::FIXED,
            start_wrist: start,
            shape: &shape,
            pose: Pose::from_translation(centre),
            prefer: FacePreference::Any,
            close_step: 0.1,
            closing: &[],
        };
        let q = model.neutral_state();
        let dt = 1.0 / 60.0;
        let mid = path.pose_at(0.6).translation;
        assert!(
            setting(mid).reach_clearance(&path, dt, false, &q, &[]) == Err(Refusal::PathThroughObject),
            "through the hand at mid-reach"
        );
        assert!(
            setting(mid + Vec3::new(0.0, 0.0, 0.4))
                .reach_clearance(&path, dt, false, &q, &[])
                .is_ok()
        );
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        model.hand_poses_from_wrist(&path.pose_at(1.2), &q, &mut poses);
        let lowest = (0..model.segments.len())
            .map(|s| (model.segments[s].shape).support_point(&model.segment_pose(s, &poses), -Vec3::Y))
            .min_by(|a, b| a.y.total_cmp(&b.y))
            .unwrap();
        let under = lowest - Vec3::Y * (0.02 + 1e-4);
        assert!(setting(under).reach_clearance(&path, dt, false, &q, &[]).is_ok());
        // A touch 0.1 mm in is within the approach's tolerance (0.2 mm).
        let touch = setting(under + Vec3::Y * 2e-4).reach_clearance(&path, dt, false, &q, &[]);
        assert!(touch.is_ok(), "{touch:?}");
        let into = setting(under + Vec3::Y * 5e-4).reach_clearance(&path, dt, false, &q, &[]);
        assert_eq!(into, Err(Refusal::PathThroughObject));
        // The digits follow Preshape's schedule: a cube where the curled index
        // tip passes at mid-reach blocks a hand that is curled from the start,
        // not one that curls over the reach (half way at mid-reach).
        let mut curled = q.clone();
        for i in model.digit_dof_range() {
            if model.dof(i).name.starts_with("index") && model.dof(i).name.ends_with("_flex") {
                curled[i] = model.dof(i).max;
            }
        }
        let curling = preshape_from(&q, model.digit_dof_range().map(|i| (i, curled[i])));
        let ticks = (path.duration / dt).ceil() as usize;
        let t = (ticks / 2) as f32 * dt;
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        model.hand_poses_from_wrist(&path.pose_at(t), &curled, &mut poses);
        let tip = model.segments.iter().position(|s| s.name == "index_distal").unwrap();
        let small = ContactShape::Cuboid {
            half_extents: Vec3::splat(0.004),
        };
        let at_tip = GraspSetting {
            shape: &small,
            pose: Pose::from_translation(model.segment_pose(tip, &poses).translation),
            ..setting(Vec3::ZERO)
        };
        assert!(
            at_tip.reach_clearance(&path, dt, false, &curled, &[]) == Err(Refusal::PathThroughObject),
            "curled all the way"
        );
        assert!(
            at_tip.reach_clearance(&path, dt, false, &q, &curling).is_ok(),
            "curling over the reach"
        );
        // The table, approach included: the same reach ending 4 cm lower
        // sweeps the open hand's fingertips through the table top.
        let low = Trajectory::reach(&ReachSpec {
            end: Pose::new(end.translation - Vec3::new(0.0, 0.04, 0.0), end.rotation),
            ..spec
        });
        let far = setting(mid + Vec3::new(0.0, 0.0, 0.4));
        assert_eq!(
            far.reach_clearance(&low, dt, false, &q, &[]),
            Err(Refusal::PathThroughTable)
        );
        let mut lowest = |path: &Trajectory| {
            (0..=(path.duration / dt) as usize)
                .map(|k| {
                    model.hand_poses_from_wrist(&path.pose_at(k as f32 * dt), &q, &mut poses);
                    (0..model.segments.len())
                        .map(|s| height_above_table(&model.segments[s].shape, &model.segment_pose(s, &poses)))
                        .fold(f32::INFINITY, f32::min)
                })
                .fold(f32::INFINITY, f32::min)
        };
        assert!(lowest(&low) < -PLAN_TOLERANCE_M, "the low reach enters the table");
        let planned = lowest(&path);
        assert!(planned >= 0.0, "the reach as planned clears it: {planned}");
    }

    /// `SkeletonModel::hand_reach` bounds the whole hand's reach from the wrist in any
    /// state within the limits: the extremes of every DOF and the neutral
    /// state, checked by each segment's farthest point in 26 directions.
    #[test]
    fn hand_reach_bounds_every_posture() {
        let model = typical_adult(Side::Left);
        let bound = model.hand_reach();
        let wrist = Pose::IDENTITY;
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut farthest = 0f32;
        for pick in [0.0, 0.5, 1.0, 0.25, 0.75] {
            let mut q = model.neutral_state();
            for i in model.digit_dof_range() {
                let d = model.dof(i);
                q[i] = d.min + (d.max - d.min) * pick;
            }
            model.hand_poses_from_wrist(&wrist, &q, &mut poses);
            for x in [-1.0f32, 0.0, 1.0] {
                for y in [-1.0f32, 0.0, 1.0] {
                    for z in [-1.0f32, 0.0, 1.0] {
                        let dir = Vec3::new(x, y, z).normalize_or_zero();
                        if dir == Vec3::ZERO {
                            continue;
                        }
                        farthest = farthest.max(model.reach_along(&poses, 0..model.segments.len(), dir));
                    }
                }
            }
        }
        assert!(
            farthest > 0.1 && farthest <= bound,
            "farthest {farthest} m, bound {bound} m"
        );
    }
}
