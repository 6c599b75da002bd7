//! grasp: a headless, data-oriented ECS engine that animates a human hand and
//! arm reaching for and grasping objects, after Teo (1994).
//!
//! The crate is in layers, each using only those before it:
//! [`geometry`] (poses, contact queries, object shapes), [`model`] (the
//! anthropometric hand and arm, its kinematics and inverse kinematics),
//! [`knowledge`] (the terms, rules and postures), [`motion`] (reach paths,
//! preshaping, closing the digits), [`plan`] (grasp planning as a library),
//! [`io`] (scenes, sequences, reports, export, rendering), [`ecs`] with the
//! stages in [`systems`] (one file each), [`batch`] and [`cli`].
//!
//! A scene runs as a [`Simulation`]: `Simulation::new(&scene)`, then
//! `run()` (or `step()` tick by tick), then `report()` and `sequences()`.

pub mod batch;
pub mod cli;
pub mod ecs;
mod error;
pub mod geometry;
pub mod io;
pub mod knowledge;
pub mod model;
pub mod motion;
mod names;
pub mod plan;
#[path = "../systems/mod.rs"]
pub mod systems;

pub use ecs::Simulation;
pub use error::GraspError;
pub use io::{Report, Scene, Sequence};
pub use systems::{GraspSystems, build_schedule};
