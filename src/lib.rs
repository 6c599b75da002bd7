//! grasp: a headless, data-oriented ECS engine that animates a human hand and
//! arm reaching for and grasping objects, after Teo (1994).

pub mod batch;
pub mod cli;
pub mod ecs;
pub mod error;
pub mod geometry;
pub mod io;
pub mod knowledge;
pub mod model;
pub mod motion;
pub mod names;
pub mod plan;
#[path = "../systems/mod.rs"]
pub mod systems;
