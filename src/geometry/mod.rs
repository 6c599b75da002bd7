//! Geometry, the bottom layer: rigid poses (`pose.rs`), the contact queries
//! between convex shapes (`contact/`, in millimetres inside parry), and the
//! object shapes a scene names with what follows from them (`shapes.rs`).
//! Depends on nothing else in the crate but `names` (serde spellings).

pub(crate) mod contact;
pub(crate) mod pose;
pub(crate) mod shapes;

pub use contact::{ContactShape, Proximity, height_above_table, proximity, signed_distance};
pub use pose::{Pose, rotation_angle_between};
pub use shapes::{OpposablePair, PairId, ShapeDraw, ShapeKind, ShapeSpec, opposable_pairs};
