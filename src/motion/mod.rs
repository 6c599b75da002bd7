//! How the hand moves: the reach path (parabola or edited spline, timed by
//! minimum jerk), the preshaping step rule, and closing a digit until it
//! touches. Pure functions over a state vector; used by the systems and by
//! planning's dry runs alike.

pub mod preshape;
pub mod trajectory;
pub mod wrap;
