//! Batch runs: hands drawn from (seed, id) alone do not leak into each other,
//! threads and shards change nothing but the speed, failing hands are
//! reported while the batch goes on, and bad specs are refused up front.

mod common;
use common::{FailureKind, Outcome, assert_clean, scene_path};
use grasp::Simulation;
use grasp::batch::{BatchSpec, Shard, merge, run, to_jsonl};
use std::path::PathBuf;
use std::sync::OnceLock;

fn study() -> BatchSpec {
    let path = scene_path("grasp_study.batch.ron");
    BatchSpec::from_ron(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

/// The study run once on two threads: its JSON lines.
fn two_threads() -> &'static String {
    static RUN: OnceLock<String> = OnceLock::new();
    RUN.get_or_init(|| to_jsonl(&run(&study(), Shard::ALL, 2).unwrap().0))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grasp-batch-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_hand_of_a_batch_reports_what_it_reports_alone() {
    let spec = study();
    let (hands, summary) = run(&spec, Shard::ALL, 2).unwrap();
    assert_eq!(hands.len(), 200);
    assert_eq!(summary.hands, 200);
    assert!(hands.windows(2).all(|w| w[0].id < w[1].id), "sorted by id");
    // Varied: both sides, a spread of sizes, both object kinds.
    assert!(hands.iter().any(|h| h.side == grasp::model::Side::Left));
    assert!(hands.iter().any(|h| h.side == grasp::model::Side::Right));
    let lengths: Vec<f32> = hands.iter().map(|h| h.hand.length).collect();
    let spread = lengths.iter().cloned().fold(f32::MIN, f32::max) - lengths.iter().cloned().fold(f32::MAX, f32::min);
    assert!(spread > 0.03, "hand lengths spread {spread} m");
    assert_eq!(summary.grasps.values().sum::<usize>(), 200);
    // Each hand alone, in a World of its own.
    let alone: Vec<_> = std::thread::scope(|s| {
        let jobs: Vec<_> = hands
            .chunks(100)
            .map(|part| {
                let spec = &spec;
                s.spawn(move || {
                    part.iter()
                        .map(|h| {
                            let mut sim = Simulation::new(&spec.scene(&[h.id]).unwrap());
                            sim.run();
                            sim.report().hands.remove(0)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    });
    for (h, a) in hands.iter().zip(&alone) {
        assert_eq!(&h.report, a, "hand {} differs when run alone", h.id);
    }
}

/// Every hand of the study (varied sizes, sides, bars and boxes) grasps the
/// way the catalogue scenes must: no segment more than 0.5 mm inside the
/// object or the table at any keyframe, no joint outside its limits, the
/// thumb and at least one VF2 finger ending within 1 mm of the object, and
/// the arm at the grasp pose to 1 mm.
#[test]
fn every_hand_of_the_study_grasps_without_entering_its_object() {
    let (hands, _) = run(&study(), Shard::ALL, 2).unwrap();
    let mut deepest = 0f32;
    for h in &hands {
        let r = &h.report;
        let id = h.id;
        assert_eq!(r.outcome, Outcome::Grasped, "hand {id}: {}", r.reason);
        assert_clean(r, &format!("hand {id}"));
        let touches = |prefix: &str| {
            r.contacts
                .iter()
                .any(|c| c.segment.starts_with(prefix) && c.distance_m <= 0.001)
        };
        assert!(
            touches("thumb"),
            "hand {id}: the thumb does not touch: {:?}",
            r.contacts
        );
        assert!(
            r.vf2.iter().any(|f| touches(&f.to_string())),
            "hand {id}: no VF2 finger touches: {:?}",
            r.contacts
        );
        deepest = deepest.max(r.max_penetration_m);
    }
    println!("study: deepest penetration {deepest} m over {} hands", hands.len());
}

#[test]
fn one_thread_and_two_give_the_same_bytes() {
    let one = to_jsonl(&run(&study(), Shard::ALL, 1).unwrap().0);
    assert_eq!(&one, two_threads());
}

#[test]
fn three_shards_merged_equal_the_whole_batch() {
    let spec = study();
    let dirs: Vec<PathBuf> = (0..3)
        .map(|i| {
            let shard = Shard { index: i, count: 3 };
            let (hands, summary) = run(&spec, shard, 1).unwrap();
            assert!(hands.iter().all(|h| h.id % 3 == i), "shard {i} takes ids = {i} mod 3");
            let dir = temp_dir(&format!("shard{i}"));
            std::fs::write(dir.join("hands.jsonl"), to_jsonl(&hands)).unwrap();
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&summary).unwrap()).unwrap();
            dir
        })
        .collect();
    let out = temp_dir("merged");
    let summary = merge(&dirs, &out).unwrap();
    assert_eq!(summary.hands, 200);
    assert_eq!(
        &std::fs::read_to_string(out.join("hands.jsonl")).unwrap(),
        two_threads()
    );
    // A hand in two shards is refused.
    let err = merge(&[dirs[0].clone(), dirs[0].clone()], &temp_dir("twice"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("in two shards"), "{err}");
}

#[test]
fn a_failing_hand_is_reported_and_the_batch_goes_on() {
    let path = scene_path("grasp_study.batch.ron");
    // A third population out of every arm's reach.
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "    objects: [",
        "    objects: [\n        (shape: Cylinder(radius_m: 0.02, height_m: 0.3), x_m: 1.5, z_m: 1.2, tasks: [\"lift_steel_cylinder\"]),",
    );
    let mut spec = BatchSpec::from_ron(&text, "far.batch.ron").unwrap();
    spec.count = 30;
    let (hands, summary) = run(&spec, Shard::ALL, 2).unwrap();
    let far = summary.outcomes.get("unreachable").copied().unwrap_or(0);
    let grasped = summary.outcomes.get("grasped").copied().unwrap_or(0);
    assert!(far > 0 && grasped > 0, "{:?}", summary.outcomes);
    assert_eq!(far + grasped, 30);
    for h in hands
        .iter()
        .filter(|h| h.report.outcome == Outcome::Failed(FailureKind::Unreachable))
    {
        assert!(!h.report.reason.is_empty(), "hand {} says why", h.id);
    }
}

#[test]
fn a_bad_spec_is_refused_before_any_work() {
    let text = std::fs::read_to_string(scene_path("grasp_study.batch.ron")).unwrap();
    let err = BatchSpec::from_ron(&text.replace("count: 200,", "count: 200,,"), "b.ron")
        .unwrap_err()
        .to_string();
    let line = text.lines().position(|l| l.contains("count: 200,")).unwrap() + 1;
    assert!(err.starts_with(&format!("b.ron:{line}:")), "{err}");
    let err = BatchSpec::from_ron(
        &text.replace(
            "hand_length_m: (min: 0.17, max: 0.21)",
            "hand_length_m: (min: 0.21, max: 0.17)",
        ),
        "b.ron",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("hands.hand_length_m") && err.contains("min <= max"),
        "{err}"
    );
    let err = BatchSpec::from_ron(&text.replace("\"lift_heavy_box\"", "\"juggle\""), "b.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("objects[1].tasks[0]") && err.contains("juggle"), "{err}");
}

#[test]
fn the_shard_comes_from_the_flag_slurm_or_kubernetes() {
    use grasp::cli::shard_from;
    let none = |_: &str| None;
    assert_eq!(
        shard_from(Some("2/5"), None, none).unwrap(),
        Shard { index: 2, count: 5 }
    );
    assert!(shard_from(Some("5/5"), None, none).is_err());
    let slurm = |k: &str| match k {
        "SLURM_ARRAY_TASK_ID" => Some("3".to_string()),
        "SLURM_ARRAY_TASK_COUNT" => Some("8".to_string()),
        _ => None,
    };
    assert_eq!(shard_from(None, None, slurm).unwrap(), Shard { index: 3, count: 8 });
    let k8s = |k: &str| (k == "JOB_COMPLETION_INDEX").then(|| "1".to_string());
    assert_eq!(shard_from(None, Some(4), k8s).unwrap(), Shard { index: 1, count: 4 });
    assert!(
        shard_from(None, None, k8s)
            .unwrap_err()
            .to_string()
            .contains("--shards")
    );
    assert_eq!(shard_from(None, None, none).unwrap(), Shard::ALL);
}

#[test]
fn the_cli_writes_the_outputs_and_a_rerun_skips_a_finished_shard() {
    let dir = temp_dir("cli");
    let grasp = common::grasp_cli;
    let spec = scene_path("grasp_study.batch.ron");
    let out = grasp(&[
        "batch",
        &spec,
        "-o",
        dir.to_str().unwrap(),
        "--shard",
        "1/4",
        "--threads",
        "2",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines = std::fs::read_to_string(dir.join("hands.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 50);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["hands"], 50);
    assert!(summary["hand_ticks_per_second"].as_f64().unwrap() > 0.0);
    let again = grasp(&["batch", &spec, "-o", dir.to_str().unwrap(), "--shard", "1/4"]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("already done"));
    // A bad spec fails with its position, exit 2, and writes nothing.
    let bad = dir.join("bad.batch.ron");
    std::fs::write(&bad, "(version: 1, name: \"x\", seed: 1, count: )").unwrap();
    let empty = temp_dir("bad-out");
    let out = grasp(&["batch", bad.to_str().unwrap(), "-o", empty.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.batch.ron:1:"));
    assert!(!empty.join("hands.jsonl").exists());
}

/// `grasp batch SPEC --scene-of ID -o FILE` writes hand ID alone as a scene
/// file; `grasp run` on it reports exactly what the batch reports for that
/// hand (a hand of a study can be looked at, rendered and exported). An id
/// outside the batch is refused, naming the field, and writes nothing.
#[test]
fn one_hand_of_a_batch_is_written_as_a_scene_that_runs_the_same() {
    let dir = common::fresh_dir("scene-of");
    let spec = scene_path("coverage.batch.ron");
    let scene = dir.join("hand_52.ron");
    let out = common::grasp_cli(&["batch", &spec, "--scene-of", "52", "-o", scene.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&scene).unwrap();
    let alone = grasp::io::Scene::from_ron(&text, "hand_52.ron", grasp::io::Libraries::embedded()).unwrap();
    let mut sim = Simulation::new(&alone);
    sim.run();
    let batch = BatchSpec::from_ron(&std::fs::read_to_string(&spec).unwrap(), &spec).unwrap();
    let mut within = Simulation::new(&batch.scene(&[52]).unwrap());
    within.run();
    assert_eq!(sim.report().hands, within.report().hands);
    let missing = dir.join("missing.ron");
    let out = common::grasp_cli(&["batch", &spec, "--scene-of", "1000", "-o", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("count") && err.contains("hand 1000 is not in the batch"),
        "{err}"
    );
    assert!(!missing.exists());
}
