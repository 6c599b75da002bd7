//! The ECS layer, on everything below: the components and resources
//! (`components.rs`), the tiles a tick runs the schedule over (`tiles.rs`),
//! spawning a scene into a World (`spawn.rs`), stepping it (`simulation.rs`)
//! and reading out the report and sequences (`readout.rs`). The stages
//! themselves are the systems in `systems/` at the top level (the design
//! card), one file each, in this layer.

pub mod components;
pub(crate) mod readout;
pub(crate) mod simulation;
pub(crate) mod spawn;
pub(crate) mod tiles;

pub use readout::CONTACT_REPORT_M;
pub use simulation::Simulation;
pub use tiles::{HandTiles, TILE_HANDS};
