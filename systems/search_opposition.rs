//! Stage 2, SearchOpposition: for each hand with a grasp choice and no plan,
//! gather what planning needs (the hand, its object, the rules' choice, the
//! digits of its virtual fingers, the scene's timing), call the planning
//! library (`plan::plan`: the start posture, the opposition search, the reach
//! path, the digits that close) and insert the plan, or mark the hand failed
//! with the typed reason.

use crate::ecs::components::{
    GlobalPose, GraspChoice, GraspObject, GraspPlan, Hand, HandState, IkStatus, Phase, Postures, SimClock, Skeleton,
    VfRole, VirtualFinger, WrapState, WristTarget,
};
use crate::ecs::tiles::{HandTiles, load_state, store_state};
use crate::io::report::FailureKind;
use crate::knowledge::{FewerFingers, VfMember};
use crate::model::skeleton::Digit;
use crate::motion::wrap::close_step;
use crate::plan::setting::SearchFailure;
use crate::plan::{PlanError, PlanRequest, PlanTiming, plan};
use bevy_ecs::prelude::*;

/// Hands waiting for a plan.
type Unplanned<'a> = (
    Entity,
    &'a Hand,
    &'a Skeleton,
    &'a mut GraspChoice,
    &'a mut Phase,
    &'a mut IkStatus,
    &'a mut HandState,
    Option<&'a Children>,
);

pub fn search_opposition(
    mut commands: Commands,
    clock: Res<SimClock>,
    postures: Res<Postures>,
    tiles: Res<HandTiles>,
    mut hands: Query<Unplanned, Without<GraspPlan>>,
    mut vfs: Query<&mut VirtualFinger>,
    objects: Query<(&GraspObject, &GlobalPose)>,
) {
    let timing = PlanTiming {
        reach_s: clock.reach_s,
        apex_height_m: clock.apex_height_m,
        tick_s: clock.dt,
        close_step_rad: close_step(clock.close_speed, clock.dt),
    };
    let mut state_now = Vec::new();
    for (entity, hand, skel, mut choice, mut phase, mut ik_status, mut state, children) in
        hands.iter_many_unique_mut(tiles.current()).flatten()
    {
        if *phase != Phase::Planning {
            continue;
        }
        let Ok((object, object_pose)) = objects.get(hand.object) else {
            continue;
        };
        load_state(&state, &mut state_now);
        let [vf1, vf2, vf3] = [VfRole::Vf1, VfRole::Vf2, VfRole::Vf3].map(|r| digits_of(children, r, &vfs));
        let request = PlanRequest {
            model: &skel.model,
            base: hand.upright_base,
            trunk: hand.trunk,
            start: hand.start,
            state: &state_now,
            path: &hand.path,
            object: &object.shape,
            object_pose: object_pose.0,
            opposition: choice.opposition,
            grasp: choice.grasp,
            prefer_faces: choice.prefer_faces,
            posture: &choice.posture,
            fewer_fingers: &choice.fewer_fingers,
            postures: &postures.0,
            vf1: &vf1,
            vf2: &vf2,
            vf3: &vf3,
            timing,
        };
        match plan(&request) {
            Ok(mut planned) => {
                if let Some(fewer) = planned.narrowed.take() {
                    narrow_vf2(children, &mut vfs, &mut choice, fewer);
                }
                ik_status.position_error_m = planned.start_residual.position_error_m;
                ik_status.angle_error_rad = planned.start_residual.angle_error_rad;
                store_state(&mut state, &planned.start_state);
                commands.entity(entity).insert((
                    planned.plan,
                    WristTarget {
                        pose: hand.start,
                        time: 0.0,
                    },
                    WrapState { digits: planned.wraps },
                ));
                *phase = Phase::Reaching;
            }
            Err(failure) => {
                if let Some(r) = failure.start_residual {
                    ik_status.position_error_m = r.position_error_m;
                    ik_status.angle_error_rad = r.angle_error_rad;
                }
                *phase = Phase::Failed {
                    kind: failure_kind(&failure.error),
                    reason: failure.error.to_string(),
                };
            }
        }
    }
}

/// Takes the narrower VF2 the plan fell back on: the VF2 entity's members
/// and the posture become the narrower one's, the rules' VF2 is kept in the
/// choice for the report.
fn narrow_vf2(
    children: Option<&Children>,
    vfs: &mut Query<&mut VirtualFinger>,
    choice: &mut GraspChoice,
    fewer: FewerFingers,
) {
    for c in children.into_iter().flat_map(|c| c.iter()) {
        if let Ok(mut vf) = vfs.get_mut(c)
            && vf.role == VfRole::Vf2
        {
            choice.rule_vf2 = vf.members.iter().filter_map(|m| m.digit()).collect();
            vf.members = fewer.vf2.iter().map(|&d| VfMember::Digit(d)).collect();
        }
    }
    choice.posture = fewer.posture;
}

/// The report's kind of a planning failure.
fn failure_kind(error: &PlanError) -> FailureKind {
    match error {
        PlanError::StartPose(_) | PlanError::Arm(_) => FailureKind::Unreachable,
        PlanError::NoPosture(_) | PlanError::Vf1NotOneDigit(_) => FailureKind::NoRule,
        PlanError::StartsInObject { .. } => FailureKind::Blocked,
        PlanError::Search(s) => match s {
            SearchFailure::TooWide(_) => FailureKind::TooWide,
            SearchFailure::TooNarrow(_) => FailureKind::TooNarrow,
            SearchFailure::Blocked(_) => FailureKind::Blocked,
            SearchFailure::Unreachable(_) | SearchFailure::NoArmPosture(_) => FailureKind::Unreachable,
        },
    }
}

/// Real digits of a hand's virtual finger `role` (none for the palm): the
/// VF entities are the hand's children, so this reads the hand's few
/// children, not every VF of the World.
fn digits_of(children: Option<&Children>, role: VfRole, vfs: &Query<&mut VirtualFinger>) -> Vec<Digit> {
    children
        .into_iter()
        .flat_map(|c| c.iter())
        .filter_map(|c| vfs.get(c).ok())
        .filter(|v| v.role == role)
        .flat_map(|v| v.members.iter())
        .filter_map(|m| m.digit())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::components::GlobalPose;
    use crate::geometry::pose::rotation_angle_between;
    use crate::model::arm_ik::wrist_pose;
    use crate::systems::infer_rules;
    use crate::systems::stage_test::{planned, run, simulation};

    /// SearchOpposition alone, after InferRules: the hand gets a plan whose
    /// path ends at its target, its arm posed at the start, its wrist target
    /// at the start and a closing state per digit, and starts reaching; a
    /// planned hand is not planned again.
    #[test]
    fn search_opposition_plans_the_grasp_and_poses_the_arm_at_the_start() {
        let mut sim = planned("lift_steel_cylinder.ron");
        let e = sim.hands[0];
        let w = &sim.world;
        assert_eq!(*w.get::<Phase>(e).unwrap(), Phase::Reaching);
        let (hand, skel) = (w.get::<Hand>(e).unwrap(), w.get::<Skeleton>(e).unwrap());
        let plan = w.get::<GraspPlan>(e).expect("planned");
        let end = plan.trajectory.pose_at(plan.trajectory.duration);
        assert!((end.translation - plan.target.translation).length() < 1e-6);
        assert!(rotation_angle_between(end.rotation, plan.target.rotation) < 1e-4);
        let wrist = wrist_pose(&skel.model, &hand.base, &w.get::<HandState>(e).unwrap().0);
        assert!((wrist.translation - hand.start.translation).length() < 1e-4);
        assert!(rotation_angle_between(wrist.rotation, hand.start.rotation) < 1e-3);
        assert_eq!(w.get::<WristTarget>(e).unwrap().pose, hand.start);
        let wraps = &w.get::<WrapState>(e).unwrap().digits;
        assert_eq!(wraps.iter().map(|d| d.digit).collect::<Vec<_>>(), plan.closing);
        assert_eq!(plan.closing.len(), 5, "four fingers and the thumb close");
        let target = plan.target;
        run(&mut sim.world, search_opposition);
        assert_eq!(sim.world.get::<GraspPlan>(e).unwrap().target, target);
    }

    /// An object beyond the arm's reach: the hand fails as unreachable with
    /// the search's reason, and gets no plan.
    #[test]
    fn an_object_out_of_reach_fails_the_hand() {
        let mut sim = simulation("lift_steel_cylinder.ron");
        let (e, object) = (sim.hands[0], sim.objects[0]);
        sim.world.get_mut::<GlobalPose>(object).unwrap().0.translation.x += 1.0;
        run(&mut sim.world, infer_rules);
        run(&mut sim.world, search_opposition);
        let Phase::Failed { kind, reason } = sim.world.get::<Phase>(e).unwrap() else {
            panic!("the hand fails");
        };
        assert_eq!(*kind, FailureKind::Unreachable);
        assert!(reason.contains("arm reach"), "{reason}");
        assert!(sim.world.get::<GraspPlan>(e).is_none());
    }
}
