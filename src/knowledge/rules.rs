//! The knowledge base (thesis section 4.1, appendix A): object and task
//! attributes, a library of named task goals, and production rules that choose
//! the opposition, grasp kind, thumb posture, virtual-finger mapping and library
//! posture. Loaded from RON (`postures/knowledge.ron` is embedded as the
//! default); evaluated without a World. Missing attributes are inferred from
//! what is known (thesis 6.2.3) and every assumption is reported.

use crate::error::{GraspError, parse_ron};
use crate::geometry::shapes::{ShapeKind, ShapeSpec};
use crate::knowledge::postures::PostureLibrary;
use crate::knowledge::terms::*;
use crate::model::skeleton::{Checker, Digit, MAX_DIMENSION_M};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The default knowledge base, embedded from `postures/knowledge.ron`.
pub const DEFAULT_KNOWLEDGE: &str = include_str!("../../postures/knowledge.ron");
pub const DEFAULT_KNOWLEDGE_NAME: &str = "postures/knowledge.ron";
/// The knowledge-base format version this build reads.
pub const KNOWLEDGE_VERSION: u32 = 2;

/// Largest mass the knowledge base may name (a threshold, a range's end, a
/// catalogue object's mass), kilograms.
pub const MAX_MASS_KG: f32 = 10_000.0;
/// Largest density the knowledge base may give a material, kg/m^3 (osmium,
/// the densest, is 22,590).
pub const MAX_DENSITY_KG_M3: f32 = 100_000.0;

/// A catalogue object: the typical object of a task goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogueObject {
    pub shape: ShapeSpec,
    #[serde(default)]
    pub mass_kg: Option<f32>,
    #[serde(default)]
    pub material: Option<String>,
}

/// The grasp a person uses for a goal, as the sources describe it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectedGrasp {
    pub opposition: Opposition,
    pub thumb: ThumbPosture,
    pub vf2: Vec<Digit>,
    pub posture: String,
}

/// A named task goal, e.g. "lift_steel_cylinder".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskGoal {
    pub description: String,
    pub force: Level,
    pub precision: Level,
    /// The object the goal is about, at the sizes the task implies.
    pub object: CatalogueObject,
    pub expected: ExpectedGrasp,
    /// Where the expected grasp comes from (thesis, MacKenzie & Iberall, Feix, Cutkosky).
    pub source: String,
}

/// An interval; either end may be open. Metres or kilograms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Range {
    pub min: Option<f32>,
    pub max: Option<f32>,
}

impl Range {
    fn admits(&self, v: f32) -> bool {
        self.min.is_none_or(|m| v >= m) && self.max.is_none_or(|m| v <= m)
    }
    fn words(&self) -> String {
        match (self.min, self.max) {
            (Some(a), Some(b)) => format!("[{a}, {b}]"),
            (Some(a), None) => format!(">= {a}"),
            (None, Some(b)) => format!("<= {b}"),
            (None, None) => "any".into(),
        }
    }
}

/// Conditions of a rule; each present field must hold.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Conditions {
    pub shapes: Option<Vec<ShapeKind>>,
    pub force: Option<Vec<Level>>,
    pub precision: Option<Vec<Level>>,
    /// Smallest dimension of the object, metres.
    pub thickness_m: Option<Range>,
    /// Middle dimension, metres.
    pub width_m: Option<Range>,
    /// Largest dimension ("dimensions large"), metres.
    pub length_m: Option<Range>,
    pub mass_kg: Option<Range>,
    /// Whether the object lies flat on the table ([`ObjectFacts::lies_flat`]).
    pub lies_flat: Option<bool>,
}

/// What a rule decides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decision {
    pub opposition: Opposition,
    pub grasp: GraspKind,
    pub vf2: VfMapping,
    /// Library postures: one, or four (for a VF2 of 1, 2, 3, 4 fingers).
    pub postures: Vec<String>,
    /// Faces the opposition search should prefer.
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

/// Thresholds for inferring missing attributes (thesis 6.2.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InferenceSettings {
    /// Force Medium from this mass, High from `force_high_from_kg`.
    pub force_medium_from_kg: f32,
    pub force_high_from_kg: f32,
    /// Precision High when the smallest dimension is at most this, or the
    /// largest at most `precision_high_below_length_m`.
    pub precision_high_below_thickness_m: f32,
    pub precision_high_below_length_m: f32,
    /// Precision Low when the object is at least this heavy.
    pub precision_low_from_kg: f32,
    /// Density assumed for a material the table does not list, kg/m^3.
    pub default_density_kg_m3: f32,
    /// Densities by material, kg/m^3.
    pub densities_kg_m3: BTreeMap<String, f32>,
}

/// The knowledge base as written in RON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnowledgeBase {
    pub version: u32,
    pub inference: InferenceSettings,
    pub tasks: BTreeMap<String, TaskGoal>,
    pub rules: Vec<Rule>,
}

/// What is known of the object when the rules run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectFacts {
    pub shape: ShapeKind,
    /// Smallest, middle and largest dimension, metres.
    pub thickness_m: f32,
    pub width_m: f32,
    pub length_m: f32,
    pub volume_m3: f32,
    pub mass_kg: Option<f32>,
    pub material: Option<String>,
    /// It rests on the table with its smallest dimension upright (a key or
    /// a coin lying flat: [`ShapeSpec::lies_flat`]); false for an object in
    /// the air or of unknown pose.
    pub lies_flat: bool,
}

impl ObjectFacts {
    pub fn of(shape: &ShapeSpec, mass_kg: Option<f32>, material: Option<String>) -> ObjectFacts {
        let [thickness_m, width_m, length_m] = shape.sorted_dimensions();
        ObjectFacts {
            shape: shape.kind(),
            thickness_m,
            width_m,
            length_m,
            volume_m3: shape.volume_m3(),
            mass_kg,
            material,
            lies_flat: false,
        }
    }
}

/// The outcome of inference: the decision, the rule that fired, why each rule
/// ranked before it did not, and the assumptions made for missing attributes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inference {
    pub rule: String,
    pub decision: Decision,
    pub vf2: Vec<Digit>,
    /// The library posture chosen.
    pub posture: String,
    /// With VF2 by palm-width quarters in pad opposition: the narrower VF2s, one finger fewer
    /// each, and the posture the rule names for each, for the plan to fall
    /// back on when the outer fingers do not reach the object (thesis 4.1:
    /// as many fingers as the object allows, nearest the thumb).
    pub fewer_fingers: Vec<FewerFingers>,
    pub task: TaskAttributes,
    pub mass_kg: f32,
    pub trace: Vec<String>,
    pub assumptions: Vec<String>,
}

/// A narrower VF2: the fingers nearest the thumb, and the library posture
/// the rule names for that many.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FewerFingers {
    pub vf2: Vec<Digit>,
    pub posture: String,
}

/// No rule fired.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoRule {
    pub trace: Vec<String>,
    /// What inference completed before the rules ran, as in [`Inference`].
    pub task: TaskAttributes,
    pub mass_kg: f32,
    pub assumptions: Vec<String>,
}

impl Conditions {
    fn specificity(&self) -> usize {
        [
            self.shapes.is_some(),
            self.force.is_some(),
            self.precision.is_some(),
            self.thickness_m.is_some(),
            self.width_m.is_some(),
            self.length_m.is_some(),
            self.mass_kg.is_some(),
            self.lies_flat.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count()
    }

    /// None when all conditions hold, else the first that fails, in words.
    fn first_failure(&self, obj: &ObjectFacts, mass: f32, task: &TaskAttributes) -> Option<String> {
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
        if let Some(flat) = self.lies_flat
            && flat != obj.lies_flat
        {
            return Some(if flat { "does not lie flat" } else { "lies flat" }.to_string());
        }
        for (name, range, v, unit) in [
            ("thickness", self.thickness_m, obj.thickness_m, "m"),
            ("width", self.width_m, obj.width_m, "m"),
            ("length", self.length_m, obj.length_m, "m"),
            ("mass", self.mass_kg, mass, "kg"),
        ] {
            if let Some(r) = range
                && !r.admits(v)
            {
                return Some(format!("{name} {v:.4} {unit} not {} {unit}", r.words()));
            }
        }
        None
    }
}

/// Number of VF2 fingers for an object of size `d` against palm width `w`.
pub fn vf2_count(mapping: VfMapping, d: f32, palm_width: f32) -> usize {
    match mapping {
        VfMapping::AllFingers => 4,
        VfMapping::IndexSide | VfMapping::Index => 1,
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
    }
}

/// VF2 fingers, nearest the thumb first (thesis 4.1: favour the fingers near the thumb).
pub fn vf2_fingers(mapping: VfMapping, d: f32, palm_width: f32) -> Vec<Digit> {
    Digit::FINGERS[..vf2_count(mapping, d, palm_width)].to_vec()
}

impl InferenceSettings {
    /// Every threshold and density positive, finite and within its bound;
    /// force High from no less than Medium.
    fn check(&self, c: &Checker) -> Result<(), GraspError> {
        let f = |name: &str| format!("inference.{name}");
        for (field, v, max, unit) in [
            (
                "force_medium_from_kg",
                self.force_medium_from_kg,
                MAX_MASS_KG,
                "kilograms",
            ),
            ("force_high_from_kg", self.force_high_from_kg, MAX_MASS_KG, "kilograms"),
            (
                "precision_high_below_thickness_m",
                self.precision_high_below_thickness_m,
                MAX_DIMENSION_M,
                "metres",
            ),
            (
                "precision_high_below_length_m",
                self.precision_high_below_length_m,
                MAX_DIMENSION_M,
                "metres",
            ),
            (
                "precision_low_from_kg",
                self.precision_low_from_kg,
                MAX_MASS_KG,
                "kilograms",
            ),
            (
                "default_density_kg_m3",
                self.default_density_kg_m3,
                MAX_DENSITY_KG_M3,
                "kg/m^3",
            ),
        ] {
            c.positive(&f(field), v, max, unit)?;
        }
        if self.force_high_from_kg < self.force_medium_from_kg {
            return Err(c.broken(f("force_high_from_kg"), "must be at least force_medium_from_kg"));
        }
        for (m, d) in &self.densities_kg_m3 {
            c.positive(&f(&format!("densities_kg_m3.{m}")), *d, MAX_DENSITY_KG_M3, "kg/m^3")?;
        }
        Ok(())
    }
}

impl Conditions {
    /// Each range's ends finite, from 0 to their bound, and ordered.
    fn check(&self, c: &Checker, field: &str) -> Result<(), GraspError> {
        for (name, range, max, unit) in [
            ("thickness_m", self.thickness_m, MAX_DIMENSION_M, "metres"),
            ("width_m", self.width_m, MAX_DIMENSION_M, "metres"),
            ("length_m", self.length_m, MAX_DIMENSION_M, "metres"),
            ("mass_kg", self.mass_kg, MAX_MASS_KG, "kilograms"),
        ] {
            let Some(r) = range else { continue };
            let f = |end: &str| format!("{field}.{name}.{end}");
            for (end, v) in [("min", r.min), ("max", r.max)] {
                if let Some(v) = v {
                    c.number(&f(end), v, (0.0, max), unit)?;
                }
            }
            if let (Some(lo), Some(hi)) = (r.min, r.max)
                && lo > hi
            {
                return Err(c.broken(f("max"), format!("must be at least min ({lo}), got {hi}")));
            }
        }
        Ok(())
    }
}

impl KnowledgeBase {
    /// Parses and validates a knowledge base; `origin` names the file in errors.
    pub fn from_ron(text: &str, origin: &str) -> Result<KnowledgeBase, GraspError> {
        let kb: KnowledgeBase = parse_ron(text, origin)?;
        let bad = |field: String, rule: String| Err(GraspError::invalid(origin, field, rule));
        if kb.version != KNOWLEDGE_VERSION {
            return bad(
                "version".into(),
                format!("must be {KNOWLEDGE_VERSION}, got {}", kb.version),
            );
        }
        let c = Checker { origin };
        kb.inference.check(&c)?;
        for (i, r) in kb.rules.iter().enumerate() {
            let f = |name: &str| format!("rules[{i}].{name}");
            if kb.rules[..i].iter().any(|o| o.name == r.name) {
                return bad(f("name"), format!("duplicate rule name {:?}", r.name));
            }
            if r.then.grasp.opposition() != r.then.opposition {
                return bad(
                    f("then.grasp"),
                    format!(
                        "{:?} implements {:?} opposition, but the rule selects {:?}",
                        r.then.grasp,
                        r.then.grasp.opposition(),
                        r.then.opposition
                    ),
                );
            }
            let n = r.then.postures.len();
            let quarters = r.then.vf2 == VfMapping::PalmWidthQuarters;
            if !((n == 1 && !quarters) || (n == 4 && quarters)) {
                return bad(
                    f("then.postures"),
                    format!("must name four postures (one per VF2 size) with PalmWidthQuarters, else one; got {n}"),
                );
            }
            let side = r.then.opposition == Opposition::Side;
            if side != (r.then.vf2 == VfMapping::IndexSide) {
                return bad(
                    f("then.vf2"),
                    "IndexSide goes with Side opposition, and only with it".into(),
                );
            }
            r.when.check(&c, &f("when"))?;
        }
        for (name, t) in &kb.tasks {
            let f = |field: &str| format!("tasks.{name}.object.{field}");
            for (dimension, v) in t.object.shape.dimensions() {
                c.positive(&f(&format!("shape.{dimension}")), v, MAX_DIMENSION_M, "metres")?;
            }
            if let Some(m) = t.object.mass_kg {
                c.positive(&f("mass_kg"), m, MAX_MASS_KG, "kilograms")?;
            }
        }
        Ok(kb)
    }

    /// The embedded knowledge base, parsed once per process.
    pub fn default_base() -> KnowledgeBase {
        static PARSED: std::sync::OnceLock<KnowledgeBase> = std::sync::OnceLock::new();
        PARSED
            .get_or_init(|| {
                KnowledgeBase::from_ron(DEFAULT_KNOWLEDGE, DEFAULT_KNOWLEDGE_NAME)
                    .expect("embedded knowledge base is valid")
            })
            .clone()
    }

    /// Checks that every posture a rule or goal names is in `lib`, with the
    /// rule's opposition and, per VF2 size, that many VF2 fingers.
    pub fn check_postures(&self, lib: &PostureLibrary, origin: &str) -> Result<(), GraspError> {
        for (i, r) in self.rules.iter().enumerate() {
            for (k, name) in r.then.postures.iter().enumerate() {
                let field = format!("rules[{i}].then.postures[{k}]");
                let Some(p) = lib.get(name) else {
                    let known: Vec<&str> = lib.postures.keys().map(String::as_str).collect();
                    return Err(GraspError::invalid(
                        origin,
                        field,
                        format!("names no posture in the library: {name:?}; known: {}", known.join(", ")),
                    ));
                };
                if p.opposition != r.then.opposition {
                    return Err(GraspError::invalid(
                        origin,
                        field,
                        format!(
                            "posture {name:?} is for {:?} opposition, the rule selects {:?}",
                            p.opposition, r.then.opposition
                        ),
                    ));
                }
                let wanted = match (r.then.vf2, r.then.postures.len()) {
                    (_, 4) => Some(k + 1),
                    (VfMapping::AllFingers, _) => Some(4),
                    (VfMapping::IndexSide | VfMapping::Index, _) => Some(1),
                    (VfMapping::PalmWidthQuarters, _) => None,
                };
                if wanted.is_some_and(|n| p.vf2.len() != n) {
                    return Err(GraspError::invalid(
                        origin,
                        field,
                        format!(
                            "entry {k} is for a VF2 of {} finger(s), but posture {name:?} has {}",
                            wanted.unwrap_or(0),
                            p.vf2.len()
                        ),
                    ));
                }
            }
        }
        for (name, t) in &self.tasks {
            if lib.get(&t.expected.posture).is_none() {
                return Err(GraspError::invalid(
                    origin,
                    format!("tasks.{name}.expected.posture"),
                    format!("names no posture in the library: {:?}", t.expected.posture),
                ));
            }
        }
        Ok(())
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

    /// Fills in missing mass, force and precision from what is known (thesis
    /// 6.2.3: mass and size imply force), saying what was assumed.
    pub fn complete(&self, obj: &ObjectFacts, task: &TaskQuery) -> (f32, TaskAttributes, Vec<String>) {
        let inf = &self.inference;
        let mut assumptions = Vec::new();
        let mass = match obj.mass_kg {
            Some(m) => m,
            None => {
                let (density, whence) = match obj
                    .material
                    .as_ref()
                    .and_then(|m| inf.densities_kg_m3.get(m).map(|d| (m, d)))
                {
                    Some((m, d)) => (*d, format!("{m} {d} kg/m^3")),
                    None => (
                        inf.default_density_kg_m3,
                        format!(
                            "{} kg/m^3 (material {})",
                            inf.default_density_kg_m3,
                            obj.material
                                .as_deref()
                                .map_or("not given".into(), |m| format!("{m:?} not in the table"))
                        ),
                    ),
                };
                let m = density * obj.volume_m3;
                assumptions.push(format!(
                    "mass {m:.3} kg assumed from the volume {:.6} m^3 and density {whence}",
                    obj.volume_m3
                ));
                m
            }
        };
        let force = match task.force {
            Some(f) => f,
            None => {
                let f = if mass >= inf.force_high_from_kg {
                    Level::High
                } else if mass >= inf.force_medium_from_kg {
                    Level::Medium
                } else {
                    Level::Low
                };
                assumptions.push(format!(
                    "force {f:?} inferred from mass {mass:.3} kg (Medium from {} kg, High from {} kg)",
                    inf.force_medium_from_kg, inf.force_high_from_kg
                ));
                f
            }
        };
        let precision = match task.precision {
            Some(p) => p,
            None => {
                let small = obj.thickness_m <= inf.precision_high_below_thickness_m
                    || obj.length_m <= inf.precision_high_below_length_m;
                let p = if small {
                    Level::High
                } else if mass >= inf.precision_low_from_kg {
                    Level::Low
                } else {
                    Level::Medium
                };
                let why = if small {
                    format!(
                        "a small object (thickness {:.4} m <= {} m or length {:.4} m <= {} m)",
                        obj.thickness_m,
                        inf.precision_high_below_thickness_m,
                        obj.length_m,
                        inf.precision_high_below_length_m
                    )
                } else if p == Level::Low {
                    format!("a heavy object ({mass:.3} kg >= {} kg)", inf.precision_low_from_kg)
                } else {
                    "neither small nor heavy".to_string()
                };
                assumptions.push(format!("precision {p:?} inferred: {why}"));
                p
            }
        };
        (mass, TaskAttributes { force, precision }, assumptions)
    }

    /// Runs the rules; `palm_width` (metres) sizes VF2 for quarter mappings.
    pub fn infer(&self, obj: &ObjectFacts, task: &TaskQuery, palm_width: f32) -> Result<Inference, NoRule> {
        let (mass, attributes, assumptions) = self.complete(obj, task);
        let mut trace = Vec::new();
        for rule in self.ordered_rules() {
            match rule.when.first_failure(obj, mass, &attributes) {
                Some(why) => trace.push(format!("{}: {why}", rule.name)),
                None => {
                    let vf2 = vf2_fingers(rule.then.vf2, obj.thickness_m, palm_width);
                    let by_count = rule.then.postures.len() == 4;
                    let posture_for = |n: usize| rule.then.postures[if by_count { n - 1 } else { 0 }].clone();
                    let fewer_fingers = if by_count && rule.then.opposition == Opposition::Pad {
                        (1..vf2.len())
                            .rev()
                            .map(|n| FewerFingers {
                                vf2: vf2[..n].to_vec(),
                                posture: posture_for(n),
                            })
                            .collect()
                    } else {
                        Vec::new()
                    };
                    return Ok(Inference {
                        rule: rule.name.clone(),
                        decision: rule.then.clone(),
                        posture: posture_for(vf2.len()),
                        vf2,
                        fewer_fingers,
                        task: attributes,
                        mass_kg: mass,
                        trace,
                        assumptions,
                    });
                }
            }
        }
        Err(NoRule {
            trace,
            task: attributes,
            mass_kg: mass,
            assumptions,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder() -> ObjectFacts {
        ObjectFacts::of(
            &ShapeSpec::Cylinder {
                radius_m: 0.02,
                height_m: 0.30,
            },
            Some(2.9),
            Some("steel".into()),
        )
    }

    /// A glass cylinder of radius 25 mm, 0.2 kg, `height_m` tall.
    fn glass(height_m: f32) -> ObjectFacts {
        ObjectFacts::of(
            &ShapeSpec::Cylinder {
                radius_m: 0.025,
                height_m,
            },
            Some(0.2),
            Some("glass".into()),
        )
    }

    fn query(force: Level, precision: Level) -> TaskQuery {
        TaskQuery {
            force: Some(force),
            precision: Some(precision),
        }
    }

    #[test]
    fn medium_precision_power_task_adducts_the_thumb() {
        let kb = KnowledgeBase::default_base();
        let inf = kb
            .infer(&cylinder(), &query(Level::Medium, Level::Medium), 0.085)
            .unwrap();
        assert_eq!(inf.decision.grasp, GraspKind::PowerThumbAdducted);
        assert!(!inf.trace.is_empty(), "the higher-priority rules' failures are traced");
        assert!(inf.assumptions.is_empty());
    }

    /// VF2 by palm-width quarters: a 50 mm glass against an 85 mm palm takes
    /// three fingers and the posture named for them, and the plan may fall
    /// back on two (prismatic_3), then the index alone (prismatic_2); a rule
    /// with one posture offers none.
    #[test]
    fn palm_width_quarters_offer_the_narrower_vf2s_nearest_the_thumb() {
        let kb = KnowledgeBase::default_base();
        let inf = kb.infer(&glass(0.10), &query(Level::Low, Level::High), 0.085).unwrap();
        assert_eq!(inf.rule, "cylinder_precision_large_pad");
        assert_eq!(inf.vf2, [Digit::Index, Digit::Middle, Digit::Ring]);
        assert_eq!(inf.posture, "prismatic_4");
        let fewer: Vec<(Vec<Digit>, &str)> = inf
            .fewer_fingers
            .iter()
            .map(|f| (f.vf2.clone(), f.posture.as_str()))
            .collect();
        assert_eq!(
            fewer,
            [
                (vec![Digit::Index, Digit::Middle], "prismatic_3"),
                (vec![Digit::Index], "prismatic_2"),
            ]
        );
        let power = kb
            .infer(&cylinder(), &query(Level::Medium, Level::Medium), 0.085)
            .unwrap();
        assert!(power.fewer_fingers.is_empty());
    }

    /// A key (50 x 25 x 3 mm) lying flat on the table is taken by its edges
    /// in a tip pinch; standing in a lock it is held in a lateral pinch, the
    /// lying rule's trace saying why it did not fire.
    #[test]
    fn a_thin_flat_object_lying_flat_is_taken_at_its_edges() {
        let kb = KnowledgeBase::default_base();
        let key = ObjectFacts::of(
            &ShapeSpec::Cuboid {
                size_m: (0.05, 0.025, 0.003),
            },
            Some(0.008),
            Some("brass".into()),
        );
        let turn = query(Level::Medium, Level::Medium);
        let lying = ObjectFacts {
            lies_flat: true,
            ..key.clone()
        };
        let inf = kb.infer(&lying, &turn, 0.085).unwrap();
        assert_eq!(inf.rule, "thin_flat_object_lying_tip_pinch");
        assert_eq!(
            (inf.decision.opposition, inf.posture.as_str()),
            (Opposition::Pad, "tip_pinch")
        );
        assert_eq!(inf.vf2, [Digit::Index]);
        let inf = kb.infer(&key, &turn, 0.085).unwrap();
        assert_eq!(inf.rule, "thin_flat_object_lateral_pinch");
        assert!(
            inf.trace
                .iter()
                .any(|t| t == "thin_flat_object_lying_tip_pinch: does not lie flat"),
            "{:?}",
            inf.trace
        );
    }

    /// A drinking glass (precision Low) shorter than appendix A's "dimensions
    /// large" (8 cm), which no rule took before, is taken with the finger
    /// pads round it, VF2 by palm-width quarters; a tall one still in the palm.
    #[test]
    fn a_short_glass_at_low_precision_is_taken_with_the_pads() {
        let kb = KnowledgeBase::default_base();
        let drink = query(Level::Medium, Level::Low);
        let short = kb.infer(&glass(0.06), &drink, 0.085).unwrap();
        assert_eq!(short.rule, "short_cylinder_low_precision_pad");
        assert_eq!(
            (short.decision.opposition, short.posture.as_str()),
            (Opposition::Pad, "prismatic_4")
        );
        assert_eq!(short.vf2, [Digit::Index, Digit::Middle, Digit::Ring]);
        let tall = kb.infer(&glass(0.12), &drink, 0.085).unwrap();
        assert_eq!(tall.rule, "cylinder_precision_small_dimensions_large_palm");
        assert_eq!(tall.decision.opposition, Opposition::Palm);
    }

    #[test]
    fn rules_run_by_priority_then_specificity() {
        let kb = KnowledgeBase::default_base();
        let order = kb.ordered_rules();
        for w in order.windows(2) {
            assert!(
                w[0].priority > w[1].priority
                    || (w[0].priority == w[1].priority && w[0].when.specificity() >= w[1].when.specificity()),
                "{} before {}",
                w[0].name,
                w[1].name
            );
        }
    }

    #[test]
    fn at_equal_priority_the_more_specific_rule_fires_whatever_the_file_order() {
        let start = DEFAULT_KNOWLEDGE.find("    rules: [").unwrap();
        let rules = r#"    rules: [
        (
            name: "any_cylinder_power",
            priority: 10,
            when: (shapes: [Cylinder]),
            then: (opposition: Palm, grasp: PowerThumbAbducted, vf2: AllFingers, postures: ["power_thumb_abducted"]),
            source: "test",
        ),
        (
            name: "heavy_steel_cylinder_adducted",
            priority: 10,
            when: (shapes: [Cylinder], force: [High], mass_kg: (min: 1.0)),
            then: (opposition: Palm, grasp: PowerThumbAdducted, vf2: AllFingers, postures: ["power_thumb_adducted"]),
            source: "test",
        ),
    ],
)
"#;
        let text = format!("{}{rules}", &DEFAULT_KNOWLEDGE[..start]);
        let kb = KnowledgeBase::from_ron(&text, "k.ron").unwrap();
        let inf = kb.infer(&cylinder(), &query(Level::High, Level::Low), 0.085).unwrap();
        assert_eq!(inf.rule, "heavy_steel_cylinder_adducted", "3 conditions beat 1");
        // Fewer conditions met: the general rule, listed first, fires.
        let light = query(Level::Low, Level::Low);
        let inf = kb.infer(&cylinder(), &light, 0.085).unwrap();
        assert_eq!(inf.rule, "any_cylinder_power");
        // At a higher priority the general rule wins even though less specific.
        let kb = KnowledgeBase::from_ron(&text.replacen("priority: 10", "priority: 11", 1), "k.ron").unwrap();
        let inf = kb.infer(&cylinder(), &query(Level::High, Level::Low), 0.085).unwrap();
        assert_eq!(inf.rule, "any_cylinder_power");
    }

    #[test]
    fn a_task_no_rule_covers_reports_every_rule_tried() {
        let kb = KnowledgeBase::default_base();
        let huge = ObjectFacts::of(
            &ShapeSpec::Cuboid {
                size_m: (0.5, 0.5, 0.5),
            },
            Some(1.0),
            None,
        );
        let err = kb.infer(&huge, &query(Level::Low, Level::High), 0.085).unwrap_err();
        assert_eq!(err.trace.len(), kb.rules.len());
    }

    #[test]
    fn missing_attributes_are_inferred_and_reported() {
        let kb = KnowledgeBase::default_base();
        // A steel bar with no mass given: 7850 kg/m^3 x volume; heavy -> force High, precision Low.
        let mut bar = cylinder();
        bar.mass_kg = None;
        let inf = kb.infer(&bar, &TaskQuery::default(), 0.085).unwrap();
        let expected_mass = 7850.0 * std::f32::consts::PI * 0.02 * 0.02 * 0.30;
        assert!((inf.mass_kg - expected_mass).abs() < 1e-3, "{}", inf.mass_kg);
        assert_eq!(inf.task.force, Level::High);
        assert_eq!(inf.task.precision, Level::Low);
        assert_eq!(inf.decision.opposition, Opposition::Palm);
        assert_eq!(inf.assumptions.len(), 3, "{:?}", inf.assumptions);
        assert!(inf.assumptions[0].contains("steel 7850"), "{:?}", inf.assumptions);
        // A 20 mm cube of unknown material: water density, light, small -> precision High.
        let cube = ObjectFacts::of(
            &ShapeSpec::Cuboid {
                size_m: (0.02, 0.02, 0.02),
            },
            None,
            None,
        );
        let inf = kb.infer(&cube, &TaskQuery::default(), 0.085).unwrap();
        assert!((inf.mass_kg - 0.008).abs() < 1e-5);
        assert_eq!(
            inf.task,
            TaskAttributes {
                force: Level::Low,
                precision: Level::High
            }
        );
        assert_eq!(inf.decision.opposition, Opposition::Pad);
        assert!(inf.assumptions[0].contains("not given"), "{:?}", inf.assumptions);
        // What is given is kept.
        let inf = kb
            .infer(
                &cube,
                &TaskQuery {
                    force: Some(Level::High),
                    precision: None,
                },
                0.085,
            )
            .unwrap();
        assert_eq!(inf.task.force, Level::High);
        assert_eq!(inf.assumptions.len(), 2);
    }

    #[test]
    fn a_bad_rule_file_names_line_and_column() {
        let kb = DEFAULT_KNOWLEDGE.replacen("opposition: Palm,", "opposition: Fist,", 1);
        let err = KnowledgeBase::from_ron(&kb, "rules.ron").unwrap_err().to_string();
        let line = kb.lines().position(|l| l.contains("Fist")).unwrap() + 1;
        assert!(err.starts_with(&format!("rules.ron:{line}:")), "{err}");
        assert!(err.contains("Fist"), "{err}");
        let kb = DEFAULT_KNOWLEDGE.replacen("force: [High]", "force: [Huge]", 1);
        let err = KnowledgeBase::from_ron(&kb, "rules.ron").unwrap_err().to_string();
        assert!(err.starts_with("rules.ron:") && err.contains("Huge"), "{err}");
    }

    /// The embedded base with the first `from` replaced by `to`: the error it gives.
    fn refused(from: &str, to: &str) -> String {
        let text = DEFAULT_KNOWLEDGE.replacen(from, to, 1);
        assert_ne!(text, DEFAULT_KNOWLEDGE, "{from} is in the file");
        KnowledgeBase::from_ron(&text, "k.ron").unwrap_err().to_string()
    }

    #[test]
    fn task_objects_are_finite_positive_and_bounded() {
        let cylinder = "object: (shape: Cylinder(radius_m: 0.02, height_m: 0.30), mass_kg: 2.96,";
        for (v, got) in [
            ("inf", "got inf"),
            ("NaN", "got NaN"),
            ("0", "got 0"),
            ("1e30", "got 1000000000000000000000000000000"),
            ("1001", "got 1001"),
        ] {
            let err = refused(
                cylinder,
                &format!("object: (shape: Cylinder(radius_m: {v}, height_m: 0.30), mass_kg: 2.96,"),
            );
            assert!(
                err.starts_with("k.ron: tasks.lift_steel_cylinder.object.shape.radius_m: ")
                    && err.contains("positive finite number of metres up to 1000")
                    && err.contains(got),
                "{v}: {err}"
            );
        }
        for v in ["inf", "NaN", "-1", "20000"] {
            let err = refused("mass_kg: 2.96,", &format!("mass_kg: {v},"));
            assert!(
                err.starts_with("k.ron: tasks.lift_steel_cylinder.object.mass_kg: ")
                    && err.contains("kilograms up to 10000"),
                "{v}: {err}"
            );
        }
        let err = refused(
            "Cuboid(size_m: (0.025, 0.025, 0.025))",
            "Cuboid(size_m: (0.025, inf, 0.025))",
        );
        assert!(
            err.contains("tasks.pick_up_small_cube.object.shape.size_m.y: "),
            "{err}"
        );
    }

    #[test]
    fn inference_settings_are_finite_positive_and_bounded() {
        for (from, to, field) in [
            (
                "force_high_from_kg: 2.0",
                "force_high_from_kg: inf",
                "inference.force_high_from_kg",
            ),
            (
                "precision_high_below_length_m: 0.04",
                "precision_high_below_length_m: 2000",
                "inference.precision_high_below_length_m",
            ),
            (
                "default_density_kg_m3: 1000",
                "default_density_kg_m3: 1e6",
                "inference.default_density_kg_m3",
            ),
            ("\"steel\": 7850", "\"steel\": inf", "inference.densities_kg_m3.steel"),
            ("\"wood\": 700", "\"wood\": NaN", "inference.densities_kg_m3.wood"),
        ] {
            let err = refused(from, to);
            assert!(
                err.starts_with(&format!("k.ron: {field}: ")) && err.contains("up to"),
                "{to}: {err}"
            );
        }
    }

    #[test]
    fn rule_ranges_are_finite_ordered_and_bounded() {
        let first = "thickness_m: (max: 0.006), width_m: (min: 0.015)";
        for (to, field, words) in [
            (
                "thickness_m: (max: inf), width_m: (min: 0.015)",
                "rules[0].when.thickness_m.max",
                "in [0, 1000]",
            ),
            (
                "thickness_m: (max: NaN), width_m: (min: 0.015)",
                "rules[0].when.thickness_m.max",
                "got NaN",
            ),
            (
                "thickness_m: (max: 0.006), width_m: (min: -0.1)",
                "rules[0].when.width_m.min",
                "in [0, 1000]",
            ),
            (
                "thickness_m: (min: 0.01, max: 0.006), width_m: (min: 0.015)",
                "rules[0].when.thickness_m.max",
                "at least min (0.01)",
            ),
            (
                "thickness_m: (max: 0.006), mass_kg: (max: 1e9)",
                "rules[0].when.mass_kg.max",
                "kilograms in [0, 10000]",
            ),
        ] {
            let err = refused(first, to);
            assert!(
                err.starts_with(&format!("k.ron: {field}: ")) && err.contains(words),
                "{to}: {err}"
            );
        }
    }

    #[test]
    fn inconsistent_rules_are_rejected_with_the_field() {
        let kb = DEFAULT_KNOWLEDGE.replacen("grasp: LateralPinch", "grasp: Precision", 1);
        let err = KnowledgeBase::from_ron(&kb, "k.ron").unwrap_err().to_string();
        assert!(err.contains("then.grasp") && err.contains("Pad"), "{err}");
    }
}
