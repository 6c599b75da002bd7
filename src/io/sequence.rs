//! Keyframed sequences (thesis sections 4.2.5, 4.3): the skeleton description
//! (the role of fig. 4.7's script) plus keyframes of the joint state vector and
//! root translation at constant intervals, and the objects' poses. RON on disk.

use crate::error::{GraspError, parse_ron};
use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::io::scene::MAX_PATH_POINTS;
use crate::model::skeleton::{Checker, MAX_ANGLE_RAD, SkeletonModel};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Format version written by this build.
pub const SEQUENCE_VERSION: u32 = 2;

/// The units a sequence's numbers are in, as its `units` field says.
pub const SEQUENCE_UNITS: &str = "metres, seconds, radians";

/// Most keyframes a sequence may hold, loaded or resampled (`grasp stretch
/// --fps` refuses a rate that would make more, before any work).
pub const MAX_KEYFRAMES: usize = 1_000_000;

/// Latest keyframe time, seconds (about 28 hours; f32 times there are still
/// 8 ms apart, so a million keyframes over the span stay distinct).
pub const MAX_TIME_S: f32 = 1e5;

/// Shortest interval between keyframes, seconds (a BVH file prints its
/// frame time to a microsecond; resampling keeps its grid
/// [`RESAMPLE_MERGE_S`] away from the last keyframe).
pub const MIN_KEYFRAME_INTERVAL_S: f32 = 1e-5;

/// Lowest resampling rate, keyframes per second: one per [`MAX_TIME_S`].
pub const MIN_FPS: f32 = 1.0 / MAX_TIME_S;

/// A resampling grid time this close to the last keyframe merges with it, seconds.
pub const RESAMPLE_MERGE_S: f32 = 1e-4;

/// One keyframe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    /// Seconds from the start.
    pub time: f32,
    /// Every DOF of the skeleton, radians, in skeleton order.
    pub angles: Vec<f32>,
    /// World position of the skeleton root (the shoulder), metres.
    pub root_translation: Vec3,
}

/// An object's pose in the sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceObject {
    pub name: String,
    pub shape: ContactShape,
    /// World pose, metres.
    pub pose: Pose,
}

/// A saved animation of one hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    pub version: u32,
    pub hand: String,
    /// Units of every number below.
    pub units: String,
    /// Root (shoulder) base orientation and position with the trunk
    /// upright, world: every keyframe's root has this orientation, at its
    /// own `root_translation` (where the trunk's lean has carried it).
    pub base: Pose,
    pub skeleton: SkeletonModel,
    pub objects: Vec<SequenceObject>,
    /// Control points of an edited reach path, world, metres (empty: the
    /// default parabola).
    pub path: Vec<Vec3>,
    pub keyframes: Vec<Keyframe>,
}

/// The state of a sequence at one time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// Seconds, clamped to the sequence's span.
    pub time: f32,
    /// Every DOF, radians, linear between the neighbouring keyframes (joint
    /// ranges are under a turn, so there is no wrap to cross).
    pub angles: Vec<f32>,
    /// Each joint's local rotation (its rest rotation, then its DOFs),
    /// slerped between the neighbouring keyframes' rotations; unit.
    pub rotations: Vec<Quat>,
    /// World position of the skeleton root, metres.
    pub root_translation: Vec3,
}

/// Line and column (1-based) of the first `field:` in RON `text`.
fn field_position(text: &str, field: &str) -> (usize, usize) {
    let mut from = 0;
    while let Some(k) = text[from..].find(field) {
        let at = from + k;
        let before = text[..at].chars().next_back();
        let after = text[at + field.len()..].trim_start();
        if !before.is_some_and(|c| c.is_alphanumeric() || c == '_') && after.starts_with(':') {
            let line = text[..at].matches('\n').count() + 1;
            let column = at - text[..at].rfind('\n').map_or(0, |n| n + 1) + 1;
            return (line, column);
        }
        from = at + field.len();
    }
    (1, 1)
}

impl Sequence {
    /// Reads and checks a sequence file.
    pub fn load(path: &std::path::Path) -> Result<Sequence, GraspError> {
        Sequence::from_ron(&crate::io::files::read(path)?, &path.display().to_string())
    }

    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(4)).expect("sequence serialises")
    }

    /// Parses a sequence; a malformed file or another version gives file:line:column.
    pub fn from_ron(text: &str, origin: &str) -> Result<Sequence, GraspError> {
        // The version first, so a file of another version is named as such
        // rather than by the first field this build does not know.
        #[derive(Deserialize)]
        struct Head {
            version: u32,
        }
        if let Ok(Head { version }) = crate::error::ron_options().from_str::<Head>(text)
            && version != SEQUENCE_VERSION
        {
            let (line, column) = field_position(text, "version");
            return Err(GraspError::Syntax {
                origin: origin.to_string(),
                line,
                column,
                message: format!("unsupported sequence version {version} (this build reads {SEQUENCE_VERSION})"),
            });
        }
        let seq: Sequence = parse_ron(text, origin)?;
        seq.check(origin)?;
        Ok(seq)
    }

    /// What a loaded sequence must be for sampling, stretching, export and
    /// rendering: the hand's name file-safe, the units this build writes,
    /// the base and every object's pose and shape within their bounds, the
    /// skeleton as [`SkeletonModel::check`] says, at most [`MAX_PATH_POINTS`]
    /// path points, and 1 to [`MAX_KEYFRAMES`] keyframes, each with a full
    /// state of angles within a turn, its root translation in bounds and a
    /// time in [0, [`MAX_TIME_S`]], at least [`MIN_KEYFRAME_INTERVAL_S`] after the
    /// one before.
    pub fn check(&self, origin: &str) -> Result<(), GraspError> {
        let c = Checker { origin };
        let file_safe = |ch: char| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-';
        if self.hand.is_empty() || !self.hand.chars().all(file_safe) {
            return Err(c.broken(
                "hand",
                format!(
                    "must be non-empty ASCII letters, digits, '_' or '-', got {:?}",
                    self.hand
                ),
            ));
        }
        if self.units != SEQUENCE_UNITS {
            return Err(c.broken(
                "units",
                format!(
                    "must be {SEQUENCE_UNITS:?} (what every number is in), got {:?}",
                    self.units
                ),
            ));
        }
        c.pose("base", &self.base)?;
        self.skeleton.check(origin, "skeleton")?;
        for (i, o) in self.objects.iter().enumerate() {
            c.shape(&format!("objects[{i}].shape"), &o.shape)?;
            c.pose(&format!("objects[{i}].pose"), &o.pose)?;
        }
        if self.path.len() > MAX_PATH_POINTS {
            return Err(c.broken(
                "path",
                format!("at most {MAX_PATH_POINTS} control points, got {}", self.path.len()),
            ));
        }
        for (k, p) in self.path.iter().enumerate() {
            c.point(&format!("path[{k}]"), *p)?;
        }
        self.check_keyframes(&c)
    }

    /// The keyframes' part of [`Sequence::check`].
    fn check_keyframes(&self, c: &Checker) -> Result<(), GraspError> {
        let n = self.skeleton.dof_count;
        if !(1..=MAX_KEYFRAMES).contains(&self.keyframes.len()) {
            return Err(c.broken(
                "keyframes",
                format!("must hold 1 to {MAX_KEYFRAMES} keyframes, got {}", self.keyframes.len()),
            ));
        }
        let mut last = f32::NEG_INFINITY;
        for (i, k) in self.keyframes.iter().enumerate() {
            let f = |name: &str| format!("keyframes[{i}].{name}");
            c.number(&f("time"), k.time, (0.0, MAX_TIME_S), "seconds")?;
            if k.time - last < MIN_KEYFRAME_INTERVAL_S {
                return Err(c.broken(
                    f("time"),
                    format!(
                        "must be at least {MIN_KEYFRAME_INTERVAL_S} s after the keyframe before ({last} s), got {} s",
                        k.time
                    ),
                ));
            }
            last = k.time;
            if k.angles.len() != n {
                return Err(c.broken(
                    f("angles"),
                    format!("must hold the skeleton's {n} DOFs, got {}", k.angles.len()),
                ));
            }
            // The field's name is made only for an angle out of bounds.
            if let Some(d) = k.angles.iter().position(|a| !a.is_finite() || a.abs() > MAX_ANGLE_RAD) {
                c.angle(&f(&format!("angles[{d}]")), k.angles[d])?;
            }
            c.point(&f("root_translation"), k.root_translation)?;
        }
        // A BVH file's frames are spaced by the first keyframe interval.
        if let [a, b, ..] = self.keyframes.as_slice() {
            let span = self.duration() - a.time;
            if span / (b.time - a.time) > MAX_KEYFRAMES as f32 {
                return Err(c.broken(
                    "keyframes[1].time",
                    format!(
                        "the first keyframe interval ({} s, a BVH file's frame time) must be at least \
                         the span ({span} s) over {MAX_KEYFRAMES} frames",
                        b.time - a.time
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Seconds from the first keyframe to the last.
    pub fn duration(&self) -> f32 {
        self.keyframes.last().map_or(0.0, |k| k.time)
    }

    /// Each joint's local rotation in keyframe `k`.
    fn rotations(&self, k: &Keyframe) -> Vec<Quat> {
        (0..self.skeleton.joints.len())
            .map(|j| {
                self.skeleton.joints[j]
                    .local_pose(self.skeleton.joint_angles(j, &k.angles))
                    .rotation
            })
            .collect()
    }

    /// The state at time `t`, seconds, clamped to the keyframes' span: at a
    /// keyframe's time exactly that keyframe; between two, angles and root
    /// linear and joint rotations slerped. Needs at least one keyframe.
    pub fn sample(&self, t: f32) -> Sample {
        let keys = &self.keyframes;
        let first = &keys[0];
        let t = t.clamp(first.time, self.duration());
        // The first keyframe after t (or the last one).
        let b = keys.partition_point(|k| k.time <= t).min(keys.len() - 1);
        let a = b.saturating_sub(1);
        let (ka, kb) = (&keys[a], &keys[b]);
        if ka.time == t || kb.time == t || a == b || kb.time <= ka.time {
            let k = if kb.time == t { kb } else { ka };
            return Sample {
                time: t,
                angles: k.angles.clone(),
                rotations: self.rotations(k),
                root_translation: k.root_translation,
            };
        }
        let u = (t - ka.time) / (kb.time - ka.time);
        let (ra, rb) = (self.rotations(ka), self.rotations(kb));
        Sample {
            time: t,
            angles: ka.angles.iter().zip(&kb.angles).map(|(x, y)| x + (y - x) * u).collect(),
            rotations: ra.iter().zip(&rb).map(|(x, y)| x.slerp(*y, u).normalize()).collect(),
            root_translation: ka.root_translation.lerp(kb.root_translation, u),
        }
    }

    /// World poses of the joints at time `t`, from the slerped joint rotations.
    pub fn joint_poses_at(&self, t: f32) -> Vec<Pose> {
        let s = self.sample(t);
        let base = Pose::new(s.root_translation, self.base.rotation);
        let mut out: Vec<Pose> = Vec::with_capacity(self.skeleton.joints.len());
        for (j, def) in self.skeleton.joints.iter().enumerate() {
            let parent = def.parent.map_or(base, |p| out[p]);
            out.push(parent.mul(&Pose::new(def.offset, s.rotations[j])));
        }
        out
    }

    /// Checks, before any work, that this sequence (read from `origin`) can
    /// be stretched to `duration` seconds and then resampled at `fps`
    /// keyframes per second (either may be left out): a duration positive
    /// and at most [`MAX_TIME_S`], a sequence with a span to stretch, a rate
    /// of at least [`MIN_FPS`] that makes at most [`MAX_KEYFRAMES`]
    /// keyframes. The result is still to be checked with [`Sequence::check`]
    /// (rounding at the edges of these bounds can break them).
    pub fn check_retiming(&self, origin: &str, duration: Option<f32>, fps: Option<f32>) -> Result<(), GraspError> {
        let (start, end) = (self.keyframes[0].time, self.duration());
        let mut span = f64::from(end - start);
        if let Some(d) = duration {
            if !(d.is_finite() && d > 0.0 && d <= MAX_TIME_S) {
                return Err(GraspError::invalid(
                    "command line",
                    "--duration",
                    format!("must be a positive number of seconds up to {MAX_TIME_S}, got {d}"),
                ));
            }
            if end <= 0.0 {
                return Err(GraspError::invalid(
                    origin,
                    "keyframes",
                    "a sequence of no duration cannot be stretched",
                ));
            }
            span *= f64::from(d) / f64::from(end);
        }
        if let Some(f) = fps {
            if !(f.is_finite() && f >= MIN_FPS) {
                return Err(GraspError::invalid(
                    "command line",
                    "--fps",
                    format!("must be a number of keyframes per second of at least {MIN_FPS}, got {f}"),
                ));
            }
            // The grid's times before the end, and the last keyframe.
            let count = (span * f64::from(f)).floor() + 2.0;
            if count > MAX_KEYFRAMES as f64 {
                return Err(GraspError::invalid(
                    "command line",
                    "--fps",
                    format!(
                        "{f} keyframes per second over {span} s would make {count} keyframes, more than \
                         the {MAX_KEYFRAMES} a sequence may hold"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The same motion over `duration` seconds: every keyframe time scaled
    /// ([`Sequence::check_retiming`] says whether it can be, and
    /// [`Sequence::check`] whether the result plays).
    pub fn stretched(&self, duration: f32) -> Sequence {
        let scale = duration / self.duration();
        self.with_keyframes(
            self.keyframes
                .iter()
                .map(|k| Keyframe {
                    time: k.time * scale,
                    ..k.clone()
                })
                .collect(),
        )
    }

    /// The motion sampled at `fps` keyframes per second from the first
    /// keyframe's time, with the last keyframe kept as it is (checked as
    /// [`Sequence::stretched`] is).
    pub fn resampled(&self, fps: f32) -> Sequence {
        let (start, end) = (self.keyframes[0].time, self.duration());
        let step = 1.0 / fps;
        let mut keyframes: Vec<Keyframe> = (0..)
            .map(|k| start + k as f32 * step)
            .take_while(|&t| t < end - RESAMPLE_MERGE_S)
            .map(|t| {
                let s = self.sample(t);
                Keyframe {
                    time: t,
                    angles: s.angles,
                    root_translation: s.root_translation,
                }
            })
            .collect();
        keyframes.push(self.keyframes[self.keyframes.len() - 1].clone());
        self.with_keyframes(keyframes)
    }

    /// This sequence's skeleton, objects and header with other keyframes.
    fn with_keyframes(&self, keyframes: Vec<Keyframe>) -> Sequence {
        Sequence {
            version: self.version,
            hand: self.hand.clone(),
            units: self.units.clone(),
            base: self.base,
            skeleton: self.skeleton.clone(),
            objects: self.objects.clone(),
            path: self.path.clone(),
            keyframes,
        }
    }
}
