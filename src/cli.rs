//! The `grasp` command line: run a scene, or check it without running.

use crate::error::{GraspError, write_atomic};
use crate::knowledge::KnowledgeBase;
use crate::scene::{DEMO_SCENE, DEMO_SCENE_NAME, Scene};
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
    },
    /// Validate a scene without running it.
    Check { scene: PathBuf },
}

/// Loads and validates a scene file; knowledge files it names are read relative to it.
pub fn load_scene(path: &Path) -> Result<Scene, GraspError> {
    let text = std::fs::read_to_string(path).map_err(|e| GraspError::io(path, e))?;
    let origin = path.display().to_string();
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Scene::from_ron(&text, &origin, |name| {
        let p = dir.join(name);
        let t = std::fs::read_to_string(&p).map_err(|e| GraspError::io(&p, e))?;
        KnowledgeBase::from_ron(&t, &p.display().to_string())
    })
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
        Command::Run { scene, out, json } => {
            let scene = match scene {
                Some(p) => load_scene(&p)?,
                None => Scene::from_ron(DEMO_SCENE, DEMO_SCENE_NAME, |_| {
                    Err(GraspError::Output("the demo scene names no knowledge file".into()))
                })?,
            };
            let report = run_scene(&scene, &out, json)?;
            print!("{}", report.table());
            println!("wrote {}", out.join("report.ron").display());
            Ok(0)
        }
        Command::Check { scene } => {
            let s = load_scene(&scene)?;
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
