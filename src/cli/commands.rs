//! One function per command of the `grasp` binary, each returning the
//! process's exit code; bad input is a [`GraspError`] (exit code 2).

use super::args::LibraryArgs;
use crate::batch::BatchSpec;
use crate::ecs::simulation::Simulation;
use crate::error::GraspError;
use crate::io::files::{Outputs, check_output, read, write_atomic};
use crate::io::report::Report;
use crate::io::scene::{DEMO_SCENE, DEMO_SCENE_NAME, Libraries, Scene};
use crate::io::sequence::{Sample, Sequence};
use std::path::{Path, PathBuf};

/// `grasp run`: the scene (the embedded demo when none is given), its report
/// and sequences written to `out`.
pub(super) fn run(
    scene: Option<&Path>,
    out: &Path,
    json: bool,
    gltf: bool,
    libs: &LibraryArgs,
) -> Result<i32, GraspError> {
    let scene = match scene {
        Some(p) => load_scene(p, libs)?,
        None => {
            let mut l = Libraries::embedded();
            (l.knowledge, l.postures) = libs.load()?;
            Scene::from_ron(DEMO_SCENE, DEMO_SCENE_NAME, l)?
        }
    };
    let report = run_scene(&scene, out, json, gltf)?;
    print!("{}", report.table());
    println!("wrote {}", out.join("report.ron").display());
    Ok(0)
}

/// `grasp check`: the scene validated, not run.
pub(super) fn check(scene: &Path, libs: &LibraryArgs) -> Result<i32, GraspError> {
    let s = load_scene(scene, libs)?;
    println!(
        "{}: ok ({} hands, {} objects)",
        scene.display(),
        s.hands.len(),
        s.objects.len()
    );
    Ok(0)
}

/// `grasp explain`: the rule engine's account of each hand.
pub(super) fn explain(scene: &Path, libs: &LibraryArgs) -> Result<i32, GraspError> {
    emit(&super::explain::explain(&load_scene(scene, libs)?));
    Ok(0)
}

/// `grasp export`: sequences to one glTF binary, or one sequence to BVH.
pub(super) fn export(seqs: &[PathBuf], out: &Path) -> Result<i32, GraspError> {
    check_output(out)?;
    let sequences = seqs.iter().map(|p| Sequence::load(p)).collect::<Result<Vec<_>, _>>()?;
    let all: Vec<&Sequence> = sequences.iter().collect();
    let bytes = match (out.extension().and_then(|e| e.to_str()), all.as_slice()) {
        (Some("glb"), _) => crate::io::export::to_glb(&all),
        (Some("bvh"), [one]) => crate::io::export::to_bvh(one).into_bytes(),
        (Some("bvh"), _) => {
            return Err(GraspError::invalid(
                "command line",
                "SEQ",
                "a BVH file holds one skeleton: give one sequence",
            ));
        }
        _ => {
            return Err(GraspError::invalid(
                "command line",
                "--out",
                format!("{}: the extension must be .glb or .bvh", out.display()),
            ));
        }
    };
    write_atomic(out, &bytes)?;
    println!("wrote {} ({} bytes)", out.display(), bytes.len());
    Ok(0)
}

/// `grasp render`: a PNG of the sequence at one time (`time`, default the
/// end) or a strip of `strip` frames spread over it, of `size` pixels.
pub(super) fn render(
    seq: &Path,
    out: &Path,
    time: Option<f32>,
    strip: Option<usize>,
    (width, height): (Option<u32>, Option<u32>),
) -> Result<i32, GraspError> {
    check_output(out)?;
    let sequence = Sequence::load(seq)?;
    let times: Vec<f32> = match (time, strip) {
        (Some(t), _) => vec![seconds(t)?],
        (None, Some(n)) if n == 0 || n > crate::io::render::MAX_FRAMES => {
            return Err(GraspError::invalid(
                "command line",
                "--strip",
                format!("must be 1 to {} frames, got {n}", crate::io::render::MAX_FRAMES),
            ));
        }
        (None, Some(n)) => {
            let (start, end) = (sequence.keyframes[0].time, sequence.duration());
            (0..n)
                .map(|k| {
                    if n > 1 {
                        start + (end - start) * k as f32 / (n - 1) as f32
                    } else {
                        end
                    }
                })
                .collect()
        }
        (None, None) => vec![sequence.duration()],
    };
    let opts = crate::io::render::RenderOptions {
        width: width.unwrap_or(600 * times.len() as u32),
        height: height.unwrap_or(1200),
        times,
    };
    let picture = crate::io::render::render(&sequence, &opts)
        .map_err(|e| GraspError::invalid("command line", "--width/--height", e.to_string()))?;
    write_atomic(out, &picture.png())?;
    println!("wrote {} ({} x {})", out.display(), opts.width, opts.height);
    Ok(0)
}

/// `grasp batch`: the spec's hands (the shard's, on `threads` threads)
/// written to `out`, unless `out` already holds this batch and shard (by its
/// summary's digest, and a `hands.jsonl` that matches the summary).
pub(super) fn batch(
    spec: &Path,
    out: &Path,
    shard: Option<&str>,
    shards: Option<u32>,
    threads: Option<usize>,
) -> Result<i32, GraspError> {
    use crate::batch::Finished;
    let origin = spec.display().to_string();
    let batch = BatchSpec::from_ron(&read(spec)?, &origin)?;
    let shard = shard_from(shard, shards, |k| std::env::var(k).ok())?;
    match crate::batch::finished(out, &batch, shard) {
        Finished::Done(_) => {
            println!("{}: shard {}/{} already done", out.display(), shard.index, shard.count);
            return Ok(0);
        }
        Finished::Stale(why) => eprintln!(
            "{}: {why}: running shard {}/{} again",
            out.display(),
            shard.index,
            shard.count
        ),
        Finished::Absent => {}
    }
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let summary = with_progress(crate::batch::hand_ticks(&batch, shard), |done| {
        crate::batch::run_to_dir(&batch, shard, threads, done, out)
    })?;
    println!(
        "{}: {} hands, {:?}, {:.0} hand-ticks/s",
        out.display(),
        summary.hands,
        summary.outcomes,
        summary.hand_ticks_per_second
    );
    Ok(0)
}

/// `grasp batch SPEC --scene-of ID -o FILE`: one hand of a batch as a scene file.
pub(super) fn batch_scene(spec: &Path, out: &Path, id: u32) -> Result<i32, GraspError> {
    let origin = spec.display().to_string();
    let batch = BatchSpec::from_ron(&read(spec)?, &origin)?;
    crate::io::files::write_atomic(out, batch.scene_of(id)?.as_bytes())?;
    println!("{}: hand {id} of {}", out.display(), batch.name);
    Ok(0)
}

/// `grasp merge`: shard outputs joined into one.
pub(super) fn merge(dirs: &[PathBuf], out: &Path) -> Result<i32, GraspError> {
    let summary = crate::batch::merge(dirs, out)?;
    println!("{}: {} hands from {} shards", out.display(), summary.hands, dirs.len());
    Ok(0)
}

/// `grasp sample`: the sequence's state at `time`, as a table or JSON.
pub(super) fn sample(seq: &Path, time: f32, json: bool) -> Result<i32, GraspError> {
    let sequence = Sequence::load(seq)?;
    let view = sample_view(&sequence, &sequence.sample(seconds(time)?));
    let text = if json {
        serde_json::to_string_pretty(&view).expect("sample serialises") + "\n"
    } else {
        let [x, y, z] = view.root_translation_m;
        let mut t = format!(
            "{} at t = {:.4} s (of {:.4} s); root ({x:.4}, {y:.4}, {z:.4}) m\n",
            view.hand,
            view.time_s,
            sequence.duration()
        );
        for j in &view.joints {
            let dofs: Vec<String> = j
                .dofs
                .iter()
                .map(|d| format!("{} {:.2}", d.name, d.rad.to_degrees()))
                .collect();
            let [qx, qy, qz, qw] = j.rotation;
            t += &format!(
                "  {:14} {:60} q ({qx:.5}, {qy:.5}, {qz:.5}, {qw:.5})\n",
                j.name,
                dofs.join(", ")
            );
        }
        t
    };
    emit(&text);
    Ok(0)
}

/// `grasp stretch`: the sequence retimed to `duration` seconds and/or
/// resampled at `fps`, written to `out`.
pub(super) fn stretch(seq: &Path, duration: Option<f32>, fps: Option<f32>, out: &Path) -> Result<i32, GraspError> {
    check_output(out)?;
    let mut sequence = Sequence::load(seq)?;
    if duration.is_none() && fps.is_none() {
        return Err(GraspError::invalid(
            "command line",
            "--duration/--fps",
            "give a new duration, a new keyframe rate, or both",
        ));
    }
    let duration = duration.map(|d| positive(d, "--duration")).transpose()?;
    let fps = fps.map(|f| positive(f, "--fps")).transpose()?;
    sequence.check_retiming(&seq.display().to_string(), duration, fps)?;
    if let Some(d) = duration {
        sequence = sequence.stretched(d);
    }
    if let Some(f) = fps {
        sequence = sequence.resampled(f);
    }
    // What grasp writes it reads back: the result passes the same check.
    sequence.check(&format!("{} (the stretched sequence, not written)", out.display()))?;
    write_atomic(out, sequence.to_ron().as_bytes())?;
    println!(
        "wrote {} ({} keyframes over {:.4} s)",
        out.display(),
        sequence.keyframes.len(),
        sequence.duration()
    );
    Ok(0)
}

/// A scene file with the libraries `libs` names in place of its own.
/// The scene file is read first, so a missing scene is the error reported
/// even when a `--knowledge` or `--postures` file is bad too.
fn load_scene(path: &Path, libs: &LibraryArgs) -> Result<Scene, GraspError> {
    let text = read(path)?;
    let (knowledge, postures) = libs.load()?;
    Scene::from_file_text(path, &text, knowledge, postures)
}

/// Runs a scene and writes DIR/report.ron (+ .json), `DIR/<hand>.seq.ron`
/// (+ DIR/scene.glb), all or none: every file it may write is checked
/// before the run ([`check_output`]), and all are written as one [`Outputs`].
pub fn run_scene(scene: &Scene, out: &Path, json: bool, gltf: bool) -> Result<Report, GraspError> {
    let sequence_path = |name: &str| out.join(format!("{name}.seq.ron"));
    let mut targets: Vec<PathBuf> = scene.hands.iter().map(|h| sequence_path(&h.name)).collect();
    targets.extend(gltf.then(|| out.join("scene.glb")));
    targets.extend(json.then(|| out.join("report.json")));
    targets.push(out.join("report.ron"));
    for t in &targets {
        check_output(t)?;
    }
    let mut sim = Simulation::new(scene);
    sim.run();
    let report = sim.report();
    let sequences = sim.sequences();
    let mut files = Outputs::new();
    for (name, seq) in &sequences {
        files.add(sequence_path(name), seq.to_ron())?;
    }
    if gltf && !sequences.is_empty() {
        let all: Vec<&Sequence> = sequences.iter().map(|(_, s)| s).collect();
        let objects = sim.objects();
        files.add(
            out.join("scene.glb"),
            crate::io::export::to_glb_with_objects(&all, &objects),
        )?;
    }
    if json {
        files.add(out.join("report.json"), report.to_json())?;
    }
    files.add(out.join("report.ron"), report.to_ron())?;
    files.commit()?;
    Ok(report)
}

/// A sequence's state at one time, by joint, for people and JSON.
#[derive(serde::Serialize)]
struct SampleView<'a> {
    hand: &'a str,
    time_s: f32,
    root_translation_m: [f32; 3],
    joints: Vec<JointView<'a>>,
}

#[derive(serde::Serialize)]
struct DofView<'a> {
    name: &'a str,
    rad: f32,
}

#[derive(serde::Serialize)]
struct JointView<'a> {
    name: &'a str,
    dofs: Vec<DofView<'a>>,
    /// Local rotation, unit quaternion (x, y, z, w).
    rotation: [f32; 4],
}

fn sample_view<'a>(seq: &'a Sequence, s: &Sample) -> SampleView<'a> {
    SampleView {
        hand: &seq.hand,
        time_s: s.time,
        root_translation_m: s.root_translation.to_array(),
        joints: seq
            .skeleton
            .joints
            .iter()
            .zip(&s.rotations)
            .map(|(j, r)| JointView {
                name: &j.name,
                dofs: j
                    .dofs
                    .iter()
                    .enumerate()
                    .map(|(k, d)| DofView {
                        name: &d.name,
                        rad: s.angles[j.first_dof + k],
                    })
                    .collect(),
                rotation: r.to_array(),
            })
            .collect(),
    }
}

/// Writes `text` to standard output; a reader that stops early (`| head`)
/// is not an error.
fn emit(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// Runs `work`, showing its progress in hand-ticks on a bar when standard
/// error is a terminal (quiet otherwise: logs and CI stay clean).
fn with_progress<T>(total: u64, work: impl FnOnce(&std::sync::atomic::AtomicU64) -> T + Send) -> T
where
    T: Send,
{
    use std::io::IsTerminal;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let done = AtomicU64::new(0);
    if !std::io::stderr().is_terminal() {
        return work(&done);
    }
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} hand-ticks, {per_sec}, eta {eta}")
                    .expect("a valid progress template"),
            );
            while !finished.load(Ordering::Relaxed) {
                bar.set_position(done.load(Ordering::Relaxed));
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
            bar.finish_and_clear();
        });
        let out = work(&done);
        finished.store(true, Ordering::Relaxed);
        out
    })
}

/// The shard to run: `--shard i/n`, else Slurm's array task id and count,
/// else Kubernetes' JOB_COMPLETION_INDEX with `--shards n`, else all hands.
pub fn shard_from(
    flag: Option<&str>,
    shards: Option<u32>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<crate::batch::Shard, GraspError> {
    use crate::batch::Shard;
    let parse = |text: &str, field: &str| Shard::parse(text).map_err(|e| GraspError::invalid("command line", field, e));
    if let Some(f) = flag {
        return parse(f, "--shard");
    }
    if let (Some(i), Some(n)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT")) {
        return parse(&format!("{i}/{n}"), "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT");
    }
    if let Some(i) = env("JOB_COMPLETION_INDEX") {
        let Some(n) = shards else {
            return Err(GraspError::invalid(
                "command line",
                "--shards",
                "JOB_COMPLETION_INDEX is set: give the shard count with --shards",
            ));
        };
        return parse(&format!("{i}/{n}"), "JOB_COMPLETION_INDEX/--shards");
    }
    Ok(Shard::ALL)
}

/// A `--time` given on the command line: any finite number of seconds.
fn seconds(t: f32) -> Result<f32, GraspError> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(GraspError::invalid(
            "command line",
            "--time",
            format!("must be a number of seconds, got {t}"),
        ))
    }
}

/// A positive, finite number given on the command line, or the rule it breaks.
fn positive(value: f32, flag: &str) -> Result<f32, GraspError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GraspError::invalid(
            "command line",
            flag,
            format!("must be a positive number of seconds or frames, got {value}"),
        ))
    }
}
