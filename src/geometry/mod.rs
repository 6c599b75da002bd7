//! Geometry: rigid poses, the contact queries between convex shapes (in
//! millimetres inside parry), and the object shapes a scene names.
//! Depends on nothing else in the crate.

pub mod contact;
pub mod pose;
pub mod shapes;
