//! The reach path (thesis section 4.2.2): a parabola in the vertical plane through
//! start, apex height and end, straight in plan view, then a short approach along
//! the palm normal; held as a cubic Hermite spline, timed with a minimum-jerk
//! profile, with the hand's orientation turned by quaternion slerp. The
//! profile runs over s, or, for a default path planning has timed for its
//! arm ([`Trajectory::retime_for`]), over a blend of s with the arm's way in
//! joint space, so no arm DOF turns faster than it must.

use crate::geometry::pose::Pose;
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Shortest chord and parameter span a spline divides by (metres, or a
/// fraction of the path).
const MIN_SPAN: f32 = 1e-9;
/// The default path rises at least this far above its higher end, metres: a
/// requested apex lower than that is raised to it (the hand lifts a few
/// centimetres over its way even to an object high up).
pub const APEX_RISE_M: f32 = 0.03;
/// Least gap between the parameters of neighbouring control points.
const MIN_KNOT_GAP: f32 = 1e-4;
/// An approach shorter than this is none, metres.
const NO_APPROACH_M: f32 = 1e-6;
/// The hand has turned to its grasp orientation at this fraction of the
/// path before the approach (a path retimed for its arm may choose another,
/// [`TURN_ENDS`]).
const TURNED_BY: f32 = 0.85;
/// The fractions of the path before the approach by which a path retimed
/// for its arm may have turned the hand.
pub(crate) const TURN_ENDS: [f32; 3] = [0.7, TURNED_BY, 1.0];

/// One spline knot: position and tangent with respect to the path parameter s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Knot {
    /// Path parameter in [0, 1].
    pub s: f32,
    /// Wrist position, world, metres.
    pub position: Vec3,
    /// dp/ds, world, metres per unit s.
    pub tangent: Vec3,
}

/// A C1 cubic Hermite spline through knots at increasing s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spline {
    pub knots: Vec<Knot>,
}

impl Spline {
    /// Position at parameter s (clamped to [0, 1]).
    pub fn position(&self, s: f32) -> Vec3 {
        let s = s.clamp(0.0, 1.0);
        let k = &self.knots;
        let i = k.partition_point(|n| n.s <= s).clamp(1, k.len() - 1) - 1;
        let (a, b) = (&k[i], &k[i + 1]);
        let h = b.s - a.s;
        let u = ((s - a.s) / h).clamp(0.0, 1.0);
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        a.position * h00 + a.tangent * (h10 * h) + b.position * h01 + b.tangent * (h11 * h)
    }

    /// Catmull-Rom spline through the given points (tangents from neighbours),
    /// with s proportional to chord length. Used for user-edited control points.
    pub fn through_points(points: &[Vec3]) -> Spline {
        Spline::through_points_at(points, &chord_parameters(points))
    }

    /// Catmull-Rom spline through `points` at the given increasing parameters `s`.
    pub fn through_points_at(points: &[Vec3], s: &[f32]) -> Spline {
        let n = points.len();
        let knots = (0..n)
            .map(|i| {
                let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n - 1));
                let tangent = (points[hi] - points[lo]) / (s[hi] - s[lo]).max(MIN_SPAN);
                Knot {
                    s: s[i],
                    position: points[i],
                    tangent,
                }
            })
            .collect();
        Spline { knots }
    }
}

/// Parameters in [0, 1] proportional to the chord length along `points`.
fn chord_parameters(points: &[Vec3]) -> Vec<f32> {
    let mut acc = vec![0.0f32];
    for w in points.windows(2) {
        acc.push(acc.last().copied().unwrap_or(0.0) + (w[1] - w[0]).length().max(MIN_SPAN));
    }
    let total = *acc.last().unwrap_or(&1.0);
    acc.iter().map(|a| a / total).collect()
}

/// The time fraction at which the minimum-jerk profile reaches `s` (bisection).
pub(crate) fn minimum_jerk_inverse(s: f32) -> f32 {
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if minimum_jerk(mid) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Inputs of the default reach path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachSpec {
    pub start: Pose,
    pub end: Pose,
    /// Least apex height of the parabola above the table top (world y),
    /// metres: raised to [`APEX_RISE_M`] over the higher end when below it.
    pub apex_height: f32,
    /// Length of the final straight approach along `approach_dir`, metres.
    pub approach_distance: f32,
    /// Unit direction the wrist moves in during the final approach (world).
    pub approach_dir: Vec3,
    /// Movement time, seconds.
    pub duration: f32,
    /// Whether the wrist lifts straight off at the start (its horizontal
    /// progress eased in: `u^2 (2 - u)` of the way at parameter `u`, so it
    /// leaves the start vertically and joins the plain parabola's pace at
    /// its end), for a hand that starts beside the object.
    pub lift_off: bool,
    /// Where the trunk's lean has carried the shoulder when the hand
    /// arrives, world, metres (zero: upright; [`Trajectory::shoulder_shift`]).
    pub shoulder_shift: Vec3,
}

/// A timed wrist path: position spline plus orientation keyed on s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub spline: Spline,
    pub start_rotation: Quat,
    pub end_rotation: Quat,
    /// Orientation reaches `end_rotation` at this s (the approach keeps it).
    pub rotation_done_s: f32,
    /// An orientation the turn bends toward half way (the control point of
    /// a spherical quadratic Bezier from the start to the end rotation,
    /// which it does not pass through), for a path whose shortest turn takes
    /// the hand through orientations the arm cannot hold; None: the
    /// shortest turn.
    #[serde(default)]
    pub via_rotation: Option<Quat>,
    /// The straight final approach starts at this s (1 when there is none).
    pub approach_s: f32,
    /// Movement time, seconds.
    pub duration: f32,
    /// Apex height above the table, metres: as requested, or raised over
    /// the path's ends; for an edited path its highest point.
    pub apex_height: f32,
    /// The time law's measure of the way covered at TIMING_SAMPLES + 1 even
    /// steps of s, rising from 0 to 1 (empty: s itself).
    #[serde(default)]
    pub timing: Vec<f32>,
    /// Where the trunk's lean carries the shoulder (the skeleton's base) by
    /// the end of the reach, world, metres: the lean grows with the way
    /// (smoothstep over s up to the final approach) and holds through the
    /// approach and after ([`Trajectory::base_at`]). Zero: upright.
    #[serde(default)]
    pub shoulder_shift: Vec3,
}

/// Even steps of s at which a retimed path tables its measure of the way.
pub(crate) const TIMING_SAMPLES: usize = 48;
/// Even times at which a retiming measures its fastest rate.
const PEAK_SAMPLES: usize = 4 * TIMING_SAMPLES;
/// Blends of s and the arm's way a retiming weighs (eighths; the last,
/// all the arm's way, is not one).
const BLENDS: usize = 8;
/// A blend replaces a slower one when its fastest rate is lower by more
/// than this fraction (rounding never retimes an evenly turning arm).
const BLEND_GAIN: f32 = 1e-3;

/// The fastest rate, per unit of normalised time, of the `steps` (one per
/// even step of s) when the minimum-jerk profile runs over the cumulative
/// measure `way` (TIMING_SAMPLES + 1 values from 0 to 1): at each of
/// PEAK_SAMPLES even times, the step under way then, its change over its
/// share of the measure times the profile's speed.
fn peak_rate(steps: &[f32], way: &[f32]) -> f32 {
    let mut peak = 0.0f32;
    let mut i = 0;
    for k in 0..=PEAK_SAMPLES {
        let tau = k as f32 / PEAK_SAMPLES as f32;
        let at = minimum_jerk(tau);
        while i + 1 < steps.len() && way[i + 1] <= at {
            i += 1;
        }
        let share = way[i + 1] - way[i];
        if steps[i] > 0.0 {
            let rate = if share > 0.0 { steps[i] / share } else { f32::INFINITY };
            peak = peak.max(rate * minimum_jerk_rate(tau));
        }
    }
    peak
}

/// ds/dtau of the minimum-jerk profile: 30t^2 (1 - t)^2.
fn minimum_jerk_rate(tau: f32) -> f32 {
    let t = tau.clamp(0.0, 1.0);
    30.0 * t * t * (1.0 - t) * (1.0 - t)
}

/// Minimum-jerk time scaling (Flash & Hogan 1985): s(tau) = 10t^3 - 15t^4 + 6t^5.
pub fn minimum_jerk(tau: f32) -> f32 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

impl Trajectory {
    /// The thesis's parabola from `start` to the pre-grasp point
    /// (`end` backed off along the approach), then the straight approach.
    /// The apex is the requested height or, where that is not
    /// [`APEX_RISE_M`] above both ends, that far above the higher end.
    pub fn reach(spec: &ReachSpec) -> Trajectory {
        let p0 = spec.start.translation;
        let p_end = spec.end.translation;
        let p1 = p_end - spec.approach_dir * spec.approach_distance;
        let h = spec.apex_height.max(p0.y.max(p1.y) + APEX_RISE_M);
        // y(u) = h - k (u - u*)^2 with y(0) = y0, y(1) = y1, max h at u*.
        let (a0, a1) = ((h - p0.y).sqrt(), (h - p1.y).sqrt());
        let u_star = a0 / (a0 + a1);
        let k = (h - p0.y) / (u_star * u_star);
        let horiz = Vec3::new(p1.x - p0.x, 0.0, p1.z - p0.z);
        // The parabola covers s in [0, s_p]; the approach covers [s_p, 1],
        // split in proportion to path length so the speed stays continuous-ish.
        let para_len = horiz.length() + 2.0 * (h - p0.y) + (h - p1.y).max(0.0);
        let s_p = para_len / (para_len + spec.approach_distance);
        // Horizontal progress and its rate at u.
        let progress = |u: f32| {
            if spec.lift_off {
                (u * u * (2.0 - u), u * (4.0 - 3.0 * u))
            } else {
                (u, 1.0)
            }
        };
        let at = |u: f32| -> Knot {
            let (g, dg) = progress(u);
            let pos = Vec3::new(p0.x, 0.0, p0.z) + horiz * g + Vec3::Y * (h - k * (u - u_star).powi(2));
            let d_du = horiz * dg + Vec3::Y * (-2.0 * k * (u - u_star));
            Knot {
                s: u * s_p,
                position: pos,
                tangent: d_du / s_p,
            }
        };
        let knots: Vec<Knot> = [0.0, 0.5 * u_star, u_star, 0.5 * (u_star + 1.0), 1.0]
            .into_iter()
            .map(at)
            .collect();
        Trajectory::then_approach(knots, s_p, spec, h)
    }

    /// The thesis's spline editor: from `start` through each of `controls`
    /// to the pre-grasp point (a Catmull-Rom spline, s by chord length), then
    /// the straight approach. Each control point's parameter is moved to the
    /// nearest tick of length `tick_s`, so the wrist target is exactly on it
    /// at that tick.
    pub fn edited(spec: &ReachSpec, controls: &[Vec3], tick_s: f32) -> Trajectory {
        let p1 = spec.end.translation - spec.approach_dir * spec.approach_distance;
        let mut points = vec![spec.start.translation];
        points.extend_from_slice(controls);
        points.push(p1);
        let chord: f32 = points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        let s_p = chord / (chord + spec.approach_distance);
        let mut s = chord_parameters(&points);
        let ticks = (spec.duration / tick_s).round().max(1.0);
        for k in 1..points.len() - 1 {
            let tick = (minimum_jerk_inverse(s[k] * s_p) * ticks).round() / ticks;
            s[k] = (minimum_jerk(tick) / s_p).clamp(s[k - 1] + MIN_KNOT_GAP, 1.0 - MIN_KNOT_GAP);
        }
        let knots = Spline::through_points_at(&points, &s)
            .knots
            .into_iter()
            .map(|k| Knot {
                s: k.s * s_p,
                position: k.position,
                tangent: k.tangent / s_p,
            })
            .collect();
        let apex = points.iter().fold(f32::MIN, |m, p| m.max(p.y));
        Trajectory::then_approach(knots, s_p, spec, apex)
    }

    /// A path whose `knots` cover s in [0, s_p], then the straight approach.
    fn then_approach(mut knots: Vec<Knot>, s_p: f32, spec: &ReachSpec, apex_height: f32) -> Trajectory {
        if spec.approach_distance > NO_APPROACH_M {
            let dir = spec.approach_dir * (spec.approach_distance / (1.0 - s_p));
            // The hand comes to rest at the pre-grasp point (the low-velocity
            // phase before the grasp; a path timed all by its arm's way only
            // slows there): with a zero tangent there, the path before it
            // keeps its shape and the approach leg is a straight line along
            // the approach, neither bulging nor dipping below it.
            if let Some(last) = knots.last_mut() {
                last.tangent = Vec3::ZERO;
            }
            knots.push(Knot {
                s: 1.0,
                position: spec.end.translation,
                tangent: dir,
            });
        }
        Trajectory {
            spline: Spline { knots },
            start_rotation: spec.start.rotation,
            end_rotation: spec.end.rotation,
            rotation_done_s: s_p * TURNED_BY,
            via_rotation: None,
            approach_s: if spec.approach_distance > NO_APPROACH_M {
                s_p
            } else {
                1.0
            },
            duration: spec.duration,
            apex_height,
            timing: Vec::new(),
            shoulder_shift: spec.shoulder_shift,
        }
    }

    /// The shoulder's shift by the trunk's lean at path parameter `s`:
    /// [`Trajectory::shoulder_shift`] times the smoothstep of the way to
    /// the final approach.
    pub fn shoulder_shift_at_s(&self, s: f32) -> Vec3 {
        if self.shoulder_shift == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let r = (s / self.approach_s).clamp(0.0, 1.0);
        self.shoulder_shift * (r * r * (3.0 - 2.0 * r))
    }

    /// The skeleton's base at time `t` seconds of the reach (after it, the
    /// end's), from its `upright` pose: moved by the lean, turned not at all.
    pub fn base_at(&self, upright: &Pose, t: f32) -> Pose {
        let s = if t >= self.duration { 1.0 } else { self.s_at(t) };
        self.base_at_s(upright, s)
    }

    /// The skeleton's base at path parameter `s` (as [`Trajectory::base_at`]).
    pub fn base_at_s(&self, upright: &Pose, s: f32) -> Pose {
        Pose::new(upright.translation + self.shoulder_shift_at_s(s), upright.rotation)
    }

    /// Path parameter at time t seconds after the start.
    pub fn s_at(&self, t: f32) -> f32 {
        let a = minimum_jerk(t / self.duration);
        if self.timing.len() != TIMING_SAMPLES + 1 {
            return a;
        }
        let i = self.timing.partition_point(|&x| x <= a).clamp(1, TIMING_SAMPLES) - 1;
        let (lo, hi) = (self.timing[i], self.timing[i + 1]);
        let f = if hi > lo {
            ((a - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (i as f32 + f) / TIMING_SAMPLES as f32
    }

    /// Retimes the path for the arm that follows it, given `steps`: the
    /// largest change of any arm DOF over each of the TIMING_SAMPLES even
    /// steps of s (radians). The minimum-jerk profile then runs over a
    /// measure of the way that blends s with the arm's way, the blend
    /// (eighths, from all s to seven eighths the arm's way: every step keeps
    /// a share of s, so the measure always rises and the hand never jumps
    /// past a stretch where the arm stands still) whose fastest DOF turns
    /// slowest; s itself wins ties, so a path whose arm turns evenly keeps
    /// its timing. Returns that fastest rate (radians per movement time), or
    /// None (timing unchanged) for steps of the wrong count or no motion.
    pub fn retime_for(&mut self, steps: &[f32]) -> Option<f32> {
        let total: f32 = steps.iter().sum();
        if steps.len() != TIMING_SAMPLES || total <= MIN_SPAN {
            return None;
        }
        let n = TIMING_SAMPLES as f32;
        let measure = |blend: f32| -> Vec<f32> {
            let mut way = Vec::with_capacity(TIMING_SAMPLES + 1);
            way.push(0.0f32);
            for (i, w) in steps.iter().enumerate() {
                way.push(way[i] + (1.0 - blend) / n + blend * w / total);
            }
            let end = way[TIMING_SAMPLES];
            way.iter_mut().for_each(|x| *x /= end);
            way
        };
        let mut best = (peak_rate(steps, &measure(0.0)), 0.0);
        for k in 1..BLENDS {
            let blend = k as f32 / BLENDS as f32;
            let peak = peak_rate(steps, &measure(blend));
            if peak < best.0 * (1.0 - BLEND_GAIN) {
                best = (peak, blend);
            }
        }
        self.timing = if best.1 == 0.0 { Vec::new() } else { measure(best.1) };
        Some(best.0)
    }

    /// Desired wrist pose at time t seconds.
    pub fn pose_at(&self, t: f32) -> Pose {
        self.pose_at_s(self.s_at(t))
    }

    /// Desired wrist pose at path parameter s.
    pub fn pose_at_s(&self, s: f32) -> Pose {
        let r = (s / self.rotation_done_s).clamp(0.0, 1.0);
        // Smoothstep so the turn starts and ends gently.
        let r = r * r * (3.0 - 2.0 * r);
        let rotation = match self.via_rotation {
            None => slerp_near(self.start_rotation, self.end_rotation, r),
            Some(via) => {
                let via = slerp_near(self.start_rotation, via, 1.0);
                let (a, b) = (
                    slerp_near(self.start_rotation, via, r),
                    slerp_near(via, self.end_rotation, r),
                );
                slerp_near(a, b, r)
            }
        };
        Pose::new(self.spline.position(s), rotation)
    }
}

/// Turns about the vertical, each way, of the half-way orientation that
/// [`via_rotations`] also tries, degrees.
const VIA_YAW_DEG: f32 = 45.0;

/// Orientations a reach path's turn from `start` to `end` may bend toward
/// (its [`Trajectory::via_rotation`]) when the arm cannot hold the shortest
/// turn's: the turn about the vertical done first, the rest first, the long
/// way round, and the half-way orientation turned [`VIA_YAW_DEG`] about the
/// vertical either way. Each is a control the turn bends toward (it
/// passes through none exactly); the arm's tracking decides.
pub(crate) fn via_rotations(start: Quat, end: Quat) -> Vec<Quat> {
    let turn = slerp_near(start, end, 1.0) * start.inverse();
    let mut vias = Vec::with_capacity(5);
    let twist = Quat::from_xyzw(0.0, turn.y, 0.0, turn.w);
    if twist.length() > 1e-3 {
        let twist = twist.normalize();
        vias.push((twist * start).normalize());
        vias.push((turn * twist.inverse() * start).normalize());
    }
    let (axis, angle) = turn.to_axis_angle();
    if angle > 1e-3 {
        vias.push((Quat::from_axis_angle(axis, 0.5 * angle - std::f32::consts::PI) * start).normalize());
    }
    let half = slerp_near(start, end, 0.5);
    for yaw in [VIA_YAW_DEG, -VIA_YAW_DEG] {
        vias.push((Quat::from_rotation_y(yaw.to_radians()) * half).normalize());
    }
    vias
}

/// The shorter way from `a` toward `b`, a fraction `t` of it (normalised).
fn slerp_near(a: Quat, b: Quat, t: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, t).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ReachSpec {
        ReachSpec {
            start: Pose::from_translation(Vec3::new(0.3, 0.02, 0.25)),
            end: Pose::new(Vec3::new(0.4, 0.15, 0.1), Quat::from_rotation_x(1.57)),
            apex_height: 0.25,
            approach_distance: 0.04,
            approach_dir: -Vec3::Z,
            duration: 1.2,
            lift_off: false,
            shoulder_shift: Vec3::ZERO,
        }
    }

    /// A lifted-off reach starts and ends where the plain one does, with the
    /// same apex; over its first 5% it rises at least 5 times as far as it
    /// moves across (the plain one: under 5 times), and it never runs
    /// back toward its start.
    #[test]
    fn a_lifted_off_reach_leaves_the_start_straight_up() {
        let plain = Trajectory::reach(&spec());
        let lifted = Trajectory::reach(&ReachSpec {
            lift_off: true,
            ..spec()
        });
        for s in [0.0, 1.0] {
            assert!(plain.pose_at_s(s).translation.distance(lifted.pose_at_s(s).translation) < 1e-5);
        }
        let top = |t: &Trajectory| {
            (0..=200)
                .map(|i| t.pose_at_s(i as f32 / 200.0).translation.y)
                .fold(f32::MIN, f32::max)
        };
        assert!(
            (top(&plain) - top(&lifted)).abs() < 2e-3,
            "{} {}",
            top(&plain),
            top(&lifted)
        );
        let ratio = |t: &Trajectory| {
            let (a, b) = (t.pose_at_s(0.0).translation, t.pose_at_s(0.05).translation);
            (b.y - a.y) / (b - a).with_y(0.0).length()
        };
        assert!(
            ratio(&lifted) >= 5.0 && ratio(&plain) < 5.0,
            "{} {}",
            ratio(&lifted),
            ratio(&plain)
        );
        let start = lifted.pose_at_s(0.0).translation.with_y(0.0);
        let mut far = 0.0;
        for i in 1..=200 {
            let d = lifted
                .pose_at_s(i as f32 / 200.0)
                .translation
                .with_y(0.0)
                .distance(start);
            assert!(d >= far - 1e-4, "back toward the start at s = {}", i as f32 / 200.0);
            far = d.max(far);
        }
    }

    /// A turn bent toward a via orientation starts and ends where the
    /// shortest turn does, turns smoothly (no step between 400 samples more
    /// than 2.5 times its mean over the turn; the shortest, 2 times), and half way lies nearer
    /// the via than the shortest turn's half-way orientation; each of
    /// `via_rotations` for a quarter turn about the vertical with a tilt
    /// is a proper rotation, and the first one turns about the vertical only.
    #[test]
    fn a_bent_turn_keeps_its_ends_and_bends_toward_the_via() {
        let mut tr = Trajectory::reach(&spec());
        tr.start_rotation = Quat::from_rotation_x(-1.2);
        tr.end_rotation = Quat::from_rotation_y(1.5) * Quat::from_rotation_x(-0.9);
        let shortest = tr.clone();
        let vias = via_rotations(tr.start_rotation, tr.end_rotation);
        assert_eq!(vias.len(), 5);
        let yaw_only = vias[0] * tr.start_rotation.inverse();
        assert!(yaw_only.x.abs() < 1e-5 && yaw_only.z.abs() < 1e-5, "{yaw_only:?}");
        let n = 400;
        let steps = |t: &Trajectory| {
            let steps: Vec<f32> = (1..=n)
                .map(|i| {
                    let (a, b) = ((i - 1) as f32 / n as f32, i as f32 / n as f32);
                    t.pose_at_s(a).rotation.angle_between(t.pose_at_s(b).rotation)
                })
                .collect();
            let turning = (n as f32 * t.rotation_done_s).ceil();
            (
                steps.iter().fold(0.0f32, |m, &x| m.max(x)),
                steps.iter().sum::<f32>() / turning,
            )
        };
        let (largest, mean) = steps(&shortest);
        assert!(largest <= 2.0 * mean, "the shortest turn: {largest} vs mean {mean}");
        let half = tr.rotation_done_s * 0.5;
        for via in vias {
            assert!((via.length() - 1.0).abs() < 1e-5);
            tr.via_rotation = Some(via);
            assert!(tr.pose_at_s(0.0).rotation.angle_between(tr.start_rotation) < 1e-3);
            assert!(tr.pose_at_s(1.0).rotation.angle_between(tr.end_rotation) < 1e-3);
            let (largest, mean) = steps(&tr);
            assert!(largest <= 2.5 * mean, "{via:?}: step {largest} against mean {mean}");
            let bent = tr.pose_at_s(half).rotation.angle_between(via);
            let straight = shortest.pose_at_s(half).rotation.angle_between(via);
            assert!(bent < straight, "{via:?}: {bent} vs {straight}");
        }
    }

    #[test]
    fn parabola_reaches_apex_and_endpoints() {
        let tr = Trajectory::reach(&spec());
        let n = 2000;
        let top = (0..=n)
            .map(|i| tr.spline.position(i as f32 / n as f32).y)
            .fold(f32::MIN, f32::max);
        assert!((top - 0.25).abs() < 1e-4, "apex {top}");
        assert!((tr.pose_at(0.0).translation - spec().start.translation).length() < 1e-6);
        assert!((tr.pose_at(1.2).translation - spec().end.translation).length() < 1e-6);
        let r = tr.pose_at(1.2).rotation;
        assert!(crate::geometry::pose::rotation_angle_between(r, spec().end.rotation) < 1e-3);
    }

    #[test]
    fn straight_in_plan_view_during_the_parabola() {
        let s = spec();
        let tr = Trajectory::reach(&s);
        let p0 = s.start.translation;
        let p1 = s.end.translation - s.approach_dir * s.approach_distance;
        let d = Vec3::new(p1.x - p0.x, 0.0, p1.z - p0.z).normalize();
        let s_p = tr.spline.knots[4].s;
        for i in 0..=100 {
            let p = tr.spline.position(s_p * i as f32 / 100.0) - p0;
            let off = Vec3::new(p.x, 0.0, p.z).cross(d).length();
            assert!(off < 1e-5, "plan-view deviation {off} m");
        }
    }

    #[test]
    fn an_apex_below_the_ends_is_raised_over_them() {
        let mut s = spec();
        s.apex_height = 0.1;
        let tr = Trajectory::reach(&s);
        // The pre-grasp point is the higher end (0.15 + 0.04 along +z: 0.15).
        let higher = s.start.translation.y.max(s.end.translation.y);
        assert!((tr.apex_height - (higher + APEX_RISE_M)).abs() < 1e-6);
        let top = (0..=2000)
            .map(|i| tr.spline.position(i as f32 / 2000.0).y)
            .fold(f32::MIN, f32::max);
        assert!((top - tr.apex_height).abs() < 1e-4, "apex {top}");
        // A requested apex high enough is kept.
        assert_eq!(Trajectory::reach(&spec()).apex_height, 0.25);
    }

    #[test]
    fn control_point_spline_interpolates_its_points() {
        let pts = [
            Vec3::ZERO,
            Vec3::new(0.1, 0.2, 0.0),
            Vec3::new(0.3, 0.25, 0.1),
            Vec3::new(0.4, 0.1, 0.1),
        ];
        let sp = Spline::through_points(&pts);
        for k in &sp.knots {
            let p = sp.position(k.s);
            assert!((p - k.position).length() < 1e-6);
        }
    }

    /// The fastest rate of the way `steps` (one per even step of s) as the
    /// path plays, sampled every 0.1 ms, radians per movement time.
    fn fastest_rate(path: &Trajectory, steps: &[f32]) -> f32 {
        let way = |s: f32| {
            let x = s * TIMING_SAMPLES as f32;
            let i = (x as usize).min(TIMING_SAMPLES - 1);
            steps[..i].iter().sum::<f32>() + steps[i] * (x - i as f32)
        };
        let dt = 1e-4;
        let n = (path.duration / dt) as usize;
        (0..n)
            .map(|k| (way(path.s_at((k + 1) as f32 * dt)) - way(path.s_at(k as f32 * dt))) / dt * path.duration)
            .fold(0.0, f32::max)
    }

    #[test]
    fn retiming_slows_the_path_where_the_arm_turns_fast() {
        let mut tr = Trajectory::reach(&spec());
        let plain = tr.clone();
        // The arm turns 20 times faster over an eighth of the path, early on.
        let steps: Vec<f32> = (0..TIMING_SAMPLES)
            .map(|i| if (8..16).contains(&i) { 0.2 } else { 0.01 })
            .collect();
        let before = fastest_rate(&plain, &steps);
        let peak = tr.retime_for(&steps).unwrap();
        let after = fastest_rate(&tr, &steps);
        assert!(!tr.timing.is_empty());
        assert!(after < 0.5 * before, "fastest {after} against {before} along s");
        // The rate planning compares is the played path's, within 2 %.
        assert!((after - peak).abs() <= 0.02 * peak, "played {after}, estimated {peak}");
        // The retimed path still starts and ends where and when it did.
        let t_end = tr.duration;
        assert_eq!(tr.s_at(0.0), 0.0);
        assert!((tr.s_at(t_end) - 1.0).abs() < 1e-6);
        assert!((tr.pose_at(t_end).translation - plain.pose_at(t_end).translation).length() < 1e-6);
        // Never back (but for the f32 rounding of the profile next to 1).
        let mut last = 0.0;
        for k in 0..=1000 {
            let s = tr.s_at(k as f32 * t_end / 1000.0);
            assert!(s >= last - 1e-5, "s falls at step {k}: {s} after {last}");
            last = s;
        }
    }

    /// Where the arm stands still (steps of zero) the hand still moves on:
    /// the retimed path starts at s = 0 and never jumps (at most 2% of s in
    /// a millisecond).
    #[test]
    fn a_still_arm_never_makes_the_hand_jump() {
        let mut tr = Trajectory::reach(&spec());
        let steps: Vec<f32> = (0..TIMING_SAMPLES)
            .map(|i| if (6..=40).contains(&i) { 0.05 } else { 0.0 })
            .collect();
        assert!(tr.retime_for(&steps).is_some());
        assert_eq!(tr.s_at(0.0), 0.0);
        let dt = 1e-3;
        let n = (tr.duration / dt) as usize;
        for k in 0..n {
            let (a, b) = (tr.s_at(k as f32 * dt), tr.s_at((k + 1) as f32 * dt));
            assert!(b - a <= 0.02 && b >= a - 1e-5, "s {a} -> {b} at step {k}");
        }
    }

    #[test]
    fn an_arm_that_turns_evenly_keeps_the_timing() {
        let mut tr = Trajectory::reach(&spec());
        assert!(tr.retime_for(&[0.01; TIMING_SAMPLES]).is_some());
        assert!(tr.timing.is_empty());
        assert_eq!(tr, Trajectory::reach(&spec()));
        // No motion, or steps of another count: nothing to time by.
        assert_eq!(tr.retime_for(&[0.0; TIMING_SAMPLES]), None);
        assert_eq!(tr.retime_for(&[0.01; 3]), None);
    }

    #[test]
    fn minimum_jerk_is_monotone_and_bell_shaped() {
        let mut last = 0.0;
        for i in 0..=100 {
            let s = minimum_jerk(i as f32 / 100.0);
            assert!(s >= last - 1e-7);
            last = s;
        }
        let v = |t: f32| (minimum_jerk(t + 1e-3) - minimum_jerk(t - 1e-3)) / 2e-3;
        assert!(v(0.5) > v(0.2) && v(0.5) > v(0.8) && (v(0.5) - 1.875).abs() < 1e-2);
    }
}
