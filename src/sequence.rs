//! Keyframed sequences (thesis sections 4.2.5, 4.3): the skeleton description
//! (the role of fig. 4.7's script) plus keyframes of the joint state vector and
//! root translation at constant intervals, and the objects' poses. RON on disk.

use crate::contact::ContactShape;
use crate::error::{GraspError, parse_ron};
use crate::pose::Pose;
use crate::skeleton::SkeletonModel;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Format version written by this build.
pub const SEQUENCE_VERSION: u32 = 1;

/// One keyframe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    /// Seconds from the start.
    pub time: f32,
    /// Every DOF of the skeleton, radians, in skeleton order.
    pub angles: Vec<f32>,
    /// World position of the skeleton root (the shoulder), metres.
    pub root_translation: Vec3,
}

/// An object's pose in the sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceObject {
    pub name: String,
    pub shape: ContactShape,
    /// World pose, metres.
    pub pose: Pose,
}

/// A saved animation of one hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    pub version: u32,
    pub hand: String,
    /// Units of every number below.
    pub units: String,
    /// Root (shoulder) base orientation and position, world.
    pub base: Pose,
    pub skeleton: SkeletonModel,
    pub objects: Vec<SequenceObject>,
    pub keyframes: Vec<Keyframe>,
}

impl Sequence {
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(4)).expect("sequence serialises")
    }

    pub fn from_ron(text: &str, origin: &str) -> Result<Sequence, GraspError> {
        let seq: Sequence = parse_ron(text, origin)?;
        if seq.version != SEQUENCE_VERSION {
            return Err(GraspError::invalid(
                origin,
                "version",
                format!(
                    "unsupported sequence version {} (this build reads {SEQUENCE_VERSION})",
                    seq.version
                ),
            ));
        }
        Ok(seq)
    }
}
