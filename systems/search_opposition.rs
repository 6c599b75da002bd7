//! Stage 2, SearchOpposition: for each hand with a grasp choice and no plan,
//! pose the arm at the start, read its virtual fingers, pick the best
//! opposable pair (reach, spread, least translation + rotation) and the wrist
//! pose for it (palm on a face for palm opposition; the pinch line along the
//! opposition vector for pad and side opposition), and lay out the reach path,
//! the hand shaping while reaching, and the digits that close.

use crate::ecs::components::{
    GlobalPose, GraspChoice, GraspObject, GraspPlan, Hand, HandState, IkStatus, Phase, PinchPlan, Postures, SimClock,
    Skeleton, VfRole, VirtualFinger, WrapState, WristTarget,
};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::geometry::pose::Pose;
use crate::io::report::FailureKind;
use crate::knowledge::VfMember;
use crate::knowledge::{Opposition, ThumbPosture};
use crate::model::arm_ik::{ArmIk, RESTARTS_DEG};
use crate::model::skeleton::{ArmDof, Digit};
use crate::motion::trajectory::{ReachSpec, Trajectory};
use crate::motion::wrap::{DigitWrap, WrapMode};
use crate::plan::palm::{SearchInput, approach_distance, fit_preshape, power_preshape, search_palm_grasp};
use crate::plan::pinch::{ContactSite, PinchGeometry, PinchInput, closing_mode, search_pinch_grasp};
use crate::plan::setting::{GraspSetting, Refusal, SearchFailure};
use bevy_ecs::prelude::*;
use glam::Vec3;

/// Arm posture the start pose is solved from, radians.
const ARM_GUESS: [(ArmDof, f32); 3] = [
    (ArmDof::ShoulderPitch, -0.6),
    (ArmDof::ElbowFlex, 1.2),
    (ArmDof::ShoulderYaw, 0.2),
];

/// Hands waiting for a plan.
type Unplanned<'a> = (
    Entity,
    &'a Hand,
    &'a Skeleton,
    &'a GraspChoice,
    &'a mut Phase,
    &'a mut IkStatus,
    &'a mut HandState,
    Option<&'a Children>,
);

/// What either search found, in the terms the plan needs.
struct Found {
    pair: crate::geometry::shapes::OpposablePair,
    /// Outward normal of the palm's face (palm), or the hand's dorsal direction (pinch).
    face_normal: Vec3,
    preferred: bool,
    wrist: Pose,
    preshape: Vec<(usize, f32)>,
    /// Length of the straight final approach, metres.
    approach_m: f32,
    pinch: Option<PinchPlan>,
}

fn failure(e: SearchFailure) -> Phase {
    let (kind, reason) = match e {
        SearchFailure::TooWide(w) => (FailureKind::TooWide, w),
        SearchFailure::TooNarrow(w) => (FailureKind::TooNarrow, w),
        SearchFailure::Blocked(w) => (FailureKind::Blocked, w),
        SearchFailure::Unreachable(w) | SearchFailure::NoArmPosture(w) => (FailureKind::Unreachable, w),
    };
    Phase::Failed { kind, reason }
}

#[allow(clippy::too_many_arguments)]
pub fn search_opposition(
    mut commands: Commands,
    clock: Res<SimClock>,
    postures: Res<Postures>,
    tiles: Res<HandTiles>,
    mut hands: Query<Unplanned, Without<GraspPlan>>,
    vfs: Query<&VirtualFinger>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    let ik = ArmIk::default();
    let mut q = Vec::new();
    for (entity, hand, skel, choice, mut phase, mut ik_status, mut state, children) in
        hands.iter_many_unique_mut(tiles.current()).flatten()
    {
        if *phase != Phase::Planning {
            continue;
        }
        let Ok((object, opose)) = objects.get(hand.object) else {
            continue;
        };
        let model = &skel.model;
        load_state(&state, &mut q);
        for (dof, v) in ARM_GUESS {
            q[model.arm_dof(dof)] = v;
        }
        let fail = |kind: FailureKind, reason: String| Phase::Failed { kind, reason };
        // The start posture is solved to the end (no stall detection): a hand
        // that cannot take it fails as unreachable.
        let patient = ArmIk {
            stall_iterations: 0,
            ..ik
        };
        let start_res = match patient.solve(model, &hand.base, &mut q, &hand.start) {
            Ok(r) => r,
            Err(e) => {
                *phase = fail(FailureKind::Unreachable, format!("start pose: {e}"));
                continue;
            }
        };
        ik_status.position_error_m = start_res.position_error_m;
        ik_status.angle_error_rad = start_res.angle_error_rad;
        let Some(posture) = postures.0.get(&choice.posture) else {
            *phase = fail(
                FailureKind::NoRule,
                format!("posture {:?} is not in the library", choice.posture),
            );
            continue;
        };
        let [vf1, vf2, vf3] = [VfRole::Vf1, VfRole::Vf2, VfRole::Vf3].map(|r| digits_of(children, r, &vfs));
        let setting = GraspSetting {
            model,
            base: hand.base,
            start_wrist: hand.start,
            shape: &object.shape,
            pose: opose.0,
            prefer: choice.prefer_faces,
        };
        let start_q = q.clone();
        let reach_spec = |end: &Pose, approach_dir: Vec3, approach_distance: f32| ReachSpec {
            start: hand.start,
            end: *end,
            apex_height: clock.apex_height_m,
            approach_distance,
            approach_dir,
            duration: clock.reach_s,
        };
        // A grasp pose is reachable if the arm's IK converges there from the
        // start posture or, failing that, from one of the restart postures,
        // and the default reach path to it (an edited path is the scene's
        // own) keeps the hand, shaping from `start_q` to `shaped`, out of
        // the object.
        let site = ContactSite::of(choice.opposition, posture.contact);
        let lateral = site == ContactSite::Side;
        let can_reach = |shaped: &[f32], target: &Pose, approach_dir: Vec3, approach_distance: f32| {
            let mut trial = start_q.clone();
            if ik
                .solve_with_restarts(model, &hand.base, &mut trial, target, &RESTARTS_DEG)
                .is_err()
            {
                return Err(Refusal::NoArmPosture);
            }
            if !hand.path.is_empty() {
                return Ok(());
            }
            // A path that cannot be built fails the plan with its own reason.
            match Trajectory::reach(&reach_spec(target, approach_dir, approach_distance)) {
                Ok(path) if !setting.reach_is_clear(&path, clock.dt, lateral, &start_q, shaped) => {
                    Err(Refusal::PathThroughObject)
                }
                _ => Ok(()),
            }
        };
        let found = match choice.opposition {
            Opposition::Palm => {
                let moving: Vec<Digit> = vf2.iter().chain(&vf3).copied().collect();
                let preshape = power_preshape(model, posture, &moving);
                let mut preshaped = q.clone();
                for &(i, v) in &preshape {
                    preshaped[i] = v;
                }
                let input = SearchInput {
                    setting,
                    preshape: &preshaped,
                    start_state: &q,
                };
                // Each candidate is tested as it will run: its preshape fitted
                // at the grasp pose and the wrist backed off as fit_preshape
                // does, the reach path and the approach from there.
                let mut fitted = None;
                let filter = |wrist: &Pose, dir: Vec3, _: f32, _: &[f32]| {
                    let fit = fit_preshape(model, &q, preshape.clone(), *wrist, -dir, &object.shape, &opose.0);
                    let mut shaped = q.clone();
                    for &(i, v) in &fit.0 {
                        shaped[i] = v;
                    }
                    let verdict = can_reach(&shaped, &fit.1, dir, approach_distance(model, &shaped));
                    if verdict.is_ok() {
                        fitted = Some(fit);
                    }
                    verdict
                };
                search_palm_grasp(&input, filter).map(|g| {
                    let (preshape, wrist) = fitted.take().expect("the accepted candidate was fitted");
                    for &(i, v) in &preshape {
                        preshaped[i] = v;
                    }
                    Found {
                        pair: g.pair,
                        face_normal: g.face_normal,
                        preferred: g.preferred,
                        wrist,
                        approach_m: approach_distance(model, &preshaped),
                        preshape,
                        pinch: None,
                    }
                })
            }
            Opposition::Pad | Opposition::Side => {
                let &[thumb] = vf1.as_slice() else {
                    *phase = fail(
                        FailureKind::NoRule,
                        format!("pad and side opposition need one digit in VF1, got {vf1:?}"),
                    );
                    continue;
                };
                let posture_state = posture.state(model, &q);
                let open_state = posture.open_state(model, &q);
                let input = PinchInput {
                    setting,
                    start_state: &open_state,
                    posture_state: &posture_state,
                    vf1: thumb,
                    vf2: &vf2,
                    site,
                };
                search_pinch_grasp(&input, |t, d, a, shaped| can_reach(shaped, t, d, a)).map(|g| {
                    let preshape = model.digit_dof_range().map(|i| (i, g.open_state[i])).collect();
                    Found {
                        pair: g.pair,
                        face_normal: g.dorsal,
                        preferred: g.preferred,
                        wrist: g.wrist,
                        preshape,
                        approach_m: g.approach_m,
                        pinch: Some(PinchPlan {
                            geometry: PinchGeometry::new(model, thumb, &vf2, site),
                            axis: g.axis,
                            s_contact: g.s_contact,
                            s_open: g.s_open,
                            depth_m: g.depth_m,
                            posture_state,
                        }),
                    }
                })
            }
        };
        let found = match found {
            Ok(f) => f,
            Err(e) => {
                *phase = failure(e);
                continue;
            }
        };
        let spec = reach_spec(&found.wrist, -found.face_normal, found.approach_m);
        let trajectory = if hand.path.is_empty() {
            match Trajectory::reach(&spec) {
                Ok(t) => t,
                Err(e) => {
                    *phase = fail(FailureKind::Unreachable, format!("reach path: {e}"));
                    continue;
                }
            }
        } else {
            Trajectory::edited(&spec, &hand.path, clock.dt)
        };
        // Every digit of the virtual fingers closes.
        let mut closing: Vec<Digit> = Vec::new();
        for d in vf1.iter().chain(&vf2).chain(&vf3) {
            if !closing.contains(d) {
                closing.push(*d);
            }
        }
        let mode = |d: Digit| match (found.pinch.is_some(), d, choice.grasp.thumb()) {
            (true, _, _) => closing_mode(d, site),
            (false, Digit::Thumb, ThumbPosture::Abducted) => WrapMode::ThumbWrapped,
            (false, Digit::Thumb, ThumbPosture::Adducted) => WrapMode::ThumbCmcOnly,
            (false, _, _) => WrapMode::Finger,
        };
        let wraps = closing.iter().map(|&d| DigitWrap::new(d, mode(d))).collect();
        store_state(&mut state, &q);
        commands.entity(entity).insert((
            GraspPlan {
                pair: found.pair,
                face_normal: found.face_normal,
                preferred_face: found.preferred,
                target: found.wrist,
                trajectory,
                preshape: found.preshape,
                closing,
                pinch: found.pinch,
            },
            WristTarget {
                pose: hand.start,
                time: 0.0,
            },
            WrapState { digits: wraps },
        ));
        *phase = Phase::Reaching;
    }
}

/// Real digits of a hand's virtual finger `role` (none for the palm): the
/// VF entities are the hand's children, so this reads the hand's few
/// children, not every VF of the World.
fn digits_of(children: Option<&Children>, role: VfRole, vfs: &Query<&VirtualFinger>) -> Vec<Digit> {
    children
        .into_iter()
        .flat_map(|c| c.iter())
        .filter_map(|c| vfs.get(c).ok())
        .filter(|v| v.role == role)
        .flat_map(|v| v.members.iter())
        .filter_map(|m| VfMember::digit(*m))
        .collect()
}
