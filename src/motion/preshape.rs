//! Preshaping (thesis 4.2.4): while the hand travels, each digit DOF moves
//! toward its share of the planned shape in fixed steps. The rule is written
//! once here; the Preshape system and planning's reach-path check both use it.

use crate::motion::trajectory::Trajectory;

/// Size of one preshaping step, radians (thesis 4.2.4: 0.1 rad): Preshape
/// moves a digit DOF by this much a tick toward its share of the shape.
pub const PRESHAPE_STEP_RAD: f32 = 0.1;

/// How much of its planned shape a hand is due to have at time `t` of its
/// reach `path`, 0 to 1: spread over the whole reach or, for a `lateral`
/// pinch (whose anvil, the index, is in place before the straight
/// approach), over the path before the approach.
pub fn preshape_progress(path: &Trajectory, t: f32, lateral: bool) -> f32 {
    if lateral {
        (path.s_at(t) / path.approach_s).clamp(0.0, 1.0)
    } else {
        (t / path.duration).clamp(0.0, 1.0)
    }
}

/// One preshaping step of a DOF at `at` toward `due`: [`PRESHAPE_STEP_RAD`]
/// toward it (not clamped to the limits), or None within a step of it.
pub fn preshape_step(at: f32, due: f32) -> Option<f32> {
    let behind = due - at;
    (behind.abs() >= PRESHAPE_STEP_RAD - 1e-6).then(|| at + PRESHAPE_STEP_RAD.copysign(behind))
}
