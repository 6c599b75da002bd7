//! Opposition search (thesis section 4.2.2) for palm opposition, over a
//! continuum: the palm on each face of the three opposable pairs of a box or
//! a cylinder, a round face at every azimuth, the hand rolled, along a lying
//! bar; each pose tested for reach and hand spread, ranked by least wrist
//! translation plus rotation less the arm's comfort there, the best tested
//! as they will run; and the wrist pose that puts the palm on the chosen
//! surface.

use crate::geometry::contact::{ContactShape, SeparatingAxis, distance_within, penetration_depth};
use crate::geometry::pose::{Pose, rotation_angle_between};
use crate::geometry::shapes::{OpposablePair, PairId, ROUND_AZIMUTHS_DEG, half_extent};
use crate::knowledge::postures::Posture;
use crate::model::hand::deepest_in;
use crate::model::skeleton::{Digit, SkeletonModel};
use crate::motion::trajectory::Trajectory;
use crate::motion::wrap::{
    CONTACT_GAP_M, CONTACT_REPORT_M, DigitWrap, StopCause, WrapScene, close_until_stopped, digit_clear_of,
    dry_run_ticks, member_gap,
};
use crate::plan::setting::{
    COMFORT_COST_M, Found, GraspSetting, PLAN_TOLERANCE_M, RESTING_FACE_Y, ROTATION_COST_M_PER_RAD, ReachCheck,
    Refusal, SearchFailure, Tally, preshape_from,
};
use glam::{Mat3, Quat, Vec3};

/// Least height of the preshaped hand above the table at a palm grasp, metres.
pub(crate) const PALM_TABLE_CLEARANCE_M: f32 = 0.01;
/// Gap left between the palm and the object at the grasp pose, metres.
pub(crate) const PALM_GAP_M: f32 = 0.0002;

/// Largest distance from the thumb tip to any finger tip with the hand fully
/// open (thesis 4.2.2: the hand's spread), metres.
pub(crate) fn max_hand_spread(model: &SkeletonModel) -> f32 {
    let mut q = model.neutral_state();
    // The fingers spread as far as they go; the thumb extended radially.
    for d in Digit::FINGERS {
        let i = model.abduction_dof(d, 0);
        q[i] = model.dof(i).max;
    }
    let i = model.flexion_dof(Digit::Thumb, 0);
    q[i] = model.dof(i).min;
    let mut poses = Vec::new();
    model.joint_poses(&Pose::IDENTITY, &q, &mut poses);
    let thumb = model.tip_position(Digit::Thumb, &poses);
    Digit::FINGERS
        .iter()
        .map(|&d| (model.tip_position(d, &poses) - thumb).length())
        .fold(0.0, f32::max)
}

/// The chosen pair and where the wrist must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PalmGrasp {
    pub pair: OpposablePair,
    /// Outward normal of the surface the palm presses on, world.
    pub face_normal: Vec3,
    /// Whether the face is of the kind the task prefers.
    pub preferred: bool,
    /// Wrist pose at the grasp, world.
    pub wrist: Pose,
    /// Whether the hand comes in open (the digits at their start angles),
    /// the shaping thumb being in the way.
    pub open: bool,
    /// Ranking cost: translation metres + ROTATION_COST_M_PER_RAD x radians
    /// (less COMFORT_COST_M x the arm's comfort, once scored).
    pub cost: f32,
}

/// Inputs of the palm-opposition search.
pub(crate) struct SearchInput<'a> {
    pub setting: GraspSetting<'a>,
    /// State vector of the hand's preshape; the object is placed so the
    /// preshaped thumb clears it while the palm approaches.
    pub preshape: &'a [f32],
    /// State vector at the start (the preshape runs linearly from it).
    pub start_state: &'a [f32],
}

/// Clearance kept between the preshaped thumb and the object's proximal side, metres.
pub(crate) const THUMB_CLEARANCE_M: f32 = 0.003;

/// Shortest straight final approach along the palm normal, metres.
pub(crate) const MIN_APPROACH_M: f32 = 0.05;

/// How much farther than the preshaped hand's deepest point the approach
/// starts, metres.
const APPROACH_MARGIN_M: f32 = 0.01;

/// Length of the final straight approach: far enough that no segment of the
/// preshaped hand reaches past the palm's surface plane when it starts, metres.
pub(crate) fn approach_distance(model: &SkeletonModel, preshape: &[f32]) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    model.hand_poses_from_wrist(&Pose::IDENTITY, preshape, &mut poses);
    let deepest = model.reach_along(&poses, 0..model.segments.len(), -Vec3::Y);
    (deepest - model.palm_extent(-Vec3::Y) + APPROACH_MARGIN_M).max(MIN_APPROACH_M)
}

/// Steps of the shaping at which the thumb's reach is measured.
const THUMB_REACH_STEPS: usize = 10;

/// Most distal point (hand-frame x, metres) the thumb reaches while the hand
/// shapes linearly from `from` to `to`.
fn thumb_reach_x(model: &SkeletonModel, from: &[f32], to: &[f32]) -> f32 {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let mut q = to.to_vec();
    let mut reach = f32::MIN;
    for k in 0..=THUMB_REACH_STEPS {
        let u = k as f32 / THUMB_REACH_STEPS as f32;
        for (i, v) in q.iter_mut().enumerate() {
            *v = from[i] + (to[i] - from[i]) * u;
        }
        model.hand_poses_from_wrist(&Pose::IDENTITY, &q, &mut poses);
        reach = reach.max(model.reach_along(&poses, model.digits[Digit::Thumb.row()].segments, Vec3::X));
    }
    reach
}

/// Wrist pose that lays the palm over the face of `pair` with outward
/// normal `n`, hand z along `z_axis`, before it touches ([`palm_touch`]);
/// `thumb_x` is [`thumb_reach_x`] of the search's preshape and of the open
/// hand. The object's far side lies just inside the MCP row, or, where the
/// shaping thumb would meet it there, beyond the thumb's reach; unless the
/// open hand's thumb clears it at the MCP row: then the hand comes in open
/// (the second value).
fn palm_over_face(
    input: &SearchInput,
    pair: &OpposablePair,
    n: Vec3,
    z_axis: Vec3,
    thumb_x: ThumbReach,
) -> (Pose, bool) {
    let m = input.setting.model;
    let y = n;
    let x = y.cross(z_axis).normalize();
    let z = x.cross(y);
    let rotation = Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize();
    let palm = &m.segments[m.palm];
    let mcp_x = m.palm_extent(Vec3::X);
    let palm_z = palm.local.translation.z;
    let depth_x = across_palm(input.setting, pair, x);
    let depth_n = half_extent(input.setting.shape, &input.setting.pose, n);
    // Object centre in the hand frame: its far side just inside the MCP row,
    // centred on the palm's breadth, one half-width below the palm surface.
    let palm_bottom = m.palm_extent(-Vec3::Y);
    let behind_x = across_palm(input.setting, pair, -x);
    let clear_x = |thumb: f32| thumb + THUMB_CLEARANCE_M + behind_x;
    let at_row = mcp_x - MCP_ROW_INSET * depth_x;
    let open = at_row < clear_x(thumb_x.shaping) && at_row >= clear_x(thumb_x.open);
    let x = if open {
        at_row
    } else {
        at_row.max(clear_x(thumb_x.shaping))
    };
    let c_hand = Vec3::new(x, -(palm_bottom + depth_n), palm_z);
    (
        Pose::new(input.setting.pose.translation - rotation * c_hand, rotation),
        open,
    )
}

/// The palm over the face of `pair` with outward normal `n` at `wrist`
/// ([`palm_over_face`]) brought onto it: the grasp's wrist pose.
fn palm_touch(input: &SearchInput, pair: &OpposablePair, n: Vec3, wrist: Pose) -> Pose {
    let m = input.setting.model;
    let palm = &m.segments[m.palm];
    let mut wrist = wrist;
    // Touch exactly: slide along n until the palm's gap is PALM_GAP_M (a
    // flat face needs one slide, a curved one a few).
    for _ in 0..PALM_SLIDES {
        let palm_pose = wrist.mul(&palm.local);
        let d = distance_within(
            &palm.shape,
            &palm_pose,
            input.setting.shape,
            &input.setting.pose,
            0.5 * PALM_SLIDE_TOL_M,
        );
        wrist.translation -= n * (d - PALM_GAP_M);
        if (d - PALM_GAP_M).abs() < PALM_SLIDE_TOL_M {
            break;
        }
    }
    // A short object on the table: slide the hand up along the face until the
    // preshaped hand clears the table (the fingers then wrap its upper part);
    // on a round face only along its straight direction, which keeps the
    // palm on it.
    let up = if pair.curved {
        pair.along[0] * pair.along[0].y
    } else {
        Vec3::Y - n * n.y
    };
    if up.length() > SLOPED_FACE_UP {
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        m.hand_poses_from_wrist(&wrist, input.preshape, &mut poses);
        let low = -m.reach_along(&poses, 0..m.segments.len(), -Vec3::Y);
        if low < PALM_TABLE_CLEARANCE_M {
            let up = up.normalize();
            wrist.translation += up * ((PALM_TABLE_CLEARANCE_M - low) / up.y);
        }
    }
    wrist
}

/// Half the object's extent along the fingers' direction `x` where the
/// palm holds it: a box's half extent; across a round face, the bar's
/// section at the palm (its radius, longer as the bar crosses the palm
/// obliquely), not its length.
fn across_palm(setting: GraspSetting, pair: &OpposablePair, x: Vec3) -> f32 {
    if !pair.curved {
        return half_extent(setting.shape, &setting.pose, x);
    }
    let across = (1.0 - pair.along[0].dot(x).powi(2)).max(0.0).sqrt();
    let oblique = 0.5 * pair.width / across.max(MOST_OBLIQUE_COS);
    oblique.min(half_extent(setting.shape, &setting.pose, x))
}

/// The most a bar may cross the palm obliquely in [`across_palm`]: the
/// cosine of the angle between the fingers and the bar's section.
const MOST_OBLIQUE_COS: f32 = 0.5;

/// How far along the fingers the thumb reaches ([`thumb_reach_x`]) as the
/// hand shapes, and with the hand open.
#[derive(Clone, Copy, Debug)]
struct ThumbReach {
    shaping: f32,
    open: f32,
}

/// The object's centre sits this fraction of its depth along the fingers
/// short of the MCP row: its far side just inside the row.
const MCP_ROW_INSET: f32 = 0.9;
/// Most slides of the palm onto a face (a flat face needs one).
const PALM_SLIDES: usize = 3;
/// A face along which "up" has at least this component is one the hand
/// slides up, to clear the table.
const SLOPED_FACE_UP: f32 = 0.5;

/// The palm's slide onto a face stops once its correction is this small, metres.
const PALM_SLIDE_TOL_M: f32 = 1e-5;

/// Ranks the candidates and returns the first graspable one: the faces the
/// task prefers first (thesis 4.2.2, condition 3), then least cost, the
/// arm's comfort there counting (`arm_comfort`, the natural posture's limit
/// margin, or why no posture meets the pose: a cheap test that passes over
/// most of the continuum). `arm_follows` tests whether the arm follows a
/// reach path to a candidate (with the direction of the approach that leads
/// to it; its turn bent where it must when asked), `arm_can_reach` the best
/// [`MAX_CHECKED`] of those that pass, as they will run: first those whose
/// shortest turn the arm follows, then, while full checks are left, those
/// whose turn must bend; a candidate either refuses is skipped, its reason
/// noted in the failure.
pub(crate) fn search_palm_grasp(
    input: &SearchInput,
    mut arm_comfort: impl FnMut(&Pose) -> Result<f32, Refusal>,
    mut arm_follows: impl FnMut(&Pose, Vec3, bool) -> Result<(), Refusal>,
    mut arm_can_reach: impl FnMut(&PalmGrasp) -> Result<(), Refusal>,
) -> Result<PalmGrasp, SearchFailure> {
    let mut tally = Tally::default();
    let (candidates, fitting) = palm_candidates(input, &mut tally);
    let mut comfortable: Vec<PalmGrasp> = candidates
        .into_iter()
        .filter_map(|mut c| match arm_comfort(&c.wrist) {
            Ok(comfort) => {
                c.cost -= COMFORT_COST_M * comfort;
                Some(c)
            }
            Err(why) => {
                // Not a refusal of the hand's: the arm cannot take the pose.
                tally.note(format!("{}: {why}", c.pair.id));
                None
            }
        })
        .collect();
    comfortable.sort_by(|a, b| b.preferred.cmp(&a.preferred).then(a.cost.total_cmp(&b.cost)));
    let mut checked = 0;
    // Those whose reach path the arm follows with the shortest turn first;
    // then those whose turn must bend, while full checks are left.
    let mut bent = Vec::new();
    for c in &comfortable {
        if checked == MAX_CHECKED {
            break;
        }
        let c = PalmGrasp {
            wrist: palm_touch(input, &c.pair, c.face_normal, c.wrist),
            ..*c
        };
        match arm_follows(&c.wrist, -c.face_normal, false) {
            Err(why) if why.is_arm_turn() => bent.push(c),
            followed => match followed.and_then(|()| fully_checked(&mut checked, arm_can_reach(&c))) {
                Ok(()) => return Ok(c),
                Err(why) => tally.refuse(&c.pair, why),
            },
        }
    }
    for c in bent.into_iter().take(MAX_BENT_TRIED) {
        if checked == MAX_CHECKED {
            break;
        }
        let verdict =
            arm_follows(&c.wrist, -c.face_normal, true).and_then(|()| fully_checked(&mut checked, arm_can_reach(&c)));
        match verdict {
            Ok(()) => return Ok(c),
            Err(why) => tally.refuse(&c.pair, why),
        }
    }
    Err(tally.failure(fitting))
}

/// Counts `verdict` among a search's [`MAX_CHECKED`] full checks, unless it
/// refused a candidate whose grasp pose is in the table, found without a
/// reach path.
fn fully_checked(checked: &mut usize, verdict: Result<(), Refusal>) -> Result<(), Refusal> {
    *checked += usize::from(verdict != Err(Refusal::PoseInTable));
    verdict
}

/// Candidates of a palm grasp that get the full test (the reach path, the
/// dry-run closing), best first.
pub(crate) const MAX_CHECKED: usize = 16;
/// Candidates whose reach turn must bend that are tried at most (each
/// tracks up to six turns), best first.
const MAX_BENT_TRIED: usize = 8;
/// Rolls of the hand about the palm normal from the finger row along a
/// straight direction of the face: on a flat face, with the row along
/// either axis, the whole turn in 30-degree steps; on a round face an
/// oblique hold (the bar across the palm) either way.
const HAND_ROLLS_DEG: [f32; 3] = [0.0, 30.0, -30.0];

/// The palm's faces of one pair with outward normal `n`: a flat face as
/// it is, a round one at every [`ROUND_AZIMUTHS_DEG`] about its axis
/// (with the other pair's, the whole turn in 22.5-degree steps).
fn palm_faces(pair: &OpposablePair, n: Vec3) -> Vec<Vec3> {
    if !pair.curved {
        return vec![n];
    }
    ROUND_AZIMUTHS_DEG
        .iter()
        .map(|a| Quat::from_axis_angle(pair.along[0], a.to_radians()) * n)
        .collect()
}

/// Where along a lying cylinder's axis the palm may hold it, from its
/// centre, metres: [0, +-1/2, +-1] of the length left beyond the palm's
/// breadth and [`ALONG_MARGIN_M`] each side (the hand within the object);
/// the centre alone for a short or an upright one.
fn along_offsets(setting: &GraspSetting, pair: &OpposablePair) -> Vec<f32> {
    let axis = pair.along[0];
    if !pair.curved || axis.y.abs() > SLOPED_FACE_UP {
        return vec![0.0];
    }
    let free = half_extent(setting.shape, &setting.pose, axis) - 0.5 * setting.model.palm_width() - ALONG_MARGIN_M;
    if free < 2.0 * ALONG_MARGIN_M {
        return vec![0.0];
    }
    vec![0.0, 0.5 * free, -0.5 * free, free, -free]
}

/// A round face's normal at most this far below level still faces the
/// side, not the table (rounding of a lying axis).
const LEVEL_Y: f32 = 1e-3;

/// Length of a lying cylinder kept clear of the palm at each end, metres.
const ALONG_MARGIN_M: f32 = 0.01;

/// Keeps the nearest wrist target beyond the arm's reach of each pair.
fn nearest_beyond(beyond: &mut Vec<(PairId, f32)>, id: PairId, dist: f32) {
    match beyond.iter_mut().find(|(p, _)| *p == id) {
        Some((_, d)) => *d = d.min(dist),
        None => beyond.push((id, dist)),
    }
}

/// The palm on each face of each opposable pair that is not on the table
/// nor on the far side (a round face at every azimuth), the finger row
/// along each straight direction of the face and rolled from it: the
/// candidates within the hand's spread and the arm's reach (the others
/// noted in `tally`), and how many were within the spread.
fn palm_candidates(input: &SearchInput, tally: &mut Tally) -> (Vec<PalmGrasp>, usize) {
    let setting = &input.setting;
    let spread = max_hand_spread(setting.model);
    let (reach, shoulder, start) = (setting.arm_reach(), setting.shoulder(), setting.start_wrist);
    let thumb_x = ThumbReach {
        shaping: thumb_reach_x(setting.model, input.start_state, input.preshape),
        open: thumb_reach_x(setting.model, input.start_state, input.start_state),
    };
    let resting = setting.resting();
    let mut candidates = Vec::new();
    let mut fitting = 0;
    let mut beyond = Vec::new();
    for (pair, n0) in setting.pairs().iter().flat_map(|p| [(*p, p.axis), (*p, -p.axis)]) {
        for n in palm_faces(&pair, n0) {
            if resting && n.y < -RESTING_FACE_Y {
                tally.note(format!("{}: face rests on the table", pair.id));
                continue;
            }
            // The palm comes from the hand's side or from above, never round
            // the far side, nor from below an object on the table.
            if !setting.approaches_from_near_side(n) || (resting && pair.curved && n.y < -LEVEL_Y) {
                continue;
            }
            let preferred = setting.prefer.admits(n);
            // Hand z (the finger row) runs along the face: along either of a flat
            // face's axes, along a round face's straight direction (a cylinder's axis).
            let straight = if pair.curved { &pair.along[..1] } else { &pair.along[..] };
            for z0 in straight.iter().flat_map(|a| [*a, -*a]) {
                for roll in HAND_ROLLS_DEG {
                    let z = Quat::from_axis_angle(n, roll.to_radians()) * z0;
                    let (wrist, open) = palm_over_face(input, &pair, n, z, thumb_x);
                    let wrap = 2.0 * across_palm(*setting, &pair, wrist.rotation * Vec3::X);
                    if pair.width > spread || wrap > spread {
                        tally.too_wide = true;
                        tally.note(format!(
                            "{}: width {:.3} m / wrap {:.3} m exceeds the hand spread {:.3} m",
                            pair.id, pair.width, wrap, spread
                        ));
                        continue;
                    }
                    tally.fits = true;
                    fitting += 1;
                    for t in along_offsets(setting, &pair) {
                        let wrist = Pose::new(wrist.translation + pair.along[0] * t, wrist.rotation);
                        let dist = (wrist.translation - shoulder).length();
                        if dist > reach {
                            nearest_beyond(&mut beyond, pair.id, dist);
                            continue;
                        }
                        tally.reaches = true;
                        let translation = (wrist.translation - start.translation).length();
                        let rotation = rotation_angle_between(start.rotation, wrist.rotation);
                        candidates.push(PalmGrasp {
                            pair,
                            face_normal: n,
                            preferred,
                            wrist,
                            open,
                            cost: translation + ROTATION_COST_M_PER_RAD * rotation,
                        });
                    }
                }
            }
        }
    }
    for (id, dist) in beyond {
        tally.note(format!(
            "{id}: wrist target {dist:.3} m from the shoulder at the nearest, arm reach {reach:.3} m"
        ));
    }
    (candidates, fitting)
}

/// The palm-opposition plan: the power preshape of the closing digits
/// (VF2's fingers, VF3's thumb), the search over the faces with each
/// candidate tested as it will run ([`PalmCheck`]: its preshape fitted at
/// the grasp pose, the reach path and the approach from there, the digits
/// closed in a dry run; a hand whose fingers stop on the table short of a
/// bar lying there tried again moved back along the palm), and the
/// accepted candidate's fitted shape.
pub(crate) fn plan_palm(
    reach: &ReachCheck,
    posture: &Posture,
    vf2: &[Digit],
    vf3: &[Digit],
    wraps: &[DigitWrap],
) -> Result<Found, SearchFailure> {
    let s = &reach.setting;
    let (m, q) = (s.model, reach.start_state);
    let moving: Vec<Digit> = vf2.iter().chain(vf3).copied().collect();
    let preshape = power_preshape(m, posture, &moving);
    // The digits at their start angles: the open hand a thin object lying
    // under the palm needs on the way in, the curled one sweeping through it.
    let open: Vec<(usize, f32)> = preshape.iter().map(|&(i, _)| (i, q[i])).collect();
    let check = PalmCheck {
        reach,
        preshape,
        open,
        wraps,
    };
    let preshaped = check.shaped_to(&check.preshape);
    let input = SearchInput {
        setting: *s,
        preshape: &preshaped,
        start_state: q,
    };
    let mut fitted = None;
    let filter = |c: &PalmGrasp| {
        let fingers = c.wrist.rotation * Vec3::X;
        let back = -(fingers - c.face_normal * fingers.dot(c.face_normal)).normalize_or_zero();
        let mut verdict = check.at(c, c.wrist);
        // Fingers short of the object on the table: moved back along the
        // palm, the palm onto the face again; else the first verdict stands.
        if matches!(verdict, Err(Refusal::NotHeld { on_table: true, .. })) && back != Vec3::ZERO {
            for shift in FINGERS_SHORT_SHIFTS_M {
                let moved = Pose::new(c.wrist.translation + back * shift, c.wrist.rotation);
                let retried = check.at(c, palm_touch(&input, &c.pair, c.face_normal, moved));
                if retried.is_ok() {
                    verdict = retried;
                    break;
                }
            }
        }
        verdict.map(|fit| fitted = Some(fit))
    };
    let comfort = |wrist: &Pose| reach.arm_comfort(wrist);
    let unfitted_approach = approach_distance(m, &preshaped);
    let follows = |wrist: &Pose, dir: Vec3, bend: bool| reach.arm_follows_default(wrist, dir, unfitted_approach, bend);
    let g = search_palm_grasp(&input, comfort, follows, filter)?;
    let ((preshape, wrist), path) = fitted.expect("the accepted candidate was fitted");
    Ok(Found {
        pair: g.pair,
        face_normal: g.face_normal,
        preferred: g.preferred,
        wrist,
        approach_m: approach_distance(m, &check.shaped_to(&preshape)),
        preshape: preshape_from(q, preshape),
        path,
        pinch: None,
        shaped_before_approach: reach.shaped_before_approach,
    })
}

/// Where the moved-back retries of a palm candidate whose fingers stop on
/// the table short of the object go, metres back along the palm.
const FINGERS_SHORT_SHIFTS_M: [f32; 2] = [0.005, 0.010];

/// A preshape fitted at the grasp pose, and the wrist it fits.
type Fitted = (Vec<(usize, f32)>, Pose);

/// One palm candidate's test as it will run, at a given wrist pose.
struct PalmCheck<'a> {
    reach: &'a ReachCheck<'a>,
    /// The power preshape, and the digits open at their start angles.
    preshape: Vec<(usize, f32)>,
    open: Vec<(usize, f32)>,
    wraps: &'a [DigitWrap],
}

impl PalmCheck<'_> {
    /// The start state with the digits of `goals` at their angles.
    fn shaped_to(&self, goals: &[(usize, f32)]) -> Vec<f32> {
        let mut shaped = self.reach.start_state.to_vec();
        for &(i, v) in goals {
            shaped[i] = v;
        }
        shaped
    }

    /// Candidate `c` with its wrist at `wrist`: the preshape (or, where the
    /// curled one sweeps through the object or the table on the way in, or
    /// for an `open` candidate, the open hand) fitted there, the reach path
    /// and the approach checked, the digits closed in a dry run; the fitted
    /// shape and wrist with the reach path checked, or why not.
    fn at(&self, c: &PalmGrasp, wrist: Pose) -> Result<(Fitted, Option<Trajectory>), Refusal> {
        let (s, q) = (&self.reach.setting, self.reach.start_state);
        let dir = -c.face_normal;
        let shapes = if c.open {
            &[&self.open][..]
        } else {
            &[&self.preshape, &self.open][..]
        };
        // In the table only when every shape tried is (else a full check
        // ran, and its verdict stands).
        let mut verdict = Err(Refusal::PoseInTable);
        let mut poses = vec![Pose::IDENTITY; s.model.joints.len()];
        for &shape in shapes {
            let fit = fit_preshape(s.model, q, shape.clone(), wrist, -dir, s.shape, &s.pose);
            let shaped = self.shaped_to(&fit.0);
            // A shape already in the table where the hand arrives: no path
            // to it can be clean.
            s.model.hand_poses_from_wrist(&fit.1, &shaped, &mut poses);
            let lowest = -s.model.reach_along(&poses, 0..s.model.segments.len(), -Vec3::Y);
            if lowest < -PLAN_TOLERANCE_M {
                continue;
            }
            let approach = approach_distance(s.model, &shaped);
            verdict = self
                .reach
                .check(&preshape_from(q, fit.0.iter().copied()), &fit.1, dir, approach)
                .and_then(|(path, arrival)| {
                    // The digits close from where Preshape leaves them.
                    let arrived = arrival.as_deref().unwrap_or(&shaped);
                    closes_on_the_object(s, &fit.1, arrived, self.wraps).map(|()| (fit, path))
                });
            match verdict {
                Err(Refusal::PathThroughObject | Refusal::PathThroughTable) => continue,
                _ => break,
            }
        }
        verdict
    }
}

/// Whether the digits `wraps`, closed from `shaped` at the grasp pose
/// `wrist` as WrapContact closes them ([`close_until_stopped`], the scene's
/// closing step), all end within [`CONTACT_REPORT_M`] of the object, and the
/// palm too (the report's test of a grasp); else which did not.
fn closes_on_the_object(s: &GraspSetting, wrist: &Pose, shaped: &[f32], wraps: &[DigitWrap]) -> Result<(), Refusal> {
    let m = s.model;
    let mut poses = vec![Pose::IDENTITY; m.joints.len()];
    m.hand_poses_from_wrist(wrist, shaped, &mut poses);
    let palm_gap = member_gap(m, &poses, None, s.shape, &s.pose);
    if palm_gap.is_nan() || palm_gap > CONTACT_REPORT_M {
        return Err(Refusal::NotHeld {
            reason: format!("the palm {:.1} mm from the object", palm_gap * 1e3),
            on_table: false,
        });
    }
    let scene = WrapScene {
        model: m,
        wrist: *wrist,
        object: s.shape,
        object_pose: s.pose,
        posture: &[],
    };
    let mut q = shaped.to_vec();
    let mut wraps = wraps.to_vec();
    close_until_stopped(&scene, &mut q, &mut wraps, s.close_step, dry_run_ticks(s.close_step));
    m.hand_poses_from_wrist(wrist, &q, &mut poses);
    let off: Vec<(&DigitWrap, f32)> = wraps
        .iter()
        .map(|w| (w, member_gap(m, &poses, Some(w.digit), s.shape, &s.pose)))
        .filter(|&(_, gap)| gap.is_nan() || gap > CONTACT_REPORT_M)
        .collect();
    if off.is_empty() {
        return Ok(());
    }
    let reason: Vec<String> = off
        .iter()
        .map(|(w, gap)| {
            let by = w.stopped_by.map_or("nothing".into(), |c| c.to_string());
            format!("the {} stops on {by} {:.1} mm from the object", w.digit, gap * 1e3)
        })
        .collect();
    Err(Refusal::NotHeld {
        reason: reason.join(", "),
        on_table: off.iter().any(|(w, _)| w.stopped_by == Some(StopCause::Table)),
    })
}

/// Halvings of a digit's preshape when it would enter the object.
const EASE_STEPS: usize = 10;

/// Fits the preshaped hand to the object at the grasp pose, so that it
/// arrives touching and not inside: a digit whose posture angles would take
/// it within CONTACT_GAP_M of the object or the table (where Preshape would
/// refuse the steps) keeps the largest fraction of them (from its start
/// angles, to 1/2^10) that does not, and then, if a segment is still
/// inside (a proximal phalanx lower than the palm on a thick bar), the wrist
/// backs off along the face normal `n` by the deepest overlap, up to three
/// times (one slide clears a flat face; the arm's reach was checked before
/// the back-off, a few millimetres away). Returns the eased preshape and the
/// wrist pose. The wrap closes the digits from there.
pub(crate) fn fit_preshape(
    model: &SkeletonModel,
    start: &[f32],
    preshape: Vec<(usize, f32)>,
    wrist: Pose,
    n: Vec3,
    object: &ContactShape,
    object_pose: &Pose,
) -> (Vec<(usize, f32)>, Pose) {
    let scene = WrapScene {
        model,
        wrist,
        object,
        object_pose: *object_pose,
        posture: &[],
    };
    let mut shaped = start.to_vec();
    let mut eased = preshape.clone();
    for d in Digit::ALL {
        let mine: Vec<usize> = (0..preshape.len())
            .filter(|&k| model.digit_of_dof(preshape[k].0) == Some(d))
            .collect();
        if mine.is_empty() {
            continue;
        }
        let mut axes = [SeparatingAxis::default(); 3];
        let mut clear_at = |f: f32| {
            for &k in &mine {
                let (i, goal) = preshape[k];
                shaped[i] = start[i] + (goal - start[i]) * f;
            }
            digit_clear_of(&scene, d, &shaped, 0, CONTACT_GAP_M, &mut axes)
        };
        if clear_at(1.0) {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..EASE_STEPS {
            let mid = 0.5 * (lo + hi);
            if clear_at(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        for &k in &mine {
            let (i, goal) = preshape[k];
            eased[k] = (i, start[i] + (goal - start[i]) * lo);
        }
    }
    for &(i, v) in &eased {
        shaped[i] = v;
    }
    extend_fingers_clear(model, &wrist, object, object_pose, &mut eased, &mut shaped);
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let mut axes = vec![SeparatingAxis::default(); model.segments.len()];
    let mut wrist = wrist;
    for _ in 0..BACK_OFF_PASSES {
        model.hand_poses_from_wrist(&wrist, &shaped, &mut poses);
        let deepest = deepest_in(model, &poses, object, object_pose, &mut axes);
        if deepest <= 0.0 {
            break;
        }
        wrist.translation += n * (deepest + BACK_OFF_MARGIN_M);
    }
    (eased, wrist)
}

/// A finger of the fitted shape `shaped` still inside the object at the
/// grasp pose (its proximal phalanx lower than the palm on a thick bar)
/// extends at its MCP, as far as the joint allows, just enough to clear, so
/// the palm stays on the object; `eased` (the preshape) takes the new angle.
fn extend_fingers_clear(
    model: &SkeletonModel,
    wrist: &Pose,
    object: &ContactShape,
    object_pose: &Pose,
    eased: &mut [(usize, f32)],
    shaped: &mut [f32],
) {
    let mut poses = vec![Pose::IDENTITY; model.joints.len()];
    let mut axes = vec![SeparatingAxis::default(); model.segments.len()];
    for d in Digit::FINGERS {
        let Some(k) = eased
            .iter()
            .position(|&(i, _)| model.digit_of_dof(i) == Some(d) && model.dof(i).name.ends_with("_mcp_flex"))
        else {
            continue;
        };
        let (i, from) = eased[k];
        let most = model.dof(i).min;
        let segments = model.digits[d.row()].segments;
        let mut inside = |shaped: &[f32]| {
            model.hand_poses_from_wrist(wrist, shaped, &mut poses);
            segments.iter().any(|&s| {
                let pose = model.segment_pose(s, &poses);
                penetration_depth(&model.segments[s].shape, &pose, object, object_pose, &mut axes[s]) > 0.0
            })
        };
        if most >= from || !inside(shaped) {
            continue;
        }
        shaped[i] = most;
        if inside(shaped) {
            shaped[i] = from;
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..EASE_STEPS {
            let mid = 0.5 * (lo + hi);
            shaped[i] = from + (most - from) * mid;
            if inside(shaped) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        shaped[i] = from + (most - from) * hi;
        eased[k].1 = shaped[i];
    }
}

/// Passes of [`fit_preshape`]'s back-off (each slides by the deepest overlap).
const BACK_OFF_PASSES: usize = 3;
/// Extra slide of each back-off pass, metres.
const BACK_OFF_MARGIN_M: f32 = 5e-5;

/// Power-grasp hand shape while reaching (thesis 4.2.4): the posture's angles
/// for the closing digits (VF2's fingers and VF3's thumb); the others stay extended.
pub(crate) fn power_preshape(model: &SkeletonModel, posture: &Posture, digits: &[Digit]) -> Vec<(usize, f32)> {
    let moving = |i: usize| model.digit_of_dof(i).is_some_and(|d| digits.contains(&d));
    posture
        .angles
        .iter()
        .filter(|&&(i, _)| moving(i))
        .map(|&(i, a)| (i, model.dof(i).clamp(a)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::contact::ContactShape;
    use crate::knowledge::FacePreference;
    use crate::model::hand::typical_adult;
    use crate::model::skeleton::Side;

    /// A 5 x 16 x 5 cm box standing on the table in front of a right hand resting beside it.
    fn search(prefer: FacePreference) -> (PalmGrasp, Vec3) {
        search_refusing(prefer, None).expect("graspable")
    }

    /// As `search`, with every candidate refused for `refuse` when given.
    fn search_refusing(prefer: FacePreference, refuse: Option<Refusal>) -> Result<(PalmGrasp, Vec3), SearchFailure> {
        let shape = ContactShape::Cuboid {
            half_extents: Vec3::new(0.025, 0.08, 0.025),
        };
        let pose = Pose::new(Vec3::new(0.42, 0.08, 0.02), Quat::from_rotation_y(0.2));
        search_refusing_first(&shape, pose, prefer, refuse, usize::MAX)
    }

    /// As `search` on `shape` at `pose`, with the first `first` candidates
    /// fully checked refused for `refuse` when given.
    fn search_refusing_first(
        shape: &ContactShape,
        pose: Pose,
        prefer: FacePreference,
        refuse: Option<Refusal>,
        first: usize,
    ) -> Result<(PalmGrasp, Vec3), SearchFailure> {
        let model = typical_adult(Side::Right);
        let base = Pose::from_translation(Vec3::new(0.0, 0.40, 0.18));
        let start = crate::model::hand::start_pose(&model, (0.28, 0.22), 0.0);
        let solver = model.arm_solver().unwrap();
        let to_shoulder = solver.shoulder_frame(&base).inverse();
        let mut q = model.neutral_state();
        let natural = solver.solve_natural(&to_shoulder.mul(&start)).expect("start reachable");
        solver.write(&mut q, &natural.angles);
        let input = SearchInput {
            setting: GraspSetting {
                model: &model,
                base,
                trunk: crate::model::trunk::Trunk::FIXED,
                start_wrist: start,
                shape,
                pose,
                prefer,
                close_step: 0.1,
                closing: &[],
            },
            preshape: &q,
            start_state: &q,
        };
        let comfort = |t: &Pose| {
            solver
                .solve_natural_scored(&to_shoulder.mul(t))
                .map(|(_, c)| c)
                .map_err(Refusal::NoArmPosture)
        };
        let mut calls = 0;
        let g = search_palm_grasp(
            &input,
            comfort,
            |_, _, _| Ok(()),
            |c| {
                calls += 1;
                match &refuse {
                    Some(why) if calls <= first => Err(why.clone()),
                    _ => solver
                        .reaches(&to_shoulder.mul(&c.wrist))
                        .map_err(Refusal::NoArmPosture),
                }
            },
        )?;
        Ok((g, start.translation - pose.translation))
    }

    /// Every candidate refused for its path is a blocked grasp; refused by
    /// the arm, one with no arm posture. Either way the notes say why.
    #[test]
    fn a_grasp_whose_every_path_enters_the_object_is_blocked() {
        let path = Refusal::PathThroughObject;
        match search_refusing(FacePreference::Any, Some(path.clone())) {
            Err(SearchFailure::Blocked(why)) => assert!(why.contains(&path.to_string()), "{why}"),
            other => panic!("{other:?}"),
        }
        let arm = Refusal::NoArmPosture(crate::model::ArmMiss::Limits { joint: "wrist_flex" });
        match search_refusing(FacePreference::Any, Some(arm.clone())) {
            Err(SearchFailure::NoArmPosture(why)) => assert!(why.contains(&arm.to_string()), "{why}"),
            other => panic!("{other:?}"),
        }
    }

    /// Candidates whose grasp pose is in the table take none of the
    /// search's [`MAX_CHECKED`] full checks: on a bar 30 cm long lying
    /// across the reach (candidates round it and along it), with the first
    /// `MAX_CHECKED + 4` refused so, the next is taken; refused for their
    /// reach path instead, the search gives up after `MAX_CHECKED`.
    #[test]
    fn a_grasp_pose_in_the_table_takes_no_full_check() {
        let bar = ContactShape::Cylinder {
            radius: 0.02,
            half_height: 0.15,
        };
        let lying = Pose::new(
            Vec3::new(0.36, 0.02, 0.1),
            Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
        let search = |why: Refusal| search_refusing_first(&bar, lying, FacePreference::Any, Some(why), MAX_CHECKED + 4);
        assert!(search(Refusal::PoseInTable).is_ok());
        let path = search(Refusal::PathThroughTable);
        assert!(matches!(path, Err(SearchFailure::Blocked(_))), "{path:?}");
    }

    #[test]
    fn task_preference_picks_the_face_kind() {
        let (top, _) = search(FacePreference::Top);
        assert!(
            top.preferred && top.face_normal.y > 0.99,
            "top face: {}",
            top.face_normal
        );
        let (side, to_hand) = search(FacePreference::Side);
        assert!(
            side.preferred && side.face_normal.y.abs() < 1e-3,
            "side face: {}",
            side.face_normal
        );
        let horizontal = Vec3::new(to_hand.x, 0.0, to_hand.z);
        assert!(
            side.face_normal.dot(horizontal) > -1e-3,
            "never the far side: {}",
            side.face_normal
        );
        // Without a preference the cheaper of the two wins.
        let (any, _) = search(FacePreference::Any);
        assert!(
            any.cost <= top.cost.min(side.cost) + 1e-6,
            "{} vs {} / {}",
            any.cost,
            top.cost,
            side.cost
        );
    }

    #[test]
    fn bottom_face_on_the_table_is_never_chosen() {
        for prefer in [FacePreference::Any, FacePreference::Side, FacePreference::Top] {
            let (g, _) = search(prefer);
            assert!(g.face_normal.y > -0.7, "{prefer:?}: {}", g.face_normal);
        }
    }
}
