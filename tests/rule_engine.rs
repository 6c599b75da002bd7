//! The rule engine without a World: every catalogue task of the embedded
//! knowledge base, on its typical object, gives the grasp the sources expect;
//! VF2 follows the palm-width quarters; rule and posture files with errors are
//! rejected with file:line:column or the field, from the command line too.

use grasp::geometry::ShapeSpec;
use grasp::knowledge::PostureLibrary;
use grasp::knowledge::{
    KnowledgeBase, Level, ObjectFacts, Opposition, TaskQuery, ThumbPosture, VfMapping, vf2_fingers,
};
use grasp::model::typical_adult;
use grasp::model::{Digit, Side};
use std::process::Command;

fn palm_width() -> f32 {
    typical_adult(Side::Right).palm_width()
}

#[test]
fn every_catalogue_task_gives_its_expected_grasp() {
    let kb = KnowledgeBase::default_base();
    let lib = PostureLibrary::default_library();
    kb.check_postures(&lib, "postures/knowledge.ron").unwrap();
    let required = [
        "lift_steel_cylinder",
        "drink_from_glass",
        "move_glass",
        "lift_large_glass",
        "pick_up_coin",
        "pick_up_pencil",
        "pick_up_small_cube",
        "lift_heavy_box",
        "turn_key",
    ];
    for name in required {
        assert!(kb.task(name).is_some(), "catalogue task {name} missing");
    }
    let w = palm_width();
    for (name, goal) in &kb.tasks {
        let facts = ObjectFacts::of(&goal.object.shape, goal.object.mass_kg, goal.object.material.clone());
        let task = TaskQuery {
            force: Some(goal.force),
            precision: Some(goal.precision),
        };
        let inf = kb
            .infer(&facts, &task, w)
            .unwrap_or_else(|e| panic!("{name}: no rule: {:?}", e.trace));
        let e = &goal.expected;
        assert_eq!(
            inf.decision.opposition, e.opposition,
            "{name}: opposition ({})",
            inf.rule
        );
        assert_eq!(inf.decision.grasp.thumb(), e.thumb, "{name}: thumb ({})", inf.rule);
        assert_eq!(inf.vf2, e.vf2, "{name}: VF2 fingers ({})", inf.rule);
        assert_eq!(inf.posture, e.posture, "{name}: posture ({})", inf.rule);
        assert!(inf.assumptions.is_empty(), "{name}: nothing to assume");
        assert!(!goal.source.is_empty(), "{name}: expected grasp has a source");
    }
}

/// The grasps the sources give for the catalogue (thesis, MacKenzie &
/// Iberall, Feix et al., Cutkosky), written here independently of the
/// knowledge base's own `expected` entries: (task, opposition, thumb, VF2, posture).
const SOURCES: [(&str, Opposition, ThumbPosture, &[Digit], &str); 10] = [
    (
        "lift_steel_cylinder",
        Opposition::Palm,
        ThumbPosture::Abducted,
        &Digit::FINGERS,
        "power_thumb_abducted",
    ),
    (
        "drink_from_glass",
        Opposition::Palm,
        ThumbPosture::Abducted,
        &Digit::FINGERS,
        "power_thumb_abducted",
    ),
    (
        "move_glass",
        Opposition::Pad,
        ThumbPosture::Abducted,
        &[Digit::Index, Digit::Middle],
        "prismatic_3",
    ),
    (
        "lift_large_glass",
        Opposition::Pad,
        ThumbPosture::Abducted,
        &[Digit::Index, Digit::Middle, Digit::Ring],
        "prismatic_4",
    ),
    (
        "pick_up_coin",
        Opposition::Pad,
        ThumbPosture::Abducted,
        &[Digit::Index],
        "tip_pinch",
    ),
    (
        "pick_up_pencil",
        Opposition::Pad,
        ThumbPosture::Abducted,
        &[Digit::Index],
        "tip_pinch",
    ),
    (
        "pick_up_small_cube",
        Opposition::Pad,
        ThumbPosture::Abducted,
        &[Digit::Index, Digit::Middle],
        "tripod",
    ),
    (
        "lift_heavy_box",
        Opposition::Palm,
        ThumbPosture::Abducted,
        &Digit::FINGERS,
        "power_thumb_abducted",
    ),
    (
        "turn_key",
        Opposition::Side,
        ThumbPosture::Adducted,
        &[Digit::Index],
        "lateral_pinch",
    ),
    (
        "hold_hammer",
        Opposition::Palm,
        ThumbPosture::Adducted,
        &Digit::FINGERS,
        "power_thumb_adducted",
    ),
];

#[test]
fn the_rules_give_what_the_sources_say_for_each_catalogue_task() {
    let kb = KnowledgeBase::default_base();
    for (name, opposition, thumb, vf2, posture) in SOURCES {
        let goal = kb.task(name).unwrap_or_else(|| panic!("{name} missing"));
        let facts = ObjectFacts::of(&goal.object.shape, goal.object.mass_kg, goal.object.material.clone());
        let task = TaskQuery {
            force: Some(goal.force),
            precision: Some(goal.precision),
        };
        let inf = kb.infer(&facts, &task, palm_width()).unwrap();
        assert_eq!(inf.decision.opposition, opposition, "{name}");
        assert_eq!(inf.decision.grasp.thumb(), thumb, "{name}");
        assert_eq!(inf.vf2, vf2, "{name}");
        assert_eq!(inf.posture, posture, "{name}");
    }
}

#[test]
fn the_same_glass_is_power_to_drink_and_precision_to_move() {
    let kb = KnowledgeBase::default_base();
    let (drink, moving) = (kb.task("drink_from_glass").unwrap(), kb.task("move_glass").unwrap());
    assert_eq!(drink.object, moving.object, "one glass");
    let facts = ObjectFacts::of(&drink.object.shape, drink.object.mass_kg, None);
    let run = |g: &grasp::knowledge::TaskGoal| {
        kb.infer(
            &facts,
            &TaskQuery {
                force: Some(g.force),
                precision: Some(g.precision),
            },
            palm_width(),
        )
        .unwrap()
    };
    let (a, b) = (run(drink), run(moving));
    assert_eq!(a.decision.opposition.to_string(), "palm");
    assert_eq!(a.decision.grasp.to_string(), "power_thumb_abducted");
    assert_eq!(b.decision.opposition.to_string(), "pad");
    assert_eq!(b.decision.grasp.to_string(), "precision");
    // The precision rule outranks the power rule, so moving's trace is empty
    // and drinking's trace says why the precision rule did not fire.
    assert!(
        a.trace
            .iter()
            .any(|t| t.starts_with("cylinder_precision_large_pad") && t.contains("precision Low")),
        "{:?}",
        a.trace
    );
}

#[test]
fn vf2_follows_the_palm_width_quarters_for_cylinders_of_every_size() {
    let kb = KnowledgeBase::default_base();
    let w = palm_width();
    let task = TaskQuery {
        force: Some(Level::Low),
        precision: Some(Level::High),
    };
    // Diameters at 0.15, 0.35, 0.6 and 0.9 palm widths: 1, 2, 3, 4 fingers.
    for (q, n, posture) in [
        (0.15, 1, "prismatic_2"),
        (0.35, 2, "prismatic_3"),
        (0.60, 3, "prismatic_4"),
        (0.90, 4, "prismatic_5"),
    ] {
        let d = q * w;
        let facts = ObjectFacts::of(
            &ShapeSpec::Cylinder {
                radius_m: 0.5 * d,
                height_m: 0.12,
            },
            Some(0.1),
            None,
        );
        let inf = kb.infer(&facts, &task, w).unwrap();
        assert_eq!(inf.vf2, Digit::FINGERS[..n].to_vec(), "d = {q} W");
        assert_eq!(inf.posture, posture, "d = {q} W");
    }
    // The boundaries themselves (appendix A: < W/4 is one finger).
    let m = VfMapping::PalmWidthQuarters;
    assert_eq!(vf2_fingers(m, 0.2499 * w, w).len(), 1);
    assert_eq!(vf2_fingers(m, 0.2501 * w, w).len(), 2);
    assert_eq!(vf2_fingers(m, 0.7501 * w, w).len(), 4);
}

fn grasp_bin(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_grasp")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scene(name: &str) -> String {
    format!("{}/scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn write_tmp(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("grasp-rules-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn a_rule_file_with_an_unknown_word_is_rejected_with_file_line_and_column() {
    let text = grasp::knowledge::DEFAULT_KNOWLEDGE.replacen("precision: [High]", "precision: [Extreme]", 1);
    let line = text.lines().position(|l| l.contains("Extreme")).unwrap() + 1;
    let path = write_tmp("vocab.ron", &text);
    let (code, _, err) = grasp_bin(&["check", &scene("move_glass.ron"), "--knowledge", &path]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{path}:{line}:")), "{err}");
    assert!(err.contains("Extreme"), "{err}");
    let text = grasp::knowledge::DEFAULT_KNOWLEDGE.replacen("priority: 30,", "priority: 30,,", 1);
    let path = write_tmp("syntax.ron", &text);
    let (code, _, err) = grasp_bin(&["check", &scene("move_glass.ron"), "--knowledge", &path]);
    assert_eq!(code, 2);
    let line = text.lines().position(|l| l.contains("30,,")).unwrap() + 1;
    assert!(err.contains(&format!("{path}:{line}:")), "{err}");
}

#[test]
fn a_posture_file_breaking_a_joint_limit_is_rejected_with_the_posture_and_joint() {
    let text = grasp::knowledge::DEFAULT_POSTURES.replacen("\"index_pip_flex\": 20,", "\"index_pip_flex\": 130,", 1);
    assert_ne!(text, grasp::knowledge::DEFAULT_POSTURES, "fixture edit applies");
    let path = write_tmp("postures.ron", &text);
    let out_dir = std::env::temp_dir().join(format!("grasp-rules-out-{}", std::process::id()));
    let (code, _, err) = grasp_bin(&[
        "run",
        &scene("move_glass.ron"),
        "--postures",
        &path,
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("postures.prismatic_3.degrees.index_pip_flex"), "{err}");
    assert!(err.contains("130") && err.contains("[0, 100]"), "{err}");
    assert!(!out_dir.exists(), "nothing written");
}

#[test]
fn a_rule_naming_a_missing_posture_is_rejected_at_load() {
    let text =
        grasp::knowledge::DEFAULT_KNOWLEDGE.replacen("postures: [\"lateral_pinch\"]", "postures: [\"key_grip\"]", 1);
    let path = write_tmp("missing_posture.ron", &text);
    let (code, _, err) = grasp_bin(&["check", &scene("turn_key.ron"), "--knowledge", &path]);
    assert_eq!(code, 2);
    assert!(
        err.contains("rules[0].then.postures[0]") && err.contains("key_grip"),
        "{err}"
    );
}

#[test]
fn explain_prints_the_fired_rule_and_why_the_ones_before_it_did_not_fire() {
    let (code, out, err) = grasp_bin(&["explain", &scene("drink_from_glass.ron")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fired: cylinder_precision_small_dimensions_large_palm -> palm opposition"),
        "{out}"
    );
    assert!(
        out.contains("did not fire: thin_flat_object_lateral_pinch: shape Cylinder"),
        "{out}"
    );
    assert!(
        out.contains("did not fire: cylinder_precision_large_pad: precision Low"),
        "{out}"
    );
    assert!(out.contains("VF2 [index, middle, ring, little]"), "{out}");
}

#[test]
fn a_scene_may_name_its_own_knowledge_base_and_posture_library() {
    let dir = std::env::temp_dir().join(format!("grasp-own-kb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A knowledge base in which moving the glass needs little precision.
    let kb = grasp::knowledge::DEFAULT_KNOWLEDGE.replacen(
        "description: \"Move the same glass to another place on the table\",\n            force: Low, precision: High,",
        "description: \"Move the same glass to another place on the table\",\n            force: Medium, precision: Low,",
        1,
    );
    assert_ne!(kb, grasp::knowledge::DEFAULT_KNOWLEDGE, "fixture edit applies");
    std::fs::write(dir.join("my_rules.ron"), &kb).unwrap();
    std::fs::write(dir.join("my_postures.ron"), grasp::knowledge::DEFAULT_POSTURES).unwrap();
    let text = std::fs::read_to_string(scene("move_glass.ron")).unwrap().replacen(
        "    apex_height_m: 0.25,",
        "    apex_height_m: 0.25,\n    knowledge: \"my_rules.ron\",\n    postures: \"my_postures.ron\",",
        1,
    );
    let path = dir.join("scene.ron");
    std::fs::write(&path, &text).unwrap();
    let (code, out, err) = grasp_bin(&["explain", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fired: cylinder_precision_small_dimensions_large_palm -> palm opposition"),
        "{out}"
    );
    // The command line overrides the scene's file.
    let (code, out, err) = grasp_bin(&[
        "explain",
        path.to_str().unwrap(),
        "--knowledge",
        &format!("{}/postures/knowledge.ron", env!("CARGO_MANIFEST_DIR")),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fired: cylinder_precision_large_pad -> pad opposition"),
        "{out}"
    );
    // A bad posture file named by the scene is reported with its own path.
    let bad = grasp::knowledge::DEFAULT_POSTURES.replacen("\"thumb_cmc_abd\": 90", "\"thumb_cmc_abd\": 95", 1);
    std::fs::write(dir.join("my_postures.ron"), bad).unwrap();
    let (code, _, err) = grasp_bin(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("my_postures.ron") && err.contains("thumb_cmc_abd") && err.contains("[0, 90]"),
        "{err}"
    );
}

/// `grasp explain` says when the object lies flat, the fact that steers a
/// key on the table to a tip pinch at its edges; the shipped key, upright in
/// its lock, does not lie flat and takes the lateral pinch.
#[test]
fn explain_says_when_an_object_lies_flat() {
    let text = std::fs::read_to_string(scene("turn_key.ron")).unwrap();
    let flat = text
        .replacen("position_m: (0.36, 0.12, 0.10)", "position_m: (0.36, 0.0015, 0.10)", 1)
        .replacen("rotation_deg: (0.0, 0.0, 0.0)", "rotation_deg: (90.0, 0.0, 0.0)", 1);
    assert_ne!(flat, text, "fixture edit applies");
    let (code, out, err) = grasp_bin(&["explain", &write_tmp("flat_key.ron", &flat)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("material brass, lying flat on the table)"), "{out}");
    assert!(
        out.contains("fired: thin_flat_object_lying_tip_pinch -> pad opposition"),
        "{out}"
    );
    let (code, out, err) = grasp_bin(&["explain", &scene("turn_key.ron")]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("lying flat"), "{out}");
    assert!(
        out.contains("did not fire: thin_flat_object_lying_tip_pinch: does not lie flat"),
        "{out}"
    );
    assert!(
        out.contains("fired: thin_flat_object_lateral_pinch -> side opposition"),
        "{out}"
    );
}
