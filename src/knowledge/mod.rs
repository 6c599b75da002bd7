//! What the hand knows, on the model: the terms a grasp is described in
//! (`terms.rs`: opposition, grasp kind, task levels, virtual-finger members),
//! the knowledge base's inference settings, task library and production
//! rules (`rules.rs`), and the posture library (`postures.rs`), all loaded
//! from RON and evaluated without a World.

pub(crate) mod postures;
pub(crate) mod rules;
pub(crate) mod terms;

pub use postures::{DEFAULT_POSTURES, DEFAULT_POSTURES_NAME, PadContact, Posture, PostureLibrary, PostureSpec};
pub use rules::{
    CatalogueObject, Conditions, DEFAULT_KNOWLEDGE, DEFAULT_KNOWLEDGE_NAME, Decision, ExpectedGrasp, FewerFingers,
    Inference, InferenceSettings, KNOWLEDGE_VERSION, KnowledgeBase, MAX_DENSITY_KG_M3, MAX_MASS_KG, NoRule,
    ObjectFacts, Range, Rule, TaskGoal, vf2_count, vf2_fingers,
};
pub use terms::{
    FacePreference, GraspKind, Level, Opposition, TaskAttributes, TaskQuery, ThumbPosture, VfMapping, VfMember,
};
