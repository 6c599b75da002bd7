//! The body, on geometry: the anthropometric tables (`anthropometry.rs`,
//! one per published source), the kinematic skeleton of one arm and hand
//! (`skeleton.rs`: joints, DOFs, limits, ellipsoid segments, forward
//! kinematics over a state vector), the builder that sizes it from hand
//! length and breadth (`hand.rs`), and the arm's inverse kinematics: closed
//! form (`arm_solver.rs`, what planning and SolveIk use) and damped least
//! squares (`arm_ik.rs`, the oracle of the tests and the benchmark's
//! baseline).

pub mod anthropometry;
pub(crate) mod arm_ik;
pub(crate) mod arm_solver;
pub(crate) mod hand;
pub(crate) mod skeleton;
pub(crate) mod trunk;

pub use arm_ik::{
    AVOID_STEP_RAD, ArmIk, ArmPostureDeg, IkError, IkResidual, LIMIT_MARGIN, POLISH, RESTARTS_DEG, STALL_RATIO,
    wrist_pose,
};
pub use arm_solver::{
    ARM_DOF_NAMES, ArmChain, ArmMiss, ArmPosture, ArmSolver, MAX_TRACKING_SWING_DEG, NATURAL_ELBOW_OUT_DEG,
    NATURAL_ELBOW_WEIGHT, NotSrs, SwivelIntervals,
};
pub use hand::{
    ArmDimensions, HandDimensions, START_CLEARANCE_M, build_skeleton, hand_depth_in, start_pose, typical_adult,
};
pub use skeleton::{
    ArmDof, Digit, DigitChain, Dof, JointDef, MAX_ANGLE_RAD, MAX_COORDINATE_M, MAX_DIMENSION_M, MAX_JOINT_DOFS,
    MAX_JOINTS, SegmentDef, SegmentKind, Side, SkeletonModel, UNIT_TOLERANCE,
};
pub use trunk::{DEFAULT_MAX_LEAN_DEG, LEAN_STEP_DEG, MAX_LEAN_DEG, TRUNK_PER_UPPER_ARM, Trunk, lean_toward};
