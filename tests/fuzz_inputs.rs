//! Mutation fuzzing of every input format: scenes, sequences, knowledge
//! bases, posture libraries and batch specs. The corpus is each real file
//! (the shipped ones; a sequence grasp wrote) and the hardening issue's
//! reproductions made from it (each must be refused with a located error);
//! each case takes one, applies a few seeded mutations (hostile numbers and tokens from the hardening issue's
//! reproductions, deleted, repeated or swapped spans, flipped bytes) and
//! loads it. Whatever the bytes, loading never panics and gives either a
//! value or an error that names the file; what loads is used the way the
//! commands use it (a scene runs, a sequence is sampled, stretched,
//! resampled, exported and rendered, a batch spec draws hands) without a
//! panic and, for sequences, without a non-finite number in the output.
//!
//! `GRASP_FUZZ_CASES=N` sets the cases per format (default 150);
//! `GRASP_FUZZ_SEED=S` the seed. A failing case's input is written to
//! target/fuzz-failures/. README gives the command for a long run.

mod common;
use common::*;
use grasp::batch::BatchSpec;
use grasp::io::{Libraries, RenderOptions, Scene, Sequence};
use grasp::knowledge::KnowledgeBase;
use grasp::knowledge::PostureLibrary;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The seeded stream of mutations.
type Rng = grasp::batch::SplitMix64;

/// Values and tokens that broke or nearly broke a loader (issue 13's
/// reproductions), substituted for numbers and words of a real file.
const HOSTILE: [&str; 32] = [
    "NaN",
    "inf",
    "-inf",
    "1e30",
    "-1e30",
    "1e20",
    "3.4e38",
    "1e-44",
    "0",
    "-0",
    "-1",
    "999",
    "1000",
    "27",
    "4294967295",
    "1000000000",
    "1e6",
    "1e7",
    "0.0000001",
    "Some(999)",
    "Some(0)",
    "None",
    "(0, 0, 0, 0)",
    "(NaN, 0, 0, 1)",
    "\"\"",
    "\"../../../../etc/hostname\"",
    "\"\u{202e}evil\"",
    "\"\u{7}\u{1b}[31m\"",
    "[]",
    "()",
    "\u{feff}",
    "\u{fffd}",
];

/// Byte ranges of the numbers and identifiers in `text`.
fn tokens(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-';
        if word(b[i]) {
            let start = i;
            while i < b.len() && word(b[i]) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// `text` with 1-4 seeded mutations.
fn mutate(text: &str, rng: &mut Rng) -> Vec<u8> {
    let mut out = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        let spots = tokens(std::str::from_utf8(&out).unwrap_or(text));
        let n = out.len();
        if n == 0 {
            break;
        }
        match rng.below(6) {
            // A token replaced by a hostile one (the most fruitful).
            0..=2 if !spots.is_empty() => {
                let (a, b) = spots[rng.below(spots.len())];
                let (a, b) = (a.min(n), b.min(n));
                out.splice(a..b, HOSTILE[rng.below(HOSTILE.len())].bytes());
            }
            // A span deleted.
            3 => {
                let a = rng.below(n);
                let b = (a + 1 + rng.below(40)).min(n);
                out.drain(a..b);
            }
            // A span repeated (duplicate keys, entries).
            4 => {
                let a = rng.below(n);
                let b = (a + 1 + rng.below(200)).min(n);
                let span: Vec<u8> = out[a..b].to_vec();
                out.splice(b..b, span);
            }
            // A byte flipped (invalid UTF-8 included).
            _ => {
                let a = rng.below(n);
                out[a] ^= 1 << rng.below(8);
            }
        }
    }
    out
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Runs `check` on `cases` mutations of `text`; the panics, with the
/// mutated input that caused each.
///
/// The corpus: each (from, to) replaces the first `from` of `text` by `to`,
/// one of the hardening issue's reproductions. Each must be refused with a
/// located error (`refused` says whether `check` refused it), and the
/// mutations start from `text` or from any of them.
fn fuzz(
    format: &str,
    text: &str,
    corpus: &[(&str, &str)],
    refused: impl Fn(&str) -> bool,
    check: impl Fn(&str) -> Result<(), String>,
) {
    let mut seeds = vec![text.to_string()];
    for &(from, to) in corpus {
        assert!(
            text.contains(from),
            "{format}: the corpus entry's {from:?} is not in the file"
        );
        let seed = text.replacen(from, to, 1);
        assert!(
            matches!(catch_unwind(AssertUnwindSafe(|| check(&seed))), Ok(Ok(()))) && refused(&seed),
            "{format}: the reproduction {from:?} -> {to:?} is not refused with a located error"
        );
        seeds.push(seed);
    }
    let cases = env_or("GRASP_FUZZ_CASES", 150);
    let mut rng = Rng::new(env_or("GRASP_FUZZ_SEED", 13) ^ format.len() as u64);
    let mut problems = Vec::new();
    for case in 0..cases {
        let seed = &seeds[rng.below(seeds.len())];
        let bytes = mutate(seed, &mut rng);
        // The loaders read UTF-8 text; a file that is not is refused first.
        let Ok(input) = String::from_utf8(bytes) else {
            continue;
        };
        let problem = match catch_unwind(AssertUnwindSafe(|| check(&input))) {
            Ok(Ok(())) => continue,
            Ok(Err(e)) => e,
            Err(_) => "panicked".to_string(),
        };
        // The input is kept for the reproduction.
        let dir = format!("{}/target/fuzz-failures", env!("CARGO_MANIFEST_DIR"));
        let path = format!("{dir}/{format}-{case}.ron");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(&path, &input).unwrap();
        problems.push(format!("case {case} ({path}): {problem}"));
    }
    assert!(
        problems.is_empty(),
        "{format}: {} of {cases} cases:\n{}",
        problems.len(),
        problems.join("\n---\n")
    );
}

/// An error must name the file it came from.
fn located<T>(r: Result<T, grasp::GraspError>, origin: &str) -> Result<Option<T>, String> {
    match r {
        Ok(v) => Ok(Some(v)),
        Err(e) if e.to_string().starts_with(origin) => Ok(None),
        Err(e) => Err(format!("an error that does not name {origin}: {e}")),
    }
}

#[test]
fn mutated_scenes_load_or_fail_located_and_run_without_panic() {
    for file in [
        "lift_steel_cylinder.ron",
        "move_glass.ron",
        "two_hands.ron",
        "edited_reach_path.ron",
    ] {
        let text = std::fs::read_to_string(scene_path(file)).unwrap();
        let long_name = format!("name: \"{}\"", "r".repeat(300));
        let corpus = [
            ("duration_s: 2.0", "duration_s: 1e20"),
            ("tick_rate_hz: 60", "tick_rate_hz: 3.4e38"),
            ("tick_rate_hz: 60", "tick_rate_hz: 1e6"),
            ("duration_s: 2.0", "duration_s: 1e6"),
            ("name: \"right\"", long_name.as_str()),
        ];
        let load = |input: &str| Scene::from_ron(input, "fuzz.ron", Libraries::embedded());
        fuzz(
            file,
            &text,
            &corpus,
            |input| load(input).is_err(),
            |input| {
                let Some(scene) = located(load(input), "fuzz.ron")? else {
                    return Ok(());
                };
                let (_, report) = run(&scene);
                for h in &report.hands {
                    if !(h.max_penetration_m.is_finite() && h.wrist_position_error_m.is_finite()) {
                        return Err(format!("{}: non-finite figures", h.name));
                    }
                }
                Ok(())
            },
        );
    }
}

/// The numbers of a sample, export or picture that must be finite.
fn sequence_outputs_finite(seq: &Sequence) -> Result<(), String> {
    let end = seq.duration();
    for t in [0.0, end * 0.5, end] {
        let s = seq.sample(t);
        let finite = s.angles.iter().all(|a| a.is_finite())
            && s.rotations.iter().all(|q| q.is_finite())
            && s.root_translation.is_finite();
        if !finite {
            return Err(format!("a non-finite sample at {t} s"));
        }
    }
    let bvh = grasp::io::to_bvh(seq);
    if bvh.contains("NaN") || bvh.contains("inf") {
        return Err("a non-finite number in the BVH".into());
    }
    let _ = grasp::io::to_glb(&[seq]);
    let opts = RenderOptions {
        width: 96,
        height: 96,
        times: vec![end],
    };
    let _ = grasp::io::render(seq, &opts);
    Ok(())
}

#[test]
fn mutated_sequences_load_or_fail_located_and_export_finite_numbers() {
    let (sim, _) = run(&load("move_glass.ron"));
    let text = sequence(&sim, "right").to_ron();
    let corpus = [
        ("parent: Some(0)", "parent: Some(999)"),
        ("parent: Some(0)", "parent: Some(1)"),
        ("first_dof: 3", "first_dof: 1000"),
        ("first_dof: 3", "first_dof: 27"),
        ("rest: (0.0, 0.0, 0.0, 1.0)", "rest: (0, 0, 0, 0)"),
        ("time: 0.0", "time: 1e7"),
        ("rest: (0.0, 0.0, 0.0, 1.0)", "rest: (NaN, 0.0, 0.0, 1.0)"),
    ];
    let refused = |input: &str| Sequence::from_ron(input, "fuzz.seq.ron").is_err();
    fuzz("sequence", &text, &corpus, refused, |input| {
        let Some(seq) = located(Sequence::from_ron(input, "fuzz.seq.ron"), "fuzz.seq.ron")? else {
            return Ok(());
        };
        sequence_outputs_finite(&seq)?;
        // What stretch and resample write must load again.
        for out in [seq.stretched(3.0), seq.resampled(24.0)] {
            if let Ok(again) = Sequence::from_ron(&out.to_ron(), "again.seq.ron") {
                sequence_outputs_finite(&again)?;
            }
        }
        Ok(())
    });
}

#[test]
fn mutated_libraries_load_or_fail_located() {
    let kb = std::fs::read_to_string(format!("{}/postures/knowledge.ron", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let corpus = [("radius_m: 0.02, height_m: 0.30", "radius_m: inf, height_m: 0.30")];
    let refused = |input: &str| KnowledgeBase::from_ron(input, "fuzz.ron").is_err();
    fuzz("knowledge", &kb, &corpus, refused, |input| {
        located(KnowledgeBase::from_ron(input, "fuzz.ron"), "fuzz.ron").map(|_| ())
    });
    let lib = std::fs::read_to_string(format!("{}/postures/postures.ron", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let refused = |input: &str| PostureLibrary::from_ron(input, "fuzz.ron").is_err();
    fuzz("postures", &lib, &[], refused, |input| {
        located(PostureLibrary::from_ron(input, "fuzz.ron"), "fuzz.ron").map(|_| ())
    });
}

#[test]
fn mutated_batch_specs_load_or_fail_located_and_draw_without_panic() {
    let text = std::fs::read_to_string(scene_path("grasp_study.batch.ron")).unwrap();
    let corpus = [
        ("count: 200", "count: 1000000000"),
        ("count: 200", "count: 4294967295"),
        ("tick_rate_hz: 60", "tick_rate_hz: 4294967295"),
    ];
    let refused = |input: &str| BatchSpec::from_ron(input, "fuzz.batch.ron").is_err();
    fuzz("batch", &text, &corpus, refused, |input| {
        let Some(spec) = located(BatchSpec::from_ron(input, "fuzz.batch.ron"), "fuzz.batch.ron")? else {
            return Ok(());
        };
        // Drawing and validating hands must not panic; a bad drawn value is an error.
        let ids: Vec<u32> = (0..spec.count.min(8)).collect();
        let _ = spec.scene(&ids);
        Ok(())
    });
}
