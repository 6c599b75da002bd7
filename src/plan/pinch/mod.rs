//! The precision grasp algorithm (thesis section 4.2.3) and side opposition.
//! The pinch line runs from VF1 (the thumb pad) to VF2 (the centroid of the
//! VF2 fingers' pads, or the radial side of the index's middle phalanx for a
//! lateral pinch). Its length is measured as the widest slab that fits between
//! the digits across the line. An array of lengths from the initial posture to
//! the library posture is binary-searched for the opposition vector's
//! magnitude; the hand is then turned by quaternion so the pinch line lies
//! along the opposition vector, with the pinch line's midpoint at the object.

mod clearance;
pub(crate) mod geometry;
mod input;
mod search;
mod table;

use crate::geometry::pose::Pose;
use crate::knowledge::postures::Posture;
use crate::model::skeleton::Digit;
use crate::plan::output::PinchPlan;
use crate::plan::setting::{COMFORT_COST_M, Found, ReachCheck, Reached, Refusal, SearchFailure, Tally, preshape_from};
use clearance::pinch_approach_distance;
use glam::Vec3;
use input::{PinchGrasp, PinchInput};
use search::{Candidate, PinchSearch};

pub(crate) use geometry::pinch_alignment_deg;
pub use geometry::{ContactSite, ContactSurface, OppositionLine, PinchGeometry};
pub(crate) use input::closing_mode;

/// Finds the pinch posture for the best opposable pair and the wrist pose that
/// aligns its pinch line with the pair's opposition vector. Candidates are
/// ranked by the faces the task prefers, then cost; each is placed clear of
/// the object and the table, closed in a dry run and turned until the closed
/// pinch line is aligned, and tested by `arm_can_reach` (the wrist pose, its
/// approach direction and length, and the open shape). The first candidate
/// whose every digit stops on the object, aligned, is taken; one that closes
/// short of that (a digit off the object, the pinch line further than
/// [`input::ALIGNMENT_GOAL_DEG`] off even turned) is refused, and why noted: the
/// search never hands the runtime a pinch its dry run knows fails.
pub(crate) fn search_pinch_grasp(
    input: &PinchInput,
    mut arm_comfort: impl FnMut(&Pose) -> Result<f32, Refusal>,
    mut arm_can_reach: impl FnMut(&Pose, Vec3, f32, &[f32]) -> Result<(Reached, bool), Refusal>,
) -> Result<PinchGrasp, SearchFailure> {
    let search = PinchSearch::new(input);
    let m = input.setting.model;
    let (reach, shoulder) = (input.setting.arm_reach(), input.setting.shoulder());
    let mut tally = Tally::default();
    let mut candidates = search.candidates(&mut tally);
    let found = candidates.len();
    rank_comfortable(input, &mut candidates, &mut tally, &mut arm_comfort);
    for c in candidates.iter().take(MAX_TRIED) {
        let contact_state = search.table.state(m, c.s_contact);
        let Some((wrist, s_open, table_clearance)) = search.place(c, &contact_state) else {
            tally.blocked += 1;
            continue;
        };
        let open_state = search.open_at(s_open, &contact_state);
        let dist = (wrist.translation - shoulder).length();
        if dist > reach {
            tally.note(format!(
                "{}: wrist target {dist:.3} m from the shoulder, arm reach {reach:.3} m",
                c.pair.id
            ));
            continue;
        }
        tally.reaches = true;
        let (wrist, closed, all_touch) = search.align_closed(c, (wrist, table_clearance), &open_state);
        if let Err(why) = search.judge(c, &wrist, &closed, all_touch) {
            tally.refuse(&c.pair, why);
            continue;
        }
        let approach = pinch_approach_distance(input, &wrist, &open_state);
        let ((path, arrival), shaped_before_approach) =
            match arm_can_reach(&wrist, -(wrist.rotation * Vec3::Y), approach, &open_state) {
                Ok(reached) => reached,
                Err(why) => {
                    tally.refuse(&c.pair, why);
                    continue;
                }
            };
        if let Some(arrived) = arrival.as_ref().filter(|a| **a != open_state)
            && let Err(why) = search.closes_from(c, &wrist, arrived)
        {
            tally.refuse(&c.pair, why);
            continue;
        }
        return Ok(PinchGrasp {
            pair: c.pair,
            axis: c.axis,
            line: c.line,
            dorsal: wrist.rotation * Vec3::Y,
            preferred: c.preferred,
            wrist,
            s_contact: c.s_contact,
            s_open,
            open_state,
            depth_m: c.depth,
            approach_m: approach,
            path,
            shaped_before_approach,
        });
    }
    Err(no_pinch(tally, found, candidates.len()))
}

/// Why a search of `found` candidates, `comfortable` of them ranked (the
/// arm takes their poses), accepted none, as `tally` noted it.
fn no_pinch(mut tally: Tally, found: usize, comfortable: usize) -> SearchFailure {
    if tally.blocked > 0 {
        tally.note(format!(
            "{} hand orientations would touch the object with the palm or a finger outside the virtual fingers, or the table",
            tally.blocked
        ));
    }
    // Counted among the candidates tried of those the arm can take, unless
    // it takes none.
    tally.failure(if comfortable == 0 {
        found
    } else {
        comfortable.min(MAX_TRIED)
    })
}

/// Candidates of a pinch that are placed and closed in a dry run at most,
/// best first (on the coverage study as it was in 2026-11, trying them all
/// took no more hands and cost about a seventh more time).
const MAX_TRIED: usize = 32;

/// The candidates the arm can take where the pinch lies on the object
/// (before the hand is lifted clear of it, a few millimetres at most for
/// most), their cost less their comfort there: a pose no arm posture meets
/// is passed over before its dry runs, noted in `tally` (on the coverage
/// study 2 of 1,000 hands lose a grasp this way, and the study runs 60%
/// faster); ranked by the faces the task prefers, then cost, those beyond
/// the best [`MAX_TRIED`] noted.
fn rank_comfortable(
    input: &PinchInput,
    candidates: &mut Vec<Candidate>,
    tally: &mut Tally,
    arm_comfort: &mut impl FnMut(&Pose) -> Result<f32, Refusal>,
) {
    candidates.retain_mut(|c| {
        let wrist = Pose::new(input.setting.pose.translation - c.rotation * c.centre, c.rotation);
        match arm_comfort(&wrist) {
            Ok(comfort) => {
                c.cost -= COMFORT_COST_M * comfort;
                true
            }
            Err(why) => {
                tally.note(format!("{}: {why}", c.pair.id));
                false
            }
        }
    });
    candidates.sort_by(|a, b| b.preferred.cmp(&a.preferred).then(a.cost.total_cmp(&b.cost)));
    if candidates.len() > MAX_TRIED {
        tally.note(format!(
            "{} hand orientations beyond the best {MAX_TRIED} not tried",
            candidates.len() - MAX_TRIED
        ));
    }
}

/// The pad- or side-opposition plan: the pinch path from the posture's
/// open form to the library posture, the search with each candidate tested
/// as it will run (the arm's IK, the reach path with the hand opening from
/// the start state), and the accepted pinch. A search the library posture
/// fails is tried again with the posture fitted to the hand
/// ([`PinchGeometry::fitted_posture`]: the thumb and VF2 closing until they
/// meet), whose pinch closes to nothing and whose path takes other shapes
/// on the way (a lying pencil too thin for the library's tips, or too
/// thick for its fingers to close on from above). Its failure is the
/// library's, unless that was too narrow.
pub(crate) fn plan_pinch(
    reach: &ReachCheck,
    posture: &Posture,
    thumb: Digit,
    vf2: &[Digit],
    site: ContactSite,
) -> Result<Found, SearchFailure> {
    let (m, q) = (reach.setting.model, reach.start_state);
    let geometry = PinchGeometry::new(m, thumb, vf2, site);
    let library = posture.state(m, q);
    let open_state = posture.open_state(m, q);
    let pinch_to = |posture_state: Vec<f32>| pinch_with(reach, &geometry, posture_state, &open_state);
    match pinch_to(library.clone()) {
        // Too wide for the open hand: so is the fitted posture's path.
        Err(first @ SearchFailure::TooWide(_)) => Err(first),
        Err(first) => {
            let fitted = geometry.fitted_posture(m, &library);
            if fitted == library {
                return Err(first);
            }
            match (pinch_to(fitted), first) {
                (Err(fitted_why), SearchFailure::TooNarrow(_)) => Err(fitted_why),
                (Err(_), first) => Err(first),
                (planned, _) => planned,
            }
        }
        planned => planned,
    }
}

/// [`plan_pinch`] closing toward `posture_state` from `open_state`.
fn pinch_with(
    reach: &ReachCheck,
    geometry: &PinchGeometry,
    posture_state: Vec<f32>,
    open_state: &[f32],
) -> Result<Found, SearchFailure> {
    let (m, q) = (reach.setting.model, reach.start_state);
    let vf2: Vec<Digit> = geometry.vf2.iter().map(|c| c.digit).collect();
    let input = PinchInput {
        setting: reach.setting,
        start_state: open_state,
        posture_state: &posture_state,
        vf1: geometry.vf1.digit,
        vf2: &vf2,
        site: geometry.site,
    };
    let opening = |open: &[f32]| preshape_from(q, m.digit_dof_range().map(|i| (i, open[i])));
    // A pad pinch opening as it moves in may sweep its tips lower than they
    // arrive (its fingers extending from the flat start hand), into the
    // table under a thing lying there: then the hand is tried in shape
    // before the approach, moving in as it arrives.
    let in_shape = ReachCheck {
        shaped_before_approach: true,
        ..*reach
    };
    let check = |t: &Pose, d: Vec3, a: f32, open: &[f32]| match reach.check(&opening(open), t, d, a) {
        Err(Refusal::PathThroughTable) if !reach.shaped_before_approach => {
            in_shape.check(&opening(open), t, d, a).map(|r| (r, true))
        }
        checked => checked.map(|r| (r, reach.shaped_before_approach)),
    };
    let g = search_pinch_grasp(&input, |t| reach.arm_comfort(t), check)?;
    Ok(Found {
        pair: g.pair,
        face_normal: g.dorsal,
        preferred: g.preferred,
        wrist: g.wrist,
        preshape: opening(&g.open_state),
        approach_m: g.approach_m,
        path: g.path,
        shaped_before_approach: g.shaped_before_approach,
        pinch: Some(PinchPlan {
            geometry: geometry.clone(),
            axis: g.axis,
            line: g.line,
            s_contact: g.s_contact,
            s_open: g.s_open,
            depth_m: g.depth_m,
            posture_state,
        }),
    })
}
