//! Files in and out, on knowledge, model and geometry: scenes as written
//! and their validation (`scene/`), keyframed sequences (`sequence.rs`), run
//! reports (`report.rs`), glTF and BVH export (`export/`), PNG rendering
//! (`render.rs`), and reading inputs safely and writing outputs all or
//! nothing (`files.rs`).

pub(crate) mod export;
pub(crate) mod files;
pub(crate) mod render;
pub(crate) mod report;
pub(crate) mod scene;
pub(crate) mod sequence;

pub use export::{
    BVH_DEFAULT_FPS, OBJECT_RGBA, ROUND_SEGMENTS, SKIN_RGBA, SPHERE_RINGS, to_bvh, to_glb, to_glb_with_objects,
};
pub use files::{MAX_INPUT_BYTES, Outputs, check_output, load_knowledge, load_postures, read, write_atomic};
pub use render::{
    BACKGROUND_RGB, Camera, HAND_RGB, MAX_FRAMES, OBJECT_RGB, Panel, Picture, RenderError, RenderOptions, TABLE_RGB,
    View, is_hand_colour, is_object_colour, render,
};
pub use report::{
    CONTACT_REPORT_M, ContactReport, DigitReport, FailureKind, GRASP_PENETRATION_LIMIT_M, HandReport, Outcome, Report,
};
pub use scene::{
    DEMO_SCENE, DEMO_SCENE_NAME, HandSpec, Libraries, MAX_HAND_TICKS, MAX_HANDS, MAX_NAME_CHARS, MAX_OBJECTS,
    MAX_PATH_POINTS, MAX_SCENE_KEYFRAMES, MAX_TICKS, ObjectSpec, Scene, SceneHand, SceneObject, SceneSpec, TaskSpec,
    tick_count,
};
pub use sequence::{
    Keyframe, MAX_KEYFRAMES, MAX_TIME_S, MIN_FPS, MIN_KEYFRAME_INTERVAL_S, RESAMPLE_MERGE_S, SEQUENCE_UNITS,
    SEQUENCE_VERSION, Sample, Sequence, SequenceObject,
};
