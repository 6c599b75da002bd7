//! A scene as written ([`SceneSpec`]) checked field by field and turned into
//! the runtime [`Scene`]: each broken rule is an error naming the field's
//! path (`hands[0].hand_length_m`) and the rule.

use super::{
    HandSpec, MAX_HAND_TICKS, MAX_HANDS, MAX_NAME_CHARS, MAX_OBJECTS, MAX_PATH_POINTS, MAX_SCENE_KEYFRAMES, MAX_TICKS,
    ObjectSpec, Scene, SceneHand, SceneObject, SceneSpec, TaskSpec, tick_count,
};
use crate::error::{GraspError, quoted};
use crate::geometry::contact::height_above_table;
use crate::geometry::pose::Pose;
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::{KnowledgeBase, ObjectFacts, TaskQuery};
use crate::model::MAX_DIMENSION_M;
use crate::model::hand::{ArmDimensions, HandDimensions};
use crate::model::skeleton::Checker;
use crate::model::trunk::{Trunk, max_lean_rule};
use glam::{Quat, Vec3};
use std::collections::{HashMap, HashSet};

/// How far an object may reach below the table top (rounding), metres.
const SINK_TOLERANCE_M: f32 = 1e-4;
/// How far the tick rate over the keyframe rate may be from a whole number.
const RATE_RATIO_TOLERANCE: f32 = 1e-4;

/// The rules every field is checked by, naming the file in errors.
struct Check<'a> {
    origin: &'a str,
}

impl Check<'_> {
    fn positive(&self, field: &str, v: f32, unit: &str) -> Result<f32, GraspError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.broken(field, format!("must be a positive finite number of {unit}, got {v}")))
        }
    }

    fn finite(&self, field: &str, v: &[f32]) -> Result<(), GraspError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.broken(field, format!("must be finite, got {v:?}")))
        }
    }

    /// A position (a table point `(x, z)` or a point): the model's rule,
    /// every coordinate finite and within [`crate::model::MAX_COORDINATE_M`], so what a
    /// run writes a sequence may hold.
    fn position(&self, field: &str, v: &[f32]) -> Result<(), GraspError> {
        let p = match *v {
            [x, z] => Vec3::new(x, 0.0, z),
            [x, y, z] => Vec3::new(x, y, z),
            _ => unreachable!("a position has 2 or 3 coordinates"),
        };
        Checker { origin: self.origin }.point(field, p)
    }

    /// An object's dimension: the model's rule, positive, finite, at most
    /// [`MAX_DIMENSION_M`].
    fn dimension(&self, field: &str, v: f32) -> Result<f32, GraspError> {
        Checker { origin: self.origin }.positive(field, v, MAX_DIMENSION_M, "metres")?;
        Ok(v)
    }

    fn broken(&self, field: impl Into<String>, rule: impl Into<String>) -> GraspError {
        GraspError::invalid(self.origin, field, rule)
    }

    /// The timing; the ticks per keyframe.
    fn timing(&self, spec: &SceneSpec) -> Result<u32, GraspError> {
        self.positive("duration_s", spec.duration_s, "seconds")?;
        self.positive("tick_rate_hz", spec.tick_rate_hz, "hertz")?;
        self.positive("keyframe_rate_hz", spec.keyframe_rate_hz, "hertz")?;
        self.positive("apex_height_m", spec.apex_height_m, "metres")?;
        self.positive("close_speed_deg_s", spec.close_speed_deg_s, "degrees per second")?;
        if !(spec.reach_fraction > 0.0 && spec.reach_fraction < 1.0) {
            return Err(self.broken(
                "reach_fraction",
                format!("must lie strictly between 0 and 1, got {}", spec.reach_fraction),
            ));
        }
        let ticks = tick_count(spec.duration_s, spec.tick_rate_hz);
        if ticks > MAX_TICKS {
            return Err(self.broken(
                "duration_s",
                format!(
                    "duration_s x tick_rate_hz must be at most {MAX_TICKS} ticks, got {} s x {} Hz",
                    spec.duration_s, spec.tick_rate_hz
                ),
            ));
        }
        let ratio = spec.tick_rate_hz / spec.keyframe_rate_hz;
        if ratio < 1.0 - RATE_RATIO_TOLERANCE || (ratio - ratio.round()).abs() > RATE_RATIO_TOLERANCE {
            return Err(self.broken(
                "keyframe_rate_hz",
                format!(
                    "must divide tick_rate_hz {} into a whole number of ticks, got {}",
                    spec.tick_rate_hz, spec.keyframe_rate_hz
                ),
            ));
        }
        Ok(ratio.round() as u32)
    }

    /// The scene's size: at least one hand, and the hands, objects,
    /// hand-ticks and keyframes within their limits.
    fn size(&self, spec: &SceneSpec, ticks_per_keyframe: u32) -> Result<(), GraspError> {
        if spec.hands.is_empty() {
            return Err(self.broken("hands", "must list at least one hand"));
        }
        if spec.hands.len() > MAX_HANDS {
            return Err(self.broken(
                "hands",
                format!(
                    "at most {MAX_HANDS} hands in one scene (`grasp batch` runs more), got {}",
                    spec.hands.len()
                ),
            ));
        }
        if spec.objects.len() > MAX_OBJECTS {
            return Err(self.broken(
                "objects",
                format!("at most {MAX_OBJECTS} objects in one scene, got {}", spec.objects.len()),
            ));
        }
        let hands = spec.hands.len() as u64;
        let ticks = tick_count(spec.duration_s, spec.tick_rate_hz);
        if hands * ticks > MAX_HAND_TICKS {
            return Err(self.broken(
                "hands",
                format!("{hands} hands x {ticks} ticks exceed the {MAX_HAND_TICKS} hand-ticks of one scene"),
            ));
        }
        let keyframes = (ticks - 1) / u64::from(ticks_per_keyframe) + 1;
        if hands * keyframes > MAX_SCENE_KEYFRAMES {
            return Err(self.broken(
                "keyframe_rate_hz",
                format!(
                    "{hands} hands x {keyframes} keyframes exceed the {MAX_SCENE_KEYFRAMES} keyframes of one scene"
                ),
            ));
        }
        Ok(())
    }

    /// Object `i`, named unlike the objects before it (whose names and
    /// indices `names` holds; this one's is added).
    fn object<'s>(
        &self,
        i: usize,
        o: &'s ObjectSpec,
        names: &mut HashMap<&'s str, usize>,
    ) -> Result<SceneObject, GraspError> {
        let f = |name: &str| format!("objects[{i}].{name}");
        if names.insert(&o.name, i).is_some() {
            return Err(self.broken(f("name"), format!("duplicate object name {:?}", o.name)));
        }
        for (name, v) in o.shape.dimensions() {
            self.dimension(&f(&format!("shape.{name}")), v)?;
        }
        let shape = o.shape.contact_shape();
        let (px, py, pz) = o.position_m;
        self.position(&f("position_m"), &[px, py, pz])?;
        let (rx, ry, rz) = o.rotation_deg;
        self.finite(&f("rotation_deg"), &[rx, ry, rz])?;
        if let Some(m) = o.mass_kg {
            self.positive(&f("mass_kg"), m, "kilograms")?;
        }
        let pose = o.pose();
        let rotation = pose.rotation;
        let bottom = height_above_table(&shape, &pose);
        if bottom < -SINK_TOLERANCE_M {
            return Err(self.broken(
                f("position_m"),
                format!(
                    "the object reaches {:.4} m below the table top (y = 0); objects must rest on or above it",
                    -bottom
                ),
            ));
        }
        Ok(SceneObject {
            name: o.name.clone(),
            shape,
            pose,
            facts: ObjectFacts {
                lies_flat: o.shape.lies_flat(rotation, bottom),
                ..ObjectFacts::of(&o.shape, o.mass_kg, o.material.clone())
            },
        })
    }

    /// Hand `i`, named unlike the hands before it, its object among `objects`
    /// and its task in `knowledge`.
    fn hand<'s>(
        &self,
        i: usize,
        h: &'s HandSpec,
        hand_names: &mut HashSet<&'s str>,
        objects: &HashMap<&str, usize>,
        knowledge: &KnowledgeBase,
    ) -> Result<SceneHand, GraspError> {
        let f = |name: &str| format!("hands[{i}].{name}");
        self.hand_name(&f("name"), h, hand_names)?;
        let (hand, arm) = self.body(&f, h)?;
        let (sx, sy, sz) = h.shoulder_m;
        self.position(&f("shoulder_m"), &[sx, sy, sz])?;
        if sy <= 0.0 {
            return Err(self.broken(
                f("shoulder_m"),
                format!("the shoulder must be above the table top (y > 0), got y = {sy}"),
            ));
        }
        self.finite(&f("facing_deg"), &[h.facing_deg])?;
        if let Some(rule) = max_lean_rule(h.max_lean_deg) {
            return Err(self.broken(f("max_lean_deg"), rule));
        }
        self.position(&f("start_m"), &[h.start_m.0, h.start_m.1])?;
        self.finite(&f("start_yaw_deg"), &[h.start_yaw_deg])?;
        self.path(&f, h, &arm)?;
        let object = *objects
            .get(h.object.as_str())
            .ok_or_else(|| self.broken(f("object"), format!("names no object in `objects`: {:?}", h.object)))?;
        let (task, goal) = self.task(&f("task"), &h.task, knowledge)?;
        Ok(SceneHand {
            name: h.name.clone(),
            side: h.side,
            hand,
            arm,
            base: Pose::new(Vec3::new(sx, sy, sz), Quat::from_rotation_y(h.facing_deg.to_radians())),
            trunk: Trunk::of(arm.upper_arm, h.max_lean_deg),
            start_xz: h.start_m,
            start_yaw: h.start_yaw_deg.to_radians(),
            path: h.path_m.iter().map(|&(x, y, z)| Vec3::new(x, y, z)).collect(),
            object,
            task,
            goal,
        })
    }

    /// A hand's name names its files (`<name>.seq.ron`): unique (unlike
    /// `before`, to which it is added), at most [`MAX_NAME_CHARS`] ASCII
    /// letters, digits, `_`, `-` (so never `.` or `..`).
    fn hand_name<'s>(&self, field: &str, h: &'s HandSpec, before: &mut HashSet<&'s str>) -> Result<(), GraspError> {
        if !before.insert(&h.name) {
            return Err(self.broken(field, format!("duplicate hand name {}", quoted(&h.name))));
        }
        let file_safe = |ch: char| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-';
        if h.name.is_empty() || !h.name.chars().all(file_safe) {
            return Err(self.broken(
                field,
                format!(
                    "must be non-empty ASCII letters, digits, '_' or '-' (it names a file), got {}",
                    quoted(&h.name)
                ),
            ));
        }
        if h.name.len() > MAX_NAME_CHARS {
            return Err(self.broken(
                field,
                format!(
                    "must be at most {MAX_NAME_CHARS} characters (it names a file), got {}",
                    quoted(&h.name)
                ),
            ));
        }
        Ok(())
    }

    /// The hand's and the arm's dimensions.
    fn body(&self, f: &dyn Fn(&str) -> String, h: &HandSpec) -> Result<(HandDimensions, ArmDimensions), GraspError> {
        let hand = HandDimensions {
            length: self.positive(&f("hand_length_m"), h.hand_length_m, "metres")?,
            breadth: self.positive(&f("hand_breadth_m"), h.hand_breadth_m, "metres")?,
        };
        if hand.breadth >= hand.length {
            return Err(self.broken(
                f("hand_breadth_m"),
                format!(
                    "must be smaller than hand_length_m {}, got {}",
                    hand.length, hand.breadth
                ),
            ));
        }
        let arm = ArmDimensions {
            upper_arm: self.positive(&f("upper_arm_m"), h.upper_arm_m, "metres")?,
            forearm: self.positive(&f("forearm_m"), h.forearm_m, "metres")?,
        };
        Ok((hand, arm))
    }

    /// An edited reach path: at most [`MAX_PATH_POINTS`] control points, each
    /// above the table and within the arm's reach of the shoulder.
    fn path(&self, f: &dyn Fn(&str) -> String, h: &HandSpec, arm: &ArmDimensions) -> Result<(), GraspError> {
        if h.path_m.len() > MAX_PATH_POINTS {
            return Err(self.broken(
                f("path_m"),
                format!("at most {MAX_PATH_POINTS} control points, got {}", h.path_m.len()),
            ));
        }
        let (sx, sy, sz) = h.shoulder_m;
        for (k, &(x, y, z)) in h.path_m.iter().enumerate() {
            let field = f(&format!("path_m[{k}]"));
            self.finite(&field, &[x, y, z])?;
            if y <= 0.0 {
                return Err(self.broken(
                    field,
                    format!("a control point must be above the table top (y > 0), got y = {y}"),
                ));
            }
            let reach = arm.upper_arm + arm.forearm;
            let from_shoulder = (Vec3::new(x, y, z) - Vec3::new(sx, sy, sz)).length();
            if from_shoulder > reach {
                return Err(self.broken(
                    field,
                    format!(
                        "({x}, {y}, {z}) is {from_shoulder:.3} m from the shoulder, beyond the arm's reach {reach:.3} m"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The task's attributes, and its goal's name when it names one.
    fn task(
        &self,
        field: &str,
        task: &TaskSpec,
        knowledge: &KnowledgeBase,
    ) -> Result<(TaskQuery, Option<String>), GraspError> {
        match task {
            TaskSpec::Attributes(a) => Ok((*a, None)),
            TaskSpec::Goal(g) => {
                let t = knowledge.task(g).ok_or_else(|| {
                    let known: Vec<&str> = knowledge.tasks.keys().map(String::as_str).collect();
                    self.broken(
                        field,
                        format!("unknown task goal {g:?}; known goals: {}", known.join(", ")),
                    )
                })?;
                let attributes = TaskQuery {
                    force: Some(t.force),
                    precision: Some(t.precision),
                };
                Ok((attributes, Some(g.clone())))
            }
        }
    }
}

impl Scene {
    /// Checks every field of `spec` (from `origin`) and builds the runtime
    /// scene, with the knowledge base and posture library it runs with.
    pub fn validate(
        spec: &SceneSpec,
        origin: &str,
        knowledge: KnowledgeBase,
        postures: PostureLibrary,
    ) -> Result<Scene, GraspError> {
        let c = Check { origin };
        let ticks_per_keyframe = c.timing(spec)?;
        c.size(spec, ticks_per_keyframe)?;
        let mut object_names = HashMap::with_capacity(spec.objects.len());
        let objects = (spec.objects.iter().enumerate())
            .map(|(i, o)| c.object(i, o, &mut object_names))
            .collect::<Result<Vec<_>, _>>()?;
        let mut hand_names = HashSet::with_capacity(spec.hands.len());
        let hands = (spec.hands.iter().enumerate())
            .map(|(i, h)| c.hand(i, h, &mut hand_names, &object_names, &knowledge))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Scene {
            name: spec.name.clone(),
            duration_s: spec.duration_s,
            reach_s: spec.duration_s * spec.reach_fraction,
            tick_hz: spec.tick_rate_hz,
            ticks_per_keyframe,
            apex_height_m: spec.apex_height_m,
            close_speed: spec.close_speed_deg_s.to_radians(),
            objects,
            hands,
            knowledge,
            postures,
        })
    }
}
