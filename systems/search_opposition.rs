//! Stage 2, SearchOpposition: for each hand with a grasp choice and no plan,
//! pose the arm at the start, pick the best opposable pair (reach, spread,
//! least translation + rotation), and lay out the reach path and the preshape.

use crate::components::{
    FailureKind, GlobalPose, GraspChoice, GraspObject, GraspPlan, Hand, IkStatus, Joint, Phase, SimClock, Skeleton,
    VfMember, VfRole, VirtualFinger, WrapState, WristTarget,
};
use crate::ik::ArmIk;
use crate::knowledge::{GraspKind, ThumbPosture};
use crate::opposition::{SearchFailure, SearchInput, approach_distance, search_palm_grasp};
use crate::skeleton::{Digit, SkeletonModel};
use crate::systems::{gather_state, scatter_state};
use crate::trajectory::{ReachSpec, Trajectory};
use crate::wrap::{DigitWrap, WrapMode};
use bevy_ecs::prelude::*;

/// Arm posture the start pose is solved from (radians by DOF name).
const ARM_GUESS: [(&str, f32); 3] = [("shoulder_pitch", -0.6), ("elbow_flex", 1.2), ("shoulder_yaw", 0.2)];

/// Hands waiting for a plan.
type Unplanned<'a> = (
    Entity,
    &'a Hand,
    &'a Skeleton,
    &'a GraspChoice,
    &'a mut Phase,
    &'a mut IkStatus,
);

pub fn search_opposition(
    mut commands: Commands,
    clock: Res<SimClock>,
    mut hands: Query<Unplanned, Without<GraspPlan>>,
    vfs: Query<&VirtualFinger>,
    objects: Query<(&GraspObject, &GlobalPose)>,
    mut joints: Query<&mut Joint>,
) {
    let ik = ArmIk::default();
    let mut q = Vec::new();
    for (entity, hand, skel, choice, mut phase, mut ik_status) in &mut hands {
        if *phase != Phase::Planning {
            continue;
        }
        let Ok((object, opose)) = objects.get(hand.object) else {
            continue;
        };
        let model = &skel.model;
        gather_state(skel, &joints, &mut q);
        for (name, v) in ARM_GUESS {
            if let Some(i) = model.dof_index(name) {
                q[i] = v;
            }
        }
        let fail = |kind: FailureKind, reason: String| Phase::Failed { kind, reason };
        let start_res = match ik.solve(model, &hand.base, &mut q, &hand.start) {
            Ok(r) => r,
            Err(e) => {
                *phase = fail(FailureKind::Unreachable, format!("start pose: {e}"));
                continue;
            }
        };
        ik_status.position_error_m = start_res.position_error_m;
        ik_status.angle_error_rad = start_res.angle_error_rad;
        let preshape = power_preshape(model, choice.grasp, &vf2_of(entity, &vfs));
        let mut preshaped = q.clone();
        for &(i, v) in &preshape {
            preshaped[i] = v;
        }
        let input = SearchInput {
            model,
            base: hand.base,
            start_wrist: hand.start,
            kind: object.kind,
            shape: &object.shape,
            pose: opose.0,
            preshape: &preshaped,
            start_state: &q,
            prefer: choice.prefer_faces,
        };
        let start_q = q.clone();
        let found = search_palm_grasp(&input, |target| {
            let mut trial = start_q.clone();
            ik.solve(model, &hand.base, &mut trial, target).is_ok()
        });
        let grasp = match found {
            Ok(g) => g,
            Err(SearchFailure::TooWide(why)) => {
                *phase = fail(FailureKind::TooWide, why);
                continue;
            }
            Err(SearchFailure::Unreachable(why) | SearchFailure::NoArmPosture(why)) => {
                *phase = fail(FailureKind::Unreachable, why);
                continue;
            }
        };
        let spec = ReachSpec {
            start: hand.start,
            end: grasp.wrist,
            apex_height: clock.apex_height_m,
            approach_distance: approach_distance(model, &preshaped),
            approach_dir: -grasp.face_normal,
            duration: clock.reach_s,
        };
        let trajectory = match Trajectory::reach(&spec) {
            Ok(t) => t,
            Err(e) => {
                *phase = fail(FailureKind::Unreachable, format!("reach path: {e}"));
                continue;
            }
        };
        let vf2 = vf2_of(entity, &vfs);
        let mut closing = vec![Digit::Thumb];
        closing.extend(vf2.iter().copied());
        let thumb_mode = match choice.grasp.thumb() {
            ThumbPosture::Abducted => WrapMode::ThumbWrapped,
            ThumbPosture::Adducted => WrapMode::ThumbCmcOnly,
        };
        let wraps = closing
            .iter()
            .map(|&d| {
                DigitWrap::new(
                    d,
                    if d == Digit::Thumb {
                        thumb_mode
                    } else {
                        WrapMode::Finger
                    },
                )
            })
            .collect();
        scatter_state(skel, &mut joints, &q);
        commands.entity(entity).insert((
            GraspPlan {
                pair: grasp.pair,
                face_normal: grasp.face_normal,
                preferred_face: grasp.preferred,
                target: grasp.wrist,
                trajectory,
                preshape,
                closing,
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

/// Real fingers of a hand's VF2 entity.
fn vf2_of(hand: Entity, vfs: &Query<&VirtualFinger>) -> Vec<Digit> {
    vfs.iter()
        .filter(|v| v.hand == hand && v.role == VfRole::Vf2)
        .flat_map(|v| v.members.iter())
        .filter_map(|m| match m {
            VfMember::Digit(d) => Some(*d),
            VfMember::Palm => None,
        })
        .collect()
}

/// Power-grasp hand shape while reaching (thesis 4.2.4): VF2 fingers slightly
/// flexed (DIP = 2/3 PIP), the thumb swung out of the palm plane by its posture.
pub fn power_preshape(model: &SkeletonModel, grasp: GraspKind, vf2: &[Digit]) -> Vec<(usize, f32)> {
    let mut goals = Vec::new();
    let mut set = |name: String, deg: f32| {
        if let Some(i) = model.dof_index(&name) {
            goals.push((i, model.dof(i).clamp(deg.to_radians())));
        }
    };
    for d in vf2 {
        let n = d.name();
        set(format!("{n}_mcp_flex"), 10.0);
        set(format!("{n}_pip_flex"), 18.0);
        set(format!("{n}_dip_flex"), 12.0);
    }
    let abduction = match grasp {
        GraspKind::PowerThumbAbducted => 85.0,
        GraspKind::PowerThumbAdducted => 20.0,
    };
    set("thumb_cmc_abd".into(), abduction);
    set("thumb_cmc_flex".into(), -20.0);
    set("thumb_mcp_flex".into(), 0.0);
    set("thumb_ip_flex".into(), 0.0);
    goals
}
