//! Tiles: a tick runs the schedule once per tile of hands, so a tile passes
//! through every stage while its data is in the cache; and the copies of a
//! hand's state vector the systems work on.

use crate::ecs::components::HandState;
use bevy_ecs::change_detection::Tick;
use bevy_ecs::entity::{EntityIndexSet, EntitySetIterator, UniqueEntitySlice, UniqueEntityVec};
use bevy_ecs::prelude::*;

/// Hands per tile. A tile's working set (about 25 KiB a hand) stays well
/// inside the last-level cache, and the schedule's fixed cost per run is
/// spread over enough hands to vanish.
pub const TILE_HANDS: usize = 64;

/// The hands the schedule runs over, in tiles, and the tile it is running
/// over now. [`crate::ecs::simulation::Simulation::step`] selects each tile in
/// turn and runs the schedule on it; the systems visit
/// [`HandTiles::current`] only. A World the schedule runs on needs this
/// resource ([`crate::ecs::simulation::Simulation::new`] inserts it), and a hand
/// it does not list is not simulated.
#[derive(Resource, Debug)]
pub struct HandTiles {
    hands: UniqueEntityVec,
    size: usize,
    current: usize,
    /// Per tile, the change tick of PropagatePoses' last run over it (None:
    /// never): a system's own last run is the previous tile's, so a change
    /// made to a hand between ticks is detected against its tile's.
    propagated: Vec<Option<Tick>>,
}

impl HandTiles {
    /// The hands (each once, in the given order) in tiles of `size` (at least 1).
    pub fn new(hands: impl IntoIterator<Item = Entity>, size: usize) -> HandTiles {
        let unique: EntityIndexSet = hands.into_iter().collect();
        let size = size.max(1);
        HandTiles {
            propagated: vec![None; unique.len().div_ceil(size)],
            hands: unique.into_iter().collect_set(),
            size,
            current: 0,
        }
    }

    /// How many tiles there are.
    pub fn count(&self) -> usize {
        self.hands.len().div_ceil(self.size)
    }

    /// Makes `tile` (below [`HandTiles::count`]) the current one.
    pub fn select(&mut self, tile: usize) {
        self.current = tile;
    }

    /// The hands of the current tile.
    pub fn current(&self) -> &UniqueEntitySlice {
        let len = self.hands.len();
        let start = self.current.saturating_mul(self.size).min(len);
        &self.hands[start..start.saturating_add(self.size).min(len)]
    }

    /// When PropagatePoses last ran over the current tile (None: never),
    /// recording `now` as the new last run.
    pub fn swap_propagated(&mut self, now: Tick) -> Option<Tick> {
        self.propagated.get_mut(self.current).and_then(|t| t.replace(now))
    }
}

/// Copies a hand's state vector into the scratch vector `q`.
pub(crate) fn load_state(state: &HandState, q: &mut Vec<f32>) {
    q.clear();
    q.extend_from_slice(&state.0);
}

/// Stores `q` as the hand's state, marking it changed only when it differs
/// (PropagatePoses skips hands whose state did not change).
pub(crate) fn store_state(state: &mut Mut<HandState>, q: &[f32]) {
    if state.0[..] != *q {
        state.0.copy_from_slice(q);
    }
}
