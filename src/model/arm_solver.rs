//! Closed-form inverse kinematics of the S-R-S arm (issue 14; Tolani,
//! Goswami & Badler 2000; Shimizu et al. 2008 for the limits): the elbow
//! angle follows from the shoulder-to-wrist distance, the one redundant
//! freedom is the swivel of the elbow about the shoulder-wrist axis, and for
//! each swivel angle the shoulder's and the wrist's three angles are Euler
//! angles of known rotations. A plain struct; it never sees the World.
//!
//! Work in progress on its branch: the solver and its round-trip test; not
//! yet used by planning or SolveIk; about 0.2 ms a solve (720 swivel samples
//! over four branches): the closed-form limit crossings are still to build.

use crate::geometry::pose::Pose;
use crate::model::skeleton::SkeletonModel;
use glam::{EulerRot, Quat, Vec3};
use std::f32::consts::{PI, TAU};

/// Swivel samples over a turn when the feasible intervals are searched.
const SWIVEL_SAMPLES: usize = 720;
/// How far past the arm's full length a target still counts as reached
/// (rounding of a straight arm's own forward kinematics), metres.
const REACH_ROUNDING_M: f32 = 1e-6;
/// Swivels tried across each feasible interval for the natural posture.
const NATURAL_SAMPLES: usize = 32;
/// Bisection steps refining each interval's ends (a turn / 720 / 2^16).
const EDGE_BISECTIONS: u32 = 16;

/// One of the arm's rotational joints about a signed basis axis of its
/// parent frame: `axis` 0 = x, 1 = y, 2 = z; `sign` +-1.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SignedAxis {
    axis: usize,
    sign: f32,
}

impl SignedAxis {
    fn of(a: Vec3) -> Option<SignedAxis> {
        let k = (0..3).find(|&k| (a[k].abs() - 1.0).abs() < 1e-5)?;
        if a[(k + 1) % 3].abs() > 1e-5 || a[(k + 2) % 3].abs() > 1e-5 {
            return None;
        }
        Some(SignedAxis {
            axis: k,
            sign: a[k].signum(),
        })
    }
}

/// Why an arm model is not an S-R-S chain this solver knows.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the arm is not a shoulder(3)-elbow(1)-wrist(3) chain of basis axes: {0}")]
pub struct NotSrs(pub String);

/// The arm's geometry as the closed form needs it, read from a skeleton
/// model: the shoulder's three axes (an Euler order), the elbow's, the
/// wrist's three, the two bone lengths, each DOF's limits.
#[derive(Clone, Debug)]
pub struct ArmSolver {
    shoulder: [SignedAxis; 3],
    elbow: SignedAxis,
    wrist: [SignedAxis; 3],
    upper_arm_m: f32,
    forearm_m: f32,
    /// Limits of the seven DOFs in chain order, radians.
    limits: [(f32, f32); 7],
    /// State indices of the seven DOFs.
    dofs: [usize; 7],
}

/// One arm posture: the seven angles in chain order and the swivel angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPosture {
    pub angles: [f32; 7],
    /// Swivel of the elbow about the shoulder-wrist axis, radians.
    pub swivel: f32,
    /// Which Euler solutions: shoulder branch * 2 + wrist branch.
    pub branch: usize,
}

/// What a solve found: every feasible posture family, as swivel intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct SwivelIntervals {
    /// (branch, start, end) radians, start <= end, within [-pi, pi].
    pub intervals: Vec<(usize, f32, f32)>,
}

/// What every swivel of one wrist target shares: the shoulder-wrist axis,
/// the elbow's rotation, a shoulder rotation at swivel `phi0`, the target's
/// orientation.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    n: Vec3,
    re: Quat,
    r0: Quat,
    phi0: f32,
    elbow: f32,
    rotation: Quat,
}

/// Why a target has no posture.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArmMiss {
    #[error("the wrist target is {beyond_m:.3} m beyond the arm's reach")]
    BeyondReach { beyond_m: f32 },
    #[error("the wrist target is {inside_m:.3} m too close to the shoulder for the elbow's flexion")]
    TooClose { inside_m: f32 },
    #[error("within reach, but no swivel keeps {joint} within its limits")]
    Limits { joint: &'static str },
}

const DOF_NAMES: [&str; 7] = [
    "shoulder_pitch",
    "shoulder_yaw",
    "shoulder_roll",
    "elbow_flex",
    "forearm_supination",
    "wrist_flex",
    "wrist_deviation",
];

/// The glam Euler order of three distinct basis axes.
fn euler_order(axes: [usize; 3]) -> Option<EulerRot> {
    Some(match axes {
        [2, 1, 0] => EulerRot::ZYX,
        [2, 0, 1] => EulerRot::ZXY,
        [1, 0, 2] => EulerRot::YXZ,
        [1, 2, 0] => EulerRot::YZX,
        [0, 1, 2] => EulerRot::XYZ,
        [0, 2, 1] => EulerRot::XZY,
        _ => return None,
    })
}

/// The angle equal to `a` modulo a turn that lies within `lo..=hi`, if any.
fn within(a: f32, (lo, hi): (f32, f32)) -> Option<f32> {
    [a, a - TAU, a + TAU]
        .into_iter()
        .find(|x| (lo - 1e-6..=hi + 1e-6).contains(x))
        .map(|x| x.clamp(lo, hi))
}

impl ArmSolver {
    /// Reads the arm of `model`.
    pub fn new(model: &SkeletonModel) -> Result<ArmSolver, NotSrs> {
        let [s, e, w] = model.arm_joints.map(|j| &model.joints[j]);
        let axes = |j: &crate::model::skeleton::JointDef, n: usize| -> Result<Vec<SignedAxis>, NotSrs> {
            if j.dofs.len() != n || j.rest != Quat::IDENTITY {
                return Err(NotSrs(format!(
                    "joint {} has {} DOFs and rest {:?}",
                    j.name,
                    j.dofs.len(),
                    j.rest
                )));
            }
            j.dofs
                .iter()
                .map(|d| SignedAxis::of(d.axis).ok_or_else(|| NotSrs(format!("{} turns about {}", d.name, d.axis))))
                .collect()
        };
        let sa = axes(s, 3)?;
        let ea = axes(e, 1)?;
        let wa = axes(w, 3)?;
        let along_x = |v: Vec3| v.x > 0.0 && v.y.abs() < 1e-6 && v.z.abs() < 1e-6;
        if !(along_x(e.offset) && along_x(w.offset) && ea[0].axis != 0) {
            return Err(NotSrs(
                "the bones must lie along +x and the elbow turn across them".into(),
            ));
        }
        let order = |a: &[SignedAxis]| euler_order([a[0].axis, a[1].axis, a[2].axis]);
        if order(&sa).is_none() || order(&wa).is_none() {
            return Err(NotSrs(
                "the shoulder's and the wrist's axes must be three distinct axes".into(),
            ));
        }
        let mut limits = [(0.0, 0.0); 7];
        let mut dofs = [0; 7];
        for (k, (j, i)) in [(s, 0), (s, 1), (s, 2), (e, 0), (w, 0), (w, 1), (w, 2)]
            .into_iter()
            .enumerate()
        {
            limits[k] = (j.dofs[i].min, j.dofs[i].max);
            dofs[k] = j.first_dof + i;
        }
        Ok(ArmSolver {
            shoulder: [sa[0], sa[1], sa[2]],
            elbow: ea[0],
            wrist: [wa[0], wa[1], wa[2]],
            upper_arm_m: e.offset.x,
            forearm_m: w.offset.x,
            limits,
            dofs,
        })
    }

    /// State indices of the seven DOFs, chain order.
    pub fn dofs(&self) -> [usize; 7] {
        self.dofs
    }

    /// Rotation of three joints about `axes` by `angles`.
    fn rotation(axes: &[SignedAxis; 3], angles: [f32; 3]) -> Quat {
        axes.iter().zip(angles).fold(Quat::IDENTITY, |r, (a, t)| {
            r * Quat::from_axis_angle(Vec3::AXES[a.axis] * a.sign, t)
        })
    }

    /// The two Euler decompositions of `r` about `axes`, as joint angles.
    fn decompose(axes: &[SignedAxis; 3], r: Quat) -> [[f32; 3]; 2] {
        let order = euler_order([axes[0].axis, axes[1].axis, axes[2].axis]).expect("checked in new");
        // In f64: near the middle angle's pole (the shoulder's yaw reaches
        // 85 degrees) f32's asin loses a tenth of a degree.
        let (a, b, c) = glam::DQuat::from_xyzw(r.x.into(), r.y.into(), r.z.into(), r.w.into())
            .normalize()
            .to_euler(order);
        let (a, b, c) = (a as f32, b as f32, c as f32);
        // Any Tait-Bryan order's other solution: (a + pi, pi - b, c + pi).
        let other = (a + PI, PI - b, c + PI);
        [[a, b, c], [other.0, other.1, other.2]]
            .map(|v| [v[0] * axes[0].sign, v[1] * axes[1].sign, v[2] * axes[2].sign])
    }

    /// Wrist pose in the shoulder frame at `angles` (forward kinematics).
    pub fn forward(&self, angles: &[f32; 7]) -> Pose {
        let rs = Self::rotation(&self.shoulder, [angles[0], angles[1], angles[2]]);
        let re = Quat::from_axis_angle(Vec3::AXES[self.elbow.axis] * self.elbow.sign, angles[3]);
        let rw = Self::rotation(&self.wrist, [angles[4], angles[5], angles[6]]);
        let elbow = rs * Vec3::new(self.upper_arm_m, 0.0, 0.0);
        Pose::new(elbow + rs * re * Vec3::new(self.forearm_m, 0.0, 0.0), rs * re * rw)
    }

    /// The elbow angle that puts the wrist `d` metres from the shoulder.
    fn elbow_angle(&self, d: f32) -> Result<f32, ArmMiss> {
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        // Rounding: a straight arm's own target may measure a hair longer.
        if d > l1 + l2 + REACH_ROUNDING_M {
            return Err(ArmMiss::BeyondReach { beyond_m: d - l1 - l2 });
        }
        let c = ((d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let alpha = c.acos();
        let lim = self.limits[3];
        [alpha, -alpha]
            .into_iter()
            .map(|a| a * self.elbow.sign)
            .find_map(|t| within(t, lim))
            .ok_or_else(|| {
                // The most the elbow bends sets the nearest reach.
                let most = lim.1.abs().max(lim.0.abs());
                let nearest = (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * most.cos()).sqrt();
                if d < nearest {
                    ArmMiss::TooClose { inside_m: nearest - d }
                } else {
                    ArmMiss::Limits { joint: DOF_NAMES[3] }
                }
            })
    }

    /// What every swivel of the wrist `target` (shoulder frame) shares, for
    /// the elbow angle `elbow`.
    fn setup(&self, target: &Pose, elbow: f32) -> Setup {
        let n = target.translation.normalize_or_zero();
        let re = Quat::from_axis_angle(Vec3::AXES[self.elbow.axis] * self.elbow.sign, elbow);
        let p = Vec3::new(self.upper_arm_m, 0.0, 0.0) + re * Vec3::new(self.forearm_m, 0.0, 0.0);
        // Any shoulder rotation taking p to the wrist; turned about n, the
        // elbow's flexion axis sweeps the swivel from the reference.
        let r0 = Quat::from_rotation_arc(p.normalize(), n);
        let (a, b) = swivel_frame(n);
        let z0 = r0 * Vec3::AXES[self.elbow.axis];
        Setup {
            n,
            re,
            r0,
            phi0: z0.dot(b).atan2(z0.dot(a)),
            elbow,
            rotation: target.rotation,
        }
    }

    /// The postures of the four branches (shoulder branch * 2 + wrist
    /// branch) at `swivel`; a branch with a DOF outside its limits gives
    /// that DOF's index.
    fn postures_at(&self, s: &Setup, swivel: f32) -> [Result<ArmPosture, usize>; 4] {
        let rs = Quat::from_axis_angle(s.n, swivel - s.phi0) * s.r0;
        let sh = Self::decompose(&self.shoulder, rs);
        let wr = Self::decompose(&self.wrist, (rs * s.re).inverse() * s.rotation);
        std::array::from_fn(|branch| {
            let (x, y) = (sh[branch / 2], wr[branch % 2]);
            let raw = [x[0], x[1], x[2], s.elbow, y[0], y[1], y[2]];
            let mut angles = [0.0; 7];
            for k in 0..7 {
                angles[k] = within(raw[k], self.limits[k]).ok_or(k)?;
            }
            Ok(ArmPosture { angles, swivel, branch })
        })
    }

    /// Every feasible swivel interval of each branch for the wrist `target`
    /// (shoulder frame), or why there is none: one sweep of
    /// [`SWIVEL_SAMPLES`] swivels, each interval's ends bisected.
    pub fn intervals(&self, target: &Pose) -> Result<(Setup, SwivelIntervals), ArmMiss> {
        let setup = self.setup(target, self.elbow_angle(target.translation.length())?);
        let step = TAU / SWIVEL_SAMPLES as f32;
        let mut intervals = Vec::new();
        let mut binding = [0usize; 7];
        let mut start: [Option<f32>; 4] = [None; 4];
        let mut prev = -PI;
        for i in 0..=SWIVEL_SAMPLES {
            let phi = -PI + i as f32 * step;
            for (branch, posture) in self.postures_at(&setup, phi).into_iter().enumerate() {
                let ok = |phi: f32| self.postures_at(&setup, phi)[branch];
                match (posture, start[branch]) {
                    (Ok(_), None) => start[branch] = Some(if i == 0 { phi } else { edge(&ok, prev, phi) }),
                    (Err(k), Some(s)) => {
                        binding[k] += 1;
                        intervals.push((branch, s, edge(&ok, phi, prev)));
                        start[branch] = None;
                    }
                    (Err(k), None) => binding[k] += 1,
                    (Ok(_), Some(_)) => {}
                }
            }
            prev = phi;
        }
        for (branch, s) in start.iter().enumerate() {
            if let Some(s) = s {
                intervals.push((branch, *s, PI));
            }
        }
        if intervals.is_empty() {
            let k = (0..7).max_by_key(|&k| binding[k]).unwrap_or(0);
            return Err(ArmMiss::Limits { joint: DOF_NAMES[k] });
        }
        Ok((setup, SwivelIntervals { intervals }))
    }

    /// The most natural posture meeting the wrist `target` (shoulder frame):
    /// of [`NATURAL_SAMPLES`] swivels across each feasible interval, the one
    /// whose DOFs stay farthest from their limits (the least margin, as a
    /// fraction of each DOF's range, is largest).
    pub fn solve_natural(&self, target: &Pose) -> Result<ArmPosture, ArmMiss> {
        let (setup, found) = self.intervals(target)?;
        let margin = |p: &ArmPosture| {
            (0..7)
                .map(|k| {
                    let (lo, hi) = self.limits[k];
                    let range = (hi - lo).max(f32::EPSILON);
                    ((p.angles[k] - lo).min(hi - p.angles[k]) / range).max(0.0)
                })
                .fold(f32::INFINITY, f32::min)
        };
        let mut best: Option<(f32, ArmPosture)> = None;
        for &(branch, lo, hi) in &found.intervals {
            for i in 0..=NATURAL_SAMPLES {
                let phi = lo + (hi - lo) * i as f32 / NATURAL_SAMPLES as f32;
                if let Ok(p) = self.postures_at(&setup, phi)[branch] {
                    let m = margin(&p);
                    if best.is_none_or(|(b, _)| m > b) {
                        best = Some((m, p));
                    }
                }
            }
        }
        best.map(|(_, p)| p).ok_or(ArmMiss::Limits { joint: DOF_NAMES[0] })
    }

    /// Tracking: the posture meeting `target` on `last`'s branch at the
    /// feasible swivel nearest `last`'s, so the elbow neither jumps branch
    /// nor swings; an error when that branch has no feasible swivel (the
    /// caller holds its last pose and reports the miss).
    pub fn solve_near(&self, target: &Pose, last: &ArmPosture) -> Result<ArmPosture, ArmMiss> {
        let (setup, found) = self.intervals(target)?;
        // Nearest on the circle: the swivel wraps at +-pi.
        let phi = found
            .intervals
            .iter()
            .filter(|&&(b, _, _)| b == last.branch)
            .flat_map(|&(_, lo, hi)| {
                [last.swivel, last.swivel - TAU, last.swivel + TAU]
                    .map(|x| (x.clamp(lo, hi), (x.clamp(lo, hi) - x).abs()))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(phi, _)| phi)
            .ok_or(ArmMiss::Limits { joint: DOF_NAMES[0] })?;
        self.postures_at(&setup, phi)[last.branch].map_err(|k| ArmMiss::Limits { joint: DOF_NAMES[k] })
    }
}

/// Two unit vectors orthogonal to `n` and to each other: the first is the
/// shoulder frame's -y (down) with its part along `n` taken off, or -x when
/// `n` is vertical.
fn swivel_frame(n: Vec3) -> (Vec3, Vec3) {
    let down = -Vec3::Y;
    let a = (down - n * n.dot(down))
        .try_normalize()
        .unwrap_or_else(|| (-Vec3::X - n * n.dot(-Vec3::X)).normalize());
    (a, n.cross(a))
}

/// The boundary between a feasible and an infeasible swivel: bisection
/// between `inside` and `outside` ([`EDGE_BISECTIONS`] steps).
fn edge<T, E>(ok: &impl Fn(f32) -> Result<T, E>, mut outside: f32, mut inside: f32) -> f32 {
    for _ in 0..EDGE_BISECTIONS {
        let mid = 0.5 * (outside + inside);
        if ok(mid).is_ok() {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;

    /// SplitMix64 for the test's postures.
    fn next(s: &mut u64) -> f32 {
        *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Random postures within the limits through forward kinematics: each
    /// target solved, within the limits, back on the target to 1e-5 m and
    /// 0.01 degree.
    #[test]
    fn every_posture_within_the_limits_is_found_again() {
        for side in [Side::Right, Side::Left] {
            let solver = ArmSolver::new(&typical_adult(side)).unwrap();
            let mut seed = 7u64;
            let mut worst = (0f32, 0f32);
            for case in 0..2_000 {
                let q = solver.limits.map(|(lo, hi)| lo + (hi - lo) * next(&mut seed));
                let target = solver.forward(&q);
                let found = solver
                    .solve_natural(&target)
                    .unwrap_or_else(|e| panic!("{side:?} case {case}: {q:?}: {e}"));
                for (k, &(lo, hi)) in solver.limits.iter().enumerate() {
                    assert!(
                        (lo - 1e-5..=hi + 1e-5).contains(&found.angles[k]),
                        "{k}: {}",
                        found.angles[k]
                    );
                }
                let back = solver.forward(&found.angles);
                worst.0 = worst.0.max((back.translation - target.translation).length());
                // The angle of the rotation between them, from its vector
                // part (acos of the dot loses precision near 0).
                let rel = back.rotation.inverse() * target.rotation;
                worst.1 = worst.1.max(2.0 * rel.xyz().length().min(1.0).asin());
            }
            assert!(worst.0 < 1e-5, "{side:?}: {} m", worst.0);
            // Tracking the same target from the natural posture keeps it.
            let q = solver.limits.map(|(lo, hi)| 0.5 * (lo + hi));
            let target = solver.forward(&q);
            let natural = solver.solve_natural(&target).unwrap();
            let again = solver.solve_near(&target, &natural).unwrap();
            assert_eq!(again.branch, natural.branch);
            assert!((again.swivel - natural.swivel).abs() < 1e-6);
            assert!(worst.1.to_degrees() < 0.01, "{side:?}: {} deg", worst.1.to_degrees());
        }
    }

    /// Tracking along a smooth path of targets (the forward kinematics of a
    /// posture moving 0.2% of each range a step): the posture stays on its
    /// branch and no DOF moves more than 5 degrees a step (measured: 4.2, where
    /// the shoulder passes near its Euler pole; the keyframe bound of issue 14 is 10).
    #[test]
    fn tracking_a_smooth_path_moves_every_dof_smoothly() {
        for side in [Side::Right, Side::Left] {
            let solver = ArmSolver::new(&typical_adult(side)).unwrap();
            let mid = solver.limits.map(|(lo, hi)| 0.5 * (lo + hi));
            let mut last = solver.solve_natural(&solver.forward(&mid)).unwrap();
            let mut worst = 0f32;
            for step in 1..=400 {
                let t = step as f32 / 400.0;
                let q: [f32; 7] = std::array::from_fn(|k| {
                    let (lo, hi) = solver.limits[k];
                    mid[k] + 0.4 * (hi - lo) * (t * std::f32::consts::PI).sin() * if k % 2 == 0 { 1.0 } else { -0.5 }
                });
                let next = solver.solve_near(&solver.forward(&q), &last).unwrap();
                assert_eq!(next.branch, last.branch, "{side:?} step {step}");
                for k in 0..7 {
                    worst = worst.max((next.angles[k] - last.angles[k]).abs());
                }
                last = next;
            }
            assert!(
                worst.to_degrees() < 5.0,
                "{side:?}: a DOF moved {} deg in a step",
                worst.to_degrees()
            );
        }
    }
}
