//! ECS components and resources: small plain data. Hands, joints, segments,
//! objects and virtual fingers are entities; the systems (in `systems/`)
//! read and write them and call the plain functions of the layers below.

use crate::geometry::contact::{ContactShape, SeparatingAxis};
use crate::geometry::pose::Pose;
use crate::io::report::FailureKind;
use crate::io::sequence::Keyframe;
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::{
    FacePreference, FewerFingers, GraspKind, KnowledgeBase, ObjectFacts, Opposition, TaskAttributes, TaskQuery,
    VfMember,
};
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::model::trunk::Trunk;
use crate::motion::wrap::DigitWrap;
// The plan a hand carries is the plan layer's output (`grasp::plan`); the
// systems name it beside the components they read.
pub(crate) use crate::plan::GraspPlan;
use bevy_ecs::prelude::*;
use bevy_ecs::world::WorldId;
use glam::Vec3;
use std::sync::Arc;

/// The root of one arm + hand.
#[derive(Component, Clone, Debug)]
pub struct Hand {
    pub name: String,
    /// Shoulder base frame, world (the skeleton's root pose), where the
    /// trunk's lean has carried it this tick (FollowTrajectory moves it).
    pub base: Pose,
    /// The base with the trunk upright: the scene's.
    pub upright_base: Pose,
    /// How far the trunk may lean.
    pub trunk: Trunk,
    /// The object this hand is to grasp.
    pub object: Entity,
    /// Start wrist pose, world: palm down on the table (thesis section 3.3).
    pub start: Pose,
    /// Control points of an edited reach path, world (empty: the parabola).
    pub path: Vec<Vec3>,
}

/// The hand's kinematic description and its spawned entities, by model index.
///
/// Each joint and segment entity belongs to this hand alone, which
/// PropagatePoses relies on when it writes them from hands visited in
/// parallel: only the crate makes a Skeleton (`Simulation::new` spawns fresh
/// entities for each hand and checks that no two hands share one), its
/// entity lists are private, it is neither `Clone` nor copied when an
/// entity is cloned, and it carries the id of the World its entities live
/// in, so one moved into another World is not used there.
#[derive(Component, Debug)]
#[component(clone_behavior = Ignore)]
pub struct Skeleton {
    pub model: Arc<SkeletonModel>,
    /// Joint entities, `model.joints` order.
    joints: Vec<Entity>,
    /// Segment entities, `model.segments` order.
    segments: Vec<Entity>,
    /// The World the entities were spawned in.
    world: WorldId,
}

impl Skeleton {
    /// The skeleton of `model` whose joints and segments are the entities
    /// `joints` and `segments` of `world` (in model order), spawned for this
    /// hand alone.
    pub(crate) fn new(model: Arc<SkeletonModel>, joints: Vec<Entity>, segments: Vec<Entity>, world: WorldId) -> Self {
        Skeleton {
            model,
            joints,
            segments,
            world,
        }
    }

    /// Joint entities, `model.joints` order.
    pub fn joints(&self) -> &[Entity] {
        &self.joints
    }

    /// Segment entities, `model.segments` order.
    pub fn segments(&self) -> &[Entity] {
        &self.segments
    }

    /// The World whose entities these are.
    pub fn world(&self) -> WorldId {
        self.world
    }
}

/// Two hands of one World whose skeletons list the same entity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("entity {entity} belongs to the skeletons of hand {first} and hand {second}")]
pub(crate) struct SharedEntity {
    pub entity: Entity,
    pub first: Entity,
    pub second: Entity,
}

/// Checks that no joint or segment entity belongs to the skeletons of two
/// of `hands` (what PropagatePoses's parallel writes rely on).
pub(crate) fn check_skeletons(world: &World, hands: &[Entity]) -> Result<(), SharedEntity> {
    let mut owner: bevy_ecs::entity::EntityHashMap<Entity> = Default::default();
    for &hand in hands {
        let Some(skel) = world.get::<Skeleton>(hand) else {
            continue;
        };
        for &entity in skel.joints.iter().chain(&skel.segments) {
            if let Some(&first) = owner.get(&entity)
                && first != hand
            {
                return Err(SharedEntity {
                    entity,
                    first,
                    second: hand,
                });
            }
            owner.insert(entity, hand);
        }
    }
    Ok(())
}

/// A hand's state vector: every DOF's angle (radians, `SkeletonModel`
/// order). The systems read and write it here, in one block per hand;
/// PropagatePoses turns it into the joints' and segments' global poses.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct HandState(pub Vec<f32>);

/// One joint: which joint of its hand's skeleton model it is (the model holds
/// its offset, rest rotation, DOF axes and limits; its angles are in the
/// hand's `HandState`, its world pose in its `GlobalPose`).
#[derive(Component, Clone, Copy, Debug)]
pub struct Joint {
    /// Index in `SkeletonModel::joints`.
    pub index: usize,
}

/// A rigid segment (palm or phalanx) moving with its parent joint: its
/// definition (name, kind, pose in the joint's frame, shape).
#[derive(Component, Clone, Debug)]
pub struct Segment {
    /// Index in `SkeletonModel::segments` (its name, joint, pose and shape).
    pub index: usize,
}

/// World pose of a joint, segment or object, metres.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct GlobalPose(pub Pose);

/// An object to grasp; its world pose is its `GlobalPose`.
#[derive(Component, Clone, Debug)]
pub struct GraspObject {
    pub name: String,
    /// The authored shape's contact form (its kind and sizes are in `facts`).
    pub shape: ContactShape,
    /// What the rules know of it.
    pub facts: ObjectFacts,
}

/// The task a hand performs.
#[derive(Component, Clone, Debug)]
pub struct Task {
    /// As given; missing attributes are inferred by InferRules.
    pub attributes: TaskQuery,
    pub goal: Option<String>,
}

/// Where a hand is in the pipeline.
#[derive(Component, Clone, Debug, PartialEq)]
pub enum Phase {
    Planning,
    Reaching,
    Enclosing,
    Holding,
    Failed { kind: FailureKind, reason: String },
}

/// The rule engine's choice for a hand (set by InferRules).
#[derive(Component, Clone, Debug)]
pub struct GraspChoice {
    pub opposition: Opposition,
    pub grasp: GraspKind,
    /// Faces the opposition search should prefer.
    pub prefer_faces: FacePreference,
    /// Library posture the grasp shapes toward.
    pub posture: String,
    /// The narrower VF2s the plan may fall back on, widest first
    /// ([`crate::knowledge::Inference::fewer_fingers`]).
    pub fewer_fingers: Vec<FewerFingers>,
    /// The rules' VF2 when the plan took a narrower one (empty: the VF2
    /// entity's members are the rules').
    pub rule_vf2: Vec<Digit>,
    pub rule: String,
    /// Why the rules ranked before `rule` did not fire.
    pub trace: Vec<String>,
}

/// The task and object mass after inference (set by InferRules whether or
/// not a rule fires), and what was assumed for missing attributes.
#[derive(Component, Clone, Debug)]
pub struct Inferred {
    pub task: TaskAttributes,
    pub mass_kg: f32,
    pub assumptions: Vec<String>,
}

/// Which virtual finger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VfRole {
    Vf1,
    Vf2,
    /// A third virtual finger that does not oppose VF1 directly: in palm
    /// opposition the thumb, which closes over the object against the
    /// task's force (MacKenzie & Iberall 1994).
    Vf3,
}

/// A virtual finger (Iberall): real fingers or the palm acting as one. A child of its hand.
#[derive(Component, Clone, Debug)]
pub struct VirtualFinger {
    pub hand: Entity,
    pub role: VfRole,
    pub members: Vec<VfMember>,
}

/// Desired wrist pose this tick (set by FollowTrajectory, met by SolveIk).
#[derive(Component, Clone, Copy, Debug)]
pub struct WristTarget {
    pub pose: Pose,
    /// Seconds since the reach began.
    pub time: f32,
}

/// IK residual of the latest solve.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct IkStatus {
    pub position_error_m: f32,
    pub angle_error_rad: f32,
    /// Residual when the wrist arrived at the grasp pose.
    pub arrival: Option<(f32, f32)>,
    /// Consecutive ticks whose solve has not met the target.
    pub missed_ticks: u32,
    /// The first miss: the reach's time (seconds) and why.
    pub first_miss: Option<(f32, crate::model::ArmMiss)>,
    /// What the last solve that met its target left: solving again from the
    /// same arm angles toward the same target starts converged and changes
    /// nothing, so SolveIk skips it (a hand closing or holding still).
    pub met: Option<IkMet>,
}

/// A target the arm met, from which base, with which arm angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkMet {
    pub target: Pose,
    pub base: Pose,
    /// The arm's DOFs (the first of the state vector), zero past their count.
    pub arm: [f32; crate::model::arm_ik::MAX_ARM_DOFS],
}

impl IkMet {
    pub fn new(target: Pose, base: Pose, q: &[f32], arm_dofs: usize) -> IkMet {
        let mut arm = [0.0; crate::model::arm_ik::MAX_ARM_DOFS];
        arm[..arm_dofs].copy_from_slice(&q[..arm_dofs]);
        IkMet { target, base, arm }
    }
}

/// Per-digit progress of the wrap (WrapContact).
#[derive(Component, Clone, Debug, Default)]
pub struct WrapState {
    pub digits: Vec<DigitWrap>,
}

/// The recorded animation and what was measured along it.
#[derive(Component, Clone, Debug)]
pub struct Recording {
    pub keyframes: Vec<Keyframe>,
    /// Deepest penetration into the object or below the table at any tick
    /// the hand moved, metres (>= 0).
    pub max_penetration_m: f32,
    /// Where and when that deepest penetration was.
    pub deepest: Option<Penetration>,
    /// Lowest segment height above the table at any tick the hand moved, metres.
    pub min_table_clearance_m: f32,
    /// DOFs outside their limits, summed over keyframes.
    pub joint_limit_violations: usize,
    /// For an edited reach path: the closest the wrist came to each control
    /// point at any tick, metres.
    pub path_miss_m: Vec<f32>,
    /// What the last keyframe measured of each segment (by segment order),
    /// and the object pose it measured against.
    pub segment_checks: Vec<SegmentCheck>,
    pub checked_object: Option<Pose>,
}

/// A segment inside the object or below the table top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penetration {
    /// How deep, metres (> 0).
    pub depth_m: f32,
    /// Segment index in the skeleton model.
    pub segment: usize,
    /// Seconds from the start.
    pub time_s: f32,
    /// Below the table top (else into the object).
    pub table: bool,
}

/// One segment against the hand's object at the last measurement.
#[derive(Clone, Copy, Debug, Default)]
pub struct SegmentCheck {
    /// Segment pose when measured.
    pub at: Option<Pose>,
    /// How deep the segment was in the object, metres (>= 0).
    pub depth: f32,
    /// Its separating axis from the object then, for the next query.
    pub axis: SeparatingAxis,
}

impl Default for Recording {
    fn default() -> Self {
        Recording {
            keyframes: Vec::new(),
            max_penetration_m: 0.0,
            deepest: None,
            min_table_clearance_m: f32::INFINITY,
            joint_limit_violations: 0,
            path_miss_m: Vec::new(),
            segment_checks: Vec::new(),
            checked_object: None,
        }
    }
}

/// Simulation clock and timing shared by all hands.
#[derive(Resource, Clone, Copy, Debug)]
pub struct SimClock {
    /// Ticks run so far.
    pub tick: u64,
    /// Seconds per tick.
    pub dt: f32,
    pub ticks_per_keyframe: u32,
    /// Reach movement time, seconds.
    pub reach_s: f32,
    /// Whole animation length, seconds.
    pub duration_s: f32,
    /// Apex height of reach paths, metres above the table.
    pub apex_height_m: f32,
    /// Finger closing speed, radians per second.
    pub close_speed: f32,
}

impl SimClock {
    pub fn time(&self) -> f32 {
        self.tick as f32 * self.dt
    }
}

/// The knowledge base the rules read.
#[derive(Resource, Clone, Debug)]
pub struct Knowledge(pub KnowledgeBase);

/// The posture library the grasps shape toward.
#[derive(Resource, Clone, Debug)]
pub struct Postures(pub PostureLibrary);
