//! The ECS layer: components and resources, and the simulation that spawns a
//! scene into a World and steps the schedule (the stages are in `systems/`
//! at the top level).

pub mod components;
pub mod simulation;
pub mod tiles;
