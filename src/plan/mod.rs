//! Grasp planning: the opposition search for palm grasps and the precision
//! algorithm for pad and side grasps, each candidate tested as it will run.

pub mod palm;
pub mod pinch;
pub mod setting;
