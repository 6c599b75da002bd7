//! A scene running in a World: spawned (`spawn.rs`), stepped tick by tick
//! (the schedule once per tile of hands), and read out (`readout.rs`: the
//! report and the keyframe sequences).

use crate::ecs::components::{Knowledge, Phase, Postures, SimClock};
use crate::ecs::spawn::spawn_scene;
use crate::ecs::tiles::{HandTiles, TILE_HANDS};
use crate::io::report::FailureKind;
use crate::io::scene::Scene;
use crate::systems::build_schedule;
use bevy_ecs::prelude::*;

/// A running scene.
pub struct Simulation {
    pub world: World,
    pub schedule: Schedule,
    pub scene_name: String,
    /// Hand root entities in scene order.
    pub hands: Vec<Entity>,
    /// Object entities in scene order.
    pub objects: Vec<Entity>,
    /// Ticks in the whole run (inclusive of tick 0).
    pub total_ticks: u64,
}

impl Simulation {
    pub fn new(scene: &Scene) -> Simulation {
        // The systems' par_iter runs on bevy's compute pool (one thread per core).
        #[cfg(feature = "bevy-multi-threaded")]
        bevy_tasks::ComputeTaskPool::get_or_init(bevy_tasks::TaskPool::default);
        let mut world = World::new();
        let dt = 1.0 / scene.tick_hz;
        world.insert_resource(SimClock {
            tick: 0,
            dt,
            ticks_per_keyframe: scene.ticks_per_keyframe,
            reach_s: scene.reach_s,
            duration_s: scene.duration_s,
            apex_height_m: scene.apex_height_m,
            close_speed: scene.close_speed,
        });
        world.insert_resource(Knowledge(scene.knowledge.clone()));
        world.insert_resource(Postures(scene.postures.clone()));
        let (hands, objects) = spawn_scene(&mut world, scene);
        world.insert_resource(HandTiles::new(hands.iter().copied(), TILE_HANDS));
        Simulation {
            world,
            schedule: build_schedule(),
            scene_name: scene.name.clone(),
            hands,
            objects,
            total_ticks: crate::io::scene::tick_count(scene.duration_s, scene.tick_hz),
        }
    }

    /// Regroups the hands in tiles of `size` (at least 1; [`TILE_HANDS`] when
    /// spawned). The results do not depend on it, only the speed.
    pub fn set_tile_hands(&mut self, size: usize) {
        self.world
            .insert_resource(HandTiles::new(self.hands.iter().copied(), size));
    }

    /// Runs one tick: the schedule once per tile of hands ([`HandTiles`]).
    pub fn step(&mut self) {
        let tiles = self.world.resource::<HandTiles>().count();
        for tile in 0..tiles {
            self.world.resource_mut::<HandTiles>().select(tile);
            self.schedule.run(&mut self.world);
        }
        self.world.resource_mut::<SimClock>().tick += 1;
    }

    /// Runs the whole scene; hands still closing at the end fail as "not_closed".
    pub fn run(&mut self) {
        self.run_with(|| {});
    }

    /// As `run`, calling `each_tick` after every tick.
    pub fn run_with(&mut self, mut each_tick: impl FnMut()) {
        while self.world.resource::<SimClock>().tick < self.total_ticks {
            self.step();
            each_tick();
        }
        let mut q = self.world.query::<&mut Phase>();
        for mut phase in q.iter_mut(&mut self.world) {
            if matches!(*phase, Phase::Reaching | Phase::Enclosing) {
                *phase = Phase::Failed {
                    kind: FailureKind::NotClosed,
                    reason: "the digits had not all stopped when the scene's duration ran out".into(),
                };
            }
        }
    }
}
