//! Scene files (RON, human-written: metres, seconds, kilograms, degrees) and
//! their validation into a runtime `Scene` (radians, poses). The authored form
//! is kept apart from the runtime form; `Scene::from_ron` (and `validate.rs`,
//! which checks every field) is the only bridge.

use crate::error::{GraspError, parse_ron};
use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::geometry::shapes::ShapeSpec;
use crate::io::files::{read, read_named};
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::{KnowledgeBase, ObjectFacts, TaskQuery};
use crate::model::hand::{ArmDimensions, HandDimensions, build_skeleton, start_pose};
use crate::model::skeleton::Side;
use crate::model::skeleton::SkeletonModel;
use crate::model::trunk::Trunk;
use glam::Vec3;
use serde::{Deserialize, Serialize};

mod validate;
use std::path::{Path, PathBuf};

/// The demo scene embedded in the binary (`grasp run` with no argument).
pub const DEMO_SCENE: &str = include_str!("../../../scenes/lift_steel_cylinder.ron");
pub const DEMO_SCENE_NAME: &str = "scenes/lift_steel_cylinder.ron";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    pub name: String,
    pub shape: ShapeSpec,
    /// Centre of the object, world, metres.
    pub position_m: (f32, f32, f32),
    /// Orientation as X, Y, Z Euler angles (applied in that order), degrees.
    #[serde(default)]
    pub rotation_deg: (f32, f32, f32),
    /// Mass; when absent the rules infer it from the volume and the material's density.
    #[serde(default)]
    pub mass_kg: Option<f32>,
    #[serde(default)]
    pub material: Option<String>,
}

impl HandSpec {
    /// Its skeleton and its wrist's start pose, from its fields as given
    /// (unchecked: the scene's validation checks them).
    pub fn model_at_start(&self) -> (SkeletonModel, Pose) {
        let hand = HandDimensions {
            length: self.hand_length_m,
            breadth: self.hand_breadth_m,
        };
        let arm = ArmDimensions {
            upper_arm: self.upper_arm_m,
            forearm: self.forearm_m,
        };
        let model = build_skeleton(&hand, &arm, self.side);
        let wrist = start_pose(&model, self.start_m, self.start_yaw_deg.to_radians());
        (model, wrist)
    }
}

impl ObjectSpec {
    /// Its pose, world: `position_m`, `rotation_deg` as X, Y, Z Euler
    /// angles applied in that order (unchecked: the scene's validation
    /// checks them).
    pub fn pose(&self) -> Pose {
        let (px, py, pz) = self.position_m;
        let (rx, ry, rz) = self.rotation_deg;
        let rotation = glam::Quat::from_euler(glam::EulerRot::ZYX, rz.to_radians(), ry.to_radians(), rx.to_radians());
        Pose::new(Vec3::new(px, py, pz), rotation)
    }
}

/// A hand's task: a named goal from the knowledge base or explicit attributes
/// (either of which may be left out and is then inferred).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TaskSpec {
    Goal(String),
    Attributes(TaskQuery),
}

/// Most characters of a hand's name, which names its sequence file
/// (`<name>.seq.ron`).
pub const MAX_NAME_CHARS: usize = 64;

/// Most control points an edited reach path may have.
pub const MAX_PATH_POINTS: usize = 32;

/// Most ticks one scene (or one batch hand) steps, tick 0 included: 4.6 hours
/// at 60 Hz, 1,000 s at 1 kHz.
pub const MAX_TICKS: u64 = 1_000_000;
/// Most hands in one scene (a `grasp batch` runs more, shard by shard).
pub const MAX_HANDS: usize = 10_000;
/// Most objects in one scene.
pub const MAX_OBJECTS: usize = 100_000;
/// Most hand-ticks one scene steps (hands x ticks): about a quarter of an
/// hour on one core at the measured speed.
pub const MAX_HAND_TICKS: u64 = 100_000_000;
/// Most keyframes the sequences of one scene hold together (hands x keyframes
/// per hand): about 1.2 GB of sequence files at ~600 bytes a keyframe.
pub const MAX_SCENE_KEYFRAMES: u64 = 2_000_000;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandSpec {
    pub name: String,
    pub side: Side,
    /// Hand length HL (wrist crease to middle fingertip), metres.
    pub hand_length_m: f32,
    /// Hand breadth HB (across metacarpal heads II..V), metres.
    pub hand_breadth_m: f32,
    /// Shoulder to elbow, metres.
    pub upper_arm_m: f32,
    /// Elbow to wrist crease, metres.
    pub forearm_m: f32,
    /// Shoulder joint centre, world, metres.
    pub shoulder_m: (f32, f32, f32),
    /// Direction the person faces, degrees about +y from +x.
    #[serde(default)]
    pub facing_deg: f32,
    /// The most the seated trunk leans toward the object where the arm
    /// cannot reach it from where the shoulder sits, degrees (0: a fixed
    /// trunk, the thesis's; see `grasp::model::Trunk`).
    #[serde(default = "default_max_lean_deg")]
    pub max_lean_deg: f32,
    /// Start of the wrist on the table (world x, z), metres: palm down, fingers
    /// extended (thesis section 3.3).
    pub start_m: (f32, f32),
    /// Heading of the fingers in the start posture, degrees about +y from +x.
    #[serde(default)]
    pub start_yaw_deg: f32,
    /// Control points of the reach path (world, metres; the thesis's spline
    /// editor): the wrist goes from its start through each in turn to the
    /// pre-grasp point, then straight in. Empty: the default parabola.
    #[serde(default)]
    pub path_m: Vec<(f32, f32, f32)>,
    /// Name of the object to grasp.
    pub object: String,
    pub task: TaskSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub name: String,
    /// Whole animation length, seconds.
    pub duration_s: f32,
    /// Fraction of the duration spent reaching; the rest encloses and holds.
    #[serde(default = "default_reach_fraction")]
    pub reach_fraction: f32,
    pub tick_rate_hz: f32,
    /// Keyframes per second; must divide the tick rate.
    pub keyframe_rate_hz: f32,
    /// Least apex of the reach parabola above the table top, metres (a path
    /// rises [`crate::motion::APEX_RISE_M`] over its higher end when that is
    /// higher).
    pub apex_height_m: f32,
    /// Finger closing speed while wrapping, degrees per second.
    #[serde(default = "default_close_speed")]
    pub close_speed_deg_s: f32,
    /// Knowledge base file (relative to the scene); the embedded default if absent.
    #[serde(default)]
    pub knowledge: Option<String>,
    /// Posture library file (relative to the scene); the embedded default if absent.
    #[serde(default)]
    pub postures: Option<String>,
    pub objects: Vec<ObjectSpec>,
    pub hands: Vec<HandSpec>,
}

pub(crate) fn default_max_lean_deg() -> f32 {
    crate::model::trunk::DEFAULT_MAX_LEAN_DEG
}
fn default_reach_fraction() -> f32 {
    0.6
}
fn default_close_speed() -> f32 {
    360.0
}

/// A validated object.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    pub name: String,
    /// The authored shape's contact form (its kind and sizes are in `facts`).
    pub shape: ContactShape,
    /// World pose of the object's centre.
    pub pose: Pose,
    /// What the rules know of it (mass as given, or None to infer).
    pub facts: ObjectFacts,
}

/// A validated hand.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneHand {
    pub name: String,
    pub side: Side,
    pub hand: HandDimensions,
    pub arm: ArmDimensions,
    /// Shoulder base frame, world (the skeleton root).
    pub base: Pose,
    /// How far the trunk may lean, carrying the base.
    pub trunk: Trunk,
    /// Wrist start on the table plane (x, z), metres.
    pub start_xz: (f32, f32),
    /// Start heading, radians about +y.
    pub start_yaw: f32,
    /// Control points of an edited reach path, world (empty: the parabola).
    pub path: Vec<Vec3>,
    /// Index into `Scene::objects`.
    pub object: usize,
    pub task: TaskQuery,
    /// Goal name, when the task was named.
    pub goal: Option<String>,
}

/// A validated scene in runtime units (radians, poses).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub name: String,
    pub duration_s: f32,
    pub reach_s: f32,
    pub tick_hz: f32,
    /// Ticks between keyframes.
    pub ticks_per_keyframe: u32,
    pub apex_height_m: f32,
    /// Radians per second.
    pub close_speed: f32,
    pub objects: Vec<SceneObject>,
    pub hands: Vec<SceneHand>,
    pub knowledge: KnowledgeBase,
    pub postures: PostureLibrary,
}

/// Where the knowledge base and posture library come from.
pub struct Libraries<'a> {
    /// Reads a knowledge file named by the scene.
    pub load_knowledge: &'a dyn Fn(&str) -> Result<KnowledgeBase, GraspError>,
    /// Reads a posture file named by the scene.
    pub load_postures: &'a dyn Fn(&str) -> Result<PostureLibrary, GraspError>,
    /// Overrides (e.g. from the command line), used before the scene's files
    /// and the defaults; the knowledge base with where it came from, for messages.
    pub knowledge: Option<(KnowledgeBase, String)>,
    pub postures: Option<PostureLibrary>,
}

impl Libraries<'_> {
    /// The embedded defaults; a scene naming a file is an error.
    pub fn embedded() -> Libraries<'static> {
        Libraries {
            load_knowledge: &|name| Err(GraspError::Output(format!("cannot read knowledge file {name:?} here"))),
            load_postures: &|name| Err(GraspError::Output(format!("cannot read posture file {name:?} here"))),
            knowledge: None,
            postures: None,
        }
    }
}

/// A library file `name` that the scene `origin` in `dir` names in its
/// `field`: the file to read (resolved) and the path messages name it by
/// (`dir/name`, as written). It must resolve to a file inside `dir`.
fn scene_library(dir: &Path, name: &str, origin: &str, field: &str) -> Result<(PathBuf, String), GraspError> {
    let joined = dir.join(name);
    let base = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let inside = base.canonicalize().map_err(|e| GraspError::io(base, e))?;
    let file = joined.canonicalize().map_err(|e| GraspError::io(&joined, e))?;
    if !file.starts_with(&inside) {
        return Err(GraspError::invalid(
            origin,
            field,
            format!(
                "{} lies outside the scene's directory {}; a scene names library files inside it (give others with --{field})",
                crate::error::quoted(name),
                inside.display()
            ),
        ));
    }
    Ok((file, joined.display().to_string()))
}

/// Ticks a run of `duration_s` at `tick_hz` steps, tick 0 included; a timing
/// over [`MAX_TICKS`] (which scene and batch validation refuse) saturates.
pub fn tick_count(duration_s: f32, tick_hz: f32) -> u64 {
    let ticks = (duration_s * tick_hz).round();
    if ticks.is_finite() && ticks >= 0.0 {
        (ticks as u64).saturating_add(1)
    } else {
        u64::MAX
    }
}

impl Scene {
    /// Loads and validates a scene file. Library files it names are read
    /// relative to it; `knowledge` (with the file it came from, for
    /// messages) and `postures` replace them when given.
    pub fn load(
        path: &Path,
        knowledge: Option<(KnowledgeBase, String)>,
        postures: Option<PostureLibrary>,
    ) -> Result<Scene, GraspError> {
        let text = read(path)?;
        Scene::from_file_text(path, &text, knowledge, postures)
    }

    /// [`Scene::load`] on the text already read from `path`. The library
    /// files the scene names must lie inside its directory (after resolving
    /// `..` and symbolic links); others are given on the command line.
    pub(crate) fn from_file_text(
        path: &Path,
        text: &str,
        knowledge: Option<(KnowledgeBase, String)>,
        postures: Option<PostureLibrary>,
    ) -> Result<Scene, GraspError> {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let origin = path.display().to_string();
        Scene::from_ron(
            text,
            &origin,
            Libraries {
                load_knowledge: &|name| {
                    let (file, shown) = scene_library(&dir, name, &origin, "knowledge")?;
                    KnowledgeBase::from_ron(&read_named(&file, &shown)?, &shown)
                },
                load_postures: &|name| {
                    let (file, shown) = scene_library(&dir, name, &origin, "postures")?;
                    PostureLibrary::from_ron(&read_named(&file, &shown)?, &shown)
                },
                knowledge,
                postures,
            },
        )
    }

    /// Parses and validates a scene. `origin` names the file in messages;
    /// `load_knowledge` reads a knowledge file named by the scene.
    pub fn from_ron(text: &str, origin: &str, libs: Libraries) -> Result<Scene, GraspError> {
        let spec: SceneSpec = parse_ron(text, origin)?;
        let (knowledge, kb_origin) = match (libs.knowledge, &spec.knowledge) {
            (Some(k), _) => k,
            (None, Some(path)) => ((libs.load_knowledge)(path)?, path.clone()),
            (None, None) => (
                KnowledgeBase::default_base(),
                crate::knowledge::DEFAULT_KNOWLEDGE_NAME.to_string(),
            ),
        };
        let postures = match (libs.postures, &spec.postures) {
            (Some(p), _) => p,
            (None, Some(path)) => (libs.load_postures)(path)?,
            (None, None) => PostureLibrary::default_library(),
        };
        knowledge.check_postures(&postures, &kb_origin)?;
        Scene::validate(&spec, origin, knowledge, postures)
    }
}
