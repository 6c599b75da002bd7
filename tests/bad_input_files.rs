//! Bad scene files: each error kind gives a message naming file:line:column or
//! the field and its rule, a non-zero exit code, and writes nothing.

mod common;
use common::{fresh_dir, scene_path};
use std::process::Command;

/// Writes a variant of the steel-cylinder scene, runs `grasp run` on it, and
/// returns (exit code, stderr, whether the output dir appeared).
fn run_variant(name: &str, from: &str, to: &str) -> (i32, String, bool, String) {
    let dir = fresh_dir(name);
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
fn a_lean_past_the_trunk_s_range_names_the_field_and_the_rule() {
    for bad in ["75", "-5", "NaN"] {
        let (code, err, wrote, _) = run_variant(
            "lean",
            "forearm_m: 0.25,",
            &format!("forearm_m: 0.25, max_lean_deg: {bad},"),
        );
        assert_ne!(code, 0);
        assert!(
            err.contains("hands[0].max_lean_deg: must be a number of degrees from 0 (a fixed trunk) to 60"),
            "{err}"
        );
        assert!(!wrote);
    }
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
    let out = fresh_dir("ok").join("out");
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

/// Runs `grasp check` on the demo scene's bytes with `edit` applied, in a
/// file named `name`: (exit code, stderr, the file's path).
fn check_bytes(name: &str, edit: impl Fn(Vec<u8>) -> Vec<u8>) -> (i32, String, String) {
    let scene = fresh_dir(&format!("bytes-{name}")).join(name);
    std::fs::write(
        &scene,
        edit(std::fs::read(scene_path("lift_steel_cylinder.ron")).unwrap()),
    )
    .unwrap();
    let res = Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(["check", scene.to_str().unwrap()])
        .output()
        .unwrap();
    let code = res.status.code().unwrap_or(-1);
    (
        code,
        String::from_utf8_lossy(&res.stderr).into_owned(),
        scene.display().to_string(),
    )
}

fn replaced(bytes: Vec<u8>, from: &str, to: &[u8]) -> Vec<u8> {
    let at = bytes
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap_or_else(|| panic!("fixture text {from:?} present"));
    [&bytes[..at], to, &bytes[at + from.len()..]].concat()
}

#[test]
fn invalid_utf8_names_the_line_and_column_of_the_first_bad_byte() {
    // Line 18 is `            material: "steel",`; the bad byte follows `"st`, 25 characters in.
    let (code, err, path) = check_bytes("utf8.ron", |b| replaced(b, "\"steel\"", b"\"st\xffeel\""));
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        format!("error: {path}:18:26: invalid UTF-8 (byte 0xff); the file must be UTF-8 text")
    );
}

#[test]
fn a_leading_byte_order_mark_is_skipped() {
    let (code, err, path) = check_bytes("bom.ron", |b| [b"\xef\xbb\xbf".as_slice(), &b].concat());
    assert_eq!(code, 0, "{err}");
    // Columns on the first line count from after it.
    let (code, err, _) = check_bytes("bom_bad.ron", |b| [b"\xef\xbb\xbf]".as_slice(), &b].concat());
    assert_eq!(code, 2);
    assert!(
        err.starts_with(&format!("error: {}:1:1: ", path.replace("bom.ron", "bom_bad.ron"))),
        "{err}"
    );
}

#[test]
fn a_hand_name_too_long_for_a_file_name_is_refused_at_check() {
    let long = "r".repeat(300);
    let (code, err, _) = check_bytes("long_name.ron", |b| {
        replaced(b, "name: \"right\"", format!("name: \"{long}\"").as_bytes())
    });
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("hands[0].name: must be at most 64 characters (it names a file), got \"rrrr")
            && err.contains("...\" (300 characters)"),
        "{err}"
    );
    assert!(!err.contains(&"r".repeat(65)), "the name is cut: {err}");
    // 64 characters pass; `.` and `..` never do.
    let (code, err, _) = check_bytes("name_64.ron", |b| {
        replaced(b, "name: \"right\"", format!("name: \"{}\"", "r".repeat(64)).as_bytes())
    });
    assert_eq!(code, 0, "{err}");
    for dots in ["..", "."] {
        let (code, err, _) = check_bytes("dots.ron", |b| {
            replaced(b, "name: \"right\"", format!("name: \"{dots}\"").as_bytes())
        });
        assert_eq!(code, 2);
        assert!(
            err.contains("must be non-empty ASCII letters, digits, '_' or '-'"),
            "{err}"
        );
    }
}

#[test]
fn a_syntax_error_echoes_at_most_the_offending_token_cut_short() {
    let field = "colour".repeat(2000);
    let (code, err, path) = check_bytes("long_token.ron", |b| {
        replaced(b, "mass_kg: 2.96,", format!("mass_kg: 2.96, {field}: 1,").as_bytes())
    });
    assert_eq!(code, 2, "{err}");
    assert!(err.starts_with(&format!("error: {path}:17:")), "{err}");
    assert!(
        err.contains("a token of 12000 characters, cut to its first 64"),
        "{err}"
    );
    assert!(err.len() < 400, "{} bytes: {err}", err.len());
}

#[test]
fn non_printing_characters_in_messages_are_escaped() {
    // An escape sequence and a bidi isolate in a goal and control characters
    // in the file's own name; a bidi override in an object name.
    let (code, err, _) = check_bytes("ctl\u{1b}[2J\u{202e}.ron", |b| {
        replaced(
            b,
            "Goal(\"lift_steel_cylinder\")",
            "Goal(\"x\u{1b}[31m\u{2066}y\")".as_bytes(),
        )
    });
    assert_eq!(code, 2);
    assert!(
        err.contains("ctl\\u{1b}[2J\\u{202e}.ron: hands[0].task: unknown task goal \"x\\u{1b}[31m\\u{2066}y\""),
        "{err}"
    );
    assert!(!err.contains(['\u{1b}', '\u{202e}', '\u{2066}']), "{err:?}");
    let (code, err, _) = check_bytes("dup.ron", |b| {
        replaced(b, "objects: [", "objects: [(name: \"steel\u{202e}\", shape: Cylinder(radius_m: 0.02, height_m: 0.30), position_m: (0.42, 0.15, 0.02)), (name: \"steel\u{202e}\", shape: Cylinder(radius_m: 0.02, height_m: 0.30), position_m: (0.42, 0.15, 0.02)),".as_bytes())
    });
    assert_eq!(code, 2);
    assert!(
        err.contains("objects[1].name: duplicate object name \"steel\\u{202e}\""),
        "{err}"
    );
    assert!(!err.contains('\u{202e}'), "{err:?}");
}
