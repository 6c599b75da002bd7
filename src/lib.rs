//! grasp: a headless, data-oriented ECS engine that animates a human hand and
//! arm reaching for and grasping objects, after Teo (1994).

pub mod anthropometry;
pub mod batch;
pub mod components;
pub mod contact;
pub mod error;
pub mod export;
pub mod hand_model;
pub mod ik;
pub mod knowledge;
pub mod opposition;
pub mod pose;
pub mod posture;
pub mod precision;
pub mod render;
pub mod report;
pub mod scene;
pub mod sequence;
pub mod simulation;
pub mod skeleton;
pub mod trajectory;
pub mod wrap;

pub mod cli;
#[path = "../systems/mod.rs"]
pub mod systems;
