//! The `grasp` command line: `run` a scene (the embedded demo by default),
//! `check` or `explain` one, `export` sequences to glTF or BVH, `render`
//! them to PNG, `sample` or `stretch` them, and run (`batch`) and `merge`
//! batches of hands. The arguments in `args.rs`, the dispatch here, one
//! function per command in `commands.rs`.

mod args;
mod commands;
mod explain;

pub use args::{Cli, Command, LibraryArgs};
pub use commands::{run_scene, shard_from};
pub use explain::explain;

use crate::error::GraspError;

/// Entry point; returns the process exit code.
pub fn main_with(cli: Cli) -> Result<i32, GraspError> {
    match cli.command {
        Command::Run {
            scene,
            out,
            json,
            gltf,
            libs,
        } => commands::run(scene.as_deref(), &out, json, gltf, &libs),
        Command::Check { scene, libs } => commands::check(&scene, &libs),
        Command::Explain { scene, libs } => commands::explain(&scene, &libs),
        Command::Export { seqs, out } => commands::export(&seqs, &out),
        Command::Render {
            seq,
            out,
            time,
            strip,
            width,
            height,
        } => commands::render(&seq, &out, time, strip, (width, height)),
        Command::Batch {
            spec,
            out,
            shard,
            shards,
            threads,
            scene_of: None,
        } => commands::batch(&spec, &out, shard.as_deref(), shards, threads),
        Command::Batch {
            spec,
            out,
            scene_of: Some(id),
            ..
        } => commands::batch_scene(&spec, &out, id),
        Command::Merge { dirs, out } => commands::merge(&dirs, &out),
        Command::Sample { seq, time, json } => commands::sample(&seq, time, json),
        Command::Stretch {
            seq,
            duration,
            fps,
            out,
        } => commands::stretch(&seq, duration, fps, &out),
    }
}
