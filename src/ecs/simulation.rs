//! Spawns a validated scene into a World (hands, joints, segments, objects as
//! entities), steps the schedule tick by tick, and collects the report and the
//! keyframe sequences.

use crate::ecs::components::*;
use crate::geometry::contact::{SeparatingAxis, approximate_distance, farther_than};
use crate::geometry::pose::Pose;
use crate::io::report::{ContactReport, DigitReport, FailureKind, HandReport, Outcome, Report};
use crate::io::scene::Scene;
use crate::io::sequence::{SEQUENCE_VERSION, Sequence, SequenceObject};
use crate::knowledge::VfMember;
use crate::model::hand::{build_skeleton, start_pose};
use crate::plan::pinch::pinch_alignment_deg;

use crate::ecs::tiles::{HandTiles, TILE_HANDS};
use crate::systems::build_schedule;
use bevy_ecs::prelude::*;

use std::sync::Arc;

/// A segment this close to the object at the end counts as a contact, metres.
pub const CONTACT_REPORT_M: f32 = 0.001;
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
        let objects: Vec<Entity> = scene
            .objects
            .iter()
            .map(|o| {
                world
                    .spawn((
                        GraspObject {
                            name: o.name.clone(),
                            shape: o.shape,
                            facts: o.facts.clone(),
                        },
                        GlobalPose(o.pose),
                    ))
                    .id()
            })
            .collect();
        let hands = scene
            .hands
            .iter()
            .map(|h| {
                let model = Arc::new(build_skeleton(&h.hand, &h.arm, h.side));
                let start = start_pose(&model, h.start_xz, h.start_yaw);
                let q = model.neutral_state();
                // Spawned with the global poses of the neutral state, so the
                // World is consistent before the first tick.
                let mut joint_poses = Vec::with_capacity(model.joints.len());
                model.joint_poses(&h.base, &q, &mut joint_poses);
                let root = world
                    .spawn((
                        Hand {
                            name: h.name.clone(),
                            base: h.base,
                            object: objects[h.object],
                            start,
                            path: h.path.clone(),
                        },
                        Task {
                            attributes: h.task,
                            goal: h.goal.clone(),
                        },
                        Phase::Planning,
                        IkStatus::default(),
                        Recording::default(),
                        HandState(q.clone()),
                    ))
                    .id();
                let mut joints = Vec::with_capacity(model.joints.len());
                for (index, def) in model.joints.iter().enumerate() {
                    let parent = def.parent.map_or(root, |p| joints[p]);
                    joints.push(
                        world
                            .spawn((
                                Joint::new(index, def, &q),
                                GlobalPose(joint_poses[index]),
                                ChildOf(parent),
                            ))
                            .id(),
                    );
                }
                let segments = model
                    .segments
                    .iter()
                    .enumerate()
                    .map(|(index, s)| {
                        world
                            .spawn((
                                Segment { index },
                                GlobalPose(model.segment_pose(index, &joint_poses)),
                                ChildOf(joints[s.joint]),
                            ))
                            .id()
                    })
                    .collect();
                world.entity_mut(root).insert(Skeleton {
                    model,
                    joints,
                    segments,
                });
                root
            })
            .collect::<Vec<Entity>>();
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

    /// The report of every hand, in scene order.
    pub fn report(&self) -> Report {
        let w = &self.world;
        let hands = self.hands.iter().map(|&e| self.hand_report(e)).collect();
        Report {
            scene: self.scene_name.clone(),
            ticks: w.resource::<SimClock>().tick,
            hands,
        }
    }

    fn hand_report(&self, e: Entity) -> HandReport {
        let w = &self.world;
        let hand = w.get::<Hand>(e).expect("hand");
        let skel = w.get::<Skeleton>(e).expect("skeleton");
        let phase = w.get::<Phase>(e).expect("phase");
        let rec = w.get::<Recording>(e).expect("recording");
        let ik = w.get::<IkStatus>(e).expect("ik");
        let choice = w.get::<GraspChoice>(e);
        let plan = w.get::<GraspPlan>(e);
        let wrap = w.get::<WrapState>(e);
        let object = w.get::<GraspObject>(hand.object).expect("object");
        let opose = w.get::<GlobalPose>(hand.object).expect("object pose").0;
        let (outcome, reason) = match phase {
            Phase::Holding => (Outcome::Grasped, String::new()),
            Phase::Failed { kind, reason } => (Outcome::Failed(*kind), reason.clone()),
            Phase::Planning => (Outcome::Planning, String::new()),
            Phase::Reaching => (Outcome::Reaching, String::new()),
            Phase::Enclosing => (Outcome::Enclosing, String::new()),
        };
        let moved = !matches!(phase, Phase::Failed { .. }) || !rec.keyframes.is_empty();
        let contacts = if moved {
            skel.segments
                .iter()
                .filter_map(|&s| {
                    let seg = &skel.model.segments[w.get::<Segment>(s)?.index];
                    let pose = w.get::<GlobalPose>(s)?;
                    let mut axis = SeparatingAxis::default();
                    if farther_than(&seg.shape, &pose.0, &object.shape, &opose, CONTACT_REPORT_M, &mut axis) {
                        return None;
                    }
                    let d = approximate_distance(&seg.shape, &pose.0, &object.shape, &opose);
                    (d <= CONTACT_REPORT_M).then(|| ContactReport {
                        segment: seg.name.clone(),
                        distance_m: d,
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let members = |role: VfRole| -> Vec<VfMember> {
            w.get::<Children>(e)
                .into_iter()
                .flat_map(|c| c.iter())
                .filter_map(|c| w.get::<VirtualFinger>(c))
                .filter(|v| v.role == role)
                .flat_map(|v| v.members.iter().copied())
                .collect()
        };
        let pinch = plan.and_then(|p| p.pinch.as_ref()).map(|pinch| {
            let q = &w.get::<HandState>(e).expect("hand state").0;
            let wrist = w
                .get::<GlobalPose>(skel.joints[skel.model.wrist])
                .map_or(Pose::IDENTITY, |g| g.0);
            let align = pinch_alignment_deg(&skel.model, &pinch.geometry, &wrist, q, pinch.axis);
            (align, pinch.depth_m, pinch.s_contact)
        });
        let task = w.get::<Task>(e).expect("task");
        // Task, mass and assumptions after inference, whether or not a rule fired.
        let inferred = w.get::<Inferred>(e);
        let digits = wrap
            .map(|w| {
                w.digits
                    .iter()
                    .map(|d| DigitReport {
                        digit: d.digit,
                        stopped_by: d.stopped_by,
                        stiffened: d.stiffened,
                        coupling_kept: !d.coupling_broken,
                    })
                    .collect()
            })
            .unwrap_or_default();
        let (pos_err, ang_err) = ik.arrival.unwrap_or((ik.position_error_m, ik.angle_error_rad));
        HandReport {
            name: hand.name.clone(),
            object: object.name.clone(),
            outcome,
            reason,
            goal: task.goal.clone().unwrap_or_default(),
            force: inferred.map(|i| i.task.force),
            precision: inferred.map(|i| i.task.precision),
            mass_kg: inferred.map_or(object.facts.mass_kg.unwrap_or(0.0), |i| i.mass_kg),
            assumptions: inferred.map(|i| i.assumptions.clone()).unwrap_or_default(),
            opposition: choice.map(|c| c.opposition),
            grasp: choice.map(|c| c.grasp),
            thumb: choice.map(|c| c.grasp.thumb()),
            posture: choice.map(|c| c.posture.clone()).unwrap_or_default(),
            vf1: members(VfRole::Vf1),
            vf2: members(VfRole::Vf2),
            vf3: members(VfRole::Vf3),
            path_miss_m: (!rec.path_miss_m.is_empty()).then(|| rec.path_miss_m.iter().fold(0.0f32, |m, &d| m.max(d))),
            rule: choice.map(|c| c.rule.clone()).unwrap_or_default(),
            rule_trace: choice.map(|c| c.trace.clone()).unwrap_or_default(),
            opposition_pair: plan.map(|p| p.pair.id),
            face_preference: choice.map(|c| c.prefer_faces),
            preferred_face: plan.is_some_and(|p| p.preferred_face),
            pinch_alignment_deg: pinch.map(|p| p.0),
            pinch_depth_m: pinch.map(|p| p.1),
            pinch_path_fraction: pinch.map(|p| p.2),
            contacts,
            digits,
            max_penetration_m: rec.max_penetration_m,
            min_table_clearance_m: if rec.keyframes.is_empty() {
                0.0
            } else {
                rec.min_table_clearance_m
            },
            joint_limit_violations: rec.joint_limit_violations,
            wrist_position_error_m: pos_err,
            wrist_angle_error_deg: ang_err.to_degrees(),
            keyframes: rec.keyframes.len(),
            duration_s: rec.keyframes.last().map_or(0.0, |k| k.time),
        }
    }

    /// The recorded sequence of every hand that moved, by hand name; each
    /// carries every object of the scene, its own first.
    pub fn sequences(&self) -> Vec<(String, Sequence)> {
        let w = &self.world;
        let object = |e: Entity| {
            let o = w.get::<GraspObject>(e)?;
            Some(SequenceObject {
                name: o.name.clone(),
                shape: o.shape,
                pose: w.get::<GlobalPose>(e)?.0,
            })
        };
        self.hands
            .iter()
            .filter_map(|&e| {
                let hand = w.get::<Hand>(e)?;
                let rec = w.get::<Recording>(e)?;
                if rec.keyframes.is_empty() {
                    return None;
                }
                let skel = w.get::<Skeleton>(e)?;
                let objects = std::iter::once(hand.object)
                    .chain(self.objects.iter().copied().filter(|&o| o != hand.object))
                    .filter_map(object)
                    .collect();
                Some((
                    hand.name.clone(),
                    Sequence {
                        version: SEQUENCE_VERSION,
                        hand: hand.name.clone(),
                        units: "metres, seconds, radians".into(),
                        base: hand.base,
                        skeleton: (*skel.model).clone(),
                        objects,
                        path: hand.path.clone(),
                        keyframes: rec.keyframes.clone(),
                    },
                ))
            })
            .collect()
    }
}
