//! Every loaded sequence is checked whole (issue 13): its skeleton's
//! hierarchy and state layout, every number finite and within its bound,
//! rotations and axes unit, limits ordered, indices in range; `stretch`
//! checks its result before writing; and what `grasp run` writes loads,
//! samples, stretches, exports and renders.

mod common;
use common::{fresh_dir, grasp_cli, load, run, scene_path, sequence};
use glam::{Quat, Vec3};
use grasp::geometry::ContactShape;
use grasp::io::{MAX_KEYFRAMES, MAX_TIME_S, MIN_KEYFRAME_INTERVAL_S, Sequence};
use grasp::model::{MAX_ANGLE_RAD, MAX_COORDINATE_M, MAX_DIMENSION_M, UNIT_TOLERANCE};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The demo's sequence (run once per test binary).
fn demo() -> Sequence {
    static DEMO: OnceLock<Sequence> = OnceLock::new();
    DEMO.get_or_init(|| {
        let (sim, _) = run(&load("lift_steel_cylinder.ron"));
        sequence(&sim, "right")
    })
    .clone()
}

/// The error loading the demo sequence changed by `mutate` gives, saved and
/// read back as a file would be.
fn refusal(mutate: impl FnOnce(&mut Sequence)) -> String {
    let mut seq = demo();
    mutate(&mut seq);
    match Sequence::from_ron(&seq.to_ron(), "bad.seq.ron") {
        Ok(_) => panic!("the mutated sequence loaded"),
        Err(e) => e.to_string(),
    }
}

/// The mutated demo sequence is refused naming `field` and the rule (each of `rule`'s words).
fn assert_refused(what: &str, field: &str, rule: &[&str], mutate: impl FnOnce(&mut Sequence)) {
    let err = refusal(mutate);
    assert!(
        err.starts_with(&format!("bad.seq.ron: {field}: ")),
        "{what}: the error names {field}: {err}"
    );
    for word in rule {
        assert!(err.contains(word), "{what}: the error says {word:?}: {err}");
    }
}

#[test]
fn the_demo_sequence_passes_the_check() {
    let seq = demo();
    seq.check("right.seq.ron").unwrap();
    seq.skeleton.check("right.seq.ron", "skeleton").unwrap();
}

#[test]
fn parents_come_before_their_children() {
    let rule = ["parents come before their children"];
    let field = "skeleton.joints[3].parent";
    assert_refused("parent 999", field, &rule, |s| s.skeleton.joints[3].parent = Some(999));
    assert_refused("its own parent", field, &rule, |s| {
        s.skeleton.joints[3].parent = Some(3)
    });
    // A later parent is how a cycle starts (3 -> 4 -> 3).
    assert_refused("a later parent", field, &rule, |s| {
        s.skeleton.joints[3].parent = Some(4)
    });
    assert_refused(
        "the first joint with a parent",
        "skeleton.joints[0].parent",
        &["must be the root"],
        |s| s.skeleton.joints[0].parent = Some(1),
    );
}

#[test]
fn there_is_exactly_one_root() {
    assert_refused(
        "a second root",
        "skeleton.joints[6].parent",
        &["exactly one root", "None"],
        |s| s.skeleton.joints[6].parent = None,
    );
    assert_refused("no joints", "skeleton.joints", &["1 to 1024 joints", "got 0"], |s| {
        s.skeleton.joints.clear()
    });
}

#[test]
fn first_dof_is_the_running_sum_and_dof_count_the_total() {
    for bad in [1000, 27, 6] {
        assert_refused(
            "first_dof",
            "skeleton.joints[3].first_dof",
            &["must be 7", "DOFs of the joints before it", &format!("got {bad}")],
            |s| s.skeleton.joints[3].first_dof = bad,
        );
    }
    assert_refused(
        "dof_count",
        "skeleton.dof_count",
        &["number of DOFs of the joints, 28", "got 27"],
        |s| s.skeleton.dof_count = 27,
    );
    // A joint with a fourth DOF.
    assert_refused("four DOFs", "skeleton.joints[17].dofs", &["at most 3 DOFs"], |s| {
        let extra = s.skeleton.joints[17].dofs[0].clone();
        s.skeleton.joints[17].dofs.extend([extra.clone(), extra.clone(), extra]);
    });
}

#[test]
fn every_skeleton_coordinate_is_finite_and_within_its_bound() {
    let rule = ["finite", "within +-1000 m"];
    assert_eq!(MAX_COORDINATE_M, 1000.0);
    for v in [f32::NAN, f32::INFINITY, 1e30, 1000.5] {
        assert_refused("offset", "skeleton.joints[4].offset", &rule, |s| {
            s.skeleton.joints[4].offset.y = v
        });
        assert_refused("segment", "skeleton.segments[2].local.translation", &rule, |s| {
            s.skeleton.segments[2].local.translation.x = v
        });
        assert_refused("tip", "skeleton.digits[1].tip", &rule, |s| {
            s.skeleton.digits[1].tip.z = v
        });
    }
    // At the bound itself it loads.
    let mut seq = demo();
    seq.skeleton.joints[4].offset.y = MAX_COORDINATE_M;
    Sequence::from_ron(&seq.to_ron(), "edge.seq.ron").unwrap();
}

#[test]
fn rotations_are_unit_quaternions() {
    let rule = ["unit quaternion", "0.001"];
    assert_eq!(UNIT_TOLERANCE, 1e-3);
    for q in [
        Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
        Quat::from_xyzw(0.0, 0.0, 0.0, 1.002),
        Quat::from_xyzw(0.0, f32::INFINITY, 0.0, 1.0),
    ] {
        assert_refused("rest", "skeleton.joints[3].rest", &rule, |s| {
            s.skeleton.joints[3].rest = q
        });
        assert_refused("base", "base.rotation", &rule, |s| s.base.rotation = q);
        assert_refused("segment", "skeleton.segments[0].local.rotation", &rule, |s| {
            s.skeleton.segments[0].local.rotation = q
        });
        assert_refused("object", "objects[0].pose.rotation", &rule, |s| {
            s.objects[0].pose.rotation = q
        });
    }
    // Within the tolerance it loads (a file's rounding).
    let mut seq = demo();
    seq.skeleton.joints[3].rest = Quat::from_xyzw(0.0, 0.0, 0.0, 1.0009);
    Sequence::from_ron(&seq.to_ron(), "near.seq.ron").unwrap();
}

#[test]
fn dof_axes_are_unit_and_limits_ordered_finite_and_within_a_turn() {
    for axis in [
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, f32::NAN),
        Vec3::new(0.0, 0.0, 1e30),
    ] {
        assert_refused(
            "axis",
            "skeleton.joints[1].dofs[0].axis",
            &["unit vector", "0.001"],
            |s| s.skeleton.joints[1].dofs[0].axis = axis,
        );
    }
    let turn = ["finite angle", "6.2832 rad"];
    assert!((MAX_ANGLE_RAD - std::f32::consts::TAU).abs() < 1e-6);
    for v in [f32::NAN, f32::NEG_INFINITY, -7.0, -1e30] {
        assert_refused("min", "skeleton.joints[1].dofs[0].min", &turn, |s| {
            s.skeleton.joints[1].dofs[0].min = v
        });
    }
    for v in [f32::NAN, f32::INFINITY, 7.0] {
        assert_refused("max", "skeleton.joints[1].dofs[0].max", &turn, |s| {
            s.skeleton.joints[1].dofs[0].max = v
        });
    }
    assert_refused(
        "min above max",
        "skeleton.joints[1].dofs[0].max",
        &["must be at least min (3 rad)"],
        |s| s.skeleton.joints[1].dofs[0].min = 3.0,
    );
}

#[test]
fn segment_and_object_shapes_are_positive_finite_and_bounded() {
    let rule = ["positive finite number of metres up to 1000"];
    assert_eq!(MAX_DIMENSION_M, 1000.0);
    for v in [0.0, -0.01, f32::NAN, f32::INFINITY, 1e30] {
        assert_refused("ellipsoid", "skeleton.segments[3].shape.semi_axes.y", &rule, |s| {
            s.skeleton.segments[3].shape = ContactShape::Ellipsoid {
                semi_axes: Vec3::new(0.01, v, 0.01),
            }
        });
        assert_refused("palm", "skeleton.segments[0].shape.radius", &rule, |s| {
            s.skeleton.segments[0].shape = ContactShape::RoundBox {
                half_extents: Vec3::splat(0.03),
                radius: v,
            }
        });
        assert_refused("object", "objects[0].shape.half_height", &rule, |s| {
            s.objects[0].shape = ContactShape::Cylinder {
                radius: 0.02,
                half_height: v,
            }
        });
    }
}

#[test]
fn the_base_objects_and_path_are_finite_and_within_bounds() {
    let rule = ["finite", "within +-1000 m"];
    for v in [f32::NAN, f32::INFINITY, 1e30] {
        assert_refused("base", "base.translation", &rule, |s| s.base.translation.x = v);
        assert_refused("object", "objects[0].pose.translation", &rule, |s| {
            s.objects[0].pose.translation.y = v
        });
        assert_refused("path", "path[1]", &rule, |s| {
            s.path = vec![Vec3::new(0.3, 0.2, 0.1), Vec3::new(0.3, v, 0.1)]
        });
    }
    assert_refused("33 path points", "path", &["at most 32 control points"], |s| {
        s.path = vec![Vec3::new(0.3, 0.2, 0.1); 33]
    });
}

#[test]
fn every_index_of_the_skeleton_is_in_range() {
    let joints = ["must index one of the 18 joints (0 to 17), got 99"];
    let segments = ["must index one of the 16 segments (0 to 15), got 99"];
    assert_refused("segment joint", "skeleton.segments[5].joint", &joints, |s| {
        s.skeleton.segments[5].joint = 99
    });
    assert_refused("digit joint", "skeleton.digits[2].joints[2]", &joints, |s| {
        s.skeleton.digits[2].joints[2] = 99
    });
    assert_refused("digit segment", "skeleton.digits[4].segments[0]", &segments, |s| {
        s.skeleton.digits[4].segments[0] = 99
    });
    assert_refused("wrist", "skeleton.wrist", &joints, |s| s.skeleton.wrist = 99);
    assert_refused("arm joint", "skeleton.arm_joints[1]", &joints, |s| {
        s.skeleton.arm_joints[1] = 99
    });
    assert_refused("palm", "skeleton.palm", &segments, |s| s.skeleton.palm = 99);
    assert_refused(
        "digit order",
        "skeleton.digits[1].digit",
        &["must be index", "thumb, index, middle, ring, little"],
        |s| s.skeleton.digits[1].digit = grasp::model::Digit::Ring,
    );
}

#[test]
fn names_units_and_the_hand_are_what_grasp_writes() {
    assert_refused("joint name", "skeleton.joints[4].name", &["without spaces"], |s| {
        s.skeleton.joints[4].name = "thumb mcp".into()
    });
    assert_refused(
        "duplicate joint",
        "skeleton.joints[7].name",
        &["duplicate joint name \"index_mcp\""],
        |s| s.skeleton.joints[7].name = "index_mcp".into(),
    );
    assert_refused("dof name", "skeleton.joints[1].dofs[0].name", &["non-empty"], |s| {
        s.skeleton.joints[1].dofs[0].name = String::new()
    });
    assert_refused("hand", "hand", &["ASCII letters"], |s| s.hand = "../right".into());
    assert_refused("units", "units", &["metres, seconds, radians", "inches"], |s| {
        s.units = "inches".into()
    });
}

#[test]
fn keyframe_angles_roots_and_times_are_finite_and_bounded() {
    for v in [f32::NAN, f32::INFINITY, 1e30, 7.0, -6.3] {
        assert_refused("angle", "keyframes[2].angles[5]", &["finite angle", "6.2832"], |s| {
            s.keyframes[2].angles[5] = v
        });
    }
    for v in [f32::NAN, f32::NEG_INFINITY, 1e30, 1000.5] {
        assert_refused(
            "root",
            "keyframes[4].root_translation",
            &["finite", "within +-1000 m"],
            |s| s.keyframes[4].root_translation.z = v,
        );
    }
    assert_eq!(MAX_TIME_S, 1e5);
    for (time, got) in [(1e7, "got 10000000"), (-0.5, "got -0.5"), (f32::INFINITY, "got inf")] {
        assert_refused(
            "time",
            "keyframes[0].time",
            &["finite number of seconds in [0, 100000]", got],
            |s| s.keyframes[0].time = time,
        );
    }
    // Times spaced 1e-44 s apart (denormals) are not keyframes apart.
    assert_eq!(MIN_KEYFRAME_INTERVAL_S, 1e-5);
    assert_refused(
        "denormal times",
        "keyframes[1].time",
        &["at least 0.00001 s after the keyframe before"],
        |s| {
            for (k, key) in s.keyframes.iter_mut().enumerate() {
                key.time = k as f32 * 1e-44;
            }
        },
    );
    assert_refused("no keyframes", "keyframes", &["1 to 1000000 keyframes"], |s| {
        s.keyframes.clear()
    });
    // A first interval so short that a BVH file of the span would hold more
    // than MAX_KEYFRAMES frames.
    assert_refused("first interval", "keyframes[1].time", &["BVH", "1000000 frames"], |s| {
        let n = s.keyframes.len() as f32;
        for (k, key) in s.keyframes.iter_mut().enumerate().skip(1) {
            key.time = 2e-5 + (k - 1) as f32 * (50.0 / n);
        }
    });
    assert_eq!(MAX_KEYFRAMES, 1_000_000);
}

/// Runs `grasp` and returns (exit code, standard error).
fn cli(args: &[&str]) -> (Option<i32>, String) {
    let out = grasp_cli(args);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Every command that reads a sequence, on `file`, writing into `dir`:
/// each `(args, output)` pair.
fn every_reader(file: &Path, dir: &Path) -> Vec<(Vec<String>, PathBuf)> {
    let f = file.to_str().unwrap().to_string();
    let out = |name: &str| dir.join(name);
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let o = |p: &PathBuf| p.to_str().unwrap().to_string();
    let (stretched, glb, bvh, png) = (out("out.seq.ron"), out("out.glb"), out("out.bvh"), out("out.png"));
    let sample_out = out("sample.json");
    vec![
        (s(&["sample", &f, "--time", "0.5", "--json"]), sample_out),
        (
            s(&["stretch", &f, "--duration", "3", "--fps", "24", "-o", &o(&stretched)]),
            stretched,
        ),
        (s(&["export", &f, "-o", &o(&glb)]), glb),
        (s(&["export", &f, "-o", &o(&bvh)]), bvh),
        (
            s(&["render", &f, "-o", &o(&png), "--width", "200", "--height", "400"]),
            png,
        ),
    ]
}

/// A bad sequence: its name, the field its error names, the change that makes it.
type Case = (&'static str, &'static str, fn(&mut Sequence));

#[test]
fn every_command_refuses_a_bad_sequence_and_writes_nothing() {
    let cases: [Case; 5] = [
        ("parent", "skeleton.joints[3].parent", |s| {
            s.skeleton.joints[3].parent = Some(999)
        }),
        ("first_dof", "skeleton.joints[3].first_dof", |s| {
            s.skeleton.joints[3].first_dof = 1000
        }),
        ("rest", "skeleton.joints[0].rest", |s| {
            s.skeleton.joints[0].rest = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)
        }),
        ("axis", "skeleton.joints[2].dofs[1].axis", |s| {
            s.skeleton.joints[2].dofs[1].axis.x = f32::NAN
        }),
        ("object", "objects[0].shape.radius", |s| {
            s.objects[0].shape = ContactShape::Cylinder {
                radius: f32::INFINITY,
                half_height: 0.15,
            }
        }),
    ];
    for (name, field, mutate) in cases {
        let dir = fresh_dir(&format!("bad-{name}"));
        let mut seq = demo();
        mutate(&mut seq);
        let file = dir.join("bad.seq.ron");
        std::fs::write(&file, seq.to_ron()).unwrap();
        for (args, output) in every_reader(&file, &dir) {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let (code, err) = cli(&args);
            assert_eq!(code, Some(2), "{name}: {args:?}: {err}");
            assert!(
                err.contains(&format!("bad.seq.ron: {field}: ")),
                "{name}: {args:?}: {err}"
            );
            assert!(!output.exists(), "{name}: {args:?} wrote {}", output.display());
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn stretch_bounds_its_flags_before_any_work() {
    let dir = fresh_dir("flags");
    let file = dir.join("right.seq.ron");
    std::fs::write(&file, demo().to_ron()).unwrap();
    let out = dir.join("out.seq.ron");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    for (args, field, words) in [
        // 2 s at 1e12 keyframes per second: two million million keyframes.
        (vec!["--fps", "1e12"], "--fps", vec!["more than the 1000000"]),
        (
            vec!["--duration", "1e5", "--fps", "11"],
            "--fps",
            vec!["1100002 keyframes", "1000000"],
        ),
        (vec!["--fps", "1e-9"], "--fps", vec!["at least 0.00001"]),
        (vec!["--duration", "1e6"], "--duration", vec!["up to 100000"]),
        (vec!["--duration", "inf"], "--duration", vec!["inf"]),
    ] {
        let mut all = vec!["stretch", f];
        all.extend(&args);
        all.extend(["-o", o]);
        let (code, err) = cli(&all);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("command line: {field}: ")), "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: {err}");
        }
        assert!(!out.exists(), "{args:?} wrote the output");
    }
    // At the limit the library allows it: 2 s at 499,999 keyframes per
    // second make 999,999 grid keyframes and the last, 1,000,000.
    let seq = demo();
    assert_eq!(seq.duration(), 2.0);
    seq.check_retiming("right.seq.ron", None, Some(499_999.0)).unwrap();
    let e = seq
        .check_retiming("right.seq.ron", None, Some(500_000.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("1000002 keyframes") && e.contains("1000000"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stretch_checks_its_result_and_writes_nothing_it_would_refuse() {
    let dir = fresh_dir("result");
    let file = dir.join("right.seq.ron");
    std::fs::write(&file, demo().to_ron()).unwrap();
    let out = dir.join("fast.seq.ron");
    // 60 intervals in 0.0001 s are 1.7 us apart, under MIN_KEYFRAME_INTERVAL_S.
    let (code, err) = cli(&[
        "stretch",
        file.to_str().unwrap(),
        "--duration",
        "0.0001",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(
            "fast.seq.ron (the stretched sequence, not written): keyframes[1].time: must be at least 0.00001 s"
        ),
        "{err}"
    );
    assert!(!out.exists());
    // The library's retiming check says the same of the flags as the command.
    let seq = demo();
    let e = seq
        .check_retiming("right.seq.ron", None, Some(1e12))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--fps") && e.contains("1000000"), "{e}");
    seq.check_retiming("right.seq.ron", Some(3.0), Some(24.0)).unwrap();
    let mut single = demo();
    single.keyframes.truncate(1);
    let e = single
        .check_retiming("one.seq.ron", Some(3.0), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("one.seq.ron: keyframes: ") && e.contains("no duration"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// What `grasp run` writes, every other command reads: each sequence of a
/// shipped scene samples, stretches (the result loads and passes the
/// check), exports to glTF and BVH (read back: a node per joint, no node
/// its own child; a BVH joint per joint) and renders.
#[test]
fn what_grasp_run_writes_every_command_reads() {
    for scene in ["lift_steel_cylinder.ron", "two_hands.ron", "edited_reach_path.ron"] {
        let dir = fresh_dir(&format!("rt-{scene}"));
        let (code, err) = cli(&["run", &scene_path(scene), "-o", dir.to_str().unwrap()]);
        assert_eq!(code, Some(0), "{scene}: {err}");
        let mut seqs: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().ends_with(".seq.ron"))
            .collect();
        seqs.sort();
        assert!(!seqs.is_empty(), "{scene}: no sequences");
        for file in &seqs {
            let seq = Sequence::load(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let outs = dir.join(file.file_stem().unwrap());
            std::fs::create_dir_all(&outs).unwrap();
            for (args, output) in every_reader(file, &outs) {
                let args: Vec<&str> = args.iter().map(String::as_str).collect();
                let out = grasp_cli(&args);
                assert!(
                    out.status.success(),
                    "{args:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                if args[0] == "sample" {
                    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                    assert_eq!(v["joints"].as_array().unwrap().len(), seq.skeleton.joints.len());
                    continue;
                }
                assert!(output.exists(), "{args:?}");
            }
            let stretched = Sequence::load(&outs.join("out.seq.ron")).unwrap();
            stretched.check("out.seq.ron").unwrap();
            assert!((stretched.duration() - 3.0).abs() < 1e-5);
            assert_eq!(stretched.keyframes.len(), 3 * 24 + 1);
            let glb = gltf::Gltf::from_slice(&std::fs::read(outs.join("out.glb")).unwrap()).unwrap();
            let names: Vec<String> = glb
                .document
                .nodes()
                .filter_map(|n| n.name().map(String::from))
                .collect();
            for j in &seq.skeleton.joints {
                assert!(names.contains(&j.name), "{}: glb node {}", file.display(), j.name);
            }
            for node in glb.document.nodes() {
                assert!(
                    node.children().all(|c| c.index() != node.index()),
                    "a node its own child"
                );
            }
            let bvh = bvh_anim::from_str(&std::fs::read_to_string(outs.join("out.bvh")).unwrap()).unwrap();
            assert_eq!(
                bvh.joints().count(),
                seq.skeleton.joints.len() + 1,
                "the root and every joint"
            );
            assert_eq!(bvh.frames().count(), seq.keyframes.len());
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
