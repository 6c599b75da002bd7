//! Export of sequences to standard tools (thesis 6.2.6: "ported into an
//! animation package"): glTF 2.0 binary (`.glb`) for Blender, three.js and
//! game engines, and BVH (`.bvh`), the motion-capture text format.
//!
//! glTF: one node per joint, named as in the skeleton (prefixed by the hand's
//! name when a scene has several hands), nested as the joint
//! hierarchy under a node per hand placed at its shoulder frame; a unit mesh
//! (sphere, box, cylinder) scaled onto every ellipsoid segment, the palm and
//! each object; a `<digit>_tip` node at every fingertip; one animation with a
//! rotation channel per joint and a translation channel for each hand's root,
//! sampled at the keyframes (LINEAR). Metres, +Y up, right-handed, as glTF wants.

mod bvh;
mod gltf;
mod mesh;

pub use bvh::{BVH_DEFAULT_FPS, to_bvh};
pub use gltf::{OBJECT_RGBA, SKIN_RGBA, to_glb, to_glb_with_objects};
pub use mesh::{ROUND_SEGMENTS, SPHERE_RINGS};
