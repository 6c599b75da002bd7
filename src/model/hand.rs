//! Builds the arm + hand skeleton of one person from hand length, hand breadth,
//! arm lengths and side, using the tables in `anthropometry`. Hand frame
//! (wrist joint): +x distal along metacarpal III, +y dorsal, palm normal -y,
//! radial side -z for a right hand (+z for a left), origin at the distal wrist crease.

use crate::geometry::contact::{ContactShape, SeparatingAxis, penetration_depth};
use crate::geometry::pose::Pose;
use crate::model::anthropometry::{self as anth, limits_deg as lim};
use crate::model::skeleton::{Digit, DigitChain, Dof, JointDef, SegmentDef, SegmentKind, Side, SkeletonModel};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// External hand measurements, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandDimensions {
    /// Hand length HL: distal wrist crease to the tip of the middle finger, metres.
    pub length: f32,
    /// Hand breadth HB: across the metacarpal heads II..V, metres.
    pub breadth: f32,
}

impl HandDimensions {
    /// A typical adult hand: HL 0.19 m, HB 0.085 m (reference tables).
    pub const TYPICAL_ADULT: HandDimensions = HandDimensions {
        length: 0.19,
        breadth: 0.085,
    };
}

/// Arm segment lengths, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmDimensions {
    /// Shoulder to elbow centre, metres.
    pub upper_arm: f32,
    /// Elbow centre to the distal wrist crease, metres.
    pub forearm: f32,
}

impl ArmDimensions {
    /// A typical adult arm: upper arm 0.30 m, forearm 0.25 m.
    pub const TYPICAL_ADULT: ArmDimensions = ArmDimensions {
        upper_arm: 0.30,
        forearm: 0.25,
    };
}

/// Rest angle of the thumb in the palm plane, radial of the distal axis, in the
/// initial posture (thumb extended and abducted; thesis section 3.3).
pub(crate) const THUMB_REST_RADIAL_DEG: f32 = 70.0;

/// Mirror a right-hand quantity into the left hand (reflection z -> -z).
struct Mirror(f32);

impl Mirror {
    fn point(&self, p: Vec3) -> Vec3 {
        Vec3::new(p.x, p.y, self.0 * p.z)
    }
    /// Rotation axes are pseudo-vectors: a reflection maps axis a to -(M a).
    fn axis(&self, a: Vec3) -> Vec3 {
        if self.0 > 0.0 { a } else { -Vec3::new(a.x, a.y, -a.z) }
    }
    fn rotation(&self, q: Quat) -> Quat {
        if self.0 > 0.0 {
            q
        } else {
            Quat::from_xyzw(-q.x, -q.y, q.z, q.w)
        }
    }
}

fn dof(name: String, axis: Vec3, limits_deg: [f32; 2]) -> Dof {
    Dof {
        name,
        axis: axis.normalize(),
        min: limits_deg[0].to_radians(),
        max: limits_deg[1].to_radians(),
    }
}

struct Builder {
    mirror: Mirror,
    joints: Vec<JointDef>,
    segments: Vec<SegmentDef>,
    dof_count: usize,
}

impl Builder {
    /// Adds a joint; offsets, axes and rest rotations are given for the right hand.
    fn joint(&mut self, name: &str, parent: Option<usize>, offset: Vec3, rest: Quat, dofs: Vec<Dof>) -> usize {
        let dofs: Vec<Dof> = dofs
            .into_iter()
            .map(|d| Dof {
                axis: self.mirror.axis(d.axis),
                ..d
            })
            .collect();
        let first_dof = self.dof_count;
        self.dof_count += dofs.len();
        self.joints.push(JointDef {
            name: name.to_string(),
            parent,
            offset: self.mirror.point(offset),
            rest: self.mirror.rotation(rest),
            dofs,
            first_dof,
        });
        self.joints.len() - 1
    }

    fn segment(&mut self, name: String, kind: SegmentKind, joint: usize, centre: Vec3, shape: ContactShape) -> usize {
        self.segments.push(SegmentDef {
            name,
            kind,
            joint,
            local: Pose::from_translation(self.mirror.point(centre)),
            shape,
        });
        self.segments.len() - 1
    }
}

/// Ellipsoid semi-axes of one bone of length `len` (metres), digit row `row`, bone `k`.
fn bone_shape(hand: &HandDimensions, digit: Digit, k: usize, len: f32) -> ContactShape {
    let row = digit.row();
    let c = anth::SEMI_DEPTH_HB[row][k] * hand.breadth;
    let b = if k == 2 {
        anth::DISTAL_SEMI_BREADTH_HB[row] * hand.breadth
    } else {
        let ratio = anth::BREADTH_OVER_DEPTH[usize::from(digit != Digit::Thumb)];
        ratio * c
    };
    let a = 0.5 * len + 0.5 * anth::ELLIPSOID_OVERLAP_B * b;
    ContactShape::Ellipsoid {
        semi_axes: Vec3::new(a, c, b),
    }
}

/// Half-thickness of the palm, metres: mean metacarpal semi-depth.
pub(crate) fn palm_half_depth(hand: &HandDimensions) -> f32 {
    let m = &anth::METACARPAL_SEMI_DEPTH_HB;
    m.iter().sum::<f32>() / m.len() as f32 * hand.breadth
}

/// The skeleton of a typical adult ([`HandDimensions::TYPICAL_ADULT`],
/// [`ArmDimensions::TYPICAL_ADULT`]).
pub fn typical_adult(side: Side) -> SkeletonModel {
    build_skeleton(&HandDimensions::TYPICAL_ADULT, &ArmDimensions::TYPICAL_ADULT, side)
}

/// Builds the 7-DOF arm and 24-DOF hand (thesis fig. 4.3). The skeleton's root
/// is the shoulder; its world pose is given separately when posing.
pub fn build_skeleton(hand: &HandDimensions, arm: &ArmDimensions, side: Side) -> SkeletonModel {
    let mut b = Builder {
        mirror: Mirror(if side == Side::Right { 1.0 } else { -1.0 }),
        joints: Vec::new(),
        segments: Vec::new(),
        dof_count: 0,
    };
    let [shoulder, elbow, wrist] = b.arm(arm);
    let palm = b.palm(hand, wrist);
    let chains: Vec<DigitChain> = Digit::ALL.into_iter().map(|d| b.digit(hand, wrist, d)).collect();
    let digits: [DigitChain; 5] = chains.try_into().expect("five digits");
    SkeletonModel {
        side,
        joints: b.joints,
        segments: b.segments,
        digits,
        wrist,
        arm_joints: [shoulder, elbow, wrist],
        palm,
        dof_count: b.dof_count,
        packed: Default::default(),
    }
}

/// Radio-ulnar place of a digit's base joint in the hand frame, metres
/// (right hand: radial is -z).
fn base_z(hand: &HandDimensions, d: Digit) -> f32 {
    -anth::BASE_RADIOULNAR[d.row()] * anth::RADIOULNAR_SCALE_HB * hand.breadth
}

impl Builder {
    /// The arm's shoulder, elbow and wrist joints. Right-hand conventions:
    /// zero = arm straight forward along +x, palm down. The shoulder turns
    /// in pitch first: the pitch-yaw-roll order's Euler pole (yaw = +-90
    /// degrees, the arm along the lateral axis) is outside the yaw limits,
    /// where a yaw-first order has it at the hanging arm.
    fn arm(&mut self, arm: &ArmDimensions) -> [usize; 3] {
        let shoulder = self.joint(
            "shoulder",
            None,
            Vec3::ZERO,
            Quat::IDENTITY,
            vec![
                dof("shoulder_pitch".into(), Vec3::Z, lim::SHOULDER_PITCH),
                dof("shoulder_yaw".into(), Vec3::Y, lim::SHOULDER_YAW),
                dof("shoulder_roll".into(), Vec3::X, lim::SHOULDER_ROLL),
            ],
        );
        let elbow = self.joint(
            "elbow",
            Some(shoulder),
            Vec3::new(arm.upper_arm, 0.0, 0.0),
            Quat::IDENTITY,
            vec![dof("elbow_flex".into(), Vec3::Z, lim::ELBOW_FLEX)],
        );
        let wrist = self.joint(
            "wrist",
            Some(elbow),
            Vec3::new(arm.forearm, 0.0, 0.0),
            Quat::IDENTITY,
            vec![
                dof("forearm_supination".into(), Vec3::X, lim::FOREARM_SUPINATION),
                dof("wrist_flex".into(), -Vec3::Z, lim::WRIST_FLEX),
                dof("wrist_deviation".into(), Vec3::Y, lim::WRIST_DEVIATION),
            ],
        );
        [shoulder, elbow, wrist]
    }

    /// The palm: a rounded box from the wrist crease to the MCP III row,
    /// spanning the finger bases radio-ulnarly (the thesis's polygonal palm).
    fn palm(&mut self, hand: &HandDimensions, wrist: usize) -> usize {
        let hb = hand.breadth;
        let hd = palm_half_depth(hand);
        let index_half_b = anth::BREADTH_OVER_DEPTH[1] * anth::SEMI_DEPTH_HB[1][0] * hb;
        let little_half_b = anth::BREADTH_OVER_DEPTH[1] * anth::SEMI_DEPTH_HB[4][0] * hb;
        let z_radial = base_z(hand, Digit::Index) - index_half_b;
        let z_ulnar = base_z(hand, Digit::Little) + little_half_b;
        let palm_len = anth::BASE_AXIAL_HL[Digit::Middle.row()] * hand.length;
        let radius = PALM_EDGE_RADIUS_OF_HALF_DEPTH * hd;
        let half = Vec3::new(
            0.5 * palm_len - radius,
            hd - radius,
            0.5 * (z_ulnar - z_radial) - radius,
        );
        self.segment(
            "palm".into(),
            SegmentKind::Palm,
            wrist,
            Vec3::new(0.5 * palm_len, 0.0, 0.5 * (z_ulnar + z_radial)),
            ContactShape::RoundBox {
                half_extents: half,
                radius,
            },
        )
    }

    /// One digit's three joints and bones, from the wrist: the thumb's CMC,
    /// MCP and IP (its metacarpal, proximal and distal bones), a finger's
    /// MCP, PIP and DIP (its three phalanges).
    fn digit(&mut self, hand: &HandDimensions, wrist: usize, digit: Digit) -> DigitChain {
        let row = digit.row();
        let lens = anth::SEGMENT_LENGTH_HL[row].map(|f| f * hand.length);
        let (names, dofs, base_y, rest) = digit_joints(hand, digit);
        let base = Vec3::new(anth::BASE_AXIAL_HL[row] * hand.length, base_y, base_z(hand, digit));
        let offsets = [base, Vec3::new(lens[0], 0.0, 0.0), Vec3::new(lens[1], 0.0, 0.0)];
        let rests = [rest, Quat::IDENTITY, Quat::IDENTITY];
        let bone_names = if digit == Digit::Thumb {
            ["metacarpal", "proximal", "distal"]
        } else {
            ["proximal", "middle", "distal"]
        };
        let mut joints = [0usize; 3];
        let mut segments = [0usize; 3];
        let mut parent = wrist;
        for (k, dofs) in dofs.into_iter().enumerate() {
            let j = self.joint(
                &format!("{digit}_{}", names[k]),
                Some(parent),
                offsets[k],
                rests[k],
                dofs,
            );
            let shape = bone_shape(hand, digit, k, lens[k]);
            segments[k] = self.segment(
                format!("{digit}_{}", bone_names[k]),
                SegmentKind::Phalanx(digit, k as u8),
                j,
                Vec3::new(0.5 * lens[k], 0.0, 0.0),
                shape,
            );
            joints[k] = j;
            parent = j;
        }
        DigitChain {
            digit,
            joints,
            segments,
            tip: Vec3::new(lens[2], 0.0, 0.0),
        }
    }
}

/// A digit's joint names, their DOFs (right-hand axes), its base joint's
/// dorsal offset and rest rotation.
fn digit_joints(hand: &HandDimensions, digit: Digit) -> ([&'static str; 3], [Vec<Dof>; 3], f32, Quat) {
    if digit == Digit::Thumb {
        let rest = Quat::from_rotation_y(THUMB_REST_RADIAL_DEG.to_radians());
        // Palmar abduction turns about the palm's distal axis (-x for a right
        // hand moves the radial thumb volar); expressed in the rest frame.
        let abd_axis = rest.conjugate() * -Vec3::X;
        return (
            ["cmc", "mcp", "ip"],
            [
                vec![
                    dof(format!("{digit}_cmc_abd"), abd_axis, lim::THUMB_CMC_ABD),
                    dof(format!("{digit}_cmc_flex"), -Vec3::Y, lim::THUMB_CMC_FLEX),
                ],
                vec![
                    dof(format!("{digit}_mcp_abd"), Vec3::Z, lim::THUMB_MCP_ABD),
                    dof(format!("{digit}_mcp_flex"), -Vec3::Y, lim::THUMB_MCP_FLEX),
                ],
                vec![dof(format!("{digit}_ip_flex"), -Vec3::Y, lim::THUMB_IP_FLEX)],
            ],
            -0.5 * palm_half_depth(hand),
            rest,
        );
    }
    // Abduction = away from the middle finger; the middle finger's positive is radial.
    let abd = if matches!(digit, Digit::Index | Digit::Middle) {
        Vec3::Y
    } else {
        -Vec3::Y
    };
    (
        ["mcp", "pip", "dip"],
        [
            vec![
                dof(format!("{digit}_mcp_abd"), abd, lim::FINGER_MCP_ABD),
                dof(format!("{digit}_mcp_flex"), -Vec3::Z, lim::FINGER_MCP_FLEX),
            ],
            vec![dof(format!("{digit}_pip_flex"), -Vec3::Z, lim::FINGER_PIP_FLEX)],
            vec![dof(format!("{digit}_dip_flex"), -Vec3::Z, lim::FINGER_DIP_FLEX)],
        ],
        0.0,
        Quat::IDENTITY,
    )
}

/// The palm's edges are rounded by this fraction of its half-depth.
const PALM_EDGE_RADIUS_OF_HALF_DEPTH: f32 = 0.6;

/// Clearance of the lowest segment above the table in the start posture, metres.
pub const START_CLEARANCE_M: f32 = 0.0005;

/// Start wrist pose: palm down, fingers along `yaw`, lowest segment just above the table.
pub fn start_pose(model: &SkeletonModel, xz: (f32, f32), yaw: f32) -> Pose {
    let rotation = Quat::from_rotation_y(yaw);
    let wrist = Pose::new(Vec3::new(xz.0, 0.0, xz.1), rotation);
    let q = model.neutral_state();
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    model.hand_poses_from_wrist(&wrist, &q, &mut poses);
    let lowest = -model.reach_along(&poses, 0..model.segments.len(), -Vec3::Y);
    Pose::new(Vec3::new(xz.0, START_CLEARANCE_M - lowest, xz.1), rotation)
}

/// How far the hand at `wrist`, its digits at `q`, lies inside `shape` at
/// `pose`: the deepest segment's penetration, metres (0 when every segment
/// is clear of it or touches it).
pub fn hand_depth_in(model: &SkeletonModel, wrist: &Pose, q: &[f32], shape: &ContactShape, pose: &Pose) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    model.hand_poses_from_wrist(wrist, q, &mut poses);
    let mut axes = vec![SeparatingAxis::default(); model.segments.len()];
    deepest_in(model, &poses, shape, pose, &mut axes)
}

/// The deepest penetration of any segment of the hand at joint `poses` into
/// `shape` at `pose`, metres (0 when clear); `axes` caches each segment's
/// last separating axis.
pub(crate) fn deepest_in(
    model: &SkeletonModel,
    poses: &[Pose],
    shape: &ContactShape,
    pose: &Pose,
    axes: &mut [SeparatingAxis],
) -> f32 {
    (0..model.segments.len())
        .map(|s| {
            penetration_depth(
                &model.segments[s].shape,
                &model.segment_pose(s, poses),
                shape,
                pose,
                &mut axes[s],
            )
        })
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::skeleton::ArmDof;

    /// The typed DOF lookups planning uses resolve to the DOFs of those
    /// names, at the same state indices on both sides and every hand size.
    #[test]
    fn typed_dof_lookups_name_the_same_dofs_on_every_hand() {
        let arm = [
            (ArmDof::ShoulderPitch, "shoulder_pitch"),
            (ArmDof::ShoulderYaw, "shoulder_yaw"),
            (ArmDof::ShoulderRoll, "shoulder_roll"),
            (ArmDof::ElbowFlex, "elbow_flex"),
            (ArmDof::ForearmSupination, "forearm_supination"),
            (ArmDof::WristFlex, "wrist_flex"),
            (ArmDof::WristDeviation, "wrist_deviation"),
        ];
        let reference = typical_adult(Side::Right);
        for side in [Side::Right, Side::Left] {
            for (length, breadth) in [(0.15, 0.07), (0.19, 0.085), (0.22, 0.10)] {
                let m = build_skeleton(&HandDimensions { length, breadth }, &ArmDimensions::TYPICAL_ADULT, side);
                for (dof, name) in arm {
                    assert_eq!(m.dof(m.arm_dof(dof)).name, name, "{side:?} HL {length}");
                    assert_eq!(m.arm_dof(dof), reference.arm_dof(dof), "{side:?} HL {length} {name}");
                }
                for digit in Digit::ALL {
                    let (abd, flex) = if digit == Digit::Thumb {
                        (["cmc_abd", "mcp_abd"], ["cmc_flex", "mcp_flex", "ip_flex"])
                    } else {
                        (["mcp_abd", ""], ["mcp_flex", "pip_flex", "dip_flex"])
                    };
                    for (k, joint) in flex.iter().enumerate() {
                        let i = m.flexion_dof(digit, k);
                        assert_eq!(m.dof(i).name, format!("{digit}_{joint}"), "{side:?} HL {length}");
                        assert_eq!(i, reference.flexion_dof(digit, k));
                    }
                    for (k, joint) in abd.iter().enumerate().filter(|(_, j)| !j.is_empty()) {
                        let i = m.abduction_dof(digit, k);
                        assert_eq!(m.dof(i).name, format!("{digit}_{joint}"), "{side:?} HL {length}");
                        assert_eq!(i, reference.abduction_dof(digit, k));
                    }
                }
            }
        }
    }

    /// `dof(i)` (a binary search over the joints) is the i-th DOF in state
    /// order, on both sides, with the fixed joints in between.
    #[test]
    fn dof_lookup_matches_state_order() {
        for side in [Side::Right, Side::Left] {
            let m = typical_adult(side);
            assert_eq!(m.dofs().count(), m.dof_count);
            for (i, d) in m.dofs().enumerate() {
                assert!(
                    std::ptr::eq(m.dof(i), d),
                    "{side:?} dof {i}: {} vs {}",
                    m.dof(i).name,
                    d.name
                );
            }
        }
    }

    /// The packed joint and segment tables give the same poses and shapes, bit
    /// for bit, as the definitions, over a sweep of states within the limits.
    #[test]
    fn packed_kinematics_match_the_joint_definitions() {
        for side in [Side::Right, Side::Left] {
            let m = typical_adult(side);
            for step in 0..=8 {
                let u = step as f32 / 8.0;
                let q: Vec<f32> = m.dofs().map(|d| d.min + (d.max - d.min) * u).collect();
                for (j, def) in m.joints.iter().enumerate() {
                    assert_eq!(
                        m.local_pose(j, &q),
                        def.local_pose(m.joint_angles(j, &q)),
                        "{side:?} joint {}",
                        def.name
                    );
                }
                let mut poses = Vec::new();
                m.joint_poses(&Pose::IDENTITY, &q, &mut poses);
                for (s, def) in m.segments.iter().enumerate() {
                    assert_eq!(
                        m.segment_pose(s, &poses),
                        poses[def.joint].mul(&def.local),
                        "{}",
                        def.name
                    );
                    assert_eq!(m.packed_segment(s).shape, def.shape, "{}", def.name);
                }
            }
        }
    }

    /// A model read back through serde alone (not Sequence::from_ron) builds
    /// its packed tables on first use: same poses as the original.
    #[test]
    fn a_deserialised_model_has_its_kinematics() {
        let m = typical_adult(Side::Right);
        let back: SkeletonModel = ron::from_str(&ron::to_string(&m).unwrap()).unwrap();
        assert_eq!(back, m);
        let q = m.neutral_state();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        m.joint_poses(&Pose::IDENTITY, &q, &mut a);
        back.joint_poses(&Pose::IDENTITY, &q, &mut b);
        assert_eq!(a, b);
        assert_eq!(back.segment_pose(back.palm, &b), m.segment_pose(m.palm, &a));
    }

    #[test]
    fn flat_hand_reproduces_hand_length() {
        let m = typical_adult(Side::Right);
        let mut poses = Vec::new();
        m.joint_poses(&Pose::IDENTITY, &m.neutral_state(), &mut poses);
        let wrist = poses[m.wrist].translation;
        let tip = m.tip_position(Digit::Middle, &poses);
        let hl = (tip - wrist).length();
        assert!(
            (hl - 0.19).abs() / 0.19 < 0.02,
            "wrist to middle tip {hl} m vs HL 0.19 m"
        );
    }

    #[test]
    fn counts_match_fig_4_3() {
        let m = typical_adult(Side::Right);
        let hand_joints = m.joints.len() - m.wrist;
        assert_eq!(hand_joints, 16, "wrist + thumb CMC/MCP/IP + 4 x MCP/PIP/DIP");
        assert_eq!(m.hand_dof_count(), 24);
        assert_eq!(m.dof_count, 28, "24 hand DOFs + shoulder 3 + elbow 1");
        assert_eq!(m.segments.len(), 16, "palm + 15 bones");
        let pip = &m.joints[m.joint_index("index_pip").unwrap()].dofs[0];
        assert!((pip.max.to_degrees() - 100.0).abs() < 1e-3);
        assert!(m.dofs().all(|d| d.min < d.max));
    }

    #[test]
    fn left_hand_mirrors_right() {
        let r = typical_adult(Side::Right);
        let l = typical_adult(Side::Left);
        let mut q = r.neutral_state();
        for (i, a) in q.iter_mut().enumerate() {
            *a = (0.1 + 0.01 * i as f32).min(0.3);
        }
        let (mut pr, mut pl) = (Vec::new(), Vec::new());
        r.joint_poses(&Pose::IDENTITY, &q, &mut pr);
        l.joint_poses(&Pose::IDENTITY, &q, &mut pl);
        for d in Digit::ALL {
            let a = r.tip_position(d, &pr);
            let b = l.tip_position(d, &pl);
            assert!((a - Vec3::new(b.x, b.y, -b.z)).length() < 1e-5, "{d:?}: {a} vs {b}");
        }
    }

    #[test]
    fn thumb_rests_radial_and_abducts_volar() {
        let m = typical_adult(Side::Right);
        let mut q = m.neutral_state();
        let mut poses = Vec::new();
        m.joint_poses(&Pose::IDENTITY, &q, &mut poses);
        let tip = m.tip_position(Digit::Thumb, &poses) - poses[m.wrist].translation;
        assert!(tip.z < -0.05, "right thumb is radial (-z): {tip}");
        q[m.dof_index("thumb_cmc_abd").unwrap()] = 80f32.to_radians();
        m.joint_poses(&Pose::IDENTITY, &q, &mut poses);
        let tip = m.tip_position(Digit::Thumb, &poses) - poses[m.wrist].translation;
        assert!(tip.y < -0.08, "abducted thumb points volar (-y): {tip}");
        q[m.dof_index("index_mcp_flex").unwrap()] = 1.0;
        m.joint_poses(&Pose::IDENTITY, &q, &mut poses);
        let tip = m.tip_position(Digit::Index, &poses) - poses[m.wrist].translation;
        assert!(tip.y < -0.05, "flexion curls toward the palm: {tip}");
    }
}
