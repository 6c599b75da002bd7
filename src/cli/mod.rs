//! The `grasp` command line: run a scene, or check it without running.

use crate::ecs::simulation::Simulation;
use crate::error::GraspError;
use crate::io::files::{read, write_atomic};
use crate::io::scene::{DEMO_SCENE, DEMO_SCENE_NAME, Libraries, Scene};
use crate::io::sequence::{Sample, Sequence};
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::{KnowledgeBase, ObjectFacts};
use crate::model::skeleton::Digit;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(
    name = "grasp",
    version,
    about = "Headless hand reach-and-grasp animation (after Teo 1994)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Knowledge base and posture library files that replace the scene's (or the embedded) ones.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LibraryArgs {
    /// Knowledge base file (RON) to use instead of the scene's or the embedded one.
    #[arg(long)]
    pub knowledge: Option<PathBuf>,
    /// Posture library file (RON) to use instead of the scene's or the embedded one.
    #[arg(long)]
    pub postures: Option<PathBuf>,
}

impl LibraryArgs {
    /// Reads the files given: (knowledge base with its path, posture library).
    #[allow(clippy::type_complexity)]
    pub fn load(&self) -> Result<(Option<(KnowledgeBase, String)>, Option<PostureLibrary>), GraspError> {
        let knowledge = match &self.knowledge {
            Some(p) => Some((load_knowledge(p)?, p.display().to_string())),
            None => None,
        };
        Ok((knowledge, self.postures.as_deref().map(load_postures).transpose()?))
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scene (the embedded demo when none is given) and write report + sequences.
    Run {
        /// Scene file (RON).
        scene: Option<PathBuf>,
        /// Output directory.
        #[arg(short, long, default_value = "out")]
        out: PathBuf,
        /// Also write report.json.
        #[arg(long)]
        json: bool,
        /// Also write DIR/scene.glb: every hand that moved and every object, animated (glTF 2.0).
        #[arg(long)]
        gltf: bool,
        #[command(flatten)]
        libs: LibraryArgs,
    },
    /// Validate a scene without running it.
    Check {
        scene: PathBuf,
        #[command(flatten)]
        libs: LibraryArgs,
    },
    /// Print, for each hand, what the rules know, assume and decide, and why
    /// each rule before the one that fired did not.
    Explain {
        scene: PathBuf,
        #[command(flatten)]
        libs: LibraryArgs,
    },
    /// Export sequences for other tools: FILE.glb (glTF 2.0 binary: meshes,
    /// joint hierarchy, one animation; several sequences share one scene) or
    /// FILE.bvh (motion capture; one sequence).
    Export {
        /// Sequence files (`<hand>.seq.ron`).
        #[arg(required = true)]
        seqs: Vec<PathBuf>,
        /// Output file; its extension picks the format.
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Draw a sequence as a PNG: front, side and top views at one time
    /// (default: the end) or a strip of frames spread over the whole sequence.
    Render {
        seq: PathBuf,
        /// Output PNG file.
        #[arg(short, long)]
        out: PathBuf,
        /// The time to draw, seconds (clamped to the sequence).
        #[arg(long, conflicts_with = "strip", allow_negative_numbers = true)]
        time: Option<f32>,
        /// Draw N frames, evenly spaced from the start to the end.
        #[arg(long)]
        strip: Option<usize>,
        /// Picture width, pixels (default 600 per frame).
        #[arg(long)]
        width: Option<u32>,
        /// Picture height, pixels (default 1200: front, side and top views, one above the other).
        #[arg(long)]
        height: Option<u32>,
    },
    /// Run a batch of hands (a population drawn per hand from seed and id):
    /// DIR/hands.jsonl (a report per hand, by id) and DIR/summary.json.
    Batch {
        spec: PathBuf,
        #[arg(short, long)]
        out: PathBuf,
        /// Take the hands with id mod n = i ("i/n"). Without it: from
        /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX
        /// with --shards, else all hands.
        #[arg(long)]
        shard: Option<String>,
        /// Shard count for JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs).
        #[arg(long)]
        shards: Option<u32>,
        /// Worker threads, each stepping its own sub-worlds of 100 hands (default: the cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Join batch shard outputs (DIR/hands.jsonl + DIR/summary.json each) into one.
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Print a sequence's state at a time (interpolated between keyframes).
    Sample {
        /// Sequence file (`<hand>.seq.ron`).
        seq: PathBuf,
        /// Seconds; clamped to the sequence's span.
        #[arg(long, allow_negative_numbers = true)]
        time: f32,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Retime a sequence: scale it to a new duration and/or resample it at a
    /// new keyframe rate.
    Stretch {
        seq: PathBuf,
        /// New duration, seconds.
        #[arg(long)]
        duration: Option<f32>,
        /// New keyframe rate, keyframes per second.
        #[arg(long)]
        fps: Option<f32>,
        /// Output sequence file.
        #[arg(short, long)]
        out: PathBuf,
    },
}

/// Reads a sequence file.
pub fn load_sequence(path: &Path) -> Result<Sequence, GraspError> {
    let origin = path.display().to_string();
    Sequence::from_ron(&read(path)?, &origin)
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

/// Reads a knowledge base file.
pub fn load_knowledge(path: &Path) -> Result<KnowledgeBase, GraspError> {
    KnowledgeBase::from_ron(&read(path)?, &path.display().to_string())
}

/// Reads a posture library file.
pub fn load_postures(path: &Path) -> Result<PostureLibrary, GraspError> {
    PostureLibrary::from_ron(&read(path)?, &path.display().to_string())
}

/// Loads and validates a scene file with the embedded or scene-named libraries.
pub fn load_scene(path: &Path) -> Result<Scene, GraspError> {
    load_scene_with(path, &LibraryArgs::default())
}

/// Loads and validates a scene file; files it names are read relative to it,
/// and `libs` overrides them.
pub fn load_scene_with(path: &Path, libs: &LibraryArgs) -> Result<Scene, GraspError> {
    let text = read(path)?;
    let origin = path.display().to_string();
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let (knowledge, postures) = libs.load()?;
    Scene::from_ron(
        &text,
        &origin,
        Libraries {
            load_knowledge: &|name| load_knowledge(&dir.join(name)),
            load_postures: &|name| load_postures(&dir.join(name)),
            knowledge,
            postures,
        },
    )
}

/// The rule engine's account of every hand of a scene, as text.
pub fn explain(scene: &Scene) -> String {
    let mut out = String::new();
    for h in &scene.hands {
        let o = &scene.objects[h.object];
        let model = crate::model::hand::build_skeleton(&h.hand, &h.arm, h.side);
        let facts: &ObjectFacts = &o.facts;
        out += &format!(
            "hand {} -> object {} ({:?} {:.4} x {:.4} x {:.4} m, mass {}, material {})\n",
            h.name,
            o.name,
            facts.shape,
            facts.thickness_m,
            facts.width_m,
            facts.length_m,
            facts.mass_kg.map_or("not given".into(), |m| format!("{m} kg")),
            facts.material.as_deref().unwrap_or("not given"),
        );
        // The pairs the opposition search sees: the object where it stands,
        // a cylinder's round side facing the hand's start.
        let start = crate::model::hand::start_pose(&model, h.start_xz, h.start_yaw);
        let pairs: Vec<String> = crate::geometry::shapes::opposable_pairs(&o.shape, &o.pose, start.translation)
            .iter()
            .map(|p| format!("{} {:.4} m", p.id, p.width))
            .collect();
        out += &format!("  opposable surface pairs: {}\n", pairs.join(", "));
        out += &format!(
            "  task: {} (force {}, precision {}); palm width {:.4} m\n",
            h.goal.as_deref().unwrap_or("attributes"),
            h.task.force.map_or("?".into(), |l| format!("{l:?}")),
            h.task.precision.map_or("?".into(), |l| format!("{l:?}")),
            model.palm_width()
        );
        match scene.knowledge.infer(facts, &h.task, model.palm_width()) {
            Ok(inf) => {
                for a in &inf.assumptions {
                    out += &format!("  assumed: {a}\n");
                }
                for t in &inf.trace {
                    out += &format!("  did not fire: {t}\n");
                }
                let vf2: Vec<String> = inf.vf2.iter().map(Digit::to_string).collect();
                out += &format!(
                    "  fired: {} -> {} opposition, {}, thumb {}, VF2 [{}], posture {}\n",
                    inf.rule,
                    inf.decision.opposition,
                    inf.decision.grasp,
                    inf.decision.grasp.thumb(),
                    vf2.join(", "),
                    inf.posture
                );
                if let Some(r) = scene.knowledge.rules.iter().find(|r| r.name == inf.rule) {
                    out += &format!("  source: {}\n", r.source);
                }
                if let Some(g) = h.goal.as_deref().and_then(|g| scene.knowledge.task(g)) {
                    let e = &g.expected;
                    let vf2: Vec<String> = e.vf2.iter().map(Digit::to_string).collect();
                    out += &format!(
                        "  expected: {} opposition, thumb {}, VF2 [{}], posture {} ({})\n",
                        e.opposition,
                        e.thumb,
                        vf2.join(", "),
                        e.posture,
                        g.source
                    );
                }
            }
            Err(e) => {
                for a in &e.assumptions {
                    out += &format!("  assumed: {a}\n");
                }
                for t in &e.trace {
                    out += &format!("  did not fire: {t}\n");
                }
                out += "  no rule fired\n";
            }
        }
    }
    out
}

/// Runs a scene and writes DIR/report.ron (+ .json), DIR/<hand>.seq.ron
/// (+ DIR/scene.glb).
pub fn run_scene(scene: &Scene, out: &Path, json: bool, gltf: bool) -> Result<crate::io::report::Report, GraspError> {
    let mut sim = Simulation::new(scene);
    sim.run();
    let report = sim.report();
    let sequences = sim.sequences();
    for (name, seq) in &sequences {
        write_atomic(&out.join(format!("{name}.seq.ron")), seq.to_ron().as_bytes())?;
    }
    if gltf && !sequences.is_empty() {
        let all: Vec<&Sequence> = sequences.iter().map(|(_, s)| s).collect();
        write_atomic(&out.join("scene.glb"), &crate::io::export::to_glb(&all))?;
    }
    if json {
        write_atomic(&out.join("report.json"), report.to_json().as_bytes())?;
    }
    write_atomic(&out.join("report.ron"), report.to_ron().as_bytes())?;
    Ok(report)
}

/// Entry point; returns the process exit code.
pub fn main_with(cli: Cli) -> Result<i32, GraspError> {
    match cli.command {
        Command::Run {
            scene,
            out,
            json,
            gltf,
            libs,
        } => {
            let scene = match scene {
                Some(p) => load_scene_with(&p, &libs)?,
                None => {
                    let mut l = Libraries::embedded();
                    (l.knowledge, l.postures) = libs.load()?;
                    Scene::from_ron(DEMO_SCENE, DEMO_SCENE_NAME, l)?
                }
            };
            let report = run_scene(&scene, &out, json, gltf)?;
            print!("{}", report.table());
            println!("wrote {}", out.join("report.ron").display());
            Ok(0)
        }
        Command::Export { seqs, out } => {
            let sequences = seqs.iter().map(|p| load_sequence(p)).collect::<Result<Vec<_>, _>>()?;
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
            write_atomic(&out, &bytes)?;
            println!("wrote {} ({} bytes)", out.display(), bytes.len());
            Ok(0)
        }
        Command::Render {
            seq,
            out,
            time,
            strip,
            width,
            height,
        } => {
            let sequence = load_sequence(&seq)?;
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
            write_atomic(&out, &picture.png())?;
            println!("wrote {} ({} x {})", out.display(), opts.width, opts.height);
            Ok(0)
        }
        Command::Batch {
            spec,
            out,
            shard,
            shards,
            threads,
        } => {
            let origin = spec.display().to_string();
            let batch = crate::batch::BatchSpec::from_ron(&read(&spec)?, &origin)?;
            let shard = shard_from(shard.as_deref(), shards, |k| std::env::var(k).ok())?;
            let summary_path = out.join("summary.json");
            if let Ok(done) = std::fs::read_to_string(&summary_path)
                && let Ok(s) = serde_json::from_str::<crate::batch::BatchSummary>(&done)
                && s.name == batch.name
                && s.seed == batch.seed
                && s.shard == shard
                && out.join("hands.jsonl").exists()
            {
                println!("{}: shard {}/{} already done", out.display(), shard.index, shard.count);
                return Ok(0);
            }
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
                .max(1);
            let (hands, summary) = with_progress(crate::batch::hand_ticks(&batch, shard), |done| {
                crate::batch::run_counting(&batch, shard, threads, done)
            })?;
            write_atomic(&out.join("hands.jsonl"), crate::batch::to_jsonl(&hands).as_bytes())?;
            write_atomic(
                &summary_path,
                serde_json::to_string_pretty(&summary)
                    .expect("summary serialises")
                    .as_bytes(),
            )?;
            println!(
                "{}: {} hands, {:?}, {:.0} hand-ticks/s",
                out.display(),
                summary.hands,
                summary.outcomes,
                summary.hand_ticks_per_second
            );
            Ok(0)
        }
        Command::Merge { dirs, out } => {
            let summary = crate::batch::merge(&dirs, &out)?;
            println!("{}: {} hands from {} shards", out.display(), summary.hands, dirs.len());
            Ok(0)
        }
        Command::Sample { seq, time, json } => {
            let sequence = load_sequence(&seq)?;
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
        Command::Stretch {
            seq,
            duration,
            fps,
            out,
        } => {
            let mut sequence = load_sequence(&seq)?;
            if duration.is_none() && fps.is_none() {
                return Err(GraspError::invalid(
                    "command line",
                    "--duration/--fps",
                    "give a new duration, a new keyframe rate, or both",
                ));
            }
            if let Some(d) = duration {
                let d = positive(d, "--duration")?;
                if sequence.duration() <= 0.0 {
                    return Err(GraspError::invalid(
                        &seq.display().to_string(),
                        "keyframes",
                        "a sequence of no duration cannot be stretched",
                    ));
                }
                sequence = sequence.stretched(d);
            }
            if let Some(f) = fps {
                sequence = sequence.resampled(positive(f, "--fps")?);
            }
            write_atomic(&out, sequence.to_ron().as_bytes())?;
            println!(
                "wrote {} ({} keyframes over {:.4} s)",
                out.display(),
                sequence.keyframes.len(),
                sequence.duration()
            );
            Ok(0)
        }
        Command::Explain { scene, libs } => {
            emit(&explain(&load_scene_with(&scene, &libs)?));
            Ok(0)
        }
        Command::Check { scene, libs } => {
            let s = load_scene_with(&scene, &libs)?;
            println!(
                "{}: ok ({} hands, {} objects)",
                scene.display(),
                s.hands.len(),
                s.objects.len()
            );
            Ok(0)
        }
    }
}
