//! Keyframed sequences (thesis 4.2.5, 4.3): save and load, sampling between
//! keyframes, retiming and resampling, and bad sequence files.

mod common;
use common::{grasp_cli, load, run, sequence};
use grasp::io::Sequence;

fn demo_sequence() -> Sequence {
    let (sim, _) = run(&load("lift_steel_cylinder.ron"));
    sequence(&sim, "right")
}

#[test]
fn a_saved_sequence_loads_back_exactly() {
    let seq = demo_sequence();
    let text = seq.to_ron();
    let back = Sequence::from_ron(&text, "right.seq.ron").unwrap();
    assert_eq!(back, seq);
    assert_eq!(back.to_ron(), text, "a second save gives the same bytes");
}

#[test]
fn sampling_returns_keyframes_at_their_times_and_stays_between_them() {
    let seq = demo_sequence();
    assert!(seq.keyframes.len() > 10);
    for k in &seq.keyframes {
        let s = seq.sample(k.time);
        assert_eq!(s.angles, k.angles, "t = {}", k.time);
        assert_eq!(s.root_translation, k.root_translation);
    }
    for w in seq.keyframes.windows(2) {
        let t = 0.37 * w[0].time + 0.63 * w[1].time;
        let s = seq.sample(t);
        for (i, a) in s.angles.iter().enumerate() {
            let (lo, hi) = (w[0].angles[i].min(w[1].angles[i]), w[0].angles[i].max(w[1].angles[i]));
            assert!(
                *a >= lo - 1e-6 && *a <= hi + 1e-6,
                "dof {i} at t = {t}: {a} not in [{lo}, {hi}]"
            );
        }
        for r in &s.rotations {
            assert!((r.length() - 1.0).abs() < 1e-5, "rotation {r} not unit at t = {t}");
        }
    }
    // A three-DOF joint's rotation is the slerp of its neighbours' rotations
    // (which per-angle interpolation is not), a one-DOF joint's is its
    // interpolated angle's rotation.
    let shoulder = seq.skeleton.joint_index("shoulder").unwrap();
    let mut differ = 0;
    for w in seq.keyframes.windows(2) {
        let t = 0.5 * (w[0].time + w[1].time);
        let s = seq.sample(t);
        let j = &seq.skeleton.joints[shoulder];
        let (qa, qb) = (
            j.local_pose(seq.skeleton.joint_angles(shoulder, &w[0].angles)).rotation,
            j.local_pose(seq.skeleton.joint_angles(shoulder, &w[1].angles)).rotation,
        );
        let near = |a: glam::Quat, b: glam::Quat| (a - b).length().min((a + b).length()) < 1e-5;
        assert!(near(s.rotations[shoulder], qa.slerp(qb, 0.5)), "t = {t}");
        let per_angle = j.local_pose(seq.skeleton.joint_angles(shoulder, &s.angles)).rotation;
        if !near(per_angle, qa.slerp(qb, 0.5)) {
            differ += 1;
        }
    }
    assert!(
        differ > 0,
        "somewhere slerp and per-angle interpolation differ, and sample slerps"
    );
    let m = &seq.skeleton;
    let elbow = m.joint_index("elbow").unwrap();
    let w = &seq.keyframes[20..22];
    let t = 0.5 * (w[0].time + w[1].time);
    let s = seq.sample(t);
    let direct = m.joints[elbow].local_pose(m.joint_angles(elbow, &s.angles)).rotation;
    // (As quaternions: glam's angle_between is an acos, 7e-4 rad of noise
    // for equal f32 rotations.)
    let near = |a: glam::Quat, b: glam::Quat| (a - b).length().min((a + b).length()) < 1e-5;
    assert!(near(s.rotations[elbow], direct), "{} vs {direct}", s.rotations[elbow]);
    // Clamped at the ends.
    assert_eq!(seq.sample(-1.0).angles, seq.keyframes[0].angles);
    assert_eq!(seq.sample(1e3).angles, seq.keyframes.last().unwrap().angles);
}

#[test]
fn stretching_to_twice_the_duration_plays_the_same_motion_at_half_speed() {
    let seq = demo_sequence();
    let long = seq.stretched(2.0 * seq.duration());
    assert!((long.duration() - 2.0 * seq.duration()).abs() < 1e-5);
    for k in 0..=40 {
        let t = seq.duration() * k as f32 / 40.0;
        let (a, b) = (seq.sample(t), long.sample(2.0 * t));
        for (x, y) in a.angles.iter().zip(&b.angles) {
            assert!((x - y).abs() <= 1e-6, "t = {t}: {x} vs {y}");
        }
        assert!((a.root_translation - b.root_translation).length() <= 1e-6);
    }
}

#[test]
fn resampling_keeps_the_end_pose_and_the_motion_between() {
    let seq = demo_sequence();
    for fps in [7.0, 24.0, 100.0] {
        let r = seq.resampled(fps);
        let (end, new_end) = (seq.keyframes.last().unwrap(), r.keyframes.last().unwrap());
        assert_eq!(new_end, end, "{fps} fps keeps the last keyframe");
        assert_eq!(r.keyframes[0].angles, seq.keyframes[0].angles);
        let n = (seq.duration() * fps).ceil() as usize + 1;
        assert!(
            r.keyframes.len().abs_diff(n) <= 1,
            "{fps} fps: {} keyframes, about {n}",
            r.keyframes.len()
        );
        for w in r.keyframes.windows(2) {
            assert!(w[1].time > w[0].time && w[1].time - w[0].time <= 1.0 / fps + 1e-5);
        }
        // Each new keyframe is the old motion at its time.
        for k in &r.keyframes {
            let s = seq.sample(k.time);
            for (x, y) in s.angles.iter().zip(&k.angles) {
                assert!((x - y).abs() <= 1e-6);
            }
        }
    }
}

#[test]
fn the_cli_samples_and_stretches_sequence_files() {
    let dir = std::env::temp_dir().join(format!("grasp-seq-{}", std::process::id()));
    let seq = demo_sequence();
    let file = dir.join("right.seq.ron");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&file, seq.to_ron()).unwrap();
    // Negative times are times (clamped to the start), not flags.
    let out = grasp_cli(&["sample", file.to_str().unwrap(), "--time", "-1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let t = seq.keyframes[17].time;
    let out = grasp_cli(&["sample", file.to_str().unwrap(), "--time", &t.to_string(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hand"], "right");
    let elbow = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == "elbow")
        .unwrap();
    let i = seq.skeleton.dof_index("elbow_flex").unwrap();
    let rad = elbow["dofs"][0]["rad"].as_f64().unwrap() as f32;
    assert!((rad - seq.keyframes[17].angles[i]).abs() < 1e-6);

    let stretched = dir.join("slow.seq.ron");
    let out = grasp_cli(&[
        "stretch",
        file.to_str().unwrap(),
        "--duration",
        "6",
        "--fps",
        "24",
        "-o",
        stretched.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let back = Sequence::from_ron(&std::fs::read_to_string(&stretched).unwrap(), "slow.seq.ron").unwrap();
    assert!((back.duration() - 6.0).abs() < 1e-5);
    assert_eq!(back.keyframes.len(), 6 * 24 + 1);
    assert_eq!(
        back.keyframes.last().unwrap().angles,
        seq.keyframes.last().unwrap().angles
    );

    // Bad values name the flag; nothing is written.
    let bad = dir.join("bad.seq.ron");
    let out = grasp_cli(&[
        "stretch",
        file.to_str().unwrap(),
        "--duration=-1",
        "-o",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--duration"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!bad.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sequence_of_another_version_or_malformed_names_file_line_and_column() {
    let text = demo_sequence().to_ron();
    let current = format!("version: {},", grasp::io::SEQUENCE_VERSION);
    let other = text.replacen(&current, "version: 9,", 1);
    assert_ne!(other, text);
    let err = Sequence::from_ron(&other, "old.seq.ron").unwrap_err().to_string();
    let line = other.lines().position(|l| l.contains("version: 9")).unwrap() + 1;
    assert!(err.starts_with(&format!("old.seq.ron:{line}:")), "{err}");
    assert!(err.contains("version 9"), "{err}");
    // A newer version with fields this build does not know still says "version".
    let newer = other.replacen("hand:", "colour: \"red\",\n    hand:", 1);
    let err = Sequence::from_ron(&newer, "new.seq.ron").unwrap_err().to_string();
    assert!(err.contains("version 9"), "{err}");
    // Keyframes that parse but cannot be played name their field.
    let mut bad = demo_sequence();
    bad.keyframes[3].angles.pop();
    let err = Sequence::from_ron(&bad.to_ron(), "short.seq.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("keyframes[3].angles") && err.contains("DOFs"), "{err}");
    let mut bad = demo_sequence();
    bad.keyframes[5].time = bad.keyframes[4].time;
    let err = Sequence::from_ron(&bad.to_ron(), "order.seq.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("keyframes[5].time"), "{err}");
    let mut bad = demo_sequence();
    bad.keyframes[2].angles[0] = f32::NAN;
    let err = Sequence::from_ron(&bad.to_ron(), "nan.seq.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("keyframes[2].angles") && err.contains("finite"), "{err}");
    let broken = text.replacen("keyframes: [", "keyframes: [(", 1);
    let err = Sequence::from_ron(&broken, "broken.seq.ron").unwrap_err().to_string();
    let line = broken.lines().position(|l| l.contains("keyframes: [(")).unwrap() + 1;
    assert!(err.starts_with("broken.seq.ron:"), "{err}");
    let at: usize = err.split(':').nth(1).unwrap().parse().unwrap();
    assert!(at >= line, "{err}: the error is at or after line {line}");
}
