//! The knowledge base (thesis section 4.1, appendix A): object and task
//! attributes, named task goals, and production rules that choose the
//! opposition, grasp kind and virtual-finger mapping. Loaded from RON
//! (`postures/knowledge.ron` is embedded as the default); evaluated without a World.

use crate::error::{GraspError, parse_ron};
use crate::skeleton::Digit;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The default knowledge base, embedded from `postures/knowledge.ron`.
pub const DEFAULT_KNOWLEDGE: &str = include_str!("../postures/knowledge.ron");

/// A three-step vocabulary for task requirements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Level {
    Low,
    Medium,
    High,
}

/// Primitive object shapes (thesis section 3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ShapeKind {
    Cylinder,
    Cuboid,
}

/// Iberall's opposition types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Opposition {
    Palm,
    Pad,
    Side,
}

/// Grasp algorithms (thesis section 4.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GraspKind {
    /// Napier's coal-hammer grip: thumb abducted and wrapped like the fingers.
    PowerThumbAbducted,
    /// Napier's power grip: thumb MCP and IP extended, CMC flexed to contact.
    PowerThumbAdducted,
}

/// Thumb posture of a grasp.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ThumbPosture {
    Abducted,
    Adducted,
}

impl Opposition {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Opposition::Palm => "palm",
            Opposition::Pad => "pad",
            Opposition::Side => "side",
        }
    }
}

impl ThumbPosture {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            ThumbPosture::Abducted => "abducted",
            ThumbPosture::Adducted => "adducted",
        }
    }
}

impl GraspKind {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            GraspKind::PowerThumbAbducted => "power_thumb_abducted",
            GraspKind::PowerThumbAdducted => "power_thumb_adducted",
        }
    }
    pub fn thumb(self) -> ThumbPosture {
        match self {
            GraspKind::PowerThumbAbducted => ThumbPosture::Abducted,
            GraspKind::PowerThumbAdducted => ThumbPosture::Adducted,
        }
    }
}

/// How many real fingers form VF2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VfMapping {
    /// All four fingers (palm opposition).
    AllFingers,
    /// By object size d against palm width W: d < W/4 -> 1 finger, < W/2 -> 2,
    /// < 3W/4 -> 3, else 4; fingers nearest the thumb first (appendix A).
    PalmWidthQuarters,
}

/// Which opposable faces a task favours for the palm (thesis 4.2.2: "some of
/// the opposition surfaces may be preferred due to the nature of the task").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FacePreference {
    /// No preference: least translation + rotation decides.
    #[default]
    Any,
    /// A side face (normal within 30 degrees of horizontal): the hand wraps a
    /// roughly vertical axis, as when lifting.
    Side,
    /// The top face (normal within 45 degrees of up): the hand comes from above.
    Top,
}

impl FacePreference {
    /// Whether a face with outward unit normal `n` (world) is of the preferred kind.
    pub fn admits(self, n: Vec3) -> bool {
        match self {
            FacePreference::Any => true,
            FacePreference::Side => n.y.abs() < 0.5,
            FacePreference::Top => n.y > std::f32::consts::FRAC_1_SQRT_2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            FacePreference::Any => "any",
            FacePreference::Side => "side",
            FacePreference::Top => "top",
        }
    }
}

/// Task requirements: force and precision (thesis table 2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskAttributes {
    pub force: Level,
    pub precision: Level,
}

/// A named task goal, e.g. "lift_steel_cylinder".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskGoal {
    pub force: Level,
    pub precision: Level,
    pub description: String,
    /// The grasp a person uses, with its source.
    pub expected: String,
}

/// Conditions of a rule; each present field must hold.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Conditions {
    pub shapes: Option<Vec<ShapeKind>>,
    pub force: Option<Vec<Level>>,
    pub precision: Option<Vec<Level>>,
    /// Object's longest dimension at least this, metres ("dimensions large").
    pub min_length_m: Option<f32>,
    /// Object's smallest dimension at most this, metres.
    pub max_width_m: Option<f32>,
}

/// What a rule decides.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decision {
    pub opposition: Opposition,
    pub grasp: GraspKind,
    pub vf2: VfMapping,
    /// Faces the palm should prefer in the opposition search.
    #[serde(default)]
    pub prefer_faces: FacePreference,
}

/// A production rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rule {
    pub name: String,
    /// Higher fires first; ties go to the more specific rule, then file order.
    pub priority: i32,
    #[serde(default)]
    pub when: Conditions,
    pub then: Decision,
    /// Where the rule comes from (thesis section, taxonomy).
    pub source: String,
}

/// The knowledge base as written in RON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnowledgeBase {
    pub version: u32,
    pub tasks: BTreeMap<String, TaskGoal>,
    pub rules: Vec<Rule>,
}

/// What is known of the object when the rules run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectFacts {
    pub shape: ShapeKind,
    /// Longest dimension, metres.
    pub length_m: f32,
    /// Smallest dimension, metres.
    pub width_m: f32,
    pub mass_kg: f32,
}

/// The outcome of inference: the decision, the rule that fired, and why each
/// rule ranked before it did not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inference {
    pub rule: String,
    pub decision: Decision,
    pub vf2: Vec<Digit>,
    pub trace: Vec<String>,
}

impl Conditions {
    fn specificity(&self) -> usize {
        [
            self.shapes.is_some(),
            self.force.is_some(),
            self.precision.is_some(),
            self.min_length_m.is_some(),
            self.max_width_m.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count()
    }

    /// None when all conditions hold, else the first that fails, in words.
    fn first_failure(&self, obj: &ObjectFacts, task: &TaskAttributes) -> Option<String> {
        if let Some(s) = &self.shapes
            && !s.contains(&obj.shape)
        {
            return Some(format!("shape {:?} not in {:?}", obj.shape, s));
        }
        if let Some(f) = &self.force
            && !f.contains(&task.force)
        {
            return Some(format!("force {:?} not in {:?}", task.force, f));
        }
        if let Some(p) = &self.precision
            && !p.contains(&task.precision)
        {
            return Some(format!("precision {:?} not in {:?}", task.precision, p));
        }
        if let Some(l) = self.min_length_m
            && obj.length_m < l
        {
            return Some(format!("length {:.3} m < {l:.3} m", obj.length_m));
        }
        if let Some(w) = self.max_width_m
            && obj.width_m > w
        {
            return Some(format!("width {:.3} m > {w:.3} m", obj.width_m));
        }
        None
    }
}

/// VF2 fingers for an object of size `d` against palm width `w`.
pub fn vf2_fingers(mapping: VfMapping, d: f32, palm_width: f32) -> Vec<Digit> {
    let n = match mapping {
        VfMapping::AllFingers => 4,
        VfMapping::PalmWidthQuarters => {
            let q = d / palm_width;
            if q < 0.25 {
                1
            } else if q < 0.5 {
                2
            } else if q < 0.75 {
                3
            } else {
                4
            }
        }
    };
    Digit::FINGERS[..n].to_vec()
}

impl KnowledgeBase {
    /// Parses and validates a knowledge base; `origin` names the file in errors.
    pub fn from_ron(text: &str, origin: &str) -> Result<KnowledgeBase, GraspError> {
        let kb: KnowledgeBase = parse_ron(text, origin)?;
        if kb.version != 1 {
            return Err(GraspError::invalid(
                origin,
                "version",
                format!("must be 1, got {}", kb.version),
            ));
        }
        for (i, r) in kb.rules.iter().enumerate() {
            if kb.rules[..i].iter().any(|o| o.name == r.name) {
                return Err(GraspError::invalid(
                    origin,
                    format!("rules[{i}].name"),
                    format!("duplicate rule name {:?}", r.name),
                ));
            }
        }
        Ok(kb)
    }

    pub fn default_base() -> KnowledgeBase {
        KnowledgeBase::from_ron(DEFAULT_KNOWLEDGE, "postures/knowledge.ron").expect("embedded knowledge base is valid")
    }

    pub fn task(&self, name: &str) -> Option<&TaskGoal> {
        self.tasks.get(name)
    }

    /// Rules in evaluation order: priority, then specificity, then file order.
    pub fn ordered_rules(&self) -> Vec<&Rule> {
        let mut rules: Vec<&Rule> = self.rules.iter().collect();
        rules.sort_by_key(|r| (std::cmp::Reverse(r.priority), std::cmp::Reverse(r.when.specificity())));
        rules
    }

    /// Runs the rules; `palm_width` (metres) sizes VF2 for quarter mappings.
    pub fn infer(&self, obj: &ObjectFacts, task: &TaskAttributes, palm_width: f32) -> Result<Inference, Vec<String>> {
        let mut trace = Vec::new();
        for rule in self.ordered_rules() {
            match rule.when.first_failure(obj, task) {
                Some(why) => trace.push(format!("{}: {why}", rule.name)),
                None => {
                    return Ok(Inference {
                        rule: rule.name.clone(),
                        decision: rule.then,
                        vf2: vf2_fingers(rule.then.vf2, obj.width_m, palm_width),
                        trace,
                    });
                }
            }
        }
        Err(trace)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder() -> ObjectFacts {
        ObjectFacts {
            shape: ShapeKind::Cylinder,
            length_m: 0.30,
            width_m: 0.04,
            mass_kg: 2.9,
        }
    }

    #[test]
    fn steel_cylinder_lift_fires_the_coal_hammer_rule() {
        let kb = KnowledgeBase::default_base();
        let g = kb.task("lift_steel_cylinder").unwrap();
        let inf = kb
            .infer(
                &cylinder(),
                &TaskAttributes {
                    force: g.force,
                    precision: g.precision,
                },
                0.085,
            )
            .unwrap();
        assert_eq!(inf.decision.opposition, Opposition::Palm);
        assert_eq!(inf.decision.grasp, GraspKind::PowerThumbAbducted);
        assert_eq!(inf.vf2.len(), 4);
    }

    #[test]
    fn medium_precision_power_task_adducts_the_thumb() {
        let kb = KnowledgeBase::default_base();
        let task = TaskAttributes {
            force: Level::Medium,
            precision: Level::Medium,
        };
        let inf = kb.infer(&cylinder(), &task, 0.085).unwrap();
        assert_eq!(inf.decision.grasp, GraspKind::PowerThumbAdducted);
        assert!(!inf.trace.is_empty(), "the higher-priority rule's failure is traced");
    }

    #[test]
    fn unmatched_task_reports_every_rule_tried() {
        let kb = KnowledgeBase::default_base();
        let task = TaskAttributes {
            force: Level::Low,
            precision: Level::High,
        };
        let trace = kb.infer(&cylinder(), &task, 0.085).unwrap_err();
        assert_eq!(trace.len(), kb.rules.len());
    }

    #[test]
    fn palm_width_quarters_pick_fingers_nearest_the_thumb() {
        let w = 0.08;
        for (d, n) in [(0.01, 1), (0.03, 2), (0.05, 3), (0.07, 4)] {
            let f = vf2_fingers(VfMapping::PalmWidthQuarters, d, w);
            assert_eq!(f.len(), n);
            assert_eq!(f[0], Digit::Index);
        }
    }

    #[test]
    fn bad_rule_file_names_line_and_column() {
        let text = "(version: 1, tasks: {}, rules: [(name: \"x\", priority: 1, then: (opposition: Fist, grasp: PowerThumbAbducted, vf2: AllFingers), source: \"\")])";
        let err = KnowledgeBase::from_ron(text, "rules.ron").unwrap_err().to_string();
        assert!(err.starts_with("rules.ron:1:"), "{err}");
    }
}
