//! The thesis's fig. 5.1 task end to end: palm opposition, both power-grasp thumb
//! variants, contact within 1 mm, no penetration, limits and table respected.

mod common;
use common::*;
use grasp::geometry::PairId;
use grasp::io::HandReport;
use grasp::knowledge::{FacePreference, GraspKind, Opposition, ThumbPosture, VfMember};
use grasp::model::Digit;
use grasp::model::anthropometry::DIP_PER_PIP;
use grasp::motion::StopCause;

/// Whether a segment whose name starts with `prefix` is within 1 mm of the object.
fn touching(h: &HandReport, prefix: &str) -> bool {
    h.contacts
        .iter()
        .any(|c| c.segment.starts_with(prefix) && c.distance_m.abs() <= 0.001)
}

/// Fingers with a segment within 1 mm of the object.
fn touching_fingers(h: &HandReport) -> usize {
    ["index", "middle", "ring", "little"]
        .iter()
        .filter(|f| touching(h, f))
        .count()
}

fn assert_power_grasp(h: &HandReport, thumb: ThumbPosture, grasp: GraspKind) {
    assert_eq!(h.outcome, Outcome::Grasped, "{}", h.reason);
    assert_eq!(h.opposition, Some(Opposition::Palm));
    assert_eq!(h.thumb, Some(thumb));
    assert_eq!(h.grasp, Some(grasp));
    assert_eq!(h.vf2, Digit::FINGERS.map(VfMember::Digit));
    assert!(
        touching(h, "thumb_distal") || thumb == ThumbPosture::Abducted && touching(h, "thumb_"),
        "thumb touches: {:?}",
        h.contacts
    );
    assert!(touching(h, "palm"), "palm touches: {:?}", h.contacts);
    let fingers = touching_fingers(h);
    assert!(fingers >= 3, "{fingers} fingers touch: {:?}", h.contacts);
    for c in &h.contacts {
        assert!(c.distance_m >= -0.0005 && c.distance_m <= 0.001, "{c:?}");
    }
    assert_clean(h, "steel cylinder");
    assert!(
        h.wrist_angle_error_deg < 1.0,
        "IK residual {} deg",
        h.wrist_angle_error_deg
    );
}

#[test]
fn lift_steel_cylinder_coal_hammer_grip() {
    let scene = load("lift_steel_cylinder.ron");
    let (sim, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.rule, "cylinder_precision_small_dimensions_large_palm");
    // The lifting rule prefers a side face: the palm meets the bar's round side.
    assert_eq!(h.face_preference, Some(FacePreference::Side));
    assert!(
        h.preferred_face && matches!(h.opposition_pair, Some(PairId::RadialFacing | PairId::RadialAcross)),
        "{:?}",
        h.opposition_pair
    );
    assert_power_grasp(h, ThumbPosture::Abducted, GraspKind::PowerThumbAbducted);
    // The abducted thumb wraps: its distal segment touches the bar.
    assert!(
        h.contacts.iter().any(|c| c.segment == "thumb_distal"),
        "{:?}",
        h.contacts
    );
    // DIP = 2/3 PIP wherever the coupling was kept.
    let seq = sequence(&sim, "right");
    let last = seq.keyframes.last().unwrap();
    let model = &seq.skeleton;
    let mut checked = 0;
    for d in &h.digits {
        if d.digit == Digit::Thumb || !d.coupling_kept {
            continue;
        }
        let pip = last.angles[model.dof_index(&format!("{}_pip_flex", d.digit)).unwrap()];
        let dip = last.angles[model.dof_index(&format!("{}_dip_flex", d.digit)).unwrap()];
        assert!(
            (dip - DIP_PER_PIP * pip).abs() < 0.01,
            "{}: dip {dip} vs 2/3 pip {pip}",
            d.digit
        );
        checked += 1;
    }
    assert!(checked >= 1, "at least one finger kept its coupling");
}

#[test]
fn steered_task_uses_the_adducted_thumb() {
    let scene = steel_cylinder_with_task("task: Goal(\"hold_hammer\")");
    let (_, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.rule, "steered_power_grip_thumb_adducted");
    assert_power_grasp(h, ThumbPosture::Adducted, GraspKind::PowerThumbAdducted);
    // Adducted: MCP and IP stay fully extended, only the CMC flexed.
    let thumb = h.digits.iter().find(|d| d.digit == Digit::Thumb).unwrap();
    assert_eq!(thumb.stopped_by, Some(StopCause::Object));
}

#[test]
fn adducted_thumb_keeps_mcp_and_ip_extended() {
    let scene = steel_cylinder_with_task("task: Attributes((force: Medium, precision: Medium))");
    let (sim, report) = run(&scene);
    assert_eq!(hand(&report, "right").thumb, Some(ThumbPosture::Adducted));
    let seq = sequence(&sim, "right");
    let last = seq.keyframes.last().unwrap();
    for dof in ["thumb_mcp_flex", "thumb_ip_flex"] {
        let a = last.angles[seq.skeleton.dof_index(dof).unwrap()];
        assert!(a.abs() < 1e-6, "{dof} = {a} rad");
    }
}

#[test]
fn heavy_box_power_grasp() {
    let (_, report) = run(&load("lift_heavy_box.ron"));
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Grasped, "{}", h.reason);
    assert_eq!(h.opposition, Some(Opposition::Palm));
    assert!(h.max_penetration_m <= 0.0005, "{}", h.max_penetration_m);
    assert!(h.min_table_clearance_m >= -0.0005);
    assert_eq!(h.joint_limit_violations, 0);
    assert!(h.contacts.iter().any(|c| c.segment == "palm"));
    assert!(touching_fingers(h) >= 3, "{:?}", h.contacts);
}
