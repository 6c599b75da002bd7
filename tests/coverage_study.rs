//! The coverage study (issue 15, point 6): `scenes/coverage.batch.ron` draws
//! every task goal of the knowledge base at half to one and a half times its
//! typical object, standing or lying, yawed, over the table in front of the
//! shoulder, both sides, the 5th to the 95th percentile hand; the summary
//! counts each goal's outcomes and its valid-grasp rate.

mod common;
use common::batch_spec;
use grasp::batch::{BatchSpec, Shard, run};
use grasp::geometry::{Pose, ShapeSpec, height_above_table, signed_distance};
use grasp::model::hand_depth_in;
use std::collections::BTreeSet;

fn coverage(count: u32) -> BatchSpec {
    batch_spec("coverage.batch.ron", count)
}

/// Each goal's valid-grasp rate on the study's first 650 hands (51 to 82 a
/// goal) is at least this: the rates of 2026-12-20 less 5 points, a floor
/// against regressions on the way to the target of 98% for every
/// goal, which is not yet met (README: The coverage study).
const RATE_FLOORS: [(&str, f64); 10] = [
    ("drink_from_glass", 0.86),
    ("hold_hammer", 0.91),
    ("lift_heavy_box", 0.80),
    ("lift_large_glass", 0.95),
    ("lift_steel_cylinder", 0.90),
    ("move_glass", 0.95),
    ("pick_up_coin", 0.91),
    ("pick_up_pencil", 0.95),
    ("pick_up_small_cube", 0.95),
    ("turn_key", 0.74),
];

/// 650 hands: every goal of the knowledge base is drawn, each at least 50
/// times; each goal's outcome counts add up to its hands, its valid rate is
/// its grasped share (to 1e-12) and at least its floor ([`RATE_FLOORS`]),
/// and the goals' hands add up to the batch's; every grasped pinch (403)
/// ends with its closed pinch line within 5 degrees of its opposition
/// vector (issue 15, point 3: a pinch further off is refused at planning).
#[test]
fn the_summary_counts_every_goal() {
    let (hands, summary) = run(&coverage(650), Shard::ALL, 2).unwrap();
    let kb = grasp::knowledge::KnowledgeBase::default_base();
    let goals: BTreeSet<&String> = summary.goals.keys().collect();
    let known: BTreeSet<&String> = kb.tasks.keys().collect();
    assert_eq!(goals, known, "every goal drawn");
    let mut total = 0;
    for (goal, g) in &summary.goals {
        let mine: Vec<_> = hands.iter().filter(|h| &h.task == goal).collect();
        assert_eq!(g.hands, mine.len(), "{goal}");
        assert_eq!(g.outcomes.values().sum::<usize>(), g.hands, "{goal}");
        let grasped = mine
            .iter()
            .filter(|h| h.report.outcome == grasp::io::Outcome::Grasped)
            .count();
        assert!((g.valid_rate - grasped as f64 / g.hands as f64).abs() < 1e-12, "{goal}");
        for h in &mine {
            let off = h
                .report
                .pinch_alignment_deg
                .filter(|_| h.report.outcome == grasp::io::Outcome::Grasped);
            assert!(
                off.is_none_or(|d| d <= 5.0),
                "hand_{}: pinch line {off:?} degrees off",
                h.id
            );
        }
        assert!(g.hands >= 50, "{goal}: {} hands", g.hands);
        let floor = RATE_FLOORS
            .iter()
            .find(|(n, _)| n == goal)
            .unwrap_or_else(|| panic!("{goal} has no floor in RATE_FLOORS"))
            .1;
        assert!(
            g.valid_rate >= floor,
            "{goal}: valid {:.3} < {floor}: {:?}",
            g.valid_rate,
            g.outcomes
        );
        total += g.hands;
    }
    assert_eq!(total, summary.hands);
}

/// A population with both poses draws both: a lying object is turned a
/// quarter about x and rests on its side (its centre a cylinder's radius or
/// half a box's z above the table); a standing one is upright at half its
/// height; and the scene's contact shapes of all 400 touch the table top
/// (their lowest point at y = 0 to 1e-6 m).
#[test]
fn lying_objects_rest_on_their_side() {
    let spec = coverage(400);
    let (mut lying, mut standing) = (0, 0);
    for id in 0..400 {
        let (_, o) = spec.draw(id);
        let (rx, _, rz) = o.rotation_deg;
        let y = o.position_m.1;
        let (side, upright) = match o.shape {
            ShapeSpec::Cylinder { radius_m, height_m } => (radius_m, 0.5 * height_m),
            ShapeSpec::Cuboid { size_m, .. } => (0.5 * size_m.2, 0.5 * size_m.1),
        };
        assert_eq!(rz, 0.0);
        if rx == 90.0 {
            lying += 1;
            assert!((y - side).abs() < 1e-6, "hand {id}: centre {y}, side {side}");
        } else {
            assert_eq!(rx, 0.0);
            standing += 1;
            assert!(
                (y - upright).abs() < 1e-6,
                "hand {id}: centre {y}, half height {upright}"
            );
        }
    }
    assert!(lying > 100 && standing > 100, "{lying} lying, {standing} standing");
    // And every one rests on the table: its lowest point at y = 0 (1e-6 m).
    let scene = spec.scene(&(0..400).collect::<Vec<_>>()).unwrap();
    for o in &scene.objects {
        let low = height_above_table(&o.shape, &o.pose);
        assert!(low.abs() < 1e-6, "{}: lowest point {low} m", o.name);
    }
}

/// No one lays a hand on an object: no hand of the study's first 1,000
/// rests in its object at the start (a placement under the resting hand is
/// drawn again), yet objects still lie next to it: at least 20 within 20 mm
/// of the resting hand and 5 within 5 mm (measured: 62 and 16).
#[test]
fn no_hand_starts_inside_its_object() {
    let spec = coverage(1000);
    let (mut near, mut touching) = (0, 0);
    for id in 0..1000 {
        let (h, o) = spec.draw(id);
        let (model, wrist) = h.model_at_start();
        let q = model.neutral_state();
        let (shape, pose) = (o.shape.contact_shape(), o.pose());
        let depth = hand_depth_in(&model, &wrist, &q, &shape, &pose);
        assert!(
            depth <= grasp::plan::START_DEPTH_TOLERANCE_M,
            "hand {id} starts {depth} m inside its object"
        );
        let mut poses = vec![Pose::IDENTITY; model.joints.len()];
        model.hand_poses_from_wrist(&wrist, &q, &mut poses);
        let gap = (0..model.segments.len())
            .map(|s| signed_distance(&model.segments[s].shape, &model.segment_pose(s, &poses), &shape, &pose))
            .fold(f32::MAX, f32::min);
        near += usize::from(gap < 0.02);
        touching += usize::from(gap < 0.005);
    }
    assert!(
        near >= 20 && touching >= 5,
        "{near} within 20 mm of the resting hand, {touching} within 5 mm"
    );
}

/// Power grasps of objects lying on the table that the palm search's twelve
/// fixed wrist poses (the palm at the object's centre, a round face at four
/// azimuths, two rolls) could not take: a steel bar and a hammer handle
/// lying yawed, a heavy box on its side, a drinking glass on its side. The
/// search over the continuum (a round face at every 22.5 degrees about its
/// axis, the hand rolled 30 degrees either way, the palm along a lying
/// bar) takes each, ranked by the arm's comfort: grasped, with the palm,
/// the thumb and every VF2 finger within 1 mm of the object, at most
/// 0.5 mm into it or the table and no joint past its limits.
#[test]
fn lying_objects_are_taken_from_the_continuum() {
    for (id, r) in held(&[37, 80, 176, 218, 231]) {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Palm), "hand_{id}");
    }
}

/// Lying bars (steel cylinders and hammers, r 12-24 mm) whose best-ranked
/// palm poses, a palm against the bar's side with the fingers pointing down,
/// put the hand into the table where it arrives (`blocked` before: those
/// poses took the search's full checks): such a pose is refused without a
/// reach path and not counted among the full checks, and each bar is
/// wrapped with the palm on it; both sides.
#[test]
fn lying_bars_are_wrapped_past_palm_poses_in_the_table() {
    let ids = [69, 103, 195, 321, 661, 885];
    for (id, r) in held(&ids) {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Palm), "hand_{id}");
    }
    assert_both_sides(&ids);
}

/// Small cubes on the table (13-31 mm) whose pad pinch, opening as it
/// moved in, swept its index tip below the table top just before it
/// arrived (`blocked` or `unreachable` before; the tips extend from the
/// flat start hand): each plan has the hand in shape before the straight
/// approach, and each cube is pinched, the thumb and every VF2 finger
/// within 1 mm, at most 0.5 mm into the cube or the table at any
/// keyframe; both sides.
#[test]
fn small_cubes_are_pinched_in_shape_before_the_approach() {
    let ids = [38, 88, 118, 207, 300, 313];
    let mut plans = 0;
    let held = held_planned(&ids, |id, plan| {
        assert!(plan.pinch.is_some(), "hand_{id} pinches");
        assert!(plan.shaped_before_approach, "hand_{id} in shape before the approach");
        plans += 1;
    });
    assert_eq!(plans, ids.len(), "every hand planned");
    for (id, r) in held {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Pad), "hand_{id}");
    }
    assert_both_sides(&ids);
}

/// Keys standing on their edge whose lateral pinches closed with both
/// digits on the key but the pinch line 6 to 57 degrees off its opposition
/// vector, and a glass whose pad pinch closed 12 degrees off (hand 743):
/// planning refuses such a pinch (issue 15, point 3), so each ends
/// `blocked`, saying how far off its pinches closed, not `grasped`; both
/// sides. (The thin lying pencils this test first held, 44 to 67 degrees
/// off, are pinched level since the pinch is fitted to the hand.)
#[test]
fn a_pinch_whose_line_closes_off_the_opposition_vector_is_refused() {
    let ids = [60, 240, 260, 743, 874];
    let report = run_planned(&ids, |_, _| {});
    for id in ids {
        let r = common::hand(&report, &format!("hand_{id}"));
        assert_eq!(
            r.outcome,
            common::Outcome::Failed(grasp::io::FailureKind::Blocked),
            "hand_{id}: {}",
            r.reason
        );
        assert!(
            r.reason.contains("degrees off the opposition vector"),
            "hand_{id}: {}",
            r.reason
        );
    }
    assert_both_sides(&ids);
}

/// Coverage hands `ids` are of both sides.
fn assert_both_sides(ids: &[u32]) {
    let scene = coverage(1000).scene(ids).unwrap();
    let sides: BTreeSet<_> = scene.hands.iter().map(|h| format!("{:?}", h.side)).collect();
    assert_eq!(sides.len(), 2, "both sides: {sides:?}");
}

/// Coverage hands `ids` run together, each asserted grasped with the
/// thumb, every VF2 finger and for a palm grasp the palm within 1 mm of
/// the object, at most 0.5 mm into it or the table, no joint past its
/// limits; their reports.
fn held(ids: &[u32]) -> Vec<(u32, grasp::io::HandReport)> {
    held_planned(ids, |_, _| {})
}

/// Coverage hands `ids` run together, `planned` shown each hand's plan
/// (by id) once planning is done; their report.
fn run_planned(ids: &[u32], mut planned: impl FnMut(u32, &grasp::plan::GraspPlan)) -> grasp::io::Report {
    let mut sim = grasp::Simulation::new(&coverage(1000).scene(ids).unwrap());
    sim.step();
    for (k, &id) in ids.iter().enumerate() {
        if let Some(plan) = sim.world.get::<grasp::plan::GraspPlan>(sim.hands[k]) {
            planned(id, plan);
        }
    }
    sim.run();
    sim.report()
}

/// As [`held`], `planned` shown each hand's plan first ([`run_planned`]).
fn held_planned(ids: &[u32], planned: impl FnMut(u32, &grasp::plan::GraspPlan)) -> Vec<(u32, grasp::io::HandReport)> {
    use common::{Outcome, hand};
    let report = run_planned(ids, planned);
    ids.iter()
        .map(|&id| {
            let r = hand(&report, &format!("hand_{id}")).clone();
            assert_eq!(r.outcome, Outcome::Grasped, "hand_{id}: {}", r.reason);
            let palm = (r.opposition == Some(grasp::knowledge::Opposition::Palm)).then(|| "palm".to_string());
            let members = r.vf1.iter().chain(&r.vf2).chain(&r.vf3).map(|m| m.to_string());
            for m in members.chain(palm) {
                let on = r
                    .contacts
                    .iter()
                    .any(|c| c.segment.starts_with(&m) && c.distance_m <= 0.001);
                assert!(on, "hand_{id}: {m} is off the object: {:?}", r.contacts);
            }
            assert!(r.max_penetration_m <= 0.0005, "hand_{id}: {}", r.max_penetration_m);
            assert!(
                r.min_table_clearance_m >= -0.0005,
                "hand_{id}: {} m below the table",
                r.min_table_clearance_m
            );
            assert_eq!(r.joint_limit_violations, 0, "hand_{id}");
            (id, r)
        })
        .collect()
}

/// Hand `id`'s closed pinch line lies within 5 degrees of its opposition vector.
fn assert_aligned(id: u32, r: &grasp::io::HandReport) {
    let off = r.pinch_alignment_deg.expect("a pinch reports its alignment");
    assert!(off <= 5.0, "hand_{id}: pinch line {off} degrees off");
}

/// Pinches of glasses whose rules' VF2 (by palm-width quarters) leaves its
/// outer finger off the object at every pose the arm takes (before: the
/// ring finger 35-55 mm off, `not_held`, or `blocked`): the plan takes the
/// fingers nearest the thumb that all reach it, with the rule's posture for
/// that many, and says so; every member of the narrower VF2 and the thumb
/// within 1 mm, at most 0.5 mm into anything, no joint past its limits.
/// Both sides, 2-to-1, 3-to-2 and 4-to-3 fingers.
#[test]
fn a_pinch_takes_as_many_fingers_as_reach_the_object() {
    let ids = [12, 31, 144, 730, 367];
    let mut narrowed = BTreeSet::new();
    for (id, r) in held(&ids) {
        narrowed.insert((r.vf2_of_rule.len(), r.vf2.len()));
        assert_eq!(r.rule, "cylinder_precision_large_pad", "hand_{id}");
        assert!(
            !r.vf2.is_empty() && r.vf2.len() < r.vf2_of_rule.len() && r.vf2_of_rule.starts_with(&r.vf2),
            "hand_{id}: vf2 {:?} of the rule's {:?}",
            r.vf2,
            r.vf2_of_rule
        );
        assert_eq!(r.posture, format!("prismatic_{}", r.vf2.len() + 1), "hand_{id}");
    }
    for step in [(2, 1), (3, 2), (4, 3)] {
        assert!(narrowed.contains(&step), "{step:?} among {narrowed:?}");
    }
    assert_both_sides(&ids);
}

/// Keys lying flat on the table (25-75 mm long, 1.5-4.5 mm thick), whose
/// broad faces a lateral pinch would hold are on the table and on top
/// (before: every one of 59 `blocked`): the rules take them by their edges
/// in a tip pinch, and each is grasped, the thumb and index within 1 mm, at
/// most 0.5 mm into the key or the table, the pinch line within 5 degrees
/// of the opposition vector. Both sides, pinched across the length and
/// across the width.
#[test]
fn keys_lying_flat_are_pinched_at_their_edges() {
    let ids = [1, 10, 41, 50, 133];
    let mut pairs = BTreeSet::new();
    for (id, r) in held(&ids) {
        assert_eq!(r.rule, "thin_flat_object_lying_tip_pinch", "hand_{id}");
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Pad), "hand_{id}");
        assert_aligned(id, &r);
        pairs.insert(format!("{:?}", r.opposition_pair));
    }
    assert_eq!(pairs.len(), 2, "across the length and the width: {pairs:?}");
    assert_both_sides(&ids);
}

/// Bars lying on the table taken from above in a power grasp whose
/// fingertips meet the table behind the bar (thin hammer handles, steel
/// bars, a drinking glass on its side; before: the fingers stopped on the
/// table 3-10 mm short of the bar, `blocked`, or reached it and were judged
/// not to oppose it because the table, not the bar, stopped them): the hand
/// is moved back along the palm until the fingers come down on the bar, and
/// a finger stopped by the table while touching the bar holds. Each is
/// grasped, palm, thumb and every finger within 1 mm, at most 0.5 mm into
/// the bar or the table; on each a finger stopped on the table.
#[test]
fn bars_lying_flat_are_wrapped_with_the_fingertips_on_the_table() {
    let ids = [33, 42, 79, 226, 252];
    for (id, r) in held(&ids) {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Palm), "hand_{id}");
        let on_table = r
            .digits
            .iter()
            .filter(|d| d.stopped_by.is_some_and(|c| c.to_string() == "table"))
            .count();
        assert!(on_table >= 1, "hand_{id}: {:?}", r.digits);
    }
    assert_both_sides(&ids);
}

/// Drinking glasses 5-8 cm tall, standing or on their side, which no rule
/// took before (`no_rule`: appendix A's palm rule needs 8 cm): the rules
/// take them with the finger pads round them, and each is grasped, the
/// thumb and every VF2 finger within 1 mm, at most 0.5 mm into the glass
/// or the table; both sides.
#[test]
fn short_glasses_are_taken_with_the_pads() {
    let ids = [140, 406, 757, 824, 860];
    for (id, r) in held(&ids) {
        assert_eq!(r.rule, "short_cylinder_low_precision_pad", "hand_{id}");
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Pad), "hand_{id}");
        assert!(r.goal == "drink_from_glass", "hand_{id}: {}", r.goal);
    }
    assert_both_sides(&ids);
    let scene = coverage(1000).scene(&ids).unwrap();
    let lying = scene
        .objects
        .iter()
        .filter(|o| (o.pose.rotation * glam::Vec3::Y).y.abs() < 0.5)
        .count();
    assert!(lying >= 1 && lying < ids.len(), "{lying} of {} lying", ids.len());
}

/// Round objects pinched along a diameter that neither fixed one (toward
/// the hand, across) offered (before: coins `not_held` or `blocked`, glasses
/// `too_wide` or `unreachable`): the pinch search turns a round pair's
/// opposition vector about the object's axis in 22.5-degree steps, any
/// diameter being one. Coins flat, glasses standing and on their side,
/// both sides: each grasped, the thumb and every VF2 finger within 1 mm, at
/// most 0.5 mm into the object or the table, the pinch line within 5
/// degrees of its opposition vector.
#[test]
fn round_objects_are_pinched_along_any_diameter() {
    let ids = [225, 440, 551, 835, 951, 108, 212];
    for (id, r) in held(&ids) {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Pad), "hand_{id}");
        assert_aligned(id, &r);
    }
    assert_both_sides(&ids);
}

/// Pad grasps whose thumb, still opening as the hand came in along its
/// final approach, swept 0.6-7.4 mm into the near side of a glass or a
/// pencil (before: `penetrated`; planning checked the object only short of
/// that approach): planning now checks it over the whole path, and each is
/// grasped, every member within 1 mm and no segment more than 0.5 mm into
/// anything at any tick.
#[test]
fn a_pad_grasp_comes_in_clear_of_the_object() {
    let ids = [121, 265, 376, 577, 788];
    for (id, r) in held(&ids) {
        assert_eq!(r.opposition, Some(grasp::knowledge::Opposition::Pad), "hand_{id}");
    }
    assert_both_sides(&ids);
}

/// Pencils 3.5-7.6 mm across, standing and lying (before: `too_narrow`,
/// the tip pinch's library angles leaving the thumb and index tips 4.6-9.4
/// mm apart on these hands): the tip pinch is fitted to the hand, the thumb
/// and the index brought together, and each is grasped, both tips within 1 mm,
/// at most 0.5 mm into the pencil or the table, the pinch line within 5
/// degrees of its opposition vector; both sides.
#[test]
fn thin_pencils_are_pinched_with_the_tips_fitted_to_the_hand() {
    let ids = [2, 91, 193, 325, 352, 18, 785];
    for (id, r) in held(&ids) {
        assert_eq!(r.posture, "tip_pinch", "hand_{id}");
        assert_aligned(id, &r);
    }
    assert_both_sides(&ids);
}

/// Pencils lying on the table (before: `blocked`), thin ones (3.6-4.6 mm)
/// whose only pair the library's tips could not close on and thick ones
/// (9.3-10.5 mm) whose index, closing toward the library posture, passed
/// over the pencil: with the pinch fitted to the hand after the library's
/// failed, each is grasped, thumb and VF2 within 1 mm, at most 0.5 mm into
/// the pencil or the table, the pinch line within 5 degrees; both sides.
#[test]
fn lying_pencils_are_pinched_with_the_posture_fitted_after_the_library_fails() {
    let thin = [36, 131, 703];
    let thick = [26, 127, 443];
    let ids: Vec<u32> = thin.iter().chain(&thick).copied().collect();
    for (id, r) in held(&ids) {
        let want = if thin.contains(&id) { "tip_pinch" } else { "prismatic_2" };
        assert_eq!(r.posture, want, "hand_{id}");
        assert_aligned(id, &r);
    }
    assert_both_sides(&thin);
    assert_both_sides(&thick);
}

/// Coins 1.3-1.5 mm thick lying on the table (before: `blocked`, every
/// pose either a tip in the table or both tips above the coin's edge, the
/// window between clearing the table by 0.8 mm and reaching 30% past the
/// coin's top a few tenths of a millimetre): the table is a contact only
/// within 0.25 mm, so the tips close along it, placed 0.3 mm above it
/// where no pose clears it by 0.8 mm;
/// each is grasped with a tip pinch, both tips within 1 mm, at most 0.5 mm
/// into the coin or the table, the pinch line within 5 degrees, and some
/// segment nearer the table than 0.5 mm, where closing stopped before;
/// both sides.
#[test]
fn thin_coins_are_pinched_with_the_tips_along_the_table() {
    let ids = [210, 259, 378, 839, 994];
    for (id, r) in held(&ids) {
        assert_eq!(r.posture, "tip_pinch", "hand_{id}");
        assert_aligned(id, &r);
        assert!(
            r.min_table_clearance_m < 0.0005,
            "hand_{id}: {}",
            r.min_table_clearance_m
        );
    }
    let scene = coverage(1000).scene(&ids).unwrap();
    for o in &scene.objects {
        let grasp::geometry::ContactShape::Cylinder { half_height, .. } = o.shape else {
            panic!("a coin is a cylinder")
        };
        assert!(2.0 * half_height < 0.0015, "{}: {half_height}", o.name);
    }
    assert_both_sides(&ids);
}

/// Round objects whose closed pinch line lay level across them but off the
/// diameter the search had picked (before: reported 5.1-21.3 degrees off):
/// a round face's pinch is measured against, and turned toward, the
/// nearest of its diameters, any of which is an opposition vector; each is
/// grasped, every member within 1 mm, within 5 degrees; both sides.
#[test]
fn a_round_pinch_is_aligned_with_its_nearest_diameter() {
    let ids = [49, 428, 553, 588, 755, 840];
    for (id, r) in held(&ids) {
        assert_aligned(id, &r);
    }
    assert_both_sides(&ids);
}

/// Hands that start beside their object (a steel bar lying past the
/// fingertips, a box at the hand's side; before: refused, the reach
/// sweeping the hand through the object or the table in its first ticks):
/// the wrist lifts straight off first, rising at least three times as far
/// as it moves across over the first 0.2 s, and each is grasped, every
/// member within 1 mm, at most 0.5 mm into anything; both sides.
#[test]
fn a_hand_beside_its_object_lifts_off_first() {
    use grasp::ecs::components::{GlobalPose, Skeleton};
    let ids = [470, 769];
    let mut sim = grasp::Simulation::new(&coverage(1000).scene(&ids).unwrap());
    let wrists = |sim: &grasp::Simulation| -> Vec<glam::Vec3> {
        (sim.hands.iter())
            .map(|&e| {
                let skel = sim.world.get::<Skeleton>(e).unwrap();
                sim.world
                    .get::<GlobalPose>(skel.joints()[skel.model.wrist])
                    .unwrap()
                    .0
                    .translation
            })
            .collect()
    };
    sim.step();
    let start = wrists(&sim);
    for _ in 0..12 {
        sim.step();
    }
    for ((id, a), b) in ids.iter().zip(&start).zip(wrists(&sim)) {
        let (rise, across) = (b.y - a.y, (b - a).with_y(0.0).length());
        assert!(
            rise > 0.005 && rise >= 3.0 * across,
            "hand_{id}: rose {rise} m, moved {across} m across"
        );
    }
    held(&ids);
    assert_both_sides(&ids);
}
