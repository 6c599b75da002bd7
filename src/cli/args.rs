//! The command line as clap parses it: the commands, their arguments and
//! the library files that replace a scene's.

use crate::error::GraspError;
use crate::io::files::{load_knowledge, load_postures};
use crate::knowledge::KnowledgeBase;
use crate::knowledge::postures::PostureLibrary;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
        /// Write hand ID alone as a scene file to OUT instead of running
        /// (`grasp run OUT` then steps it as the batch does).
        #[arg(long, value_name = "ID", conflicts_with_all = ["shard", "shards", "threads"])]
        scene_of: Option<u32>,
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
