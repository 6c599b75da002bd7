//! Grasp planning as a library: a [`PlanRequest`] (one hand, its object, the
//! rules' choice, its virtual fingers, the scene's timing) in, a [`Planned`]
//! grasp or a typed [`PlanFailure`] out; no World. The SearchOpposition
//! system gathers the request, calls [`plan`] and inserts what it returns.
//!
//! [`plan`] poses the arm at the start, searches for the opposition the rules
//! chose (`palm.rs`: the opposable faces under the palm; `pinch/`: the
//! precision algorithm and side opposition), each candidate tested as it will
//! run (`setting.rs`: the arm's IK at the grasp pose, the reach path clear of
//! the object, the digits shaping as Preshape moves them), then lays out the
//! reach path and how each digit closes.

pub(crate) mod output;
pub(crate) mod palm;
pub(crate) mod pinch;
pub(crate) mod setting;

pub use output::{GraspPlan, PinchPlan, SwivelPlan};
pub use pinch::{ContactSite, ContactSurface, OppositionLine, PinchGeometry};
pub use setting::{PlanTiming, SearchFailure};

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::{FacePreference, FewerFingers, GraspKind, Opposition, ThumbPosture};
use crate::model::arm_ik::IkResidual;
use crate::model::arm_solver::{ArmMiss, ArmSolver, NotSrs};
use crate::model::hand::hand_depth_in;
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::model::trunk::Trunk;
use crate::motion::trajectory::Trajectory;
use crate::motion::wrap::{DigitWrap, WrapMode};
use glam::Vec3;
use pinch::closing_mode;
use setting::{GraspSetting, ReachCheck};

/// What planning needs to know of one hand.
#[derive(Clone, Copy)]
pub struct PlanRequest<'a> {
    pub model: &'a SkeletonModel,
    /// Shoulder base frame, world, with the trunk upright.
    pub base: Pose,
    /// How far the trunk may lean toward the object, carrying the base.
    pub trunk: Trunk,
    /// Start wrist pose, world.
    pub start: Pose,
    /// The hand's state vector now (its digits' angles are where the
    /// preshape starts; its arm is posed again for the start).
    pub state: &'a [f32],
    /// Control points of an edited reach path, world (empty: the parabola).
    pub path: &'a [Vec3],
    pub object: &'a ContactShape,
    /// The object's pose, world.
    pub object_pose: Pose,
    /// The rules' choice: opposition, grasp algorithm, faces to prefer and
    /// the library posture (by name, looked up in `postures`).
    pub opposition: Opposition,
    pub grasp: GraspKind,
    pub prefer_faces: FacePreference,
    pub posture: &'a str,
    /// Narrower VF2s to fall back on, widest first, when the search finds
    /// no pinch to take with the rules' VF2 (its outer fingers do not
    /// reach the object, say; empty: none).
    pub fewer_fingers: &'a [FewerFingers],
    pub postures: &'a PostureLibrary,
    /// The real digits of the virtual fingers (VF1 is the palm's, and so
    /// empty, in palm opposition).
    pub vf1: &'a [Digit],
    pub vf2: &'a [Digit],
    pub vf3: &'a [Digit],
    pub timing: PlanTiming,
}

/// A plan, with what the hand takes on at once.
#[derive(Clone, Debug)]
pub struct Planned {
    pub plan: GraspPlan,
    /// The hand's state at the start pose (its arm solved for it).
    pub start_state: Vec<f32>,
    /// The arm's IK residual at the start pose.
    pub start_residual: IkResidual,
    /// How each closing digit is to close, in `plan.closing` order.
    pub wraps: Vec<DigitWrap>,
    /// The narrower VF2 the plan took, when the rules' VF2 left a finger
    /// off the object ([`PlanRequest::fewer_fingers`]); None: the rules' own.
    pub narrowed: Option<FewerFingers>,
}

/// Why a hand cannot be planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The arm cannot take the start pose.
    #[error("start pose: {0}")]
    StartPose(ArmMiss),
    /// The arm is not one the closed-form solver knows.
    #[error("{0}")]
    Arm(NotSrs),
    #[error("posture {0:?} is not in the library")]
    NoPosture(String),
    #[error("pad and side opposition need one digit in VF1, got {0:?}")]
    Vf1NotOneDigit(Vec<Digit>),
    /// The hand at rest, where it starts, lies in its object: no reach
    /// begins there.
    #[error(
        "the hand starts {:.1} mm inside the object: its start_m must leave the resting hand clear of it",
        depth_m * 1000.0
    )]
    StartsInObject { depth_m: f32 },
    /// No candidate of the search was accepted.
    #[error("{0}")]
    Search(SearchFailure),
}

/// A failed plan: why, and the start pose's IK residual when the arm took it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFailure {
    pub error: PlanError,
    pub start_residual: Option<IkResidual>,
}

/// Plans one hand's grasp: the start posture, the search for the rules'
/// opposition, the reach path and the closing digits. A pinch whose search
/// finds no pose where every digit stops on the object, its pinch line
/// aligned, is planned again with each narrower VF2 of
/// [`PlanRequest::fewer_fingers`] in turn, the first that finds one taken
/// (thesis 4.1: as many fingers as the object allows); else the rules' own
/// result stands.
pub fn plan(req: &PlanRequest) -> Result<Planned, PlanFailure> {
    let first = plan_with(req);
    if first.as_ref().is_err_and(|f| matches!(f.error, PlanError::Search(_))) {
        for fewer in req.fewer_fingers {
            let narrower = PlanRequest {
                vf2: &fewer.vf2,
                posture: &fewer.posture,
                fewer_fingers: &[],
                ..*req
            };
            if let Ok(mut planned) = plan_with(&narrower) {
                planned.narrowed = Some(fewer.clone());
                return Ok(planned);
            }
        }
    }
    first
}

impl PlanRequest<'_> {
    /// The hand, arm and object the search works on, `closing` the digits
    /// that close.
    fn setting<'a>(&'a self, closing: &'a [Digit]) -> GraspSetting<'a> {
        GraspSetting {
            model: self.model,
            base: self.base,
            trunk: self.trunk,
            start_wrist: self.start,
            shape: self.object,
            pose: self.object_pose,
            prefer: self.prefer_faces,
            close_step: self.timing.close_step_rad,
            closing,
        }
    }
}

/// How far the resting hand may lie in its object at the start (rounding
/// of a hand laid against it), metres.
pub const START_DEPTH_TOLERANCE_M: f32 = 1e-4;

/// [`plan`] with the rules' virtual fingers as given.
fn plan_with(req: &PlanRequest) -> Result<Planned, PlanFailure> {
    let (start_state, start_residual) = start_posture(req).map_err(|error| PlanFailure {
        error,
        start_residual: None,
    })?;
    let fail = |error| PlanFailure {
        error,
        start_residual: Some(start_residual),
    };
    let depth_m = hand_depth_in(req.model, &req.start, &start_state, req.object, &req.object_pose);
    if depth_m > START_DEPTH_TOLERANCE_M {
        return Err(fail(PlanError::StartsInObject { depth_m }));
    }
    let posture = req
        .postures
        .get(req.posture)
        .ok_or_else(|| fail(PlanError::NoPosture(req.posture.to_string())))?;
    let solver = arm_solver(req.model).map_err(fail)?;
    let site = ContactSite::of(req.opposition, posture.contact);
    let closing = closing_digits(req);
    let reach = ReachCheck {
        setting: req.setting(&closing),
        solver,
        start_state: &start_state,
        path: req.path,
        timing: req.timing,
        shaped_before_approach: output::shaped_before_approach((req.opposition != Opposition::Palm).then_some(site)),
        clear_edited_path: false,
    };
    let wraps = closing_wraps(req, &closing, site);
    let thumb = match (req.opposition, req.vf1) {
        (Opposition::Palm, _) => None,
        (_, &[thumb]) => Some(thumb),
        _ => return Err(fail(PlanError::Vf1NotOneDigit(req.vf1.to_vec()))),
    };
    let search = |reach: &ReachCheck| match thumb {
        None => palm::plan_palm(reach, posture, req.vf2, req.vf3, &wraps),
        Some(thumb) => pinch::plan_pinch(reach, posture, thumb, req.vf2, site),
    };
    // An edited path is the scene's own: the candidates whose hand it
    // carries clear of the object and the table first, else the best as given.
    let found = if req.path.is_empty() {
        search(&reach)
    } else {
        search(&ReachCheck {
            clear_edited_path: true,
            ..reach
        })
        .or_else(|_| search(&reach))
    }
    .map_err(|e| fail(PlanError::Search(e)))?;
    // Shaped as the accepted candidate's check shaped it.
    let reach = ReachCheck {
        shaped_before_approach: found.shaped_before_approach,
        ..reach
    };
    let trajectory = reach_path(req, &reach, &found);
    let swivels = reach.swivel_plan(&trajectory, &found.wrist);
    let arrival = reach.arrival_state(&trajectory, &found.preshape).ok();
    let planned = Planned {
        plan: GraspPlan {
            pair: found.pair,
            face_normal: found.face_normal,
            preferred_face: found.preferred,
            target: found.wrist,
            trajectory,
            preshape: found.preshape,
            closing,
            arrival,
            pinch: found.pinch,
            swivels,
            shaped_before_approach: found.shaped_before_approach,
        },
        start_state,
        start_residual,
        wraps,
        narrowed: None,
    };
    Ok(planned)
}

/// The reach path to the grasp `found`: the default path the search
/// checked, timed for the arm, or the scene's edited path.
fn reach_path(req: &PlanRequest, reach: &ReachCheck, found: &setting::Found) -> Trajectory {
    let (end, dir) = (&found.wrist, -found.face_normal);
    match &found.path {
        Some(path) if req.path.is_empty() => reach.timed_for_the_arm(path, end, &found.preshape),
        _ => Trajectory::edited(&reach.spec(end, dir, found.approach_m), req.path, req.timing.tick_s),
    }
}

/// How each closing digit closes (WrapContact's wrap of it).
fn closing_wraps(req: &PlanRequest, closing: &[Digit], site: ContactSite) -> Vec<DigitWrap> {
    closing
        .iter()
        .map(|&d| {
            DigitWrap::new(
                d,
                wrap_mode(d, req.opposition != Opposition::Palm, site, req.grasp.thumb()),
            )
        })
        .collect()
}

/// The arm posed for the start wrist pose: its most natural posture there
/// ([`crate::model::ArmSolver::solve_natural`]); a hand that cannot take it
/// is unreachable.
fn start_posture(req: &PlanRequest) -> Result<(Vec<f32>, IkResidual), PlanError> {
    let solver = arm_solver(req.model)?;
    let frame = solver.shoulder_frame(&req.base);
    let posture = solver
        .solve_natural(&frame.inverse().mul(&req.start))
        .map_err(PlanError::StartPose)?;
    let mut q = req.state.to_vec();
    solver.write(&mut q, &posture.angles);
    let reached = frame.mul(&solver.forward(&posture.angles));
    Ok((
        q,
        IkResidual {
            position_error_m: reached.translation.distance(req.start.translation),
            angle_error_rad: crate::geometry::pose::rotation_angle_between(reached.rotation, req.start.rotation),
            iterations: 0,
        },
    ))
}

fn arm_solver(model: &SkeletonModel) -> Result<&ArmSolver, PlanError> {
    model.arm_solver().map_err(|e| PlanError::Arm(e.clone()))
}

/// Every digit of the virtual fingers closes, each once, VF1 first.
fn closing_digits(req: &PlanRequest) -> Vec<Digit> {
    let mut closing: Vec<Digit> = Vec::new();
    for d in req.vf1.iter().chain(req.vf2).chain(req.vf3) {
        if !closing.contains(d) {
            closing.push(*d);
        }
    }
    closing
}

/// How a digit closes: as the pinch's site has it, or for a power grasp the
/// thumb wrapped (abducted) or by its CMC alone (adducted), a finger joint by
/// joint.
fn wrap_mode(digit: Digit, pinch: bool, site: ContactSite, thumb: ThumbPosture) -> WrapMode {
    match (pinch, digit, thumb) {
        (true, _, _) => closing_mode(digit, site),
        (false, Digit::Thumb, ThumbPosture::Abducted) => WrapMode::ThumbWrapped,
        (false, Digit::Thumb, ThumbPosture::Adducted) => WrapMode::ThumbCmcOnly,
        (false, _, _) => WrapMode::Finger,
    }
}
