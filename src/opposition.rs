//! Opposition search (thesis section 4.2.2): the three opposable surface pairs of
//! a box or a cylinder (treated as a box), each tested for reach and hand spread,
//! ranked by least wrist translation plus rotation; and the wrist pose that puts
//! the palm on the chosen surface for palm opposition.

use crate::contact::{ContactShape, SeparatingAxis, distance_within, farther_than};
use crate::knowledge::{FacePreference, ShapeKind};
use crate::pose::{Pose, rotation_angle_between};
use crate::posture::{preshape_progress, preshape_step};
use crate::skeleton::{Digit, SkeletonModel};
use crate::trajectory::Trajectory;
use glam::{Mat3, Quat, Vec3};

/// Metres of wrist travel one radian of hand rotation costs in the ranking.
pub const ROTATION_COST_M_PER_RAD: f32 = 0.1;
/// Least height of the preshaped hand above the table at a palm grasp, metres.
pub const PALM_TABLE_CLEARANCE_M: f32 = 0.01;
/// Gap left between the palm and the object at the grasp pose, metres.
pub const PALM_GAP_M: f32 = 0.0002;

/// A pair of parallel opposable surfaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpposablePair {
    /// Unit axis between the two surfaces, world.
    pub axis: Vec3,
    /// Distance between the surfaces (the opposition vector's magnitude), metres.
    pub width: f32,
    /// Which pair: "x", "y", "z" of a box; "axial", "radial_facing", "radial_across" of a cylinder.
    pub label: &'static str,
}

/// Half extent of the object along a world direction, metres.
pub fn half_extent(shape: &ContactShape, pose: &Pose, dir: Vec3) -> f32 {
    (shape.support_point(pose, dir) - pose.translation).dot(dir)
}

/// A cylinder whose axis has at most this vertical component lies on its side.
pub const LYING_AXIS_Y: f32 = 0.3;

/// The three pairs. For a cylinder the two radial pairs are oriented so one
/// faces `toward` (the hand's start), since its round side has no faces of its own.
pub fn opposable_pairs(kind: ShapeKind, shape: &ContactShape, pose: &Pose, toward: Vec3) -> [OpposablePair; 3] {
    let axes = [
        pose.rotation * Vec3::X,
        pose.rotation * Vec3::Y,
        pose.rotation * Vec3::Z,
    ];
    let width = |a: Vec3| 2.0 * half_extent(shape, pose, a);
    match kind {
        ShapeKind::Cuboid => {
            let l = ["x", "y", "z"];
            std::array::from_fn(|i| OpposablePair {
                axis: axes[i],
                width: width(axes[i]),
                label: l[i],
            })
        }
        ShapeKind::Cylinder => {
            let axial = axes[1];
            let mut to = toward - pose.translation;
            if axial.y.abs() < LYING_AXIS_Y {
                // A lying cylinder: the facing pair is level, the other one
                // upright (it rests on the table), whatever the hand's height.
                to.y = 0.0;
            }
            let mut facing = to - axial * to.dot(axial);
            if facing.length_squared() < 1e-10 {
                facing = axes[0];
            }
            let facing = facing.normalize();
            let across = axial.cross(facing).normalize();
            [
                OpposablePair {
                    axis: axial,
                    width: width(axial),
                    label: "axial",
                },
                OpposablePair {
                    axis: facing,
                    width: width(facing),
                    label: "radial_facing",
                },
                OpposablePair {
                    axis: across,
                    width: width(across),
                    label: "radial_across",
                },
            ]
        }
    }
}

/// Largest distance from the thumb tip to any finger tip with the hand fully
/// open (thesis 4.2.2: the hand's spread), metres.
pub fn max_hand_spread(model: &SkeletonModel) -> f32 {
    let mut q = model.neutral_state();
    for (a, dof) in q.iter_mut().zip(model.dofs()) {
        if dof.name.ends_with("_mcp_abd") && !dof.name.starts_with("thumb") {
            *a = dof.max;
        } else if dof.name == "thumb_cmc_flex" {
            *a = dof.min;
        }
    }
    let mut poses = Vec::new();
    model.joint_poses(&Pose::IDENTITY, &q, &mut poses);
    let thumb = model.tip_position(Digit::Thumb, &poses);
    Digit::FINGERS
        .iter()
        .map(|&d| (model.tip_position(d, &poses) - thumb).length())
        .fold(0.0, f32::max)
}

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

/// The chosen pair and where the wrist must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PalmGrasp {
    pub pair: OpposablePair,
    /// Outward normal of the surface the palm presses on, world.
    pub face_normal: Vec3,
    /// Whether the face is of the kind the task prefers.
    pub preferred: bool,
    /// Wrist pose at the grasp, world.
    pub wrist: Pose,
    /// Ranking cost: translation metres + ROTATION_COST_M_PER_RAD x radians.
    pub cost: f32,
}

/// The hand, arm and object a grasp search works on.
#[derive(Clone, Copy)]
pub struct GraspSetting<'a> {
    pub model: &'a SkeletonModel,
    /// Shoulder base frame, world.
    pub base: Pose,
    pub start_wrist: Pose,
    pub kind: ShapeKind,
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

/// Why a candidate the arm's IK cannot meet is skipped.
pub const NO_ARM_POSTURE: &str = "no arm posture within joint limits";
/// Why a candidate whose reach path enters the object is skipped.
pub const PATH_THROUGH_OBJECT: &str = "the reach path takes the hand through the object";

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
    pub fn pairs(&self) -> [OpposablePair; 3] {
        opposable_pairs(self.kind, self.shape, &self.pose, self.start_wrist.translation)
    }
    /// Whether the object rests on the table.
    pub fn resting(&self) -> bool {
        crate::contact::height_above_table(self.shape, &self.pose) < 0.001
    }
    /// Whether a hand whose back faces `n` comes from the hand's side or from
    /// above, not round the object's far side.
    pub fn from_near_side(&self, n: Vec3) -> bool {
        let horizontal = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        let to_hand = horizontal(self.start_wrist.translation - self.pose.translation);
        horizontal(n).length() <= 0.5 || horizontal(n).dot(to_hand) >= -1e-3 * to_hand.length()
    }
}

/// Inputs of the palm-opposition search.
pub struct SearchInput<'a> {
    pub setting: GraspSetting<'a>,
    /// State vector of the hand's preshape; the object is placed so the
    /// preshaped thumb clears it while the palm approaches.
    pub preshape: &'a [f32],
    /// State vector at the start (the preshape runs linearly from it).
    pub start_state: &'a [f32],
}

/// Clearance kept between the preshaped thumb and the object's proximal side, metres.
pub const THUMB_CLEARANCE_M: f32 = 0.003;

/// Shortest straight final approach along the palm normal, metres.
pub const MIN_APPROACH_M: f32 = 0.05;

/// Length of the final straight approach: far enough that no segment of the
/// preshaped hand reaches past the palm's surface plane when it starts, metres.
pub fn approach_distance(model: &SkeletonModel, preshape: &[f32]) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    model.hand_poses_from_wrist(&Pose::IDENTITY, preshape, &mut poses);
    let deepest = model.reach_along(&poses, 0..model.segments.len(), -Vec3::Y);
    (deepest - model.palm_extent(-Vec3::Y) + 0.01).max(MIN_APPROACH_M)
}

/// Most distal point (hand-frame x, metres) the thumb reaches while the hand
/// shapes linearly from `from` to `to`.
fn thumb_reach_x(model: &SkeletonModel, from: &[f32], to: &[f32]) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let mut q = to.to_vec();
    let mut reach = f32::MIN;
    for k in 0..=10 {
        let u = k as f32 / 10.0;
        for (i, v) in q.iter_mut().enumerate() {
            *v = from[i] + (to[i] - from[i]) * u;
        }
        model.hand_poses_from_wrist(&Pose::IDENTITY, &q, &mut poses);
        reach = reach.max(model.reach_along(&poses, model.digits[Digit::Thumb.row()].segments, Vec3::X));
    }
    reach
}

/// Wrist pose that lays the palm on the face with outward normal `n`, hand z
/// along `z_axis`; `thumb_x` is [`thumb_reach_x`] of the search's preshape.
fn palm_on_face(input: &SearchInput, n: Vec3, z_axis: Vec3, thumb_x: f32) -> Pose {
    let m = input.setting.model;
    let y = n;
    let x = y.cross(z_axis).normalize();
    let z = x.cross(y);
    let rotation = Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize();
    let palm = &m.segments[m.palm];
    let mcp_x = m.palm_extent(Vec3::X);
    let palm_z = palm.local.translation.z;
    let depth_x = half_extent(input.setting.shape, &input.setting.pose, x);
    let depth_n = half_extent(input.setting.shape, &input.setting.pose, n);
    // Object centre in the hand frame: its far side just inside the MCP row,
    // centred on the palm's breadth, one half-width below the palm surface.
    let palm_bottom = m.palm_extent(-Vec3::Y);
    let behind_x = half_extent(input.setting.shape, &input.setting.pose, -x);
    let clear_x = thumb_x + THUMB_CLEARANCE_M + behind_x;
    let c_hand = Vec3::new((mcp_x - 0.9 * depth_x).max(clear_x), -(palm_bottom + depth_n), palm_z);
    let mut wrist = Pose::new(input.setting.pose.translation - rotation * c_hand, rotation);
    // Touch exactly: slide along n until the palm's gap is PALM_GAP_M (a
    // flat face needs one slide, a curved one a few).
    for _ in 0..3 {
        let palm_pose = wrist.mul(&palm.local);
        let d = distance_within(
            &palm.shape,
            &palm_pose,
            input.setting.shape,
            &input.setting.pose,
            0.5 * PALM_SLIDE_TOL_M,
        );
        wrist.translation -= n * (d - PALM_GAP_M);
        if (d - PALM_GAP_M).abs() < PALM_SLIDE_TOL_M {
            break;
        }
    }
    // A short object on the table: slide the hand up along the face until the
    // preshaped hand clears the table (the fingers then wrap its upper part).
    let up = Vec3::Y - n * n.y;
    if up.length() > 0.5 {
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        m.hand_poses_from_wrist(&wrist, input.preshape, &mut poses);
        let low = -m.reach_along(&poses, 0..m.segments.len(), -Vec3::Y);
        if low < PALM_TABLE_CLEARANCE_M {
            let up = up.normalize();
            wrist.translation += up * ((PALM_TABLE_CLEARANCE_M - low) / up.y);
        }
    }
    wrist
}

/// The palm's slide onto a face stops once its correction is this small, metres.
const PALM_SLIDE_TOL_M: f32 = 1e-5;

/// Ranks the pairs and returns the cheapest graspable one. `arm_can_reach`
/// tests a wrist pose (with the approach direction and distance that lead
/// to it, and the hand's planned shape): the arm's IK, the reach path;
/// candidates it rejects (with the reason, which goes into the failure's
/// notes) are skipped.
pub fn search_palm_grasp(
    input: &SearchInput,
    mut arm_can_reach: impl FnMut(&Pose, Vec3, f32, &[f32]) -> Result<(), &'static str>,
) -> Result<PalmGrasp, SearchFailure> {
    let m = input.setting.model;
    let spread = max_hand_spread(m);
    let reach = input.setting.arm_reach();
    let shoulder = input.setting.shoulder();
    let start = input.setting.start_wrist;
    let pairs = input.setting.pairs();
    let axes = [
        input.setting.pose.rotation * Vec3::X,
        input.setting.pose.rotation * Vec3::Y,
        input.setting.pose.rotation * Vec3::Z,
    ];
    let thumb_x = thumb_reach_x(m, input.start_state, input.preshape);
    let mut candidates = Vec::new();
    let (mut any_fit, mut any_reach) = (false, false);
    let mut notes = Vec::new();
    let resting = input.setting.resting();
    for (pair, n) in pairs.iter().flat_map(|p| [(*p, p.axis), (*p, -p.axis)]) {
        if resting && n.y < -0.7 {
            notes.push(format!("{}: face rests on the table", pair.label));
            continue;
        }
        // The palm comes from the hand's side or from above, never round the far side.
        if !input.setting.from_near_side(n) {
            continue;
        }
        let preferred = input.setting.prefer.admits(n);
        // Hand z runs along the other box axes (for a cylinder's radial faces: its axis).
        let z_options: Vec<Vec3> = match (input.setting.kind, pair.label) {
            (ShapeKind::Cylinder, "radial_facing" | "radial_across") => vec![axes[1], -axes[1]],
            _ => axes
                .iter()
                .filter(|a| a.dot(pair.axis).abs() < 0.5)
                .flat_map(|a| [*a, -*a])
                .collect(),
        };
        for z in z_options {
            let wrist = palm_on_face(input, n, z, thumb_x);
            let x = wrist.rotation * Vec3::X;
            let wrap = 2.0 * half_extent(input.setting.shape, &input.setting.pose, x);
            if pair.width > spread || wrap > spread {
                notes.push(format!(
                    "{}: width {:.3} m / wrap {:.3} m exceeds the hand spread {:.3} m",
                    pair.label, pair.width, wrap, spread
                ));
                continue;
            }
            any_fit = true;
            let dist = (wrist.translation - shoulder).length();
            if dist > reach {
                notes.push(format!(
                    "{}: wrist target {:.3} m from the shoulder, arm reach {:.3} m",
                    pair.label, dist, reach
                ));
                continue;
            }
            any_reach = true;
            let translation = (wrist.translation - start.translation).length();
            let rotation = rotation_angle_between(start.rotation, wrist.rotation);
            candidates.push(PalmGrasp {
                pair,
                face_normal: n,
                preferred,
                wrist,
                cost: translation + ROTATION_COST_M_PER_RAD * rotation,
            });
        }
    }
    // Faces the task prefers first (thesis 4.2.2, condition 3), then least cost.
    candidates.sort_by(|a, b| b.preferred.cmp(&a.preferred).then(a.cost.total_cmp(&b.cost)));
    let mut path_blocked = 0;
    for c in &candidates {
        match arm_can_reach(
            &c.wrist,
            -c.face_normal,
            approach_distance(m, input.preshape),
            input.preshape,
        ) {
            Ok(()) => return Ok(*c),
            Err(why) => {
                path_blocked += usize::from(why == PATH_THROUGH_OBJECT);
                notes.push(format!("{}: {why}", c.pair.label));
            }
        }
    }
    let why = notes.join("; ");
    if !any_fit {
        Err(SearchFailure::TooWide(why))
    } else if !any_reach {
        Err(SearchFailure::Unreachable(why))
    } else if path_blocked == candidates.len() {
        // The arm reaches every candidate, but each path enters the object.
        Err(SearchFailure::Blocked(why))
    } else {
        Err(SearchFailure::NoArmPosture(why))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand_model::typical_adult;
    use crate::ik::ArmIk;
    use crate::skeleton::Side;

    /// A 5 x 16 x 5 cm box standing on the table in front of a right hand resting beside it.
    fn search(prefer: FacePreference) -> (PalmGrasp, Vec3) {
        search_refusing(prefer, None).expect("graspable")
    }

    /// As `search`, with every candidate refused for `refuse` when given.
    fn search_refusing(
        prefer: FacePreference,
        refuse: Option<&'static str>,
    ) -> Result<(PalmGrasp, Vec3), SearchFailure> {
        let model = typical_adult(Side::Right);
        let base = Pose::from_translation(Vec3::new(0.0, 0.40, 0.18));
        let start = crate::simulation::start_pose(&model, (0.28, 0.22), 0.0);
        let shape = ContactShape::Cuboid {
            half_extents: Vec3::new(0.025, 0.08, 0.025),
        };
        let pose = Pose::new(Vec3::new(0.42, 0.08, 0.02), Quat::from_rotation_y(0.2));
        let ik = ArmIk::default();
        let mut q = model.neutral_state();
        q[model.dof_index("elbow_flex").unwrap()] = 1.2;
        q[model.dof_index("shoulder_pitch").unwrap()] = -0.6;
        ik.solve(&model, &base, &mut q, &start).expect("start reachable");
        let input = SearchInput {
            setting: GraspSetting {
                model: &model,
                base,
                start_wrist: start,
                kind: ShapeKind::Cuboid,
                shape: &shape,
                pose,
                prefer,
            },
            preshape: &q,
            start_state: &q,
        };
        let g = search_palm_grasp(&input, |t, _, _, _| match refuse {
            Some(why) => Err(why),
            None => ik
                .solve(&model, &base, &mut q.clone(), t)
                .map(|_| ())
                .map_err(|_| NO_ARM_POSTURE),
        })?;
        Ok((g, start.translation - pose.translation))
    }

    /// Every candidate refused for its path is a blocked grasp; refused by
    /// the arm, one with no arm posture. Either way the notes say why.
    #[test]
    fn a_grasp_whose_every_path_enters_the_object_is_blocked() {
        match search_refusing(FacePreference::Any, Some(PATH_THROUGH_OBJECT)) {
            Err(SearchFailure::Blocked(why)) => assert!(why.contains(PATH_THROUGH_OBJECT), "{why}"),
            other => panic!("{other:?}"),
        }
        match search_refusing(FacePreference::Any, Some(NO_ARM_POSTURE)) {
            Err(SearchFailure::NoArmPosture(why)) => assert!(why.contains(NO_ARM_POSTURE), "{why}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn task_preference_picks_the_face_kind() {
        let (top, _) = search(FacePreference::Top);
        assert!(
            top.preferred && top.face_normal.y > 0.99,
            "top face: {}",
            top.face_normal
        );
        let (side, to_hand) = search(FacePreference::Side);
        assert!(
            side.preferred && side.face_normal.y.abs() < 1e-3,
            "side face: {}",
            side.face_normal
        );
        let horizontal = Vec3::new(to_hand.x, 0.0, to_hand.z);
        assert!(
            side.face_normal.dot(horizontal) > -1e-3,
            "never the far side: {}",
            side.face_normal
        );
        // Without a preference the cheaper of the two wins.
        let (any, _) = search(FacePreference::Any);
        assert!(
            any.cost <= top.cost.min(side.cost) + 1e-6,
            "{} vs {} / {}",
            any.cost,
            top.cost,
            side.cost
        );
    }

    #[test]
    fn bottom_face_on_the_table_is_never_chosen() {
        for prefer in [FacePreference::Any, FacePreference::Side, FacePreference::Top] {
            let (g, _) = search(prefer);
            assert!(g.face_normal.y > -0.7, "{prefer:?}: {}", g.face_normal);
        }
    }

    /// The reach-path check: a 4 cm cube on the path, where the hand passes
    /// mid-reach, makes it fail; the same cube 40 cm aside, or on the
    /// final approach (which ends at the object by design), does not.
    #[test]
    fn a_reach_path_through_the_object_is_refused() {
        use crate::trajectory::{ReachSpec, Trajectory};
        let model = typical_adult(Side::Right);
        let start = crate::simulation::start_pose(&model, (0.25, 0.25), 0.0);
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
            kind: ShapeKind::Cuboid,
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
