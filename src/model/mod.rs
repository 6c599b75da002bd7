//! The body: anthropometric tables, the kinematic skeleton of one arm and
//! hand (joints, DOFs, limits, ellipsoid segments, forward kinematics), the
//! builder that sizes it from hand length and breadth, and the arm's
//! inverse kinematics. Built on geometry.

pub mod anthropometry;
pub mod arm_ik;
pub mod hand;
pub mod skeleton;
