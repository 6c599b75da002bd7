//! The ECS layer: components and resources, and the simulation that spawns a
//! scene into a World and steps the schedule (the stages are in `systems/`
//! at the top level).

pub mod components;
pub mod readout;
pub mod simulation;
pub mod spawn;
pub mod tiles;
