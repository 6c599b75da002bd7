//! How the hand moves, on the model: the reach path (`trajectory.rs`: the
//! parabola or an edited spline, timed by minimum jerk), the preshaping rule
//! (`preshape.rs`), and closing a digit until it touches (`wrap.rs`). Pure
//! functions over a state vector, used by the systems and by planning's dry
//! runs alike.

pub(crate) mod preshape;
pub(crate) mod trajectory;
pub(crate) mod wrap;

pub use preshape::{NON_CONTACT_CLEARANCE_M, PRESHAPE_STEP_RAD, PreshapeDof, preshape_progress};
pub use trajectory::{APEX_RISE_M, Knot, ReachSpec, Spline, Trajectory, minimum_jerk};
pub use wrap::{CONTACT_GAP_M, DigitWrap, MAX_CLOSE_STEP_RAD, StopCause, WrapMode, close_step};
