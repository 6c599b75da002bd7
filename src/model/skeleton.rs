//! The kinematic skeleton of one arm and hand: joint definitions (offsets, rest
//! rotations, DOF axes and limits), ellipsoid segments, and forward kinematics
//! over a flat joint-angle state vector. Pure data and maths; no World.

use crate::error::GraspError;
use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::model::arm_solver::{ArmChain, ArmSolver, NotSrs};
use glam::{Quat, Vec3, Vec3A};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// Largest magnitude of any coordinate a skeleton, a sequence or an object
/// holds (joint offsets, segment and object positions, fingertips, the root
/// translation, reach-path points), metres.
pub const MAX_COORDINATE_M: f32 = 1000.0;
/// Largest dimension of a segment's or an object's shape (a semi-axis, half
/// extent, rounding radius, radius or half height), metres; every dimension
/// is also positive.
pub const MAX_DIMENSION_M: f32 = 1000.0;
/// Largest magnitude of a joint limit or a keyframe angle, radians: a turn.
pub const MAX_ANGLE_RAD: f32 = std::f32::consts::TAU;
/// How far the length of a rotation quaternion or of a DOF axis may be from 1.
pub const UNIT_TOLERANCE: f32 = 1e-3;
/// Most joints a skeleton may have.
pub const MAX_JOINTS: usize = 1024;
/// Most DOFs one joint may have (the packed tables hold three axes).
pub const MAX_JOINT_DOFS: usize = 3;

/// Which hand: the left is the right mirrored through the hand's local z = 0 plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    Right,
    Left,
}

/// The five digits, thumb first; named `thumb`, `index`, ... in files,
/// reports and the skeleton's joint names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Digit {
    Thumb,
    Index,
    Middle,
    Ring,
    Little,
}

impl Digit {
    pub const ALL: [Digit; 5] = [Digit::Thumb, Digit::Index, Digit::Middle, Digit::Ring, Digit::Little];
    pub const FINGERS: [Digit; 4] = [Digit::Index, Digit::Middle, Digit::Ring, Digit::Little];

    /// Row in the anthropometric tables.
    pub fn row(self) -> usize {
        self as usize
    }
}

crate::names::display_by_serde_name!(Digit);

/// The arm's DOFs, by what they do: the shoulder's pitch, yaw and roll (in
/// that order), the elbow's flexion, the forearm's supination and the
/// wrist's flexion and deviation. [`SkeletonModel::arm_dof`] gives each one's
/// state index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ArmDof {
    ShoulderPitch,
    ShoulderYaw,
    ShoulderRoll,
    ElbowFlex,
    ForearmSupination,
    WristFlex,
    WristDeviation,
}

impl ArmDof {
    /// Which arm joint (shoulder 0, elbow 1, wrist 2) and which of its DOFs.
    fn place(self) -> (usize, usize) {
        match self {
            ArmDof::ShoulderPitch => (0, 0),
            ArmDof::ShoulderYaw => (0, 1),
            ArmDof::ShoulderRoll => (0, 2),
            ArmDof::ElbowFlex => (1, 0),
            ArmDof::ForearmSupination => (2, 0),
            ArmDof::WristFlex => (2, 1),
            ArmDof::WristDeviation => (2, 2),
        }
    }
}

/// One rotational degree of freedom of a joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dof {
    /// Name in the state vector, e.g. "index_mcp_flex".
    pub name: String,
    /// Rotation axis, unit, in the joint's rest frame (after the parent's DOFs
    /// that come before it in `Joint::dofs`).
    pub axis: Vec3,
    /// Lower limit, radians.
    pub min: f32,
    /// Upper limit, radians.
    pub max: f32,
}

impl Dof {
    pub fn clamp(&self, angle: f32) -> f32 {
        angle.clamp(self.min, self.max)
    }

    /// How far `angle` lies inside the outer `fraction` of the range at
    /// either end, radians: positive near the lower limit, negative near
    /// the upper, 0 in between.
    pub fn into_margin(&self, angle: f32, fraction: f32) -> f32 {
        let margin = fraction * (self.max - self.min);
        (self.min + margin - angle).max(0.0) - (angle - (self.max - margin)).max(0.0)
    }
}

/// A joint of the skeleton: a frame placed at `offset` in its parent's frame,
/// turned by `rest`, then by each DOF in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDef {
    /// e.g. "index_pip".
    pub name: String,
    /// Index of the parent joint in `SkeletonModel::joints` (None for the root).
    pub parent: Option<usize>,
    /// Joint centre in the parent joint's frame, metres.
    pub offset: Vec3,
    /// Rest rotation relative to the parent frame.
    pub rest: Quat,
    /// Degrees of freedom, applied in this order (1..=3).
    pub dofs: Vec<Dof>,
    /// Index of this joint's first DOF in the state vector.
    pub first_dof: usize,
}

impl JointDef {
    /// Local pose for the given angles (radians, one per DOF).
    pub fn local_pose(&self, angles: &[f32]) -> Pose {
        let mut r = self.rest;
        for (dof, &a) in self.dofs.iter().zip(angles) {
            r *= Quat::from_axis_angle(dof.axis, a);
        }
        Pose::new(self.offset, r.normalize())
    }
}

/// What a segment is, for reports and contact bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SegmentKind {
    Palm,
    /// A digit's bone: 0 = proximal-most (thumb metacarpal, finger proximal
    /// phalanx), 1 = next, 2 = distal phalanx.
    Phalanx(Digit, u8),
}

/// A rigid solid attached to a joint: the palm or one phalanx.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentDef {
    /// e.g. "index_middle", "thumb_distal", "palm".
    pub name: String,
    pub kind: SegmentKind,
    /// Joint the segment moves with.
    pub joint: usize,
    /// Shape centre and axes in the joint's frame, metres.
    pub local: Pose,
    pub shape: ContactShape,
}

/// One digit's chain: its three joints proximal to distal, its three segments,
/// and the fingertip in the distal joint's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DigitChain {
    pub digit: Digit,
    /// [CMC, MCP, IP] for the thumb; [MCP, PIP, DIP] for a finger.
    pub joints: [usize; 3],
    /// Segment indices, proximal to distal.
    pub segments: [usize; 3],
    /// Fingertip in the distal joint's frame, metres.
    pub tip: Vec3,
}

/// A whole arm + hand: joints in topological order (parents first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkeletonModel {
    pub side: Side,
    pub joints: Vec<JointDef>,
    pub segments: Vec<SegmentDef>,
    pub digits: [DigitChain; 5],
    /// Index of the wrist joint (the hand's root).
    pub wrist: usize,
    /// Indices of the arm joints driven by IK (shoulder, elbow, wrist).
    pub arm_joints: [usize; 3],
    /// Palm segment index.
    pub palm: usize,
    /// Total number of DOFs (length of the state vector).
    pub dof_count: usize,
    /// `joints` and `segments` packed for the per-tick kinematics, built on
    /// first use (so a model built or deserialised any way has them), not
    /// serialised.
    #[serde(skip)]
    pub packed: PackedTables,
}

/// A model's packed joint and segment tables, its hand's reach from the
/// wrist ([`SkeletonModel::hand_reach`]) and its arm's closed-form solver
/// ([`SkeletonModel::arm_solver`]), built once from its definitions when
/// first read. Two models compare equal whatever their tables hold: the
/// tables follow from the definitions.
#[derive(Clone, Debug, Default)]
pub struct PackedTables(OnceLock<Tables>);

#[derive(Clone, Debug)]
struct Tables {
    joints: Vec<PackedJoint>,
    segments: Vec<PackedSegment>,
    hand_reach: f32,
    arm: Result<ArmSolver, NotSrs>,
}

impl PartialEq for PackedTables {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// What the per-tick poses and contact checks read of one segment, in one
/// block with the others: its joint, its pose in the joint's frame, its shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedSegment {
    pub local: Pose,
    pub shape: ContactShape,
    pub joint: u32,
}

/// What forward kinematics reads of one joint, in one block with the other
/// joints (no names, no heap block per joint): every tick walks the joints of
/// every hand, so this is what a large World streams through the cache.
///
/// The vectors are `Vec3A`, whose fourth lane is a copy of z: glam's SSE2
/// maths loads a `Vec3` as 16 bytes, and the 4 bytes after one here would be
/// `parent` or padding, which read as denormal floats and cost a microcode
/// assist in every multiply that ignores them (see [`Pose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedJoint {
    pub rest: Quat,
    pub offset: Vec3A,
    pub axes: [Vec3A; 3],
    /// Parent joint index, `u32::MAX` for the root.
    pub parent: u32,
    pub first_dof: u16,
    pub dof_count: u16,
}

impl SkeletonModel {
    /// The packed tables, built from `joints` and `segments` on first use.
    fn tables(&self) -> &Tables {
        self.packed.0.get_or_init(|| {
            let joints = self
                .joints
                .iter()
                .map(|def| {
                    let mut axes = [Vec3A::ZERO; 3];
                    for (a, dof) in axes.iter_mut().zip(&def.dofs) {
                        *a = dof.axis.into();
                    }
                    PackedJoint {
                        rest: def.rest,
                        offset: def.offset.into(),
                        parent: def.parent.map_or(u32::MAX, |p| p as u32),
                        first_dof: def.first_dof as u16,
                        dof_count: def.dofs.len() as u16,
                        axes,
                    }
                })
                .collect();
            let segments = self
                .segments
                .iter()
                .map(|s| PackedSegment {
                    local: s.local,
                    shape: s.shape,
                    joint: s.joint as u32,
                })
                .collect();
            Tables {
                joints,
                segments,
                hand_reach: self.reach_from(self.wrist),
                arm: self.arm_chain().and_then(|c| ArmSolver::new(&c)),
            }
        })
    }

    /// Segment `s` of the packed table.
    pub fn packed_segment(&self, s: usize) -> &PackedSegment {
        &self.tables().segments[s]
    }

    /// Local pose of joint `j` at the angles of state `q` (as
    /// [`JointDef::local_pose`], from the packed table).
    pub fn local_pose(&self, j: usize, q: &[f32]) -> Pose {
        let p = self.packed_joint(j);
        let first = usize::from(p.first_dof);
        let mut r = p.rest;
        for (axis, &a) in p.axes.iter().zip(&q[first..first + usize::from(p.dof_count)]) {
            r *= Quat::from_axis_angle(Vec3::from(*axis), a);
        }
        Pose::new(p.offset.into(), r.normalize())
    }

    /// Joint `j` of the packed table.
    pub fn packed_joint(&self, j: usize) -> &PackedJoint {
        &self.tables().joints[j]
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.joints
            .iter()
            .flat_map(|j| j.dofs.iter().enumerate().map(|(k, d)| (j.first_dof + k, d)))
            .find(|(_, d)| d.name == name)
            .map(|(i, _)| i)
    }

    /// State index of an arm DOF.
    pub fn arm_dof(&self, dof: ArmDof) -> usize {
        let (joint, k) = dof.place();
        self.joints[self.arm_joints[joint]].first_dof + k
    }

    /// State index of the flexion DOF of a digit's chain joint `k` (0 CMC or
    /// MCP, 1 MCP or PIP, 2 IP or DIP): the joint's last DOF.
    pub fn flexion_dof(&self, digit: Digit, k: usize) -> usize {
        let j = &self.joints[self.digits[digit.row()].joints[k]];
        j.first_dof + j.dofs.len() - 1
    }

    /// State index of the abduction DOF of a digit's chain joint `k`: the
    /// first DOF of a joint with two (a finger's MCP, the thumb's CMC and MCP).
    pub fn abduction_dof(&self, digit: Digit, k: usize) -> usize {
        let j = &self.joints[self.digits[digit.row()].joints[k]];
        debug_assert_eq!(j.dofs.len(), 2, "{} has no abduction DOF", j.name);
        j.first_dof
    }

    /// The DOF at state index `i`.
    pub fn dof(&self, i: usize) -> &Dof {
        // Joints are in state order, so the owner is the last joint whose first
        // DOF is at or before `i` (a joint without DOFs shares its first_dof
        // with the next one, so it is never the last such joint).
        let owner = self.joints.partition_point(|j| j.first_dof <= i);
        let j = &self.joints[owner.checked_sub(1).expect("dof index in range")];
        &j.dofs[i - j.first_dof]
    }

    /// All DOFs in state-vector order.
    pub fn dofs(&self) -> impl Iterator<Item = &Dof> {
        self.joints.iter().flat_map(|j| j.dofs.iter())
    }

    /// A bound on how far any segment at or after joint `root` (its
    /// descendants: joints come after their parents) reaches from that
    /// joint's origin, whatever the angles: along each segment's chain of
    /// joints, the offsets, the segment's place on its joint and its
    /// bounding radius, metres.
    pub fn reach_from(&self, root: usize) -> f32 {
        let mut chain = vec![0f32; self.joints.len()];
        for j in root + 1..self.joints.len() {
            if let Some(p) = self.joints[j].parent {
                chain[j] = chain[p] + self.joints[j].offset.length();
            }
        }
        self.segments
            .iter()
            .filter(|s| s.joint >= root)
            .map(|s| chain[s.joint] + s.local.translation.length() + s.shape.bounding_radius())
            .fold(0.0, f32::max)
    }

    /// A bound on how far any part of the hand reaches from the wrist,
    /// whatever its angles ([`SkeletonModel::reach_from`] the wrist, found
    /// once per model), metres.
    pub fn hand_reach(&self) -> f32 {
        self.tables().hand_reach
    }

    /// The arm as the closed-form solver reads it, or why it is not an
    /// S-R-S chain (three DOFs at the shoulder, one at the elbow, three at
    /// the wrist, rests identity).
    pub fn arm_chain(&self) -> Result<ArmChain, NotSrs> {
        let [s, e, w] = self.arm_joints.map(|j| &self.joints[j]);
        for (j, n) in [(s, 3), (e, 1), (w, 3)] {
            if j.dofs.len() != n || j.rest != Quat::IDENTITY {
                return Err(NotSrs(format!(
                    "joint {} has {} DOFs (needs {n}) and rest {:?}",
                    j.name,
                    j.dofs.len(),
                    j.rest
                )));
            }
        }
        let dofs = [(s, 0), (s, 1), (s, 2), (e, 0), (w, 0), (w, 1), (w, 2)];
        Ok(ArmChain {
            shoulder_offset: s.offset,
            shoulder: [0, 1, 2].map(|i| s.dofs[i].axis),
            upper_arm: e.offset,
            elbow: e.dofs[0].axis,
            forearm: w.offset,
            wrist: [0, 1, 2].map(|i| w.dofs[i].axis),
            limits: dofs.map(|(j, i)| (j.dofs[i].min, j.dofs[i].max)),
            dofs: dofs.map(|(j, i)| j.first_dof + i),
            lateral_z: if self.side == Side::Right { 1.0 } else { -1.0 },
        })
    }

    /// The arm's closed-form inverse kinematics, or why this arm has none.
    pub fn arm_solver(&self) -> Result<&ArmSolver, &NotSrs> {
        self.tables().arm.as_ref()
    }

    /// A bound on how far any segment reaches from the skeleton's base (the
    /// root joint's offset, then [`SkeletonModel::reach_from`] the root), metres.
    pub fn reach_from_base(&self) -> f32 {
        self.joints
            .first()
            .map_or(0.0, |r| r.offset.length() + self.reach_from(0))
    }

    /// A state vector of zeros (arm straight forward, hand flat), clamped into limits.
    pub fn neutral_state(&self) -> Vec<f32> {
        self.dofs().map(|d| d.clamp(0.0)).collect()
    }

    /// Angles of joint `j` within the state vector.
    pub fn joint_angles<'a>(&self, j: usize, q: &'a [f32]) -> &'a [f32] {
        let def = &self.joints[j];
        &q[def.first_dof..def.first_dof + def.dofs.len()]
    }

    /// World poses of all joints, given the skeleton root's world pose `base`.
    pub fn joint_poses(&self, base: &Pose, q: &[f32], out: &mut Vec<Pose>) {
        out.clear();
        for j in 0..self.joints.len() {
            let parent = match self.packed_joint(j).parent {
                u32::MAX => *base,
                p => out[p as usize],
            };
            out.push(parent.mul(&self.local_pose(j, q)));
        }
    }

    /// World pose of a segment given its joint's world pose.
    pub fn segment_pose(&self, s: usize, joint_poses: &[Pose]) -> Pose {
        let seg = self.packed_segment(s);
        joint_poses[seg.joint as usize].mul(&seg.local)
    }

    /// World position of a digit's tip.
    pub fn tip_position(&self, digit: Digit, joint_poses: &[Pose]) -> Vec3 {
        let chain = &self.digits[digit.row()];
        joint_poses[chain.joints[2]].transform_point(chain.tip)
    }

    /// Poses of the joints of the wrist's subtree for a given wrist world pose,
    /// written into `out` at their joint indices (other entries untouched).
    /// Lets the grasp algorithms move fingers without re-running the arm.
    pub fn hand_poses_from_wrist(&self, wrist_pose: &Pose, q: &[f32], out: &mut [Pose]) {
        out[self.wrist] = *wrist_pose;
        for j in self.wrist + 1..self.joints.len() {
            let p = self.packed_joint(j).parent;
            if p != u32::MAX {
                out[j] = out[p as usize].mul(&self.local_pose(j, q));
            }
        }
    }

    /// Farthest extent along `dir` (unit, same frame as `joint_poses`) of the given segments, metres.
    pub fn reach_along(&self, joint_poses: &[Pose], segments: impl IntoIterator<Item = usize>, dir: Vec3) -> f32 {
        segments
            .into_iter()
            .map(|s| {
                self.segments[s]
                    .shape
                    .support_point(&self.segment_pose(s, joint_poses), dir)
                    .dot(dir)
            })
            .fold(f32::MIN, f32::max)
    }

    /// How far the palm reaches from the wrist origin along `dir` (hand frame, unit), metres.
    pub fn palm_extent(&self, dir: Vec3) -> f32 {
        let palm = &self.segments[self.palm];
        palm.shape.support_point(&palm.local, dir).dot(dir)
    }

    /// Palm breadth (radio-ulnar), metres: the W of the thesis's VF2 quarters.
    pub fn palm_width(&self) -> f32 {
        self.palm_extent(Vec3::Z) + self.palm_extent(-Vec3::Z)
    }

    /// The joint tree: each joint's children and the root joints, in joint order.
    pub fn joint_tree(&self) -> (Vec<Vec<usize>>, Vec<usize>) {
        let mut children = vec![Vec::new(); self.joints.len()];
        let mut roots = Vec::new();
        for (j, def) in self.joints.iter().enumerate() {
            match def.parent {
                Some(p) => children[p].push(j),
                None => roots.push(j),
            }
        }
        (children, roots)
    }

    /// State indices of the arm DOFs (shoulder, elbow, wrist): `0..n`.
    pub fn arm_dofs(&self) -> std::ops::Range<usize> {
        let w = &self.joints[self.wrist];
        0..w.first_dof + w.dofs.len()
    }

    /// State indices of the digits' DOFs (everything past the wrist).
    pub fn digit_dof_range(&self) -> std::ops::Range<usize> {
        self.arm_dofs().end..self.dof_count
    }

    /// State indices of one digit's DOFs.
    pub fn digit_dofs(&self, digit: Digit) -> std::ops::Range<usize> {
        let chain = &self.digits[digit.row()];
        let last = &self.joints[chain.joints[2]];
        self.joints[chain.joints[0]].first_dof..last.first_dof + last.dofs.len()
    }

    /// The digit whose chain holds state index `i`.
    pub fn digit_of_dof(&self, i: usize) -> Option<Digit> {
        Digit::ALL.into_iter().find(|&d| self.digit_dofs(d).contains(&i))
    }

    /// Number of DOFs of the hand proper (wrist and below).
    pub fn hand_dof_count(&self) -> usize {
        self.joints[self.wrist..].iter().map(|j| j.dofs.len()).sum()
    }

    /// Count of state entries outside their limits by more than `tol` radians.
    pub fn limit_violations(&self, q: &[f32], tol: f32) -> usize {
        self.dofs()
            .zip(q)
            .filter(|(d, a)| **a < d.min - tol || **a > d.max + tol)
            .count()
    }
}

/// The rules every number of a skeleton, a sequence or an object is checked
/// by, each broken rule an error naming the file, the field and the bound.
#[derive(Clone, Copy)]
pub(crate) struct Checker<'a> {
    pub(crate) origin: &'a str,
}

impl Checker<'_> {
    pub(crate) fn broken(&self, field: impl Into<String>, rule: impl Into<String>) -> GraspError {
        GraspError::invalid(self.origin, field, rule)
    }

    /// Ok when `ok`, else the field broken with the rule `rule` gives.
    fn require(&self, ok: bool, field: &str, rule: impl FnOnce() -> String) -> Result<(), GraspError> {
        if ok { Ok(()) } else { Err(self.broken(field, rule())) }
    }

    /// `v` finite and within `[lo, hi]` (in `unit`).
    pub(crate) fn number(&self, field: &str, v: f32, (lo, hi): (f32, f32), unit: &str) -> Result<(), GraspError> {
        self.require(v.is_finite() && (lo..=hi).contains(&v), field, || {
            format!("must be a finite number of {unit} in [{lo}, {hi}], got {v}")
        })
    }

    /// An angle: finite and within [`MAX_ANGLE_RAD`] either way.
    pub(crate) fn angle(&self, field: &str, v: f32) -> Result<(), GraspError> {
        self.require(v.is_finite() && v.abs() <= MAX_ANGLE_RAD, field, || {
            format!("must be a finite angle within +-{MAX_ANGLE_RAD:.4} rad (a turn), got {v}")
        })
    }

    /// `v` finite, positive and at most `max` (in `unit`).
    pub(crate) fn positive(&self, field: &str, v: f32, max: f32, unit: &str) -> Result<(), GraspError> {
        self.require(v.is_finite() && v > 0.0 && v <= max, field, || {
            format!("must be a positive finite number of {unit} up to {max}, got {v}")
        })
    }

    /// A position: every coordinate finite and within [`MAX_COORDINATE_M`].
    pub(crate) fn point(&self, field: &str, p: Vec3) -> Result<(), GraspError> {
        self.require(
            p.is_finite() && p.abs().max_element() <= MAX_COORDINATE_M,
            field,
            || format!("each coordinate must be finite and within +-{MAX_COORDINATE_M} m, got {p}"),
        )
    }

    /// Finite and of length 1 to within [`UNIT_TOLERANCE`]; `what` names
    /// the kind of value for the rule.
    fn unit(
        &self,
        field: &str,
        finite: bool,
        length: f32,
        what: &str,
        got: impl std::fmt::Display,
    ) -> Result<(), GraspError> {
        self.require(finite && (1.0 - length).abs() <= UNIT_TOLERANCE, field, || {
            format!("must be a unit {what} to within {UNIT_TOLERANCE}), got {got} of length {length}")
        })
    }

    /// A rotation: a unit quaternion to within [`UNIT_TOLERANCE`].
    pub(crate) fn rotation(&self, field: &str, q: Quat) -> Result<(), GraspError> {
        self.unit(field, q.is_finite(), q.length(), "quaternion (x, y, z, w; length 1", q)
    }

    /// A direction: a unit vector to within [`UNIT_TOLERANCE`].
    pub(crate) fn axis(&self, field: &str, v: Vec3) -> Result<(), GraspError> {
        self.unit(field, v.is_finite(), v.length(), "vector (length 1", v)
    }

    /// A pose: its translation a position, its rotation unit.
    pub(crate) fn pose(&self, field: &str, pose: &Pose) -> Result<(), GraspError> {
        self.point(&format!("{field}.translation"), pose.translation)?;
        self.rotation(&format!("{field}.rotation"), pose.rotation)
    }

    /// A shape: every dimension positive, finite and at most [`MAX_DIMENSION_M`].
    pub(crate) fn shape(&self, field: &str, shape: &ContactShape) -> Result<(), GraspError> {
        let xyz = |name: &'static str, v: Vec3| [(name, 'x', v.x), (name, 'y', v.y), (name, 'z', v.z)];
        let dimensions: Vec<(&str, char, f32)> = match *shape {
            ContactShape::Ellipsoid { semi_axes } => xyz("semi_axes", semi_axes).to_vec(),
            ContactShape::RoundBox { half_extents, radius } => {
                let mut d = xyz("half_extents", half_extents).to_vec();
                d.push(("radius", ' ', radius));
                d
            }
            ContactShape::Cylinder { radius, half_height } => {
                vec![("radius", ' ', radius), ("half_height", ' ', half_height)]
            }
            ContactShape::Cuboid { half_extents } => xyz("half_extents", half_extents).to_vec(),
            ContactShape::Sphere { radius } => vec![("radius", ' ', radius)],
        };
        for (name, lane, v) in dimensions {
            let f = match lane {
                ' ' => format!("{field}.{name}"),
                l => format!("{field}.{name}.{l}"),
            };
            self.positive(&f, v, MAX_DIMENSION_M, "metres")?;
        }
        Ok(())
    }

    /// `i` an index into a list of `len` `what`.
    pub(crate) fn index(&self, field: &str, i: usize, len: usize, what: &str) -> Result<(), GraspError> {
        self.require(i < len, field, || {
            let range = match len {
                0 => format!("there are no {what}"),
                n => format!("0 to {}", n - 1),
            };
            format!("must index one of the {len} {what} ({range}), got {i}")
        })
    }

    /// A name written into exported files (a BVH joint, a glTF node):
    /// non-empty, without spaces or control characters.
    pub(crate) fn name(&self, field: &str, name: &str) -> Result<(), GraspError> {
        let ok = !name.is_empty() && !name.chars().any(|c| c.is_whitespace() || c.is_control());
        self.require(ok, field, || {
            format!("must be a non-empty name without spaces or control characters, got {name:?}")
        })
    }
}

impl SkeletonModel {
    /// Checks everything a model read from a file holds, naming fields
    /// below `prefix` (`skeleton.joints[3].parent`): 1 to [`MAX_JOINTS`]
    /// joints, parents before their children (so no cycles) and only the
    /// first joint a root; each joint's `first_dof` the running sum of the
    /// DOFs before it and `dof_count` their total; every number finite and
    /// within its bound (see [`Checker`]), rotations and DOF axes unit,
    /// limits ordered; every index (a segment's joint, the digits' joints
    /// and segments, the wrist, the arm joints, the palm) in range.
    pub fn check(&self, origin: &str, prefix: &str) -> Result<(), GraspError> {
        let c = Checker { origin };
        let f = |name: &str| format!("{prefix}.{name}");
        let n = self.joints.len();
        if !(1..=MAX_JOINTS).contains(&n) {
            return Err(c.broken(f("joints"), format!("must hold 1 to {MAX_JOINTS} joints, got {n}")));
        }
        let mut dofs = 0;
        for (j, def) in self.joints.iter().enumerate() {
            self.check_joint(&c, &f(&format!("joints[{j}]")), j, dofs)?;
            dofs += def.dofs.len();
        }
        if self.dof_count != dofs {
            return Err(c.broken(
                f("dof_count"),
                format!(
                    "must equal the number of DOFs of the joints, {dofs}, got {}",
                    self.dof_count
                ),
            ));
        }
        for (s, seg) in self.segments.iter().enumerate() {
            let g = |name: &str| f(&format!("segments[{s}].{name}"));
            c.index(&g("joint"), seg.joint, n, "joints")?;
            c.pose(&g("local"), &seg.local)?;
            c.shape(&g("shape"), &seg.shape)?;
        }
        let segments = self.segments.len();
        for (d, chain) in self.digits.iter().enumerate() {
            let g = |name: &str| f(&format!("digits[{d}].{name}"));
            if chain.digit != Digit::ALL[d] {
                return Err(c.broken(
                    g("digit"),
                    format!(
                        "must be {} (the digits in the order thumb, index, middle, ring, little), got {}",
                        Digit::ALL[d],
                        chain.digit
                    ),
                ));
            }
            for k in 0..3 {
                c.index(&g(&format!("joints[{k}]")), chain.joints[k], n, "joints")?;
                c.index(&g(&format!("segments[{k}]")), chain.segments[k], segments, "segments")?;
            }
            c.point(&g("tip"), chain.tip)?;
        }
        c.index(&f("wrist"), self.wrist, n, "joints")?;
        for (k, &j) in self.arm_joints.iter().enumerate() {
            c.index(&f(&format!("arm_joints[{k}]")), j, n, "joints")?;
        }
        c.index(&f("palm"), self.palm, segments, "segments")
    }

    /// Joint `j`, named `field`, whose DOFs start at state index `first`.
    fn check_joint(&self, c: &Checker, field: &str, j: usize, first: usize) -> Result<(), GraspError> {
        let def = &self.joints[j];
        let f = |name: &str| format!("{field}.{name}");
        c.name(&f("name"), &def.name)?;
        if self.joints[..j].iter().any(|o| o.name == def.name) {
            return Err(c.broken(f("name"), format!("duplicate joint name {:?}", def.name)));
        }
        match (j, def.parent) {
            (0, None) => {}
            (0, Some(p)) => {
                return Err(c.broken(
                    f("parent"),
                    format!(
                        "the first joint must be the root (None): parents come before their children, got Some({p})"
                    ),
                ));
            }
            (_, None) => {
                return Err(c.broken(
                    f("parent"),
                    "only the first joint may be the root (exactly one root), got None",
                ));
            }
            (_, Some(p)) if p >= j => {
                return Err(c.broken(
                    f("parent"),
                    format!(
                        "must be a joint before this one (parents come before their children, 0 to {}), got Some({p})",
                        j - 1
                    ),
                ));
            }
            (_, Some(_)) => {}
        }
        c.point(&f("offset"), def.offset)?;
        c.rotation(&f("rest"), def.rest)?;
        if def.dofs.len() > MAX_JOINT_DOFS {
            return Err(c.broken(
                f("dofs"),
                format!("must hold at most {MAX_JOINT_DOFS} DOFs, got {}", def.dofs.len()),
            ));
        }
        for (k, dof) in def.dofs.iter().enumerate() {
            let g = |name: &str| f(&format!("dofs[{k}].{name}"));
            c.name(&g("name"), &dof.name)?;
            c.axis(&g("axis"), dof.axis)?;
            c.angle(&g("min"), dof.min)?;
            c.angle(&g("max"), dof.max)?;
            if dof.min > dof.max {
                return Err(c.broken(
                    g("max"),
                    format!("must be at least min ({} rad), got {} rad", dof.min, dof.max),
                ));
            }
        }
        if def.first_dof != first {
            return Err(c.broken(
                f("first_dof"),
                format!(
                    "must be {first}, the number of DOFs of the joints before it, got {}",
                    def.first_dof
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::{ArmDimensions, HandDimensions, build_skeleton};

    /// Every skeleton the builder makes passes the check a loaded one must,
    /// whatever its size and side (the batch's range of hands and beyond).
    #[test]
    fn every_built_skeleton_passes_the_check() {
        for side in [Side::Right, Side::Left] {
            for (length, breadth) in [(0.15, 0.065), (0.19, 0.085), (0.23, 0.11)] {
                let m = build_skeleton(&HandDimensions { length, breadth }, &ArmDimensions::TYPICAL_ADULT, side);
                m.check("built", "skeleton").unwrap();
            }
        }
    }

    /// A check names the field below the prefix it is given.
    #[test]
    fn the_check_names_fields_below_its_prefix() {
        let mut m = crate::model::hand::typical_adult(Side::Right);
        m.joints[5].parent = Some(5);
        let err = m.check("m.ron", "hands[2].model").unwrap_err().to_string();
        assert!(err.starts_with("m.ron: hands[2].model.joints[5].parent: "), "{err}");
    }
}
