//! Files in and out: scenes, sequences, reports, glTF/BVH export and PNG
//! rendering.

pub mod export;
pub mod files;
pub mod render;
pub mod report;
pub mod scene;
pub mod sequence;
