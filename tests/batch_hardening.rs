//! Batch runs that are never stale, late or misplaced: a rerun is skipped
//! only when the directory holds this spec's, shard's and program's intact
//! results; `merge` refuses a corrupt or foreign shard; a value a hand draws
//! that breaks a rule is found before the first tick and named by the
//! spec's own field and the hand's id; counts and timings over the limits
//! are refused at parse time; and a failed write leaves nothing new.

mod common;
use common::{fresh_dir, grasp_cli, listing, scene_path};
use grasp::batch::{
    BatchSpec, MAX_BATCH_HANDS, MAX_HAND_KEYFRAMES, MAX_TICKS, Shard, hand_ticks, run, run_counting, to_jsonl, validate,
};
use grasp::geometry::ShapeSpec;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The system allocator, keeping the largest single request it has seen.
struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

#[expect(
    unsafe_code,
    reason = "a global allocator is an unsafe trait; this one notes the size and forwards"
)]
// SAFETY: every call is passed to the system allocator unchanged.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above, that is from the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Largest = Largest;

fn study_text() -> String {
    std::fs::read_to_string(scene_path("grasp_study.batch.ron")).unwrap()
}

/// The study with `count` hands.
fn study_of(count: u32) -> String {
    let text = study_text();
    assert!(text.contains("count: 200,"));
    text.replace("count: 200,", &format!("count: {count},"))
}

/// `grasp batch SPEC -o OUT ARGS...`: its exit code, stdout and stderr.
fn batch(spec: &Path, out: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let mut all = vec!["batch", spec.to_str().unwrap(), "-o", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = grasp_cli(&all);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Runs `spec` into `out` and says whether the run was skipped as done.
fn skipped(spec: &Path, out: &Path) -> bool {
    let (code, stdout, stderr) = batch(spec, out, &["--threads", "2"]);
    assert_eq!(code, Some(0), "{stderr}");
    stdout.contains("already done")
}

fn summary_of(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_rerun_is_skipped_only_for_the_same_spec_shard_and_intact_files() {
    let dir = fresh_dir("rerun");
    let spec = dir.join("small.batch.ron");
    std::fs::write(&spec, study_of(20)).unwrap();
    let out = dir.join("out");
    assert!(!skipped(&spec, &out));
    let hands = out.join("hands.jsonl");
    let first = std::fs::read(&hands).unwrap();
    let s = summary_of(&out);
    assert_eq!(s["hands"], 20);
    assert_eq!(s["hands_jsonl"]["lines"], 20);
    assert_eq!(s["hands_jsonl"]["bytes"], first.len() as u64);
    assert!(s["spec_digest"].as_str().unwrap().starts_with("fnv1a64:"));
    assert!(skipped(&spec, &out), "the same spec again is done");

    // The same spec written differently (a comment, spacing, a default
    // spelled out) is the same spec: its digest is of the parsed spec.
    let respelled = format!("// the same study\n{}", study_of(20))
        .replace("count: 20,", "count:   20 ,")
        .replace("material: \"steel\",", "material: \"steel\", yaw_deg: 0.0,");
    std::fs::write(&spec, respelled).unwrap();
    assert!(skipped(&spec, &out), "a respelled spec is done");

    // Truncated, one byte changed, or missing: run again, same bytes back.
    for damage in ["truncate", "flip", "remove hands", "remove summary"] {
        match damage {
            "truncate" => std::fs::write(&hands, &first[..100]).unwrap(),
            "flip" => {
                let mut b = first.clone();
                b[first.len() / 2] ^= 0x01;
                std::fs::write(&hands, b).unwrap();
            }
            "remove hands" => std::fs::remove_file(&hands).unwrap(),
            _ => std::fs::remove_file(out.join("summary.json")).unwrap(),
        }
        assert!(!skipped(&spec, &out), "{damage}: run again");
        assert_eq!(std::fs::read(&hands).unwrap(), first, "{damage}: the same bytes");
    }

    // Another count or timing: run again, and the results are the new spec's.
    std::fs::write(&spec, study_of(12)).unwrap();
    assert!(!skipped(&spec, &out), "count changed");
    assert_eq!(std::fs::read_to_string(&hands).unwrap().lines().count(), 12);
    let slower = study_of(12).replace("duration_s: 2.0", "duration_s: 1.5");
    std::fs::write(&spec, slower).unwrap();
    assert!(!skipped(&spec, &out), "timing changed");
    assert_eq!(summary_of(&out)["ticks"], 12 * 91);
    // Another shard into the same directory runs too.
    let (code, stdout, _) = batch(&spec, &out, &["--shard", "1/2"]);
    assert_eq!(code, Some(0));
    assert!(!stdout.contains("already done"));
    assert_eq!(summary_of(&out)["hands"], 6);
    assert_eq!(listing(&out), ["hands.jsonl", "summary.json"], "no temporaries left");
}

#[test]
fn merge_verifies_each_shard_and_refuses_a_corrupt_or_foreign_one() {
    let dir = fresh_dir("merge");
    let spec = dir.join("small.batch.ron");
    std::fs::write(&spec, study_of(20)).unwrap();
    let shard = |i: u32| {
        let d = dir.join(format!("shard-{i}"));
        let (code, _, stderr) = batch(&spec, &d, &["--shard", &format!("{i}/2")]);
        assert_eq!(code, Some(0), "{stderr}");
        d
    };
    let (s0, s1) = (shard(0), shard(1));
    let merge = |dirs: &[&Path], out: &Path| {
        let mut args = vec!["merge".to_string()];
        args.extend(dirs.iter().map(|d| d.display().to_string()));
        args.extend(["-o".to_string(), out.display().to_string()]);
        let o = grasp_cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let all = dir.join("all");
    assert_eq!(merge(&[&s0, &s1], &all).0, Some(0));
    let whole = to_jsonl(
        &run(&BatchSpec::from_ron(&study_of(20), "small").unwrap(), Shard::ALL, 2)
            .unwrap()
            .0,
    );
    assert_eq!(std::fs::read_to_string(all.join("hands.jsonl")).unwrap(), whole);
    assert!(skipped(&spec, &all), "all shards merged are the whole batch, done");

    // A merge of some of the shards is not the whole batch.
    let part = dir.join("part");
    assert_eq!(merge(&[&s0], &part).0, Some(0));
    assert!(!skipped(&spec, &part), "half the shards merged is not done");
    assert_eq!(std::fs::read_to_string(part.join("hands.jsonl")).unwrap(), whole);

    // One byte changed in a shard: refused, with the file and why; nothing written.
    let hands = s1.join("hands.jsonl");
    let good = std::fs::read(&hands).unwrap();
    let mut bad = good.clone();
    bad[40] ^= 0x01;
    std::fs::write(&hands, &bad).unwrap();
    let out = dir.join("refused");
    let (code, err) = merge(&[&s0, &s1], &out);
    assert_eq!(code, Some(2));
    assert!(
        err.contains(&format!("{}: checksum:", hands.display())) && err.contains("corrupt"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    // Truncated: the same.
    std::fs::write(&hands, &good[..100]).unwrap();
    let (code, err) = merge(&[&s0, &s1], &out);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("truncated or corrupt") && err.contains("100 bytes"),
        "{err}"
    );
    std::fs::write(&hands, &good).unwrap();

    // A shard of another spec (here another count) is refused.
    let other = dir.join("other.batch.ron");
    std::fs::write(&other, study_of(21)).unwrap();
    let foreign = dir.join("foreign");
    assert_eq!(batch(&other, &foreign, &["--shard", "1/2"]).0, Some(0));
    let (code, err) = merge(&[&s0, &foreign], &out);
    assert_eq!(code, Some(2));
    assert!(err.contains("spec_digest") && err.contains("foreign"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_bad_drawn_value_is_found_before_the_first_tick_and_named_in_the_spec() {
    // Boxes as thin as -0.5 mm: a few hands, well past the first sub-world
    // of 100, draw a box of negative width.
    let text = study_of(1000).replace("x_m: (min: 0.04, max: 0.06)", "x_m: (min: -0.0005, max: 0.06)");
    let spec = BatchSpec::from_ron(&text, "bad.batch.ron").unwrap();
    let width = |id: u32| match spec.draw(id).1.shape {
        ShapeSpec::Cuboid { size_m } => size_m.0,
        ShapeSpec::Cylinder { .. } => 1.0,
    };
    for shard in [Shard::ALL, Shard { index: 1, count: 2 }] {
        let first = shard.ids(1000).find(|&id| width(id) <= 0.0).unwrap();
        assert!(first >= 100, "hand {first}");
        let done = AtomicU64::new(0);
        let err = run_counting(&spec, shard, 2, &done).unwrap_err().to_string();
        assert_eq!(
            err,
            format!(
                "bad.batch.ron: objects[1].shape.x_m (hand {first}): must be a positive finite number of metres up to 1000, got {}",
                width(first)
            )
        );
        assert_eq!(done.load(Ordering::Relaxed), 0, "no hand-tick stepped");
    }

    // The cylinder population, a hand's size and a fixed shoulder.
    for (from, to, expected) in [
        (
            "radius_m: (min: 0.015, max: 0.025)",
            "radius_m: (min: -0.015, max: 0.025)",
            "objects[0].shape.radius_m (hand ",
        ),
        (
            "hand_length_m: (min: 0.17, max: 0.21)",
            "hand_length_m: [0.19, 0.2, -0.19]",
            "hands.hand_length_m (hand ",
        ),
        (
            "shoulder_m: (0.0, 0.40, 0.18)",
            "shoulder_m: (0.0, -0.40, 0.18)",
            "hands.shoulder_m (hand 0): the shoulder must be above the table top",
        ),
    ] {
        let spec = BatchSpec::from_ron(&study_of(1000).replace(from, to), "b.ron").unwrap();
        let err = validate(&spec, Shard::ALL, 2).unwrap_err().to_string();
        assert!(err.starts_with(&format!("b.ron: {expected}")), "{err}");
    }

    // On the command line: exit 2, the message, and no output directory.
    let dir = fresh_dir("drawn");
    let path = dir.join("bad.batch.ron");
    std::fs::write(&path, &text).unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = batch(&path, &out, &[]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("objects[1].shape.x_m (hand "), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn timing_errors_name_the_timing_field() {
    for (from, to, expected) in [
        (
            "keyframe_rate_hz: 30",
            "keyframe_rate_hz: 7",
            "b.ron: timing.keyframe_rate_hz: must divide tick_rate_hz 60 into a whole number of ticks, got 7",
        ),
        (
            "reach_fraction: 0.6",
            "reach_fraction: 1.5",
            "b.ron: timing.reach_fraction: must lie strictly between 0 and 1, got 1.5",
        ),
        (
            "duration_s: 2.0",
            "duration_s: -2.0",
            "b.ron: timing.duration_s: must be a positive finite number of seconds, got -2",
        ),
    ] {
        let err = BatchSpec::from_ron(&study_text().replace(from, to), "b.ron")
            .unwrap_err()
            .to_string();
        assert_eq!(err, expected);
    }
}

#[test]
fn a_lean_past_the_trunk_s_range_names_the_hands_field() {
    let text = study_text().replace("start_m: (0.28, 0.22),", "start_m: (0.28, 0.22), max_lean_deg: 61,");
    let err = BatchSpec::from_ron(&text, "b.ron").unwrap_err().to_string();
    assert_eq!(
        err,
        "b.ron: hands.max_lean_deg: must be a number of degrees from 0 (a fixed trunk) to 60, got 61"
    );
}

#[test]
fn counts_ticks_and_keyframes_over_the_limits_are_refused_when_parsed() {
    let parse = |text: String| BatchSpec::from_ron(&text, "b.ron").map_err(|e| e.to_string());
    for count in [1_000_000_000u64, 4_294_967_295, u64::from(MAX_BATCH_HANDS) + 1] {
        assert_eq!(
            parse(study_of(0).replace("count: 0,", &format!("count: {count},"))).unwrap_err(),
            format!("b.ron: count: must be 1 to {MAX_BATCH_HANDS} hands per spec, got {count}")
        );
    }
    // Beyond a u32: a syntax error at the number.
    let err = parse(study_of(0).replace("count: 0,", "count: 4294967296,")).unwrap_err();
    let line = study_text().lines().position(|l| l.contains("count: 200,")).unwrap() + 1;
    assert!(err.starts_with(&format!("b.ron:{line}:")), "{err}");
    // The most hands a spec may hold is accepted, and its hand-ticks
    // counted without listing them.
    let most = BatchSpec::from_ron(&study_of(MAX_BATCH_HANDS), "b.ron").unwrap();
    assert_eq!(hand_ticks(&most, Shard::ALL), 121 * u64::from(MAX_BATCH_HANDS));

    let timing = |duration: &str, ticks: &str, keys: &str| {
        parse(study_text().replace(
            "duration_s: 2.0, reach_fraction: 0.6, tick_rate_hz: 60, keyframe_rate_hz: 30",
            &format!("duration_s: {duration}, reach_fraction: 0.6, tick_rate_hz: {ticks}, keyframe_rate_hz: {keys}"),
        ))
    };
    let too_many_ticks =
        format!("b.ron: timing.duration_s: duration_s x tick_rate_hz must be at most {MAX_TICKS} ticks");
    for (d, t) in [("2.0", "4294967295"), ("1e38", "1e38"), ("1000000", "1")] {
        let err = timing(d, t, t).unwrap_err();
        assert!(err.starts_with(&too_many_ticks), "{d} s at {t} Hz: {err}");
    }
    // At the limits: 999,999 s at 1 Hz is 1,000,000 ticks, with a keyframe
    // every 50 ticks 20,000 keyframes.
    let most = timing("999999", "1", "0.02").unwrap();
    assert_eq!(most.ticks_per_hand(), MAX_TICKS);
    let err = timing("999999", "1", "0.05").unwrap_err();
    assert_eq!(
        err,
        format!(
            "b.ron: timing.keyframe_rate_hz: duration_s x keyframe_rate_hz must be at most {MAX_HAND_KEYFRAMES} keyframes per hand, got 999999 s x 0.05 Hz (50000 keyframes)"
        )
    );
}

#[test]
fn a_batch_of_the_most_hands_streams_its_ids() {
    // A 10,000,000-hand spec with a bad value at a hand past the first
    // sub-world: the error comes before any tick, and nothing the size of
    // the count was allocated on the way (no list of its ids or hands).
    let text = study_of(MAX_BATCH_HANDS).replace("x_m: (min: 0.04, max: 0.06)", "x_m: (min: -0.0005, max: 0.06)");
    let spec = BatchSpec::from_ron(&text, "b.ron").unwrap();
    let done = AtomicU64::new(0);
    let err = run_counting(&spec, Shard::ALL, 2, &done).unwrap_err().to_string();
    assert!(err.contains("objects[1].shape.x_m (hand "), "{err}");
    assert_eq!(done.load(Ordering::Relaxed), 0);
    let largest = LARGEST.load(Ordering::Relaxed);
    println!("largest single allocation: {largest} bytes");
    assert!(largest < 8 << 20, "largest allocation {largest} bytes");

    // A shard of it is its ids with that remainder, without listing the rest.
    let shard = Shard {
        index: 4_321,
        count: 1_000_000,
    };
    assert_eq!(shard.len(MAX_BATCH_HANDS), 10);
    assert_eq!(
        (0..10).map(|k| shard.id(k)).collect::<Vec<_>>(),
        shard.ids(MAX_BATCH_HANDS).collect::<Vec<_>>()
    );
    for (index, count, total) in [(0, 1, 1), (2, 3, 2), (2, 3, 3), (1, 4, 200), (3, 4, 200), (0, 7, 50)] {
        let s = Shard { index, count };
        assert_eq!(s.len(total), s.ids(total).count() as u64, "{index}/{count} of {total}");
    }
}

#[test]
fn a_failed_write_leaves_nothing_new() {
    // summary.json cannot be written: a directory stands in its place.
    let dir = fresh_dir("write");
    let spec = dir.join("small.batch.ron");
    std::fs::write(&spec, study_of(10)).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("summary.json")).unwrap();
    std::fs::write(out.join("summary.json").join("keep"), "x").unwrap();
    let (code, _, stderr) = batch(&spec, &out, &[]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(&format!("{}:", out.join("summary.json").display())),
        "{stderr}"
    );
    assert_eq!(listing(&out), ["summary.json"], "no hands.jsonl, no temporaries");
    // An old hands.jsonl with no summary is not done, and is replaced.
    std::fs::remove_dir_all(out.join("summary.json")).unwrap();
    std::fs::write(out.join("hands.jsonl"), "{}\n").unwrap();
    assert!(!skipped(&spec, &out));
    assert_eq!(
        std::fs::read_to_string(out.join("hands.jsonl"))
            .unwrap()
            .lines()
            .count(),
        10
    );
}

#[test]
fn special_files_where_the_results_go_are_refused_before_the_run() {
    // A FIFO as summary.json used to block the rerun check; a directory as
    // hands.jsonl failed only after the whole run. Both are refused at once,
    // and merge reads a shard's files the same way.
    let dir = fresh_dir("special");
    let spec = dir.join("small.batch.ron");
    std::fs::write(&spec, study_of(10)).unwrap();
    let fifo_out = dir.join("fifo");
    std::fs::create_dir_all(&fifo_out).unwrap();
    let made = std::process::Command::new("mkfifo")
        .arg(fifo_out.join("summary.json"))
        .status()
        .unwrap();
    assert!(made.success());
    let (code, stdout, stderr) = batch(&spec, &fifo_out, &[]);
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    assert!(stderr.contains("summary.json: is a FIFO"), "{stderr}");
    let merged = grasp_cli(&[
        "merge",
        fifo_out.to_str().unwrap(),
        "-o",
        dir.join("m").to_str().unwrap(),
    ]);
    assert_eq!(merged.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&merged.stderr).contains("is a FIFO"));
    let dir_out = dir.join("dir");
    std::fs::create_dir_all(dir_out.join("hands.jsonl")).unwrap();
    let (code, stdout, stderr) = batch(&spec, &dir_out, &[]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("hands.jsonl: is a directory"), "{stderr}");
    assert!(!stdout.contains("hands,"), "no run: {stdout}");
    assert_eq!(listing(&dir_out), ["hands.jsonl"]);
}
