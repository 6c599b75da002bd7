//! What a World holds after (or during) a run, read out as the report and
//! the keyframe sequences.

use crate::ecs::components::*;
use crate::ecs::simulation::Simulation;
use crate::geometry::contact::{SeparatingAxis, approximate_distance, farther_than};
use crate::geometry::pose::Pose;
use crate::io::report::{
    ContactReport, DigitReport, FailureKind, GRASP_PENETRATION_LIMIT_M, HandReport, Outcome, Report,
};
use crate::io::sequence::{SEQUENCE_UNITS, SEQUENCE_VERSION, Sequence, SequenceObject};
use crate::knowledge::VfMember;
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::motion::wrap::member_gap;
use crate::plan::pinch::pinch_alignment_deg;
use bevy_ecs::prelude::*;

pub use crate::io::report::CONTACT_REPORT_M;

impl Simulation {
    /// The report of every hand, in scene order.
    pub fn report(&self) -> Report {
        let w = &self.world;
        let hands = self.hands.iter().map(|&e| hand_report(w, e)).collect();
        Report {
            scene: self.scene_name.clone(),
            ticks: w.resource::<SimClock>().tick,
            hands,
        }
    }

    /// Every object of the scene at its current pose, in scene order.
    pub fn objects(&self) -> Vec<SequenceObject> {
        self.objects
            .iter()
            .filter_map(|&e| sequence_object(&self.world, e))
            .collect()
    }

    /// The recorded sequence of every hand that moved, by hand name; each
    /// carries its own object first, then every other object some part of the
    /// hand or arm could touch (its bounding sphere within the skeleton's
    /// reach of the base anywhere the trunk's lean carried it), in scene
    /// order: a sequence's size does not grow
    /// with the scene's.
    pub fn sequences(&self) -> Vec<(String, Sequence)> {
        let w = &self.world;
        let object = |e: Entity| sequence_object(w, e);
        self.hands
            .iter()
            .filter_map(|&e| {
                let hand = w.get::<Hand>(e)?;
                let rec = w.get::<Recording>(e)?;
                if rec.keyframes.is_empty() {
                    return None;
                }
                let skel = w.get::<Skeleton>(e)?;
                // From anywhere the shoulder went: the straight way from
                // upright to where the lean carried it (Trajectory::base_at).
                let (from, to) = (hand.upright_base.translation, hand.base.translation);
                let reach = skel.model.reach_from_base();
                let touchable = |o: &SequenceObject| {
                    let p = o.pose.translation;
                    let along = (to - from).dot(p - from) / (to - from).length_squared().max(f32::MIN_POSITIVE);
                    let nearest = from + (to - from) * along.clamp(0.0, 1.0);
                    (p - nearest).length() - o.shape.bounding_radius() <= reach
                };
                let others = (self.objects.iter().copied().filter(|&o| o != hand.object))
                    .filter_map(object)
                    .filter(touchable);
                let objects = object(hand.object).into_iter().chain(others).collect();
                Some((
                    hand.name.clone(),
                    Sequence {
                        version: SEQUENCE_VERSION,
                        hand: hand.name.clone(),
                        units: SEQUENCE_UNITS.into(),
                        base: hand.upright_base,
                        skeleton: (*skel.model).clone(),
                        objects,
                        path: hand.path.clone(),
                        keyframes: rec.keyframes.clone(),
                    },
                ))
            })
            .collect()
    }
}

/// Object `e` as a sequence holds it: name, shape, current pose.
fn sequence_object(w: &World, e: Entity) -> Option<SequenceObject> {
    let o = w.get::<GraspObject>(e)?;
    Some(SequenceObject {
        name: o.name.clone(),
        shape: o.shape,
        pose: w.get::<GlobalPose>(e)?.0,
    })
}

/// The report of hand `e`.
fn hand_report(w: &World, e: Entity) -> HandReport {
    let hand = w.get::<Hand>(e).expect("hand");
    let phase = w.get::<Phase>(e).expect("phase");
    let rec = w.get::<Recording>(e).expect("recording");
    let ik = w.get::<IkStatus>(e).expect("ik");
    let choice = w.get::<GraspChoice>(e);
    let plan = w.get::<GraspPlan>(e);
    let object = w.get::<GraspObject>(hand.object).expect("object");
    let (outcome, reason) = outcome(phase, rec, &w.get::<Skeleton>(e).expect("skeleton").model, || {
        farthest_member(w, e)
    });
    let moved = !matches!(phase, Phase::Failed { .. }) || !rec.keyframes.is_empty();
    let pinch = pinch_figures(w, e, plan);
    let task = w.get::<Task>(e).expect("task");
    // Task, mass and assumptions after inference, whether or not a rule fired.
    let inferred = w.get::<Inferred>(e);
    let (pos_err, ang_err) = ik.arrival.unwrap_or((ik.position_error_m, ik.angle_error_rad));
    HandReport {
        name: hand.name.clone(),
        object: object.name.clone(),
        outcome,
        reason,
        goal: task.goal.clone().unwrap_or_default(),
        force: inferred.map(|i| i.task.force),
        precision: inferred.map(|i| i.task.precision),
        mass_kg: inferred.map_or(object.facts.mass_kg.unwrap_or(0.0), |i| i.mass_kg),
        assumptions: inferred.map(|i| i.assumptions.clone()).unwrap_or_default(),
        opposition: choice.map(|c| c.opposition),
        grasp: choice.map(|c| c.grasp),
        thumb: choice.map(|c| c.grasp.thumb()),
        posture: choice.map(|c| c.posture.clone()).unwrap_or_default(),
        vf1: vf_members(w, e, VfRole::Vf1),
        vf2: vf_members(w, e, VfRole::Vf2),
        vf3: vf_members(w, e, VfRole::Vf3),
        vf2_of_rule: choice
            .map(|c| c.rule_vf2.iter().map(|&d| VfMember::Digit(d)).collect())
            .unwrap_or_default(),
        path_miss_m: (!rec.path_miss_m.is_empty()).then(|| rec.path_miss_m.iter().fold(0.0f32, |m, &d| m.max(d))),
        apex_height_m: plan.map(|p| p.trajectory.apex_height),
        trunk_lean_deg: plan.map(|p| hand.trunk.lean_of(p.trajectory.shoulder_shift).to_degrees()),
        shoulder_shift_m: plan.map(|p| p.trajectory.shoulder_shift.to_array()),
        rule: choice.map(|c| c.rule.clone()).unwrap_or_default(),
        rule_trace: choice.map(|c| c.trace.clone()).unwrap_or_default(),
        opposition_pair: plan.map(|p| p.pair.id),
        face_preference: choice.map(|c| c.prefer_faces),
        preferred_face: plan.is_some_and(|p| p.preferred_face),
        pinch_alignment_deg: pinch.map(|p| p.0),
        pinch_depth_m: pinch.map(|p| p.1),
        pinch_path_fraction: pinch.map(|p| p.2),
        contacts: if moved { contacts(w, e) } else { Vec::new() },
        digits: w.get::<WrapState>(e).map(digit_reports).unwrap_or_default(),
        max_penetration_m: rec.max_penetration_m,
        min_table_clearance_m: if rec.keyframes.is_empty() {
            0.0
        } else {
            rec.min_table_clearance_m
        },
        joint_limit_violations: rec.joint_limit_violations,
        wrist_position_error_m: pos_err,
        wrist_angle_error_deg: ang_err.to_degrees(),
        arm_miss: ik.first_miss.map(|(t, miss)| format!("at {t:.3} s: {miss}")),
        keyframes: rec.keyframes.len(),
        duration_s: rec.keyframes.last().map_or(0.0, |k| k.time),
    }
}

/// The report's outcome of a hand in `phase` with recording `rec`, and the
/// reason of a failure: a hand holding grasped only when no segment went
/// deeper than [`GRASP_PENETRATION_LIMIT_M`] into the object or the table,
/// no keyframe had a joint past its limits, and the `farthest` member of its
/// virtual fingers ends within [`CONTACT_REPORT_M`] of the object.
fn outcome(
    phase: &Phase,
    rec: &Recording,
    model: &SkeletonModel,
    farthest: impl FnOnce() -> Option<(VfMember, f32)>,
) -> (Outcome, String) {
    match phase {
        Phase::Holding => {
            if let Some(p) = rec.deepest.filter(|p| p.depth_m > GRASP_PENETRATION_LIMIT_M) {
                return (
                    Outcome::Failed(FailureKind::Penetrated),
                    format!(
                        "the {} went {:.1} mm {} at t = {:.3} s (a grasp allows {} mm)",
                        model.segments[p.segment].name,
                        p.depth_m * 1e3,
                        if p.table {
                            "below the table top"
                        } else {
                            "into the object"
                        },
                        p.time_s,
                        GRASP_PENETRATION_LIMIT_M * 1e3
                    ),
                );
            }
            if rec.joint_limit_violations > 0 {
                return (
                    Outcome::Failed(FailureKind::NotHeld),
                    format!(
                        "{} joint-limit violations over the keyframes (a grasp allows none)",
                        rec.joint_limit_violations
                    ),
                );
            }
            match farthest() {
                Some((member, gap)) if gap.is_nan() || gap > CONTACT_REPORT_M => (
                    Outcome::Failed(FailureKind::NotHeld),
                    format!(
                        "the {} ends {:.1} mm from the object (a grasp needs every virtual finger's members within {} mm)",
                        member_words(member),
                        gap * 1e3,
                        CONTACT_REPORT_M * 1e3
                    ),
                ),
                _ => (Outcome::Grasped, String::new()),
            }
        }
        Phase::Failed { kind, reason } => (Outcome::Failed(*kind), reason.clone()),
        Phase::Planning => (Outcome::Planning, String::new()),
        Phase::Reaching => (Outcome::Reaching, String::new()),
        Phase::Enclosing => (Outcome::Enclosing, String::new()),
    }
}

/// A virtual finger's member in words: "palm", "thumb", "little finger",
/// "index's radial side".
fn member_words(m: VfMember) -> String {
    match m {
        VfMember::Palm => "palm".into(),
        VfMember::Digit(Digit::Thumb) => "thumb".into(),
        VfMember::Digit(d) => format!("{d} finger"),
        VfMember::DigitSide(d) => format!("{d}'s radial side"),
    }
}

/// Of hand `e`'s virtual-finger members (VF1, VF2 and VF3: the palm of a
/// palm grasp, the thumb, every VF2 finger), the one farthest from the
/// object at the end, with its gap (its nearest segment's), metres; None
/// without members.
fn farthest_member(w: &World, e: Entity) -> Option<(VfMember, f32)> {
    let hand = w.get::<Hand>(e)?;
    let skel = w.get::<Skeleton>(e)?;
    let object = w.get::<GraspObject>(hand.object)?;
    let opose = w.get::<GlobalPose>(hand.object)?.0;
    let poses: Vec<Pose> = skel
        .joints()
        .iter()
        .map(|&j| w.get::<GlobalPose>(j).map_or(Pose::IDENTITY, |p| p.0))
        .collect();
    [VfRole::Vf1, VfRole::Vf2, VfRole::Vf3]
        .into_iter()
        .flat_map(|role| vf_members(w, e, role))
        .map(|member| {
            (
                member,
                member_gap(&skel.model, &poses, member.digit(), &object.shape, &opose),
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Hand `e`'s segments within [`CONTACT_REPORT_M`] of its object, with their gaps.
fn contacts(w: &World, e: Entity) -> Vec<ContactReport> {
    let hand = w.get::<Hand>(e).expect("hand");
    let skel = w.get::<Skeleton>(e).expect("skeleton");
    let object = w.get::<GraspObject>(hand.object).expect("object");
    let opose = w.get::<GlobalPose>(hand.object).expect("object pose").0;
    skel.segments()
        .iter()
        .filter_map(|&s| {
            let seg = &skel.model.segments[w.get::<Segment>(s)?.index];
            let pose = w.get::<GlobalPose>(s)?;
            let mut axis = SeparatingAxis::default();
            if farther_than(&seg.shape, &pose.0, &object.shape, &opose, CONTACT_REPORT_M, &mut axis) {
                return None;
            }
            let d = approximate_distance(&seg.shape, &pose.0, &object.shape, &opose);
            (d <= CONTACT_REPORT_M).then(|| ContactReport {
                segment: seg.name.clone(),
                distance_m: d,
            })
        })
        .collect()
}

/// The members of hand `e`'s virtual finger `role`.
fn vf_members(w: &World, e: Entity, role: VfRole) -> Vec<VfMember> {
    w.get::<Children>(e)
        .into_iter()
        .flat_map(|c| c.iter())
        .filter_map(|c| w.get::<VirtualFinger>(c))
        .filter(|v| v.role == role)
        .flat_map(|v| v.members.iter().copied())
        .collect()
}

/// A pinch's figures: the closed pinch line's angle to the opposition
/// vector (degrees, in the hand's state now), the pinch's depth below the
/// palm (metres) and where on the posture path it matched the object.
fn pinch_figures(w: &World, e: Entity, plan: Option<&GraspPlan>) -> Option<(f32, f32, f32)> {
    let pinch = plan?.pinch.as_ref()?;
    let skel = w.get::<Skeleton>(e).expect("skeleton");
    let q = &w.get::<HandState>(e).expect("hand state").0;
    let wrist = w
        .get::<GlobalPose>(skel.joints()[skel.model.wrist])
        .map_or(Pose::IDENTITY, |g| g.0);
    let align = pinch_alignment_deg(&skel.model, &pinch.geometry, &wrist, q, &pinch.line);
    Some((align, pinch.depth_m, pinch.s_contact))
}

/// How each closing digit closed.
fn digit_reports(wrap: &WrapState) -> Vec<DigitReport> {
    wrap.digits
        .iter()
        .map(|d| DigitReport {
            digit: d.digit,
            stopped_by: d.stopped_by,
            stiffened: d.stiffened,
            coupling_kept: !d.coupling_broken,
        })
        .collect()
}
