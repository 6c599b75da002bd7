//! The `grasp` command line: run a scene, or check it without running.

use crate::error::{GraspError, write_atomic};
use crate::knowledge::{KnowledgeBase, ObjectFacts};
use crate::posture::PostureLibrary;
use crate::scene::{DEMO_SCENE, DEMO_SCENE_NAME, Libraries, Scene};
use crate::simulation::Simulation;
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
}

fn read(path: &Path) -> Result<String, GraspError> {
    std::fs::read_to_string(path).map_err(|e| GraspError::io(path, e))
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
        let model = crate::hand_model::build_skeleton(&h.hand, &h.arm, h.side);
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
        let pairs: Vec<String> = facts
            .surface_pairs
            .iter()
            .map(|p| format!("{} {:.4} m", p.label, p.width_m))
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
                let vf2: Vec<&str> = inf.vf2.iter().map(|d| d.name()).collect();
                out += &format!(
                    "  fired: {} -> {} opposition, {}, thumb {}, VF2 [{}], posture {}\n",
                    inf.rule,
                    inf.decision.opposition.name(),
                    inf.decision.grasp.name(),
                    inf.decision.grasp.thumb().name(),
                    vf2.join(", "),
                    inf.posture
                );
                if let Some(r) = scene.knowledge.rules.iter().find(|r| r.name == inf.rule) {
                    out += &format!("  source: {}\n", r.source);
                }
                if let Some(g) = h.goal.as_deref().and_then(|g| scene.knowledge.task(g)) {
                    let e = &g.expected;
                    let vf2: Vec<&str> = e.vf2.iter().map(|d| d.name()).collect();
                    out += &format!(
                        "  expected: {} opposition, thumb {}, VF2 [{}], posture {} ({})\n",
                        e.opposition.name(),
                        e.thumb.name(),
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

/// Runs a scene and writes DIR/report.ron (+ .json) and DIR/<hand>.seq.ron.
pub fn run_scene(scene: &Scene, out: &Path, json: bool) -> Result<crate::report::Report, GraspError> {
    let mut sim = Simulation::new(scene);
    sim.run();
    let report = sim.report();
    for (name, seq) in sim.sequences() {
        write_atomic(&out.join(format!("{name}.seq.ron")), seq.to_ron().as_bytes())?;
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
        Command::Run { scene, out, json, libs } => {
            let scene = match scene {
                Some(p) => load_scene_with(&p, &libs)?,
                None => {
                    let mut l = Libraries::embedded();
                    (l.knowledge, l.postures) = libs.load()?;
                    Scene::from_ron(DEMO_SCENE, DEMO_SCENE_NAME, l)?
                }
            };
            let report = run_scene(&scene, &out, json)?;
            print!("{}", report.table());
            println!("wrote {}", out.join("report.ron").display());
            Ok(0)
        }
        Command::Explain { scene, libs } => {
            print!("{}", explain(&load_scene_with(&scene, &libs)?));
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
