//! What the hand knows: the terms of a grasp (opposition, grasp kind, task
//! levels), the knowledge base's rules and task library, and the posture
//! library, all loaded from RON and evaluated without a World.

pub mod postures;
pub mod rules;
pub mod terms;

pub use rules::*;
pub use terms::*;
