//! What every grasp search shares: the hand, arm and object it works on
//! (`GraspSetting`), the checks a candidate must pass before it is accepted
//! (the reach path clear of the object), why candidates are refused and why a
//! search fails, and the ranking's cost of rotation.

use crate::geometry::contact::{ContactShape, SeparatingAxis, farther_than};
use crate::geometry::pose::Pose;
use crate::geometry::shapes::{OpposablePair, opposable_pairs};
use crate::knowledge::FacePreference;
use crate::model::skeleton::SkeletonModel;
use crate::motion::preshape::{preshape_progress, preshape_step};
use crate::motion::trajectory::Trajectory;
use glam::Vec3;

/// Metres of wrist travel one radian of hand rotation costs in the ranking.
pub const ROTATION_COST_M_PER_RAD: f32 = 0.1;
/// Why no pair can be grasped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SearchFailure {
    Unreachable(String),
    TooWide(String),
    /// Narrower than the posture can pinch.
    TooNarrow(String),
    /// Every pose would touch the object with a part that must not, or the table.
    Blocked(String),
    NoArmPosture(String),
}
/// The hand, arm and object a grasp search works on.
#[derive(Clone, Copy)]
pub struct GraspSetting<'a> {
    pub model: &'a SkeletonModel,
    /// Shoulder base frame, world.
    pub base: Pose,
    pub start_wrist: Pose,
    pub shape: &'a ContactShape,
    pub pose: Pose,
    /// Which faces the task favours.
    pub prefer: FacePreference,
}

/// A bound on how far any part of the hand reaches from the wrist, whatever
/// its angles: along each segment's chain of joints, the offsets, the
/// segment's place on its joint and its bounding radius, metres.
pub fn hand_radius(m: &SkeletonModel) -> f32 {
    let mut chain = vec![0f32; m.joints.len()];
    for j in m.wrist + 1..m.joints.len() {
        if let Some(p) = m.joints[j].parent {
            chain[j] = chain[p] + m.joints[j].offset.length();
        }
    }
    m.segments
        .iter()
        .map(|s| chain[s.joint] + s.local.translation.length() + s.shape.bounding_radius())
        .fold(0.0, f32::max)
}

/// Why a search skipped a candidate it found otherwise graspable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// The arm's IK meets the wrist pose from no posture within the limits.
    #[error("no arm posture within joint limits")]
    NoArmPosture,
    /// The reach path to it carries the hand through the object.
    #[error("the reach path takes the hand through the object")]
    PathThroughObject,
}

impl GraspSetting<'_> {
    /// Whether the hand stays out of the object along the reach `path`,
    /// short of its final straight approach (which ends at the object by
    /// design): on every tick (`tick_s`) the wrist moves on and the digits
    /// move from `from` (the start state) toward `to` (the planned shape) as
    /// Preshape moves them (0.1 rad steps toward their share of the shape,
    /// due over the whole reach or, for a `lateral` pinch, over the path
    /// before the approach, in shape a tick early), and the hand must be out
    /// of the object as each tick shows it. Preshape refuses steps that
    /// would take a digit in, and so does this check (it keeps the last shape
    /// for the tick, where Preshape refuses digit by digit): the path fails
    /// where the wrist's move takes the hand, in its last shape, into the
    /// object. Ticks where the whole hand is out of the object's bounding
    /// sphere cost one distance; segments out of it, one each.
    pub fn reach_is_clear(&self, path: &Trajectory, tick_s: f32, lateral: bool, from: &[f32], to: &[f32]) -> bool {
        let m = self.model;
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let mut q = from.to_vec();
        let mut stepped = from.to_vec();
        let mut axes = vec![SeparatingAxis::default(); m.segments.len()];
        let object_radius = self.shape.bounding_radius();
        let clear_above = hand_radius(m) + object_radius;
        let radii: Vec<f32> = m.segments.iter().map(|s| s.shape.bounding_radius()).collect();
        let ticks = (path.duration / tick_s).ceil() as usize;
        let mut outside = |wrist: &Pose, q: &[f32]| {
            m.hand_poses_from_wrist(wrist, q, &mut poses);
            axes.iter_mut().zip(&radii).enumerate().all(|(s, (axis, radius))| {
                let pose = m.segment_pose(s, &poses);
                pose.translation.distance(self.pose.translation) > radius + object_radius
                    || farther_than(&m.segments[s].shape, &pose, self.shape, &self.pose, 0.0, axis)
            })
        };
        for k in 1..ticks {
            let t = k as f32 * tick_s;
            let progress = preshape_progress(path, t + tick_s, lateral);
            for i in m.digit_dof_range() {
                stepped[i] = if progress >= 1.0 {
                    to[i]
                } else {
                    let due = from[i] + (to[i] - from[i]) * progress;
                    preshape_step(q[i], due).map_or(q[i], |a| m.dof(i).clamp(a))
                };
            }
            let wrist = path.pose_at(t);
            if path.s_at(t) >= path.approach_s {
                break;
            }
            if wrist.translation.distance(self.pose.translation) > clear_above {
                q.copy_from_slice(&stepped);
                continue;
            }
            // What the tick shows is the hand after Preshape's step: a step
            // that keeps it out is taken; one that would enter is refused,
            // and then the wrist's move alone must keep the hand out.
            if stepped != q && outside(&wrist, &stepped) {
                q.copy_from_slice(&stepped);
            } else if !outside(&wrist, &q) {
                return false;
            }
        }
        true
    }

    /// Shoulder to wrist with the elbow straight, metres.
    pub fn arm_reach(&self) -> f32 {
        let m = self.model;
        m.joints[m.arm_joints[1]].offset.length() + m.joints[m.arm_joints[2]].offset.length()
    }
    /// The shoulder joint's centre, world.
    pub fn shoulder(&self) -> Vec3 {
        self.base
            .transform_point(self.model.joints[self.model.arm_joints[0]].offset)
    }
    /// The object's three opposable pairs (cylinder radial pairs face the hand's start).
    pub fn pairs(&self) -> Vec<OpposablePair> {
        opposable_pairs(self.shape, &self.pose, self.start_wrist.translation)
    }
    /// Whether the object rests on the table.
    pub fn resting(&self) -> bool {
        crate::geometry::contact::height_above_table(self.shape, &self.pose) < 0.001
    }
    /// Whether a hand whose back faces `n` comes from the hand's side or from
    /// above, not round the object's far side.
    pub fn from_near_side(&self, n: Vec3) -> bool {
        let horizontal = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        let to_hand = horizontal(self.start_wrist.translation - self.pose.translation);
        horizontal(n).length() <= 0.5 || horizontal(n).dot(to_hand) >= -1e-3 * to_hand.length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;
    use glam::Quat;

    /// The reach-path check: a 4 cm cube on the path, where the hand passes
    /// mid-reach, makes it fail; the same cube 40 cm aside, or on the
    /// final approach (which ends at the object by design), does not.
    #[test]
    fn a_reach_path_through_the_object_is_refused() {
        use crate::motion::trajectory::{ReachSpec, Trajectory};
        let model = typical_adult(Side::Right);
        let start = crate::model::hand::start_pose(&model, (0.25, 0.25), 0.0);
        let end = Pose::new(Vec3::new(0.45, 0.12, 0.0), Quat::from_rotation_z(-0.5));
        let spec = ReachSpec {
            start,
            end,
            apex_height: 0.3,
            approach_distance: 0.05,
            approach_dir: -Vec3::Y,
            duration: 1.2,
        };
        let path = Trajectory::reach(&spec).unwrap();
        let shape = ContactShape::Cuboid {
            half_extents: Vec3::splat(0.02),
        };
        let setting = |centre: Vec3| GraspSetting {
            model: &model,
            base: Pose::from_translation(Vec3::new(0.0, 0.4, 0.18)),
            start_wrist: start,
            shape: &shape,
            pose: Pose::from_translation(centre),
            prefer: FacePreference::Any,
        };
        let q = model.neutral_state();
        let dt = 1.0 / 60.0;
        let mid = path.pose_at(0.6).translation;
        assert!(
            !setting(mid).reach_is_clear(&path, dt, false, &q, &q),
            "through the hand at mid-reach"
        );
        assert!(setting(mid + Vec3::new(0.0, 0.0, 0.4)).reach_is_clear(&path, dt, false, &q, &q));
        let on_approach = path.pose_at(1.2 - dt).translation;
        assert!(path.s_at(1.2 - dt) > path.approach_s);
        assert!(setting(on_approach).reach_is_clear(&path, dt, false, &q, &q));
        // The digits follow Preshape's schedule: a cube where the curled index
        // tip passes at mid-reach blocks a hand that is curled from the start,
        // not one that curls over the reach (half way at mid-reach).
        let mut curled = q.clone();
        for i in model.digit_dof_range() {
            if model.dof(i).name.starts_with("index") && model.dof(i).name.ends_with("_flex") {
                curled[i] = model.dof(i).max;
            }
        }
        let ticks = (path.duration / dt).ceil() as usize;
        let t = (ticks / 2) as f32 * dt;
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        model.hand_poses_from_wrist(&path.pose_at(t), &curled, &mut poses);
        let tip = model.segments.iter().position(|s| s.name == "index_distal").unwrap();
        let small = ContactShape::Cuboid {
            half_extents: Vec3::splat(0.004),
        };
        let at_tip = GraspSetting {
            shape: &small,
            pose: Pose::from_translation(model.segment_pose(tip, &poses).translation),
            ..setting(Vec3::ZERO)
        };
        assert!(
            !at_tip.reach_is_clear(&path, dt, false, &curled, &curled),
            "curled all the way"
        );
        assert!(
            at_tip.reach_is_clear(&path, dt, false, &q, &curled),
            "curling over the reach"
        );
    }

    /// `hand_radius` bounds the whole hand's reach from the wrist in any
    /// state within the limits: the extremes of every DOF and the neutral
    /// state, checked by each segment's farthest point in 26 directions.
    #[test]
    fn hand_radius_bounds_every_posture() {
        let model = typical_adult(Side::Left);
        let bound = hand_radius(&model);
        let wrist = Pose::IDENTITY;
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        let mut farthest = 0f32;
        for pick in [0.0, 0.5, 1.0, 0.25, 0.75] {
            let mut q = model.neutral_state();
            for i in model.digit_dof_range() {
                let d = model.dof(i);
                q[i] = d.min + (d.max - d.min) * pick;
            }
            model.hand_poses_from_wrist(&wrist, &q, &mut poses);
            for x in [-1.0f32, 0.0, 1.0] {
                for y in [-1.0f32, 0.0, 1.0] {
                    for z in [-1.0f32, 0.0, 1.0] {
                        let dir = Vec3::new(x, y, z).normalize_or_zero();
                        if dir == Vec3::ZERO {
                            continue;
                        }
                        farthest = farthest.max(model.reach_along(&poses, 0..model.segments.len(), dir));
                    }
                }
            }
        }
        assert!(
            farthest > 0.1 && farthest <= bound,
            "farthest {farthest} m, bound {bound} m"
        );
    }
}
