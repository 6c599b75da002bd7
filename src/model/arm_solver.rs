//! Closed-form inverse kinematics of the S-R-S arm (Tolani, Goswami &
//! Badler 2000; Shimizu et al. 2008 for the limits): the elbow angle follows
//! from the shoulder-to-wrist distance, the one redundant freedom is the
//! swivel of the elbow about the shoulder-wrist axis, and for each swivel
//! the shoulder's and the wrist's three angles are Euler angles of
//! rotations that are linear in the swivel's sine and cosine. A joint limit
//! is crossed where `a sin(phi) + b cos(phi) + c = 0`, so each DOF's feasible
//! swivels are arcs found in closed form; their intersection, per solution
//! branch, is every posture that meets the target. A plain struct; it never
//! sees the World.
//!
//! The swivel `phi` is the direction of the elbow's flexion axis about the
//! shoulder-wrist axis, measured from straight down (the shoulder frame's
//! -y, with its part along the axis taken off); the elbow itself points a
//! quarter turn from it.

use crate::geometry::pose::Pose;
use glam::{DMat3, DQuat, DVec3, Quat, Vec3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// How far past the arm's full length a target still counts as reached
/// (rounding of a straight arm's own forward kinematics), metres.
const REACH_ROUNDING_M: f32 = 1e-6;
/// Swivels sampled over a turn for the natural posture (with the preferred
/// swivel).
const NATURAL_SAMPLES: usize = 8;
/// Golden-section steps refining the natural swivel around the best sample.
const NATURAL_REFINE: usize = 6;
/// The natural elbow: this far out of straight down (away from the body).
pub const NATURAL_ELBOW_OUT_DEG: f32 = 30.0;
/// Weight of the elbow's departure from [`NATURAL_ELBOW_OUT_DEG`] (0 there,
/// 1 opposite) against the least limit margin in the natural score.
pub const NATURAL_ELBOW_WEIGHT: f64 = 0.25;
/// Most the tracking swivel moves in one solve; farther, the arm would
/// swing to another part of its feasible set, so the solve is a miss.
pub const MAX_TRACKING_SWING_DEG: f32 = 10.0;
/// The most tracking's Newton step moves the swivel, radians.
const NEAR_STEP_RAD: f64 = 0.05;
/// Newton steps per tracking solve (on the angles' second-order model: one
/// evaluation of the angles and their rates, one of the result).
const NEAR_ITERATIONS: usize = 3;
/// Slack of a DOF at its limit: an angle this far past is the limit.
const LIMIT_SLACK_RAD: f64 = 1e-6;

/// One of the arm's rotational joints about a signed basis axis of its
/// parent frame: `axis` 0 = x, 1 = y, 2 = z; `sign` +-1.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SignedAxis {
    axis: usize,
    sign: f64,
}

impl SignedAxis {
    fn of(a: Vec3) -> Option<SignedAxis> {
        let k = (0..3).find(|&k| (a[k].abs() - 1.0).abs() < 1e-5)?;
        if a[(k + 1) % 3].abs() > 1e-5 || a[(k + 2) % 3].abs() > 1e-5 {
            return None;
        }
        Some(SignedAxis {
            axis: k,
            sign: f64::from(a[k].signum()),
        })
    }

    fn vector(self) -> DVec3 {
        DVec3::AXES[self.axis] * self.sign
    }
}

/// Why an arm model is not an S-R-S chain this solver knows.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the arm is not a shoulder(3)-elbow(1)-wrist(3) chain of basis axes: {0}")]
pub struct NotSrs(pub String);

/// An arm as a skeleton model has it: the shoulder joint (three DOFs, rest
/// identity) at `shoulder_offset` in the base frame, the elbow (one DOF) at
/// `upper_arm` in the shoulder's frame, the wrist (three DOFs) at `forearm`
/// in the elbow's; each DOF's axis and limits (chain order) and state index.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmChain {
    pub shoulder_offset: Vec3,
    pub shoulder: [Vec3; 3],
    pub upper_arm: Vec3,
    pub elbow: Vec3,
    pub forearm: Vec3,
    pub wrist: [Vec3; 3],
    /// Limits of the seven DOFs, radians.
    pub limits: [(f32, f32); 7],
    pub dofs: [usize; 7],
    /// +1 when the base frame's +z points away from the body (a right
    /// arm), -1 when toward it.
    pub lateral_z: f32,
}

/// The arm's geometry as the closed form needs it, read from a skeleton
/// model: the shoulder's three axes (an Euler order), the elbow's, the
/// wrist's three, the two bone lengths, each DOF's limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSolver {
    shoulder: [SignedAxis; 3],
    elbow: SignedAxis,
    wrist: [SignedAxis; 3],
    /// The shoulder joint's place in the base frame.
    shoulder_offset: Vec3,
    upper_arm_m: f64,
    forearm_m: f64,
    /// Limits of the seven DOFs in chain order, radians.
    limits: [(f32, f32); 7],
    /// State indices of the seven DOFs.
    dofs: [usize; 7],
    /// The natural elbow swivel (elbow direction from straight down).
    natural_elbow: f64,
    /// Cosine and sine of each Euler DOF's two limits about its unsigned
    /// axis (0-2 shoulder, 3-5 wrist).
    limit_trig: [[(f64, f64); 2]; 6],
    /// The sign of the elbow's bend from straight, and where the elbow then
    /// points from its flexion axis about the shoulder-wrist axis.
    bend: (f64, f64),
    /// One over each DOF's range (the natural posture's margins).
    range_inverse: [f64; 7],
    /// A bit per branch (shoulder branch * 2 + wrist branch) whose middle
    /// angles the limits allow.
    branches: u8,
}

/// Every branch's bit.
const ALL_BRANCHES: u8 = 0b1111;

/// One arm posture: the seven angles in chain order, its swivel and branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPosture {
    pub angles: [f32; 7],
    /// Direction of the elbow's flexion axis about the shoulder-wrist axis,
    /// from straight down, radians in [-pi, pi).
    pub swivel: f32,
    /// Which Euler solutions: shoulder branch * 2 + wrist branch (branch 0
    /// has the middle angle within +-90 degrees).
    pub branch: usize,
}

/// Every posture family meeting one target: feasible swivel intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct SwivelIntervals {
    /// (branch, start, end) radians, start <= end, within [-pi, pi].
    pub intervals: Vec<(usize, f32, f32)>,
}

/// Why a target has no posture.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ArmMiss {
    #[error("the wrist target is {beyond_m:.4} m beyond the arm's reach")]
    BeyondReach { beyond_m: f32 },
    #[error("the wrist target is {inside_m:.4} m too close to the shoulder for the elbow's flexion")]
    TooClose { inside_m: f32 },
    #[error("within reach, but no elbow swivel keeps {joint} within its limits")]
    Limits { joint: &'static str },
    #[error("keeping {joint} within its limits would swing the elbow {swing_deg:.1} deg at once")]
    Swing { joint: &'static str, swing_deg: f32 },
}

/// The seven DOFs' names in chain order, as the skeleton names them.
pub const ARM_DOF_NAMES: [&str; 7] = [
    "shoulder_pitch",
    "shoulder_yaw",
    "shoulder_roll",
    "elbow_flex",
    "forearm_supination",
    "wrist_flex",
    "wrist_deviation",
];

/// `s sin(phi) + c cos(phi) + k`: a matrix element of the shoulder's or the
/// wrist's rotation as a function of the swivel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Wave {
    s: f64,
    c: f64,
    k: f64,
}

impl Wave {
    fn at(self, (sin, cos): (f64, f64)) -> f64 {
        self.s * sin + self.c * cos + self.k
    }

    /// The wave and its first and second derivatives.
    fn with_rates(self, (sin, cos): (f64, f64)) -> (f64, f64, f64) {
        let (a, b) = (self.s * sin, self.c * cos);
        (a + b + self.k, self.s * cos - self.c * sin, -(a + b))
    }

    /// `a self + b other`.
    fn mix(self, a: f64, other: Wave, b: f64) -> Wave {
        Wave {
            s: a * self.s + b * other.s,
            c: a * self.c + b * other.c,
            k: a * self.k + b * other.k,
        }
    }

    fn scale(self, a: f64) -> Wave {
        self.mix(a, self, 0.0)
    }

    /// The swivels in [-pi, pi) where the wave is zero (none when it never
    /// is or always is).
    fn zeros(self) -> [Option<f64>; 2] {
        // s sin + c cos = r cos(phi - delta).
        let r = self.s.hypot(self.c);
        if r < 1e-12 {
            return [None, None];
        }
        let x = -self.k / r;
        if !(-1.0..=1.0).contains(&x) {
            return [None, None];
        }
        let (delta, w) = (self.s.atan2(self.c), x.acos());
        [Some(wrap(delta + w)), Some(wrap(delta - w))]
    }
}

/// The chain index (0-6, the elbow 3) of Euler DOF `e` (0-2 shoulder, 3-5
/// wrist).
fn chain_index(e: usize) -> usize {
    if e < 3 { e } else { e + 1 }
}

/// `x` modulo a turn, in [-pi, pi).
fn wrap(x: f64) -> f64 {
    x - TAU * ((x + PI) / TAU).floor()
}

/// A rotation whose matrix elements are waves: `S sin(phi) + C cos(phi) + K`.
#[derive(Clone, Copy, Debug)]
struct WaveMat {
    s: DMat3,
    c: DMat3,
    k: DMat3,
}

impl WaveMat {
    /// Element (row, column).
    fn at(&self, r: usize, c: usize) -> Wave {
        Wave {
            s: self.s.col(c)[r],
            c: self.c.col(c)[r],
            k: self.k.col(c)[r],
        }
    }

    /// `p self q`.
    fn between(&self, p: DMat3, q: DMat3) -> WaveMat {
        WaveMat {
            s: p * self.s * q,
            c: p * self.c * q,
            k: p * self.k * q,
        }
    }

    fn transpose(&self) -> WaveMat {
        WaveMat {
            s: self.s.transpose(),
            c: self.c.transpose(),
            k: self.k.transpose(),
        }
    }
}

/// One Euler angle as a function of the swivel: an outer angle
/// `atan2(u, v)` (other branch: + pi) or the middle `asin(s)` (other
/// branch: pi - it), about its unsigned axis.
#[derive(Clone, Copy, Debug)]
enum Angle {
    Outer { u: Wave, v: Wave },
    Middle { s: Wave },
}

impl Angle {
    /// The angle of `branch` and its first and second derivatives with
    /// respect to the swivel, at the swivel whose sine and cosine are `sc`.
    fn with_rates(self, sc: (f64, f64), branch: usize) -> (f64, f64, f64) {
        match self {
            Angle::Outer { u, v } => {
                let (u0, u1, u2) = u.with_rates(sc);
                let (v0, v1, v2) = v.with_rates(sc);
                let (uf, vf) = (u0 as f32, v0 as f32);
                let a = f64::from(if branch == 0 { uf.atan2(vf) } else { (-uf).atan2(-vf) });
                let d = (u0 * u0 + v0 * v0).max(1e-24);
                let n = u1 * v0 - u0 * v1;
                let (n1, d1) = (u2 * v0 - u0 * v2, 2.0 * (u0 * u1 + v0 * v1));
                (a, n / d, (n1 * d - n * d1) / (d * d))
            }
            Angle::Middle { s } => {
                let (w0, w1, w2) = s.with_rates(sc);
                let w0 = w0.clamp(-1.0, 1.0);
                let a = f64::from((w0 as f32).asin());
                let c2 = (1.0 - w0 * w0).max(1e-12);
                let c = c2.sqrt();
                let (r1, r2) = (w1 / c, w2 / c + w0 * w1 * w1 / (c2 * c));
                if branch == 0 { (a, r1, r2) } else { (PI - a, -r1, -r2) }
            }
        }
    }

    fn at(self, sc: (f64, f64), branch: usize) -> f64 {
        match self {
            Angle::Outer { u, v } => {
                // f32 trigonometry (1e-7 rad; f64's atan2 is twice the
                // cost): the waves themselves are f64.
                let (u, v) = (u.at(sc) as f32, v.at(sc) as f32);
                f64::from(if branch == 0 { u.atan2(v) } else { (-u).atan2(-v) })
            }
            Angle::Middle { s } => {
                let a = f64::from((s.at(sc).clamp(-1.0, 1.0) as f32).asin());
                if branch == 0 { a } else { PI - a }
            }
        }
    }
}

/// The three Euler angles of a rotation `R = R_i(a) R_j(b) R_k(c)` about
/// the distinct basis axes `(i, j, k)`, from its matrix elements.
fn euler_angles(axes: [usize; 3], m: &WaveMat) -> [Angle; 3] {
    let [i, j, k] = axes;
    // +1 for the cyclic orders (xyz, yzx, zxy), -1 for the others.
    let e = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    [
        Angle::Outer {
            u: m.at(j, k).scale(-e),
            v: m.at(k, k),
        },
        Angle::Middle { s: m.at(i, k).scale(e) },
        Angle::Outer {
            u: m.at(i, j).scale(-e),
            v: m.at(i, i),
        },
    ]
}

/// Up to sixteen disjoint arcs of the swivel within [-pi, pi], ascending.
#[derive(Clone, Copy, Debug)]
struct Arcs {
    n: usize,
    a: [(f64, f64); 16],
}

impl Arcs {
    const EMPTY: Arcs = Arcs {
        n: 0,
        a: [(0.0, 0.0); 16],
    };

    fn items(&self) -> &[(f64, f64)] {
        &self.a[..self.n]
    }

    /// Appends `[lo, hi]` (ascending order), merging it with the last arc
    /// when they touch.
    fn push(&mut self, lo: f64, hi: f64) {
        if hi < lo {
            return;
        }
        if self.n > 0 && self.a[self.n - 1].1 >= lo {
            self.a[self.n - 1].1 = self.a[self.n - 1].1.max(hi);
            return;
        }
        // A DOF has at most 3 arcs, the intersection of m and n arcs at most
        // m + n - 1: six DOFs give at most 13.
        self.a[self.n] = (lo, hi);
        self.n += 1;
    }

    fn intersect(&self, other: &Arcs) -> Arcs {
        let mut out = Arcs::EMPTY;
        let (mut i, mut j) = (0, 0);
        while i < self.n && j < other.n {
            let (a, b) = (self.a[i], other.a[j]);
            let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
            if lo <= hi {
                out.push(lo, hi);
            }
            if a.1 < b.1 { i += 1 } else { j += 1 }
        }
        out
    }

    fn measure(&self) -> f64 {
        self.items().iter().map(|(lo, hi)| hi - lo).sum()
    }
}

/// What every swivel of one wrist target shares: the six Euler angles as
/// functions of the swivel, the elbow's angle, where the elbow points at
/// swivel 0.
#[derive(Clone, Copy, Debug)]
struct Setup {
    angles: [Angle; 6],
    elbow: f64,
    /// The elbow's direction from straight down, less the swivel.
    elbow_offset: f64,
    /// The shoulder-wrist axis and the swivel's frame about it (0: down).
    frame: (DVec3, DVec3, DVec3),
}

/// The angle equal to `a` modulo a turn that lies within `lo..=hi` (with
/// [`LIMIT_SLACK_RAD`]), clamped into it, if any.
fn within(a: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    [a, a - TAU, a + TAU]
        .into_iter()
        .find(|x| (lo - LIMIT_SLACK_RAD..=hi + LIMIT_SLACK_RAD).contains(x))
        .map(|x| x.clamp(lo, hi))
}

/// Two unit vectors orthogonal to `n` and to each other: the first is the
/// shoulder frame's -y (down) with its part along `n` taken off, or -x when
/// `n` is vertical.
fn swivel_frame(n: DVec3) -> (DVec3, DVec3) {
    let a = (DVec3::NEG_Y - n * n.dot(DVec3::NEG_Y))
        .try_normalize()
        .unwrap_or_else(|| (DVec3::NEG_X - n * n.dot(DVec3::NEG_X)).normalize());
    (a, n.cross(a))
}

/// The angle that turns `from` to `to` about `n` (both taken in the plane
/// normal to `n`).
fn turn_about(n: DVec3, from: DVec3, to: DVec3) -> f64 {
    n.dot(from.cross(to)).atan2(from.dot(to) - from.dot(n) * to.dot(n))
}

/// The skew matrix of `n` (`[n]x v = n x v`).
fn skew(n: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, n.z, -n.y),
        DVec3::new(-n.z, 0.0, n.x),
        DVec3::new(n.y, -n.x, 0.0),
    )
}

fn dquat(q: Quat) -> DQuat {
    DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()).normalize()
}

impl ArmSolver {
    /// The solver of the arm `chain` (a skeleton model's arm:
    /// [`crate::model::SkeletonModel::arm_solver`]).
    pub fn new(chain: &ArmChain) -> Result<ArmSolver, NotSrs> {
        let axis = |k: usize, a: Vec3| {
            SignedAxis::of(a).ok_or_else(|| NotSrs(format!("{} turns about {a}, not a basis axis", ARM_DOF_NAMES[k])))
        };
        let sa = [
            axis(0, chain.shoulder[0])?,
            axis(1, chain.shoulder[1])?,
            axis(2, chain.shoulder[2])?,
        ];
        let ea = axis(3, chain.elbow)?;
        let wa = [
            axis(4, chain.wrist[0])?,
            axis(5, chain.wrist[1])?,
            axis(6, chain.wrist[2])?,
        ];
        let along_x = |v: Vec3| v.x > 0.0 && v.y.abs() < 1e-6 && v.z.abs() < 1e-6;
        if !(along_x(chain.upper_arm) && along_x(chain.forearm) && ea.axis != 0) {
            return Err(NotSrs(
                "the bones must lie along +x and the elbow turn across them".into(),
            ));
        }
        let distinct = |a: &[SignedAxis; 3]| a[0].axis != a[1].axis && a[1].axis != a[2].axis && a[0].axis != a[2].axis;
        if !(distinct(&sa) && distinct(&wa)) {
            return Err(NotSrs(
                "the shoulder's and the wrist's axes must be three distinct axes".into(),
            ));
        }
        let out = f64::from(NATURAL_ELBOW_OUT_DEG).to_radians();
        let mut solver = ArmSolver {
            shoulder: sa,
            elbow: ea,
            wrist: wa,
            shoulder_offset: chain.shoulder_offset,
            upper_arm_m: chain.upper_arm.x.into(),
            forearm_m: chain.forearm.x.into(),
            limits: chain.limits,
            dofs: chain.dofs,
            // The swivel frame's second axis (n x down) points medially
            // when +z is lateral.
            natural_elbow: if chain.lateral_z > 0.0 { -out } else { out },
            limit_trig: [[(1.0, 0.0); 2]; 6],
            range_inverse: chain.limits.map(|(lo, hi)| 1.0 / f64::from(hi - lo).max(1e-3)),
            bend: (1.0, 0.0),
            branches: ALL_BRANCHES,
        };
        for e in 0..6 {
            let (_, (lo, hi)) = solver.euler_dof(e);
            solver.limit_trig[e] = [(lo.cos(), lo.sin()), (hi.cos(), hi.sin())];
        }
        let bent = [0.5, -0.5]
            .into_iter()
            .find_map(|a| within(a * solver.elbow.sign, solver.limit(3)))
            .unwrap_or(solver.limit(3).1);
        let upper = DVec3::X * solver.upper_arm_m;
        let q = (upper + solver.elbow_rotation(bent) * (DVec3::X * solver.forearm_m)).normalize();
        solver.bend = (
            bent.signum(),
            turn_about(q, solver.elbow.vector(), upper - q * q.dot(upper)),
        );
        // A group's second branch has its middle angle past +-90 degrees.
        let second = |e: usize| {
            let (_, (lo, hi)) = solver.euler_dof(e);
            hi - lo >= TAU || [lo, hi].iter().any(|&x| wrap(x).abs() > FRAC_PI_2) || wrap(lo) > wrap(hi)
        };
        solver.branches = (0..4)
            .filter(|&b| (b / 2 == 0 || second(1)) && (b % 2 == 0 || second(4)))
            .fold(0, |m, b| m | (1 << b));
        Ok(solver)
    }

    /// State indices of the seven DOFs, chain order.
    pub fn dofs(&self) -> [usize; 7] {
        self.dofs
    }

    /// Limits of the seven DOFs, chain order, radians.
    pub fn limits(&self) -> [(f32, f32); 7] {
        self.limits
    }

    /// Shoulder to wrist with the elbow straight, metres.
    pub fn reach(&self) -> f32 {
        (self.upper_arm_m + self.forearm_m) as f32
    }

    /// The shoulder's frame (where the solver works) in the world, for the
    /// skeleton's base pose `base`.
    pub fn shoulder_frame(&self, base: &Pose) -> Pose {
        base.mul(&Pose::from_translation(self.shoulder_offset))
    }

    /// The arm's seven angles in the state vector `q`.
    pub fn read(&self, q: &[f32]) -> [f32; 7] {
        self.dofs.map(|i| q[i])
    }

    /// Writes the seven angles into the state vector `q`.
    pub fn write(&self, q: &mut [f32], angles: &[f32; 7]) {
        for (&i, &a) in self.dofs.iter().zip(angles) {
            q[i] = a;
        }
    }

    /// Rotation of three joints about `axes` by `angles`.
    fn rotation(axes: &[SignedAxis; 3], angles: [f64; 3]) -> DQuat {
        axes.iter()
            .zip(angles)
            .fold(DQuat::IDENTITY, |r, (a, t)| r * DQuat::from_axis_angle(a.vector(), t))
    }

    fn elbow_rotation(&self, angle: f64) -> DQuat {
        DQuat::from_axis_angle(self.elbow.vector(), angle)
    }

    /// The elbow's centre in the shoulder frame at `angles`.
    pub fn elbow_position(&self, angles: &[f32; 7]) -> Vec3 {
        let a = angles.map(f64::from);
        (Self::rotation(&self.shoulder, [a[0], a[1], a[2]]) * (DVec3::X * self.upper_arm_m)).as_vec3()
    }

    /// Wrist pose in the shoulder frame at `angles` (forward kinematics).
    pub fn forward(&self, angles: &[f32; 7]) -> Pose {
        let a = angles.map(f64::from);
        let rs = Self::rotation(&self.shoulder, [a[0], a[1], a[2]]);
        let re = self.elbow_rotation(a[3]);
        let rw = Self::rotation(&self.wrist, [a[4], a[5], a[6]]);
        let wrist = rs * (DVec3::X * self.upper_arm_m + re * (DVec3::X * self.forearm_m));
        Pose::new(wrist.as_vec3(), (rs * re * rw).normalize().as_quat())
    }

    /// The posture `angles` as the solver describes it: its swivel and branch.
    pub fn posture(&self, angles: &[f32; 7]) -> ArmPosture {
        let a = angles.map(f64::from);
        let rs = Self::rotation(&self.shoulder, [a[0], a[1], a[2]]);
        let re = self.elbow_rotation(a[3]);
        let wrist = rs * (DVec3::X * self.upper_arm_m + re * (DVec3::X * self.forearm_m));
        let n = wrist.normalize_or_zero();
        let (u, v) = swivel_frame(n);
        let z = rs * self.elbow.vector();
        ArmPosture {
            angles: *angles,
            swivel: z.dot(v).atan2(z.dot(u)) as f32,
            branch: self.branch_of(&a),
        }
    }

    /// The Euler branch of the angles `a`: shoulder branch * 2 + wrist
    /// branch, a group's second branch having its middle angle past +-90
    /// degrees.
    fn branch_of(&self, a: &[f64; 7]) -> usize {
        let middle = |angle: f64, axis: SignedAxis| usize::from(wrap(angle * axis.sign).abs() > FRAC_PI_2);
        middle(a[1], self.shoulder[1]) * 2 + middle(a[5], self.wrist[1])
    }

    /// The elbow angle that puts the wrist `d` metres from the shoulder.
    fn elbow_angle(&self, d: f64) -> Result<f64, ArmMiss> {
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        // Rounding: a straight arm's own target may measure a hair longer.
        if d > l1 + l2 + f64::from(REACH_ROUNDING_M) {
            return Err(ArmMiss::BeyondReach {
                beyond_m: (d - l1 - l2) as f32,
            });
        }
        let c = ((d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let alpha = c.acos();
        let lim = self.limit(3);
        [alpha, -alpha]
            .into_iter()
            .map(|a| a * self.elbow.sign)
            .find_map(|t| within(t, lim))
            .ok_or_else(|| {
                // The most the elbow bends sets the nearest reach.
                let most = lim.1.abs().max(lim.0.abs()).min(PI);
                let nearest = (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * most.cos()).sqrt();
                if d < nearest {
                    ArmMiss::TooClose {
                        inside_m: (nearest - d) as f32,
                    }
                } else {
                    ArmMiss::Limits {
                        joint: ARM_DOF_NAMES[3],
                    }
                }
            })
    }

    /// DOF `k`'s limits, radians (f64).
    fn limit(&self, k: usize) -> (f64, f64) {
        (self.limits[k].0.into(), self.limits[k].1.into())
    }

    /// DOF `k`'s sign and limits about its unsigned axis (the six Euler
    /// DOFs: 0-2 shoulder, 3-5 wrist).
    fn euler_dof(&self, k: usize) -> (f64, (f64, f64)) {
        let sign = if k < 3 {
            self.shoulder[k].sign
        } else {
            self.wrist[k - 3].sign
        };
        let (lo, hi) = self.limit(chain_index(k));
        (sign, if sign > 0.0 { (lo, hi) } else { (-hi, -lo) })
    }

    /// What every swivel of the wrist `target` (shoulder frame) shares.
    fn setup(&self, target: &Pose) -> Result<Setup, ArmMiss> {
        let w = target.translation.as_dvec3();
        let elbow = self.elbow_angle(w.length())?;
        let n = w.normalize_or_zero();
        let re = DMat3::from_quat(self.elbow_rotation(elbow));
        let upper = DVec3::X * self.upper_arm_m;
        let p = upper + re * (DVec3::X * self.forearm_m);
        // A shoulder rotation taking p to the wrist; turned about n by
        // t, it is R(t) = N r0 + cos t (I - N) r0 + sin t [n]x r0.
        let r0 = DMat3::from_quat(DQuat::from_rotation_arc(p.normalize(), n));
        let nn = DMat3::from_cols(n * n.x, n * n.y, n * n.z);
        let (k, b, a) = (nn * r0, (DMat3::IDENTITY - nn) * r0, skew(n) * r0);
        let (u, v) = swivel_frame(n);
        let z0 = r0 * self.elbow.vector();
        let phi0 = z0.dot(v).atan2(z0.dot(u));
        // In the swivel phi = t + phi0.
        let (s0, c0) = phi0.sin_cos();
        let shoulder = WaveMat {
            s: b * s0 + a * c0,
            c: b * c0 - a * s0,
            k,
        };
        // The wrist's rotation (R_s R_e)^T R_t, linear in the same waves.
        let wrist = shoulder
            .transpose()
            .between(re.transpose(), DMat3::from_quat(dquat(target.rotation)));
        let [s1, s2, s3] = euler_angles(self.shoulder.map(|a| a.axis), &shoulder);
        let [w1, w2, w3] = euler_angles(self.wrist.map(|a| a.axis), &wrist);
        // Where the elbow points, from the flexion axis about n: a quarter
        // turn to the side the elbow bends from, fixed by the bend's sign
        // (not measured: for an arm nearly straight the elbow's offset from
        // the shoulder-wrist line is rounding).
        let elbow_offset = if elbow * self.bend.0 < 0.0 {
            self.bend.1 + PI
        } else {
            self.bend.1
        };
        Ok(Setup {
            angles: [s1, s2, s3, w1, w2, w3],
            elbow,
            elbow_offset: wrap(elbow_offset),
            frame: (n, u, v),
        })
    }

    /// The seven angles of `branch` at `swivel`; a DOF outside its limits
    /// gives its chain index.
    fn angles_at(&self, s: &Setup, swivel: f64, branch: usize) -> Result<[f64; 7], usize> {
        let sc = swivel.sin_cos();
        let mut out = [0.0; 7];
        out[3] = s.elbow;
        for (e, angle) in s.angles.iter().enumerate() {
            let (sign, lim) = self.euler_dof(e);
            let b = if e < 3 { branch / 2 } else { branch % 2 };
            out[chain_index(e)] = sign * within(angle.at(sc, b), lim).ok_or(chain_index(e))?;
        }
        Ok(out)
    }

    /// As [`ArmSolver::angles_at`], with each angle's first and second
    /// derivatives with respect to the swivel (the elbow's are 0).
    fn rates_at(&self, s: &Setup, swivel: f64, branch: usize) -> Result<[[f64; 3]; 7], usize> {
        let sc = swivel.sin_cos();
        let mut out = [[0.0; 3]; 7];
        out[3][0] = s.elbow;
        for (e, angle) in s.angles.iter().enumerate() {
            let (sign, lim) = self.euler_dof(e);
            let b = if e < 3 { branch / 2 } else { branch % 2 };
            let (a, r1, r2) = angle.with_rates(sc, b);
            out[chain_index(e)] = [sign * within(a, lim).ok_or(chain_index(e))?, sign * r1, sign * r2];
        }
        Ok(out)
    }

    /// The swivels where Euler DOF `e` may cross a limit (either branch),
    /// ascending, and how many.
    fn dof_cuts(&self, s: &Setup, e: usize) -> ([f64; 4], usize) {
        let angle = s.angles[e];
        let mut cuts = [0.0; 4];
        let mut n = 0;
        for &(cos, sin) in &self.limit_trig[e] {
            let wave = match angle {
                Angle::Outer { u, v } => u.mix(cos, v, -sin),
                Angle::Middle { s } => Wave { k: s.k - sin, ..s },
            };
            for z in wave.zeros().into_iter().flatten() {
                cuts[n] = z;
                n += 1;
            }
        }
        cuts[..n].sort_by(f64::total_cmp);
        (cuts, n)
    }

    /// The swivels where Euler DOF `e` of group branch `b` is within its
    /// limits, from its cuts: the DOF is on one side of its limits between
    /// consecutive cuts, tested at the middle.
    fn dof_arcs(&self, s: &Setup, e: usize, b: usize, (cuts, n): ([f64; 4], usize)) -> Arcs {
        let angle = s.angles[e];
        let (_, lim) = self.euler_dof(e);
        let mut out = Arcs::EMPTY;
        let mut lo = -PI;
        for &hi in cuts[..n].iter().chain([PI].iter()) {
            if hi > lo {
                let mid = 0.5 * (lo + hi);
                if within(angle.at(mid.sin_cos(), b), lim).is_some() {
                    out.push(lo, hi);
                }
            }
            lo = lo.max(hi);
        }
        out
    }

    /// Every feasible swivel of the branches `wanted` (a bit per branch):
    /// the intersection of each DOF's arcs. A group branch whose middle
    /// angle's limits exclude it (a human arm's second Euler branch) is
    /// never searched.
    fn feasible(&self, s: &Setup, wanted: u8) -> Result<[Arcs; 4], ArmMiss> {
        let wanted = wanted & self.branches;
        let mut dof = [[Arcs::EMPTY; 2]; 6];
        for (e, arcs) in dof.iter_mut().enumerate() {
            // The group branches any wanted branch needs.
            let group = |b: usize| if e < 3 { b / 2 } else { b % 2 };
            let need = (0..4)
                .filter(|b| wanted & (1 << b) != 0)
                .fold(0u8, |m, b| m | (1 << group(b)));
            if need == 0 {
                continue;
            }
            let cuts = self.dof_cuts(s, e);
            for (b, a) in arcs.iter_mut().enumerate() {
                if need & (1 << b) != 0 {
                    *a = self.dof_arcs(s, e, b, cuts);
                }
            }
        }
        let group = |g: usize, b: usize| {
            dof[3 * g][b]
                .intersect(&dof[3 * g + 1][b])
                .intersect(&dof[3 * g + 2][b])
        };
        let (sh, wr) = ([group(0, 0), group(0, 1)], [group(1, 0), group(1, 1)]);
        let out: [Arcs; 4] = std::array::from_fn(|branch| sh[branch / 2].intersect(&wr[branch % 2]));
        if out.iter().any(|a| a.n > 0) {
            return Ok(out);
        }
        // None: the DOF with the fewest feasible swivels on its better
        // branch binds.
        let binding = (0..6)
            .min_by(|&x, &y| {
                let m = |e: usize| dof[e][0].measure().max(dof[e][1].measure());
                m(x).total_cmp(&m(y))
            })
            .unwrap_or(0);
        Err(ArmMiss::Limits {
            joint: ARM_DOF_NAMES[chain_index(binding)],
        })
    }

    /// Whether some posture within the limits meets the wrist `target`
    /// (shoulder frame), else why not.
    pub fn reaches(&self, target: &Pose) -> Result<(), ArmMiss> {
        self.feasible(&self.setup(target)?, ALL_BRANCHES).map(|_| ())
    }

    /// Every feasible swivel interval of each branch for the wrist `target`
    /// (shoulder frame), or why there is none.
    pub fn intervals(&self, target: &Pose) -> Result<SwivelIntervals, ArmMiss> {
        let setup = self.setup(target)?;
        let found = self.feasible(&setup, ALL_BRANCHES)?;
        Ok(SwivelIntervals {
            intervals: found
                .iter()
                .enumerate()
                .flat_map(|(b, arcs)| arcs.items().iter().map(move |&(lo, hi)| (b, lo as f32, hi as f32)))
                .collect(),
        })
    }

    /// How natural the posture `angles` at `swivel` is, higher better: the
    /// least limit margin of the six DOFs the swivel moves (each as a
    /// fraction of half its range: 1 in the middle, 0 at a limit), less
    /// [`NATURAL_ELBOW_WEIGHT`] times the elbow's departure from its natural
    /// swivel (0 there, 1 opposite).
    fn comfort(&self, s: &Setup, swivel: f64, angles: &[f64; 7]) -> f64 {
        let margin = (0..7)
            .filter(|&k| k != 3)
            .map(|k| {
                let (lo, hi) = self.limit(k);
                ((angles[k] - lo).min(hi - angles[k]) * 2.0 * self.range_inverse[k]).max(0.0)
            })
            .fold(f64::INFINITY, f64::min);
        let elbow = swivel + s.elbow_offset;
        margin - NATURAL_ELBOW_WEIGHT * 0.5 * (1.0 - (elbow - self.natural_elbow).cos())
    }

    /// The most natural posture meeting the wrist `target` (shoulder frame):
    /// the swivel of highest comfort (least limit margin, elbow low and out):
    /// [`NATURAL_SAMPLES`] swivels over the turn and the preferred one on
    /// each branch the limits allow (the feasible arcs' middles when none of
    /// those is within the limits), the best refined by golden section over
    /// a sample step either side.
    pub fn solve_natural(&self, target: &Pose) -> Result<ArmPosture, ArmMiss> {
        self.solve_natural_scored(target).map(|(posture, _)| posture)
    }

    /// As [`ArmSolver::solve_natural`], with the posture's comfort: its
    /// least limit margin (1 with every DOF the swivel moves mid-range, 0
    /// with one at a limit) less the elbow's departure from its natural
    /// swivel, weighted by [`NATURAL_ELBOW_WEIGHT`].
    pub fn solve_natural_scored(&self, target: &Pose) -> Result<(ArmPosture, f32), ArmMiss> {
        let setup = self.setup(target)?;
        let mut best: Option<(f64, f64, usize, [f64; 7])> = None;
        let consider = |best: &mut Option<(f64, f64, usize, [f64; 7])>, phi: f64, branch: usize| {
            if let Ok(a) = self.angles_at(&setup, phi, branch) {
                let c = self.comfort(&setup, phi, &a);
                if best.is_none_or(|b| c > b.0) {
                    *best = Some((c, phi, branch, a));
                }
            }
        };
        let preferred = wrap(self.natural_elbow - setup.elbow_offset);
        let branches = (0..4).filter(|b| self.branches & (1 << b) != 0);
        for branch in branches {
            for i in 0..NATURAL_SAMPLES {
                consider(&mut best, -PI + TAU * (i as f64 + 0.5) / NATURAL_SAMPLES as f64, branch);
            }
            consider(&mut best, preferred, branch);
        }
        if best.is_none() {
            // Only narrow arcs (or none: the miss says which DOF binds).
            for (branch, arcs) in self.feasible(&setup, ALL_BRANCHES)?.iter().enumerate() {
                for &(lo, hi) in arcs.items() {
                    consider(&mut best, 0.5 * (lo + hi), branch);
                    consider(&mut best, preferred.clamp(lo, hi), branch);
                }
            }
        }
        let (mut top, x, branch, mut angles) = best.ok_or(ArmMiss::Limits {
            joint: ARM_DOF_NAMES[0],
        })?;
        let mut phi = x;
        // Golden section over a sample step either side; a swivel outside
        // the limits scores lowest.
        let step = TAU / NATURAL_SAMPLES as f64;
        let (mut a, mut b) = (x - step, x + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut score = |at: f64| match self.angles_at(&setup, at, branch) {
            Ok(q) => {
                let c = self.comfort(&setup, at, &q);
                if c > top {
                    (top, angles, phi) = (c, q, at);
                }
                c
            }
            Err(_) => f64::NEG_INFINITY,
        };
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (score(c), score(d));
        for _ in 0..NATURAL_REFINE {
            if fc > fd {
                (b, d, fd) = (d, c, fc);
                c = b - g * (b - a);
                fc = score(c);
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + g * (b - a);
                fd = score(d);
            }
        }
        let posture = ArmPosture {
            angles: angles.map(|v| v as f32),
            swivel: wrap(phi) as f32,
            branch,
        };
        Ok((posture, top as f32))
    }

    /// Where tracking starts from `last` toward the target of `setup`: the
    /// swivel of `last`'s flexion axis about the new shoulder-wrist axis
    /// (its own swivel number is measured about its own axis, and near a
    /// vertical axis the reference, down less its part along the axis,
    /// turns fast with it), and that swivel or, where it is no longer
    /// within the limits, the feasible swivel nearest it; a miss when there
    /// is none within [`MAX_TRACKING_SWING_DEG`].
    fn tracking_start(&self, setup: &Setup, a: &[f64; 7], branch: usize) -> Result<(f64, f64), ArmMiss> {
        let x = self.swivel_about(setup, a);
        if self.angles_at(setup, x, branch).is_ok() {
            return Ok((x, x));
        }
        let found = self.feasible(setup, 1 << branch)?;
        // Nearest on the circle: the swivel wraps at +-pi.
        let (phi, swing) = found[branch]
            .items()
            .iter()
            .flat_map(|&(lo, hi)| [x, x - TAU, x + TAU].map(|y| (y.clamp(lo, hi), (y.clamp(lo, hi) - y).abs())))
            .min_by(|p, q| p.1.total_cmp(&q.1))
            .ok_or(ArmMiss::Limits {
                joint: ARM_DOF_NAMES[0],
            })?;
        if swing > f64::from(MAX_TRACKING_SWING_DEG).to_radians() {
            let binding = self.angles_at(setup, x, branch).err().unwrap_or(0);
            return Err(ArmMiss::Swing {
                joint: ARM_DOF_NAMES[binding],
                swing_deg: swing.to_degrees() as f32,
            });
        }
        Ok((x, phi))
    }

    /// The swivel, about the shoulder-wrist axis of `setup`, at which the
    /// angles `a` have the elbow's flexion axis. (Along the new axis only
    /// for a target a quarter turn away: any swivel will do.)
    fn swivel_about(&self, setup: &Setup, a: &[f64; 7]) -> f64 {
        let z = Self::rotation(&self.shoulder, [a[0], a[1], a[2]]) * self.elbow.vector();
        let (n, u, v) = setup.frame;
        let z = z - n * n.dot(z);
        z.dot(v).atan2(z.dot(u))
    }

    /// Tracking: the posture meeting `target` on the branch of the angles
    /// `last` nearest them in joint space, so the elbow neither changes
    /// branch nor swings.
    /// From the swivel where `last`'s flexion axis lies about the new
    /// shoulder-wrist axis (or, where that is no longer within the limits,
    /// the feasible swivel nearest it), [`NEAR_ITERATIONS`] Newton steps on
    /// the swivel, at most [`NEAR_STEP_RAD`] in all, toward the least sum of
    /// the fourth powers of the DOF changes (which weighs the largest most).
    /// A miss when the branch has no feasible swivel, or only farther than
    /// [`MAX_TRACKING_SWING_DEG`] (the caller holds its last pose and
    /// reports the miss).
    pub fn solve_near(&self, target: &Pose, last: &[f32; 7]) -> Result<ArmPosture, ArmMiss> {
        let setup = self.setup(target)?;
        let last_angles = last.map(f64::from);
        let branch = self.branch_of(&last_angles);
        let (x, start) = self.tracking_start(&setup, &last_angles, branch)?;
        let fourth = |a: &[f64; 7]| (0..7).map(|k| (a[k] - last_angles[k]).powi(4)).sum::<f64>();
        let rates = self.rates_at(&setup, start, branch).map_err(|k| ArmMiss::Limits {
            joint: ARM_DOF_NAMES[k],
        })?;
        let here = rates.map(|r| r[0]);
        // Newton steps on the sum of the fourth powers of the DOF changes,
        // each angle taken to second order in the swivel's change.
        let mut delta = 0.0f64;
        for _ in 0..NEAR_ITERATIONS {
            let (mut f1, mut f2) = (0.0, 0.0);
            for k in 0..7 {
                let [a, r1, r2] = rates[k];
                let e = a - last_angles[k] + delta * (r1 + 0.5 * r2 * delta);
                let t = r1 + r2 * delta;
                f1 += 4.0 * e * e * e * t;
                f2 += 12.0 * e * e * t * t + 4.0 * e * e * e * r2;
            }
            let step = if f2 > 0.0 {
                -f1 / f2
            } else {
                -NEAR_STEP_RAD * f1.signum()
            };
            delta = (delta + step).clamp(-NEAR_STEP_RAD, NEAR_STEP_RAD);
        }
        // With the push off a limit, no more than the largest swing.
        let most = f64::from(MAX_TRACKING_SWING_DEG).to_radians();
        let rel = wrap(start - x);
        let delta = (rel + delta).clamp(-most, most) - rel;
        let f0 = fourth(&here);
        let (phi, angles) = [delta, 0.5 * delta]
            .into_iter()
            .filter(|&d| d != 0.0)
            .find_map(|d| {
                self.angles_at(&setup, start + d, branch)
                    .ok()
                    .filter(|a| fourth(a) < f0)
                    .map(|a| (start + d, a))
            })
            .unwrap_or((start, here));
        Ok(ArmPosture {
            angles: angles.map(|v| v as f32),
            swivel: wrap(phi) as f32,
            branch,
        })
    }
}

mod path;
pub(crate) use path::Tracked;

#[cfg(test)]
mod tests {
    use super::*;

    /// A right arm as the skeleton builds it (model::hand), limits in
    /// degrees as in model::anthropometry.
    fn right_arm() -> ArmSolver {
        let deg = |a: f32, b: f32| (a.to_radians(), b.to_radians());
        ArmSolver::new(&ArmChain {
            shoulder_offset: Vec3::ZERO,
            shoulder: [Vec3::Z, Vec3::Y, Vec3::X],
            upper_arm: Vec3::new(0.30, 0.0, 0.0),
            elbow: Vec3::Z,
            forearm: Vec3::new(0.25, 0.0, 0.0),
            wrist: [Vec3::X, -Vec3::Z, Vec3::Y],
            limits: [
                deg(-140.0, 160.0),
                deg(-60.0, 85.0),
                deg(-90.0, 90.0),
                deg(0.0, 150.0),
                deg(-20.0, 160.0),
                deg(-70.0, 75.0),
                deg(-35.0, 20.0),
            ],
            dofs: [0, 1, 2, 3, 4, 5, 6],
            lateral_z: 1.0,
        })
        .unwrap()
    }

    /// The elbow points where the swivel and the offset say: for 2,000
    /// bent postures, the elbow's direction about the shoulder-wrist axis
    /// (from forward kinematics) is the posture's swivel plus the target's
    /// offset; and a straight arm's offset is a bent one's.
    #[test]
    fn the_elbow_points_a_quarter_turn_from_the_swivel() {
        let solver = right_arm();
        let mut worst = 0f64;
        let mut seed = 1u32;
        let mut unit = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            f64::from(seed >> 8) / f64::from(1u32 << 24)
        };
        for _ in 0..2_000 {
            let q: [f32; 7] = std::array::from_fn(|k| {
                let (lo, hi) = solver.limits[k];
                lo + (hi - lo) * unit() as f32
            });
            if q[3] < 0.05 {
                continue;
            }
            let target = solver.forward(&q);
            let n = target.translation.as_dvec3().normalize();
            let (u, v) = swivel_frame(n);
            let e = solver.elbow_position(&q).as_dvec3();
            let e = e - n * n.dot(e);
            let psi = e.dot(v).atan2(e.dot(u));
            let offset = solver.setup(&target).unwrap().elbow_offset;
            worst = worst.max(wrap(psi - f64::from(solver.posture(&q).swivel) - offset).abs());
        }
        assert!(worst < 1e-3, "the elbow {worst} rad off");
        let straight = Pose::from_translation(Vec3::new(solver.reach(), 0.0, 0.0));
        let bent = Pose::from_translation(Vec3::new(solver.reach() - 0.01, 0.0, 0.0));
        let (a, b) = (solver.setup(&straight).unwrap(), solver.setup(&bent).unwrap());
        assert!(wrap(a.elbow_offset - b.elbow_offset).abs() < 1e-9);
    }

    /// Look-ahead tracking over 3,000 reaches between random postures
    /// (60 steps, the wrist's position straight and its rotation slerped):
    /// where the tick-by-tick tracker follows a path, track_path gives its
    /// postures unchanged; where it misses, the look-ahead follows some
    /// of them; every posture it gives meets its target (1e-4 m, 1e-3 rad)
    /// within the limits, its swivel at most MAX_TRACKING_SWING_DEG from
    /// the last posture's about the new axis.
    #[test]
    fn look_ahead_follows_paths_the_tracker_misses() {
        let solver = right_arm();
        let mut seed = 7u32;
        let mut unit = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            f32::from(u16::try_from(seed >> 16).unwrap()) / 65_536.0
        };
        let (mut missed, mut recovered) = (0, 0);
        for _ in 0..3_000 {
            let mut posture = || -> [f32; 7] {
                std::array::from_fn(|k| {
                    let (lo, hi) = solver.limits[k];
                    lo + (hi - lo) * (0.1 + 0.8 * unit())
                })
            };
            let (a, b) = (posture(), posture());
            let (from, to) = (solver.forward(&a), solver.forward(&b));
            let targets: Vec<Pose> = (0..=60)
                .map(|i| {
                    let u = i as f32 / 60.0;
                    Pose::new(
                        from.translation.lerp(to.translation, u),
                        from.rotation.slerp(to.rotation, u),
                    )
                })
                .collect();
            let mut last = a;
            let greedy: Result<Vec<ArmPosture>, ArmMiss> = targets
                .iter()
                .map(|t| {
                    let p = solver.solve_near(t, &last)?;
                    last = p.angles;
                    Ok(p)
                })
                .collect();
            let tracked = solver.track_path(&targets, &a);
            match (&greedy, &tracked) {
                (Ok(g), Ok(t)) => assert!(!t.planned && *g == t.postures),
                (Ok(_), Err(e)) => panic!("the tracker follows, track_path misses: {e:?}"),
                (Err(_), _) => missed += 1,
            }
            let Ok(t) = tracked else { continue };
            recovered += usize::from(t.planned);
            let mut last = a;
            for (p, target) in t.postures.iter().zip(&targets) {
                let reached = solver.forward(&p.angles);
                assert!(reached.translation.distance(target.translation) < 1e-4);
                // From the difference's vector part (acos near 1 is coarse in f32).
                let angle = 2.0
                    * (reached.rotation.inverse() * target.rotation)
                        .xyz()
                        .length()
                        .min(1.0)
                        .asin();
                assert!(angle < 1e-3, "planned {}: {angle} rad off", t.planned);
                for (k, &v) in p.angles.iter().enumerate() {
                    let (lo, hi) = solver.limits[k];
                    assert!(v >= lo - 1e-5 && v <= hi + 1e-5, "DOF {k} at {v}");
                }
                let setup = solver.setup(target).unwrap();
                let from = solver.swivel_about(&setup, &last.map(f64::from));
                let turn = wrap(f64::from(p.swivel) - from).abs().to_degrees();
                assert!(
                    turn <= f64::from(MAX_TRACKING_SWING_DEG) + 1e-3,
                    "the swivel turns {turn} deg"
                );
                last = p.angles;
            }
        }
        println!("the tracker misses {missed} paths; the look-ahead follows {recovered} of them");
        assert!(recovered > 0 && recovered < missed, "{recovered} of {missed}");
    }
}
