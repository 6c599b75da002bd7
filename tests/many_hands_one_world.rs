//! Several hands and objects in one World: two grasp, one fails unreachable,
//! and the failure does not stop the others.

mod common;
use common::*;
use grasp::knowledge::ThumbPosture;

#[test]
fn two_hands_grasp_while_a_third_is_unreachable() {
    let (sim, report) = run(&load("two_hands.ron"));
    for name in ["right", "left_small"] {
        let h = hand(&report, name);
        assert_eq!(h.outcome, Outcome::Grasped, "{name}: {}", h.reason);
        assert!(h.max_penetration_m <= 0.0005, "{name}: {}", h.max_penetration_m);
        assert_eq!(h.joint_limit_violations, 0, "{name}");
        assert!(h.contacts.iter().any(|c| c.segment == "palm"), "{name}");
    }
    let far = hand(&report, "overreach");
    assert_eq!(far.outcome, Outcome::Failed(FailureKind::Unreachable));
    assert!(far.reason.contains("arm reach"), "{}", far.reason);
    assert_eq!(far.keyframes, 0);
    assert_eq!(sim.sequences().len(), 2, "no sequence for the failed hand");
    // The left hand is mirrored: its thumb is on the +z side of its palm.
    assert_eq!(hand(&report, "left_small").thumb, Some(ThumbPosture::Adducted));
}

#[test]
fn too_wide_object_fails_with_its_reason() {
    let text = std::fs::read_to_string(scene_path("lift_heavy_box.ron")).unwrap();
    // The hand rests farther out, clear of the 30 cm box.
    let wide = text
        .replace("size_m: (0.05, 0.16, 0.05)", "size_m: (0.30, 0.16, 0.30)")
        .replace("start_m: (0.28, 0.22)", "start_m: (0.22, 0.30)");
    let scene = load_text(&wide);
    let (_, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Failed(FailureKind::TooWide));
    assert!(h.reason.contains("hand spread"), "{}", h.reason);
}
