//! Preshaping (thesis 4.2.4): while the hand travels, each digit DOF moves
//! toward its share of the planned shape in fixed steps. The step rule
//! (`preshape_step`, `PreshapeDof::due`) and the tick (`preshape_tick`) are
//! written once here; the Preshape system and planning's reach-path check
//! both run the tick.

use crate::geometry::contact::SeparatingAxis;
use crate::model::skeleton::Digit;
use crate::motion::trajectory::Trajectory;
use crate::motion::wrap::{CONTACT_GAP_M, WrapScene, digit_clear_of, digit_clearance};

/// Size of one preshaping step, radians (thesis 4.2.4: 0.1 rad): Preshape
/// moves a digit DOF by this much a tick toward its share of the shape.
pub const PRESHAPE_STEP_RAD: f32 = 0.1;

/// A DOF this close to a whole step behind still takes the step, radians.
const STEP_TOLERANCE_RAD: f32 = 1e-6;

/// How much of its planned shape a hand is due to have at time `t` of its
/// reach `path`, 0 to 1: spread over the whole reach or, `before_approach`
/// (a palm grasp, whose shape is in place as the palm moves in along its
/// normal; a lateral pinch, whose anvil, the index, is; a pad pinch whose
/// tips, opening as it moved in, would sweep into the table), over the path
/// before the straight approach.
pub fn preshape_progress(path: &Trajectory, t: f32, before_approach: bool) -> f32 {
    if before_approach {
        (path.s_at(t) / path.approach_s).clamp(0.0, 1.0)
    } else {
        (t / path.duration).clamp(0.0, 1.0)
    }
}

/// One preshaping step of a DOF at `at` toward `due`: [`PRESHAPE_STEP_RAD`]
/// toward it (not clamped to the limits), or None within a step of it.
pub(crate) fn preshape_step(at: f32, due: f32) -> Option<f32> {
    let behind = due - at;
    (behind.abs() >= PRESHAPE_STEP_RAD - STEP_TOLERANCE_RAD).then(|| at + PRESHAPE_STEP_RAD.copysign(behind))
}

/// Least gap kept between the object and the parts of the hand that are not
/// to touch it (the palm in a pinch, the digits outside the virtual
/// fingers), metres: at the grasp pose when planning, and by every
/// preshaping step.
pub const NON_CONTACT_CLEARANCE_M: f32 = 0.002;

/// One DOF's part of a planned shape: it moves from `from` (its angle when
/// the reach starts) to `goal`, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreshapeDof {
    /// State index.
    pub index: usize,
    pub from: f32,
    pub goal: f32,
}

impl PreshapeDof {
    /// The angle due when `progress` (0 to 1, [`preshape_progress`]) of the
    /// shape is due, radians: from `from` to `goal` in proportion, so a hand
    /// whose digits start the reach bent shapes from where they are. With the
    /// digits starting straight (`from` 0, as every shipped scene and study
    /// starts) it is `goal * progress`, the rule before issue 12.
    pub fn due(&self, progress: f32) -> f32 {
        self.from + (self.goal - self.from) * progress
    }
}

/// One tick of preshaping a hand in state `q` at `scene`'s wrist: each DOF
/// of `preshape` takes one [`preshape_step`] toward its angle due at
/// `progress`, within its limits; a step that brings its digit nearer the
/// object or the table than the digit's berth ([`CONTACT_GAP_M`] for the
/// `closing` digits, [`NON_CONTACT_CLEARANCE_M`] for the others) is refused,
/// unless it backs away. Once the whole shape is due (`progress` 1) each
/// digit takes its goal at once, or keeps its angles when the goal would
/// bring it nearer than its berth.
pub(crate) fn preshape_tick(
    scene: &WrapScene,
    q: &mut Vec<f32>,
    preshape: &[PreshapeDof],
    progress: f32,
    closing: &[Digit],
) {
    let model = scene.model;
    // Each digit segment's separating axis, carried between this tick's queries.
    let mut axes = [[SeparatingAxis::default(); 3]; Digit::ALL.len()];
    let berth = |d| {
        if closing.contains(&d) {
            CONTACT_GAP_M
        } else {
            NON_CONTACT_CLEARANCE_M
        }
    };
    // A hand farther from the object and the table than it reaches, with
    // the widest berth to spare, has every digit clear whatever its angles.
    let reach = model.hand_reach() + CONTACT_GAP_M.max(NON_CONTACT_CLEARANCE_M);
    let far = scene.wrist.translation.y > reach
        && scene.wrist.translation.distance(scene.object_pose.translation) > reach + scene.object.bounding_radius();
    let clear =
        |d: Digit, q: &[f32], axes: &mut [SeparatingAxis; 3]| far || digit_clear_of(scene, d, q, 0, berth(d), axes);
    if progress >= 1.0 {
        // The last step puts each digit in its planned shape at once (the
        // planner checked that shape), so the order of its joints' steps
        // cannot leave one of them behind.
        for d in Digit::ALL {
            let goals = || {
                preshape
                    .iter()
                    .filter(move |p| model.digit_of_dof(p.index) == Some(d))
                    .map(|p| (p.index, model.dof(p.index).clamp(p.goal)))
            };
            // Digits already in shape (every tick of a lateral pinch's approach) cost nothing.
            if goals().all(|(i, goal)| q[i] == goal) {
                continue;
            }
            let before = q.clone();
            for (i, goal) in goals() {
                q[i] = goal;
            }
            if !clear(d, q, &mut axes[d.row()])
                && digit_clearance(scene, d, q, 0).0 < digit_clearance(scene, d, &before, 0).0
            {
                *q = before;
            }
        }
        for p in preshape.iter().filter(|p| model.digit_of_dof(p.index).is_none()) {
            q[p.index] = model.dof(p.index).clamp(p.goal);
        }
        return;
    }
    for p in preshape {
        let i = p.index;
        let Some(stepped) = preshape_step(q[i], p.due(progress)) else {
            continue;
        };
        let old = q[i];
        q[i] = model.dof(i).clamp(stepped);
        let Some(d) = model.digit_of_dof(i) else {
            continue;
        };
        if !clear(d, q, &mut axes[d.row()]) {
            // Too close: keep the step only if it backs away.
            let after = digit_clearance(scene, d, q, 0).0;
            let new = q[i];
            q[i] = old;
            if after >= digit_clearance(scene, d, q, 0).0 {
                q[i] = new;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn due_interpolates_from_the_start_angle() {
        let bent = PreshapeDof {
            index: 0,
            from: 0.4,
            goal: 1.2,
        };
        assert!((bent.due(0.0) - 0.4).abs() < 1e-6);
        assert!((bent.due(0.5) - 0.8).abs() < 1e-6);
        assert!((bent.due(1.0) - 1.2).abs() < 1e-6);
        let straight = PreshapeDof {
            index: 0,
            from: 0.0,
            goal: 1.2,
        };
        for p in [0.0, 0.25, 0.7, 1.0] {
            assert!((straight.due(p) - 1.2 * p).abs() < 1e-6, "progress {p}");
        }
    }

    #[test]
    fn a_step_moves_a_fixed_amount_or_none_within_a_step() {
        let up = preshape_step(0.0, 1.0).expect("a step toward 1 rad");
        assert!((up - PRESHAPE_STEP_RAD).abs() < 1e-6);
        let down = preshape_step(1.0, 0.0).expect("a step toward 0 rad");
        assert!((down - (1.0 - PRESHAPE_STEP_RAD)).abs() < 1e-6);
        assert_eq!(preshape_step(0.5, 0.5 + 0.5 * PRESHAPE_STEP_RAD), None);
    }
}
