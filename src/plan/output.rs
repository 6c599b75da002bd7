//! What planning produces: the plan a hand follows (a component), and the
//! pinch of a pad or side grasp.

use crate::geometry::pose::Pose;
use crate::geometry::shapes::OpposablePair;
use crate::model::skeleton::Digit;
use crate::motion::preshape::PreshapeDof;
use crate::motion::trajectory::Trajectory;
use crate::plan::pinch::geometry::{ContactSite, OppositionLine, PinchGeometry};
use bevy_ecs::component::Component;
use glam::Vec3;

/// The planned grasp (set by SearchOpposition), a component of the hand.
#[derive(Component, Clone, Debug)]
pub struct GraspPlan {
    pub pair: OpposablePair,
    /// Outward normal of the surface the palm meets (palm opposition), or
    /// the hand's dorsal direction (pad and side), world.
    pub face_normal: Vec3,
    /// Whether that face is of the kind the task prefers.
    pub preferred_face: bool,
    /// Wrist pose at the grasp, world.
    pub target: Pose,
    pub trajectory: Trajectory,
    /// The shape Preshape moves the digits into while reaching.
    pub preshape: Vec<PreshapeDof>,
    /// Digits that close on the object (thumb and VF2).
    pub closing: Vec<Digit>,
    /// The hand's state when the reach ends, as planning replayed Preshape
    /// over it (for a default path, the state the closing was judged from;
    /// an edited path taken as given was judged from its shape); None
    /// where the replay refuses the path.
    pub arrival: Option<Vec<f32>>,
    /// Pad and side grasps: the pinch (None for palm opposition).
    pub pinch: Option<PinchPlan>,
    /// The elbow's planned swivel at each tick of the reach, where the arm
    /// would not follow the path tick by tick on its own (None: SolveIk's
    /// tracking alone follows it, or nothing does).
    pub swivels: Option<SwivelPlan>,
    /// Whether the hand is in shape before the straight approach, else it
    /// shapes over the whole reach ([`crate::motion::preshape::preshape_progress`]).
    pub shaped_before_approach: bool,
}

/// The elbow's swivel at each tick of a reach, planned with look-ahead
/// ([`crate::model::ArmSolver::track_path`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SwivelPlan {
    /// Seconds per tick; tick k is at time k x tick_s.
    pub tick_s: f32,
    /// Radians, from the planning tick (time 0) to the reach's end.
    pub swivels: Vec<f32>,
    /// The arm solver's branch they are on.
    pub branch: usize,
}

impl SwivelPlan {
    /// The swivel planned for a wrist target at `time` on a reach of
    /// `duration` seconds: the tick's, the last one's from the end on.
    pub fn at(&self, time: f32, duration: f32) -> Option<f32> {
        let last = self.swivels.len().checked_sub(1)?;
        let k = if time >= duration {
            last
        } else {
            ((time / self.tick_s).round() as usize).min(last)
        };
        Some(self.swivels[k])
    }
}

/// Whether a grasp whose pinch has `site` (None: a palm grasp) is shaped
/// before the straight approach as a rule: a palm grasp (the shape in place
/// as the palm moves in) or a lateral pinch (its anvil, the index, in
/// place); a pad pinch shapes all the way, unless its opening tips would
/// sweep through the table as it moves in ([`GraspPlan::shaped_before_approach`]).
pub(crate) fn shaped_before_approach(site: Option<ContactSite>) -> bool {
    site.is_none_or(|s| s == ContactSite::Side)
}

/// The precision algorithm's plan (thesis 4.2.3).
#[derive(Clone, Debug)]
pub struct PinchPlan {
    pub geometry: PinchGeometry,
    /// Opposition vector's unit direction, VF1 toward VF2, world.
    pub axis: Vec3,
    /// What the closed pinch line is measured against (a round face: any
    /// diameter).
    pub line: OppositionLine,
    /// Fraction of the posture path whose pinch length is the object's width.
    pub s_contact: f32,
    /// Fraction shaped to while reaching (the hand opens wider than the object).
    pub s_open: f32,
    /// Pinch line midpoint's depth below the palm at contact, metres.
    pub depth_m: f32,
    /// Full state of the library posture, or of the posture fitted to the
    /// hand where the library's search failed
    /// (`PinchGeometry::fitted_posture`): the closing digits move toward it.
    pub posture_state: Vec<f32>,
}
