//! Bad scene files: each error kind gives a message naming file:line:column or
//! the field and its rule, a non-zero exit code, and writes nothing.

mod common;
use common::scene_path;
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grasp-bad-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a variant of the steel-cylinder scene, runs `grasp run` on it, and
/// returns (exit code, stderr, whether the output dir appeared).
fn run_variant(name: &str, from: &str, to: &str) -> (i32, String, bool, String) {
    let dir = tmp(name);
    let text = std::fs::read_to_string(scene_path("lift_steel_cylinder.ron")).unwrap();
    assert!(text.contains(from), "fixture text {from:?} present");
    let scene = dir.join(format!("{name}.ron"));
    std::fs::write(&scene, text.replacen(from, to, 1)).unwrap();
    let out = dir.join("out");
    let res = Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&res.stderr).into_owned();
    let wrote = out.exists();
    (
        res.status.code().unwrap_or(-1),
        stderr,
        wrote,
        scene.display().to_string(),
    )
}

#[test]
fn malformed_ron_names_file_line_and_column() {
    let (code, err, wrote, path) = run_variant("syntax", "tick_rate_hz: 60,", "tick_rate_hz: 60,,");
    assert_ne!(code, 0);
    // Line 8 of the scene file; the column of the stray comma.
    assert!(err.contains(&format!("{path}:8:")), "{err}");
    assert!(!wrote, "nothing written");
}

#[test]
fn non_positive_dimension_names_the_field() {
    let (code, err, wrote, _) = run_variant("negative", "hand_length_m: 0.19", "hand_length_m: -0.19");
    assert_ne!(code, 0);
    assert!(
        err.contains("hands[0].hand_length_m") && err.contains("positive"),
        "{err}"
    );
    assert!(!wrote);
}

#[test]
fn nan_dimension_names_the_field() {
    let (code, err, wrote, _) = run_variant("nan", "radius_m: 0.02", "radius_m: NaN");
    assert_ne!(code, 0);
    assert!(
        err.contains("objects[0].shape.radius_m") && err.contains("NaN"),
        "{err}"
    );
    assert!(!wrote);
}

#[test]
fn unknown_task_lists_the_known_goals() {
    let (code, err, wrote, _) = run_variant("task", "Goal(\"lift_steel_cylinder\")", "Goal(\"juggle\")");
    assert_ne!(code, 0);
    assert!(
        err.contains("hands[0].task") && err.contains("juggle") && err.contains("lift_steel_cylinder"),
        "{err}"
    );
    assert!(!wrote);
}

#[test]
fn object_inside_the_table_is_rejected() {
    let (code, err, wrote, _) = run_variant(
        "sunk",
        "position_m: (0.42, 0.15, 0.02)",
        "position_m: (0.42, 0.10, 0.02)",
    );
    assert_ne!(code, 0);
    assert!(
        err.contains("objects[0].position_m") && err.contains("below the table"),
        "{err}"
    );
    assert!(!wrote);
}

#[test]
fn unknown_field_is_a_syntax_error_with_position() {
    let (code, err, wrote, path) = run_variant("field", "mass_kg: 2.96,", "mass_kg: 2.96, colour: \"red\",");
    assert_ne!(code, 0);
    assert!(err.contains(&format!("{path}:")) && err.contains("colour"), "{err}");
    assert!(!wrote);
}

#[test]
fn check_accepts_the_shipped_scenes() {
    for s in ["lift_steel_cylinder.ron", "lift_heavy_box.ron", "two_hands.ron"] {
        let res = Command::new(env!("CARGO_BIN_EXE_grasp"))
            .args(["check", &scene_path(s)])
            .output()
            .unwrap();
        assert!(res.status.success(), "{s}: {}", String::from_utf8_lossy(&res.stderr));
    }
}

#[test]
fn run_writes_report_sequences_and_json() {
    let out = tmp("ok").join("out");
    let res = Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(["run", "-o", out.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let table = String::from_utf8_lossy(&res.stdout);
    assert!(table.contains("power_thumb_abducted"), "{table}");
    for f in ["report.ron", "report.json", "right.seq.ron"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["hands"][0]["outcome"], "grasped");
    let seq = std::fs::read_to_string(out.join("right.seq.ron")).unwrap();
    let seq = grasp::io::Sequence::from_ron(&seq, "right.seq.ron").unwrap();
    assert_eq!(
        seq.keyframes.len(),
        json["hands"][0]["keyframes"].as_u64().unwrap() as usize
    );
}
