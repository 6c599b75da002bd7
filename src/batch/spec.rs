//! A batch spec: the populations of hands, objects and tasks that each hand
//! is drawn from by (seed, id) alone, and the shards that split the ids.

use crate::error::{GraspError, parse_ron};
use crate::geometry::shapes::ShapeDraw;
use crate::io::scene::{HandSpec, ObjectSpec, Scene, SceneSpec, TaskSpec, tick_count};
use crate::knowledge::KnowledgeBase;
use crate::knowledge::postures::PostureLibrary;
use crate::model::hand::hand_depth_in;
use crate::model::skeleton::Side;
use crate::model::trunk::max_lean_rule;
use crate::plan::START_DEPTH_TOLERANCE_M;
use serde::{Deserialize, Serialize};

/// Batch spec format version this build reads.
pub const BATCH_VERSION: u32 = 1;

/// Most hands one batch spec may hold (`count`): at the study's timing about
/// 5 core-hours of work at the measured speed, and 23 GB of `hands.jsonl`
/// (2.3 KB a line).
pub const MAX_BATCH_HANDS: u32 = 10_000_000;
/// Most ticks one batch hand steps, tick 0 included (`timing.duration_s` x
/// `timing.tick_rate_hz` + 1): a scene's limit, 4.6 hours at 60 Hz.
pub use crate::io::scene::MAX_TICKS;
/// Most keyframes one batch hand records (`timing.duration_s` x
/// `timing.keyframe_rate_hz` + 1): a sub-world of 100 hands then holds at
/// most 2,000,000 keyframes, about 300 MB.
pub const MAX_HAND_KEYFRAMES: u64 = 20_000;

/// Most draws of an object's placement for one hand while the drawn one
/// lies under the hand at rest.
const MAX_PLACEMENT_DRAWS: usize = 16;

/// Whether the hand at rest at its start (a scene's fields, unchecked)
/// lies in the object.
fn rests_in(hand: &HandSpec, object: &ObjectSpec) -> bool {
    let (model, wrist) = hand.model_at_start();
    let (shape, pose) = (object.shape.contact_shape(), object.pose());
    hand_depth_in(&model, &wrist, &model.neutral_state(), &shape, &pose) > START_DEPTH_TOLERANCE_M
}

/// A number drawn per hand: fixed, uniform in a range, or one of a list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Sampled {
    Fixed(f32),
    Range { min: f32, max: f32 },
    OneOf(Vec<f32>),
}

impl Sampled {
    fn draw(&self, rng: &mut SplitMix64) -> f32 {
        match self {
            Sampled::Fixed(v) => *v,
            Sampled::Range { min, max } => min + (max - min) * rng.unit(),
            Sampled::OneOf(v) => v[rng.below(v.len())],
        }
    }

    fn check(&self, field: &str, origin: &str) -> Result<(), GraspError> {
        let bad = |rule: String| Err(GraspError::invalid(origin, field, rule));
        match self {
            Sampled::Fixed(v) if !v.is_finite() => bad(format!("must be finite, got {v}")),
            Sampled::Range { min, max } if !(min.is_finite() && max.is_finite() && min <= max) => {
                bad(format!("needs finite min <= max, got ({min}, {max})"))
            }
            Sampled::OneOf(v) if v.is_empty() || !v.iter().all(|x| x.is_finite()) => {
                bad("must list one or more finite numbers".into())
            }
            _ => Ok(()),
        }
    }
}

/// Scene timing shared by every hand of a batch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchTiming {
    pub duration_s: f32,
    pub reach_fraction: f32,
    pub tick_rate_hz: f32,
    pub keyframe_rate_hz: f32,
    pub apex_height_m: f32,
}

impl Default for BatchTiming {
    fn default() -> Self {
        BatchTiming {
            duration_s: 2.0,
            reach_fraction: 0.6,
            tick_rate_hz: 60.0,
            keyframe_rate_hz: 30.0,
            apex_height_m: 0.25,
        }
    }
}

/// The hands to draw from. A left hand is the right one mirrored (z -> -z):
/// its shoulder, start and object are mirrored too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandPopulation {
    pub sides: Vec<Side>,
    pub hand_length_m: Sampled,
    pub hand_breadth_m: Sampled,
    pub upper_arm_m: Sampled,
    pub forearm_m: Sampled,
    /// For a right hand, world metres.
    pub shoulder_m: (f32, f32, f32),
    /// Wrist start on the table (x, z) for a right hand, metres.
    pub start_m: (f32, f32),
    /// The most each person's trunk leans toward the object, degrees (as a
    /// scene hand's `max_lean_deg`).
    #[serde(default = "crate::io::scene::default_max_lean_deg")]
    pub max_lean_deg: f32,
}

/// How a drawn object rests on the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Resting {
    /// On its base: a cylinder's axis, a box's y, vertical.
    Standing,
    /// On its side: turned a quarter about x, a cylinder's axis (a box's y)
    /// horizontal, then yawed.
    Lying,
}

fn standing() -> Vec<Resting> {
    vec![Resting::Standing]
}

/// Objects to draw from: one of them per hand, resting on the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectPopulation {
    /// Its shape, each dimension drawn.
    pub shape: ShapeDraw<Sampled>,
    /// Centre on the table (x, z) for a right hand, metres.
    pub x_m: Sampled,
    pub z_m: Sampled,
    #[serde(default = "zero")]
    pub yaw_deg: Sampled,
    /// The ways it may rest, one drawn per hand (default: standing).
    #[serde(default = "standing")]
    pub poses: Vec<Resting>,
    #[serde(default)]
    pub material: Option<String>,
    /// The tasks this object is used for; one is drawn per hand.
    pub tasks: Vec<String>,
}

/// A scene's timing fields, which a batch's `timing` holds.
pub(super) const TIMING_FIELDS: [&str; 5] = [
    "duration_s",
    "reach_fraction",
    "tick_rate_hz",
    "keyframe_rate_hz",
    "apex_height_m",
];

fn zero() -> Sampled {
    Sampled::Fixed(0.0)
}

/// A batch: `count` hands with ids 0..count, each drawn from (seed, id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    /// Where the spec was read from, for messages (not part of the spec:
    /// neither read from the file nor in its digest).
    #[serde(skip)]
    pub origin: String,
    pub version: u32,
    pub name: String,
    pub seed: u64,
    pub count: u32,
    #[serde(default)]
    pub timing: BatchTiming,
    pub hands: HandPopulation,
    pub objects: Vec<ObjectPopulation>,
}

/// SplitMix64 (Steele, Lea & Flood 2014): the per-hand random stream.
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The stream of hand `id` of a batch seeded `seed`.
    pub fn for_hand(seed: u64, id: u32) -> SplitMix64 {
        let mut s = SplitMix64::new(seed ^ (u64::from(id) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        s.next_u64();
        s
    }
    /// The stream whose state starts at `seed`.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Which hands a run takes: ids with id mod `count` == `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses "i/n".
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text.split_once('/').ok_or_else(|| format!("{text:?} is not i/n"))?;
        let (index, count): (u32, u32) = (
            i.trim().parse().map_err(|_| format!("{i:?} is not a shard index"))?,
            n.trim().parse().map_err(|_| format!("{n:?} is not a shard count"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: needs 0 <= i < n"));
        }
        Ok(Shard { index, count })
    }

    pub fn ids(self, total: u32) -> impl Iterator<Item = u32> {
        (self.index..total).step_by(self.count as usize)
    }

    /// How many of the ids 0..total this shard takes.
    pub fn len(self, total: u32) -> u64 {
        if self.index >= total {
            0
        } else {
            u64::from(total - self.index - 1) / u64::from(self.count) + 1
        }
    }

    /// The shard's `k`th id (`k` < `len`).
    pub fn id(self, k: u64) -> u32 {
        (u64::from(self.index) + k * u64::from(self.count)) as u32
    }

    /// Whether this shard takes hand `id`.
    pub fn takes(self, id: u32) -> bool {
        id % self.count == self.index
    }
}

impl BatchSpec {
    /// Parses and checks a batch spec; a syntax error gives file:line:column,
    /// a broken rule or limit the field's path. Values drawn per hand are
    /// checked by [`crate::batch::validate`], before a run's first tick.
    pub fn from_ron(text: &str, origin: &str) -> Result<BatchSpec, GraspError> {
        let mut spec: BatchSpec = parse_ron(text, origin)?;
        spec.origin = origin.to_string();
        let bad = |field: &str, rule: &str| Err(GraspError::invalid(origin, field, rule));
        if spec.version != BATCH_VERSION {
            return bad("version", &format!("must be {BATCH_VERSION}, got {}", spec.version));
        }
        if spec.count == 0 || spec.count > MAX_BATCH_HANDS {
            return bad(
                "count",
                &format!("must be 1 to {MAX_BATCH_HANDS} hands per spec, got {}", spec.count),
            );
        }
        if spec.hands.sides.is_empty() {
            return bad("hands.sides", "must list Right, Left or both");
        }
        let h = &spec.hands;
        for (f, s) in [
            ("hands.hand_length_m", &h.hand_length_m),
            ("hands.hand_breadth_m", &h.hand_breadth_m),
            ("hands.upper_arm_m", &h.upper_arm_m),
            ("hands.forearm_m", &h.forearm_m),
        ] {
            s.check(f, origin)?;
        }
        if let Some(rule) = max_lean_rule(h.max_lean_deg) {
            return bad("hands.max_lean_deg", &rule);
        }
        spec.check_objects()?;
        spec.check_timing()?;
        Ok(spec)
    }

    /// The object populations: their drawn numbers and their tasks.
    fn check_objects(&self) -> Result<(), GraspError> {
        let origin = self.origin.as_str();
        if self.objects.is_empty() {
            return Err(GraspError::invalid(
                origin,
                "objects",
                "must list one or more object populations",
            ));
        }
        let kb = KnowledgeBase::default_base();
        for (k, o) in self.objects.iter().enumerate() {
            let f = |name: &str| format!("objects[{k}].{name}");
            for (name, dimension) in o.shape.fields() {
                dimension.check(&f(&format!("shape.{name}")), origin)?;
            }
            o.x_m.check(&f("x_m"), origin)?;
            o.z_m.check(&f("z_m"), origin)?;
            o.yaw_deg.check(&f("yaw_deg"), origin)?;
            if o.poses.is_empty() {
                return Err(GraspError::invalid(
                    origin,
                    f("poses"),
                    "must list one or more of Standing, Lying",
                ));
            }
            if o.tasks.is_empty() {
                return Err(GraspError::invalid(
                    origin,
                    f("tasks"),
                    "must name one or more task goals",
                ));
            }
            for (t, goal) in o.tasks.iter().enumerate() {
                if kb.task(goal).is_none() {
                    let known: Vec<&str> = kb.tasks.keys().map(String::as_str).collect();
                    return Err(GraspError::invalid(
                        origin,
                        format!("objects[{k}].tasks[{t}]"),
                        format!("unknown task goal {goal:?}; known goals: {}", known.join(", ")),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The timing, by the rules of a scene's (`timing.keyframe_rate_hz`
    /// must divide the tick rate, ...), and within [`MAX_TICKS`] and
    /// [`MAX_HAND_KEYFRAMES`] per hand.
    fn check_timing(&self) -> Result<(), GraspError> {
        // A scene checks its timing before its hands and objects: an error
        // about them means the timing passed (they are checked per hand later).
        let (hand, object) = self.draw(0);
        if let Err(GraspError::Invalid { field, rule, .. }) =
            self.validate_scene(&self.scene_spec(vec![hand], vec![object]))
            && TIMING_FIELDS.contains(&field.as_str())
        {
            return Err(GraspError::invalid(&self.origin, format!("timing.{field}"), rule));
        }
        // The scene's rules bound the ticks ([`MAX_TICKS`]); the keyframes
        // per hand are the batch's own bound.
        let t = &self.timing;
        let ticks = tick_count(t.duration_s, t.tick_rate_hz);
        let per_keyframe = (t.tick_rate_hz / t.keyframe_rate_hz).round().max(1.0) as u64;
        let keyframes = (ticks - 1) / per_keyframe + 1;
        if keyframes > MAX_HAND_KEYFRAMES {
            return Err(GraspError::invalid(
                &self.origin,
                "timing.keyframe_rate_hz",
                format!(
                    "duration_s x keyframe_rate_hz must be at most {MAX_HAND_KEYFRAMES} keyframes per hand, got {} s x {} Hz ({keyframes} keyframes)",
                    t.duration_s, t.keyframe_rate_hz
                ),
            ));
        }
        Ok(())
    }

    /// Ticks each hand steps, tick 0 included.
    pub fn ticks_per_hand(&self) -> u64 {
        tick_count(self.timing.duration_s, self.timing.tick_rate_hz)
    }

    /// The hand and object of hand `id`, drawn from (seed, id) alone.
    pub fn draw(&self, id: u32) -> (HandSpec, ObjectSpec) {
        let (hand, object, _) = self.draw_with_population(id);
        (hand, object)
    }

    /// As [`BatchSpec::draw`], with the index of the object population drawn from.
    pub(super) fn draw_with_population(&self, id: u32) -> (HandSpec, ObjectSpec, usize) {
        let mut rng = SplitMix64::for_hand(self.seed, id);
        let h = &self.hands;
        let side = h.sides[rng.below(h.sides.len())];
        let mirror = if side == Side::Left { -1.0 } else { 1.0 };
        let length = h.hand_length_m.draw(&mut rng);
        // A breadth below the length, as hands have.
        let breadth = h.hand_breadth_m.draw(&mut rng).min(0.95 * length);
        let (upper, fore) = (h.upper_arm_m.draw(&mut rng), h.forearm_m.draw(&mut rng));
        let population = rng.below(self.objects.len());
        let o = &self.objects[population];
        let shape = o.shape.draw(|d| d.draw(&mut rng));
        let place = |rng: &mut SplitMix64| {
            let (x, z, yaw) = (o.x_m.draw(rng), o.z_m.draw(rng), o.yaw_deg.draw(rng));
            // A single pose draws nothing (the stream of a spec without poses
            // is what it was before they existed).
            let resting = if o.poses.len() > 1 {
                o.poses[rng.below(o.poses.len())]
            } else {
                o.poses.first().copied().unwrap_or(Resting::Standing)
            };
            let (half_height, tilt) = match resting {
                Resting::Standing => (shape.standing_half_height_m(), 0.0),
                Resting::Lying => (shape.lying_half_height_m(), 90.0),
            };
            ((x, half_height, mirror * z), (tilt, mirror * yaw, 0.0))
        };
        let (position_m, rotation_deg) = place(&mut rng);
        let task = o.tasks[rng.below(o.tasks.len())].clone();
        let mut object = ObjectSpec {
            name: format!("object_{id}"),
            shape,
            position_m,
            rotation_deg,
            mass_kg: None,
            material: o.material.clone(),
        };
        let (sx, sy, sz) = h.shoulder_m;
        let hand = HandSpec {
            name: format!("hand_{id}"),
            side,
            hand_length_m: length,
            hand_breadth_m: breadth,
            upper_arm_m: upper,
            forearm_m: fore,
            shoulder_m: (sx, sy, mirror * sz),
            facing_deg: 0.0,
            max_lean_deg: h.max_lean_deg,
            start_m: (h.start_m.0, mirror * h.start_m.1),
            start_yaw_deg: 0.0,
            path_m: Vec::new(),
            object: object.name.clone(),
            task: TaskSpec::Goal(task),
        };
        // No one lays a hand on an object: a placement under the resting
        // hand is drawn again (a few times; the last stands).
        for _ in 0..MAX_PLACEMENT_DRAWS {
            if !rests_in(&hand, &object) {
                break;
            }
            (object.position_m, object.rotation_deg) = place(&mut rng);
        }
        (hand, object, population)
    }

    /// Hand `id` alone as a scene file (RON, the units of a human-written
    /// scene): `grasp run` on it steps the hand exactly as the batch does,
    /// so one hand of a study can be looked at, rendered and exported. An
    /// id outside the batch, or a drawn value that breaks a rule, is an error.
    pub fn scene_of(&self, id: u32) -> Result<String, GraspError> {
        if id >= self.count {
            return Err(GraspError::invalid(
                &self.origin,
                "count",
                format!("hand {id} is not in the batch: ids run 0..{}", self.count),
            ));
        }
        let (hands, objects, _) = self.draw_scene(&[id])?;
        let mut spec = self.scene_spec(hands, objects);
        spec.name = format!("{}_hand_{id}", self.name);
        Ok(format!(
            "// Hand {id} of batch {:?} (seed {}), drawn by grasp {}.\n{}\n",
            self.name,
            self.seed,
            env!("CARGO_PKG_VERSION"),
            ron::ser::to_string_pretty(&spec, ron::ser::PrettyConfig::new()).expect("a scene serialises")
        ))
    }

    /// One scene with the given hands, each with its own object; a broken
    /// rule names the spec's field and the hand that drew the value.
    pub fn scene(&self, ids: &[u32]) -> Result<Scene, GraspError> {
        Ok(self.draw_scene(ids)?.2)
    }

    /// The hands `ids` drawn, their objects (hand k's is object k) and one
    /// scene of them all; a broken rule names the spec's field and the hand
    /// that drew the value, e.g. `objects[1].shape.x_m (hand 35)`.
    pub(super) fn draw_scene(&self, ids: &[u32]) -> Result<(Vec<HandSpec>, Vec<ObjectSpec>, Scene), GraspError> {
        let mut populations = Vec::with_capacity(ids.len());
        let (hands, objects) = ids
            .iter()
            .map(|&id| {
                let (hand, object, population) = self.draw_with_population(id);
                populations.push(population);
                (hand, object)
            })
            .unzip();
        let spec = self.scene_spec(hands, objects);
        match self.validate_scene(&spec) {
            Ok(scene) => Ok((spec.hands, spec.objects, scene)),
            Err(e) => Err(self.spec_error(e, ids, &spec.objects, &populations)),
        }
    }

    /// A scene of these hands and objects with the batch's timing.
    fn scene_spec(&self, hands: Vec<HandSpec>, objects: Vec<ObjectSpec>) -> SceneSpec {
        let t = &self.timing;
        SceneSpec {
            name: self.name.clone(),
            duration_s: t.duration_s,
            reach_fraction: t.reach_fraction,
            tick_rate_hz: t.tick_rate_hz,
            keyframe_rate_hz: t.keyframe_rate_hz,
            apex_height_m: t.apex_height_m,
            close_speed_deg_s: 360.0,
            knowledge: None,
            postures: None,
            objects,
            hands,
        }
    }

    fn validate_scene(&self, spec: &SceneSpec) -> Result<Scene, GraspError> {
        Scene::validate(
            spec,
            &self.origin,
            KnowledgeBase::default_base(),
            PostureLibrary::default_library(),
        )
    }

    /// A scene's error about hand or object k of `ids` (hand k drew from
    /// object population `populations[k]`), or about its timing, as the
    /// spec's: the path of the spec's field and the hand that drew the value.
    fn spec_error(&self, e: GraspError, ids: &[u32], objects: &[ObjectSpec], populations: &[usize]) -> GraspError {
        let GraspError::Invalid { field, rule, .. } = e else {
            return e;
        };
        let indexed = |prefix: &str| {
            let (k, rest) = field.strip_prefix(prefix)?.split_once("].")?;
            let k: usize = k.parse().ok().filter(|&k| k < ids.len())?;
            Some((k, rest))
        };
        let path = if let Some((k, rest)) = indexed("hands[") {
            format!("hands.{rest} (hand {})", ids[k])
        } else if let Some((k, rest)) = indexed("objects[") {
            let p = populations[k];
            let name = self.object_field(p, &objects[k], rest);
            format!("objects[{p}].{name} (hand {})", ids[k])
        } else if TIMING_FIELDS.contains(&field.as_str()) {
            format!("timing.{field}")
        } else {
            let (first, last) = (ids.first().copied().unwrap_or(0), ids.last().copied().unwrap_or(0));
            format!("{field} (hands {first} to {last})")
        };
        GraspError::invalid(&self.origin, path, rule)
    }

    /// The name in object population `p` of a drawn object's field `field`
    /// (a scene's `shape.size_m.x` is the population's `shape.x_m`, its
    /// `rotation_deg` the `yaw_deg`, its `position_m` the `x_m` or `z_m`).
    fn object_field(&self, p: usize, o: &ObjectSpec, field: &str) -> String {
        // The drawn shape's dimensions come in the order of the draw's fields.
        let drawn = o.shape.dimensions();
        let fields = self.objects[p].shape.fields();
        if let Some(k) = drawn.iter().position(|(name, _)| field == format!("shape.{name}"))
            && let Some((name, _)) = fields.get(k)
        {
            return format!("shape.{name}");
        }
        match field {
            "rotation_deg" => "yaw_deg".into(),
            "position_m" if !o.position_m.0.is_finite() => "x_m".into(),
            "position_m" if !o.position_m.2.is_finite() => "z_m".into(),
            other => other.into(),
        }
    }
}
