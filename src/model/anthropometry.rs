//! Anthropometric data tables for the hand and arm: one table per published
//! source, each as fractions of hand length (HL) or hand breadth (HB).
//! `hand.rs` turns them into a skeleton; no other file holds these numbers.

/// Digits in table order: thumb (I), index (II), middle (III), ring (IV), little (V).
pub const DIGITS: usize = 5;

/// Segment lengths, fraction of HL (Buchholz, Armstrong & Goldstein 1992,
/// J. Biomech. 25(2), table 1; thesis table 4.1). Rows: digits I..V; columns:
/// [proximal-most bone, middle, distal]. For the thumb the columns are
/// [metacarpal, proximal phalanx, distal phalanx]; for the fingers
/// [proximal, middle, distal phalanx] (finger metacarpals are inside the palm).
pub const SEGMENT_LENGTH_HL: [[f32; 3]; DIGITS] = [
    [0.251, 0.196, 0.158],
    [0.265, 0.143, 0.097],
    [0.277, 0.170, 0.108],
    [0.259, 0.165, 0.107],
    [0.206, 0.117, 0.093],
];

/// Axial distance of the thumb CMC and finger MCP joints from the distal wrist
/// crease, fraction of HL. MCP III 0.446 (Buchholz 1992 and the thesis agree);
/// II, IV, V from a CMC row at 0.073 HL plus metacarpal axial lengths 0.374,
/// 0.336, 0.295 (an open hand model citing Buchholz); thumb CMC 0.118 (thesis
/// scan of table 4.1, first column).
pub const BASE_AXIAL_HL: [f32; DIGITS] = [0.118, 0.447, 0.446, 0.409, 0.368];

/// Radio-ulnar offset of the thumb CMC and finger MCP joints from the long axis
/// of metacarpal III (radial positive), Buchholz 1992: +0.196, +0.126, 0,
/// -0.129, -0.223. Published as fractions of HB, but so read they put the finger
/// axes 11 mm apart, narrower than a finger; read against HL they span
/// MCP II..V = 66 mm = HB minus one finger breadth for the typical hand.
/// We therefore scale them by `RADIOULNAR_SCALE_HB` x HB (= HL for the typical
/// adult, HL/HB = 0.19/0.085), which keeps the spacing proportional to breadth.
pub const BASE_RADIOULNAR: [f32; DIGITS] = [0.196, 0.126, 0.0, -0.129, -0.223];
/// Ratio HL/HB of the typical adult hand (0.19 m / 0.085 m); see above.
pub const RADIOULNAR_SCALE_HB: f32 = 0.19 / 0.085;

/// Ellipsoid semi-depth C (palmar-dorsal), fraction of HB (thesis table 4.3,
/// after Buchholz 1992). Columns as `SEGMENT_LENGTH_HL`. The little finger's
/// proximal value is unreadable in the scan: 0.100 is interpolated from the
/// other fingers' proximal/middle ratio (estimate).
pub const SEMI_DEPTH_HB: [[f32; 3]; DIGITS] = [
    [0.147, 0.107, 0.081],
    [0.106, 0.092, 0.078],
    [0.114, 0.095, 0.082],
    [0.111, 0.089, 0.079],
    [0.100, 0.086, 0.072],
];

/// Metacarpal (palm) semi-depths for digits II..V, fraction of HB (thesis table
/// 4.3, row 4). The palm's half-thickness is their mean.
pub const METACARPAL_SEMI_DEPTH_HB: [f32; 4] = [0.200, 0.183, 0.173, 0.164];

/// Ellipsoid semi-breadth B (radio-ulnar), fraction of HB (thesis table 4.2).
/// Only the distal row is readable: 0.113, 0.093, 0.094, 0.091 (V unreadable:
/// 0.085 estimated). Other rows are estimates: B = ratio x C with the distal
/// row's ratio, 1.4 for the thumb and 1.18 for the fingers.
pub const DISTAL_SEMI_BREADTH_HB: [f32; DIGITS] = [0.113, 0.093, 0.094, 0.091, 0.085];
/// Estimated breadth/depth ratio for non-distal rows (thumb, fingers); see above.
pub const BREADTH_OVER_DEPTH: [f32; 2] = [1.4, 1.18];

/// Overlap between neighbouring segment ellipsoids, fraction of the
/// semi-breadth b (thesis fig. 4.4: l = 0.2 b), split over both ends.
pub const ELLIPSOID_OVERLAP_B: f32 = 0.2;

/// Joint limits in degrees, [min, max] (thesis table 1.1 and clinical norms:
/// AAOS 1965; Kapandji). Flexion positive. Finger MCP hyperextension to -20;
/// DIP to 80 (clinical; the thesis's 60 would forbid DIP = 2/3 PIP at full PIP).
pub mod limits_deg {
    pub const FINGER_MCP_FLEX: [f32; 2] = [-20.0, 90.0];
    /// Positive = away from the middle finger (middle: toward the radius).
    pub const FINGER_MCP_ABD: [f32; 2] = [-15.0, 20.0];
    pub const FINGER_PIP_FLEX: [f32; 2] = [0.0, 100.0];
    pub const FINGER_DIP_FLEX: [f32; 2] = [0.0, 80.0];
    /// Palmar abduction of the thumb CMC (thesis: range about 120 with
    /// radial abduction; clinical palmar abduction 45..70; our 0..90 covers
    /// the coal-hammer posture).
    pub const THUMB_CMC_ABD: [f32; 2] = [0.0, 90.0];
    /// CMC flexion across the palm; negative = radial extension (thesis: about 45).
    pub const THUMB_CMC_FLEX: [f32; 2] = [-20.0, 50.0];
    pub const THUMB_MCP_FLEX: [f32; 2] = [0.0, 55.0];
    pub const THUMB_MCP_ABD: [f32; 2] = [-15.0, 15.0];
    pub const THUMB_IP_FLEX: [f32; 2] = [0.0, 80.0];
    /// Wrist: extension 70 / flexion 75; ulnar 35 / radial 20.
    pub const WRIST_FLEX: [f32; 2] = [-70.0, 75.0];
    pub const WRIST_DEVIATION: [f32; 2] = [-35.0, 20.0];
    /// Forearm rotation from full-ish pronation (palm down = 0) to supination.
    pub const FOREARM_SUPINATION: [f32; 2] = [-20.0, 160.0];
    /// Shoulder yaw, after the pitch: toward the midline positive (horizontal
    /// adduction for a horizontal arm). Short of 90 either way: at +-90 the
    /// arm lies along the pitch axis, the Euler pole of the pitch-yaw-roll
    /// order (clinical horizontal adduction reaches about 130).
    pub const SHOULDER_YAW: [f32; 2] = [-60.0, 85.0];
    /// Shoulder elevation: arm raised forward positive, hanging = -90,
    /// extension behind the body to -140 (clinical: about 50).
    pub const SHOULDER_PITCH: [f32; 2] = [-140.0, 160.0];
    /// Humeral rotation, internal positive.
    pub const SHOULDER_ROLL: [f32; 2] = [-90.0, 90.0];
    pub const ELBOW_FLEX: [f32; 2] = [0.0, 150.0];
}

/// Arm segment lengths as fractions of stature, for scenes that give stature
/// instead of lengths (Drillis & Contini 1966, via Winter's tables).
pub const UPPER_ARM_OVER_STATURE: f32 = 0.186;
pub const FOREARM_OVER_STATURE: f32 = 0.146;

/// Power-grasp finger coupling: DIP flexion = this fraction of PIP flexion
/// (Rijpkema & Girard 1991; thesis section 4.2.3).
pub const DIP_PER_PIP: f32 = 2.0 / 3.0;
