//! Every catalogue scene end to end: the engine, stepping the schedule, makes
//! the choice its task goal's expected grasp names (opposition, thumb, VF2,
//! posture), and holds the object without penetrating it or the table and
//! within the joint limits; no hand passes through its object on the way,
//! and no arm flips between keyframes.

mod common;
use common::{arm_steps, hand, load, run};
use grasp::io::{FailureKind, Outcome};
use grasp::knowledge::{KnowledgeBase, Level, Opposition, VfMember};

/// (scene, goal).
const CATALOGUE: [(&str, &str); 10] = [
    ("lift_steel_cylinder.ron", "lift_steel_cylinder"),
    ("drink_from_glass.ron", "drink_from_glass"),
    ("move_glass.ron", "move_glass"),
    ("lift_large_glass.ron", "lift_large_glass"),
    ("pick_up_coin.ron", "pick_up_coin"),
    ("pick_up_pencil.ron", "pick_up_pencil"),
    ("pick_up_small_cube.ron", "pick_up_small_cube"),
    ("lift_heavy_box.ron", "lift_heavy_box"),
    ("turn_key.ron", "turn_key"),
    ("hold_hammer.ron", "hold_hammer"),
];

#[test]
fn every_catalogue_scene_makes_the_expected_choice_and_holds_cleanly() {
    let kb = KnowledgeBase::default_base();
    for (file, goal) in CATALOGUE {
        let scene = load(file);
        assert_eq!(scene.hands[0].goal.as_deref(), Some(goal), "{file}");
        let (_, report) = run(&scene);
        let h = hand(&report, "right");
        let e = &kb.task(goal).unwrap().expected;
        assert_eq!(h.opposition, Some(e.opposition), "{file}");
        assert_eq!(h.thumb, Some(e.thumb), "{file}");
        assert_eq!(h.posture, e.posture, "{file}");
        let vf2: Vec<VfMember> = e
            .vf2
            .iter()
            .map(|&d| match e.opposition {
                Opposition::Side => VfMember::DigitSide(d),
                _ => VfMember::Digit(d),
            })
            .collect();
        assert_eq!(h.vf2, vf2, "{file}");
        assert!(!h.rule.is_empty(), "{file}: a rule fired");
        assert_eq!(h.outcome, Outcome::Grasped, "{file}: {}", h.reason);
        assert!(
            h.max_penetration_m <= 0.0005,
            "{file}: {} mm",
            h.max_penetration_m * 1e3
        );
        assert!(h.min_table_clearance_m >= 0.0, "{file}: {} m", h.min_table_clearance_m);
        assert_eq!(h.joint_limit_violations, 0, "{file}");
        if e.opposition != Opposition::Palm {
            // The thumb and exactly the VF2 fingers touch (within 1 mm), the
            // pinch line within 5 degrees of the opposition vector.
            let touches = |d: &str| {
                h.contacts
                    .iter()
                    .any(|c| c.segment.starts_with(&format!("{d}_")) && c.distance_m <= 0.001)
            };
            assert!(touches("thumb"), "{file}: thumb touches: {:?}", h.contacts);
            for d in grasp::model::Digit::FINGERS {
                assert_eq!(
                    touches(&d.to_string()),
                    e.vf2.contains(&d),
                    "{file}: {d} touches iff in VF2: {:?}",
                    h.contacts
                );
            }
            let align = h.pinch_alignment_deg.expect("pinch alignment");
            assert!(align <= 5.0, "{file}: pinch alignment {align} deg");
        }
    }
}

#[test]
fn a_hand_no_rule_covers_reports_what_was_inferred_and_why_each_rule_failed() {
    let text = std::fs::read_to_string(common::scene_path("lift_heavy_box.ron")).unwrap();
    let text = text
        .replace("Cuboid(size_m: (0.05, 0.16, 0.05))", "Cuboid(size_m: (0.5, 0.5, 0.5))")
        .replace("position_m: (0.42, 0.08, 0.02)", "position_m: (0.8, 0.25, 0.02)")
        .replace("            mass_kg: 1.6,\n", "")
        .replace("material: \"cardboard, full of books\"", "material: \"wood\"")
        .replace("task: Goal(\"lift_heavy_box\")", "task: Attributes((precision: High))");
    let (_, report) = run(&common::load_text(&text));
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Failed(FailureKind::NoRule), "{}", h.reason);
    assert!((h.mass_kg - 700.0 * 0.125).abs() < 0.01, "{}", h.mass_kg);
    assert_eq!((h.force, h.precision), (Some(Level::High), Some(Level::High)));
    assert_eq!(h.assumptions.len(), 2, "{:?}", h.assumptions);
    let kb = KnowledgeBase::default_base();
    for r in &kb.rules {
        assert!(
            h.reason.contains(&format!("{}: ", r.name)),
            "{} missing from {}",
            r.name,
            h.reason
        );
    }
    assert!(h.reason.contains("assumed: mass 87.500 kg"), "{}", h.reason);
}

/// Every catalogue scene, the two-hand scene and the edited reach path,
/// checked on every tick, not only at keyframes: no segment of a hand is
/// ever more than 0.5 mm inside its object (the planner refuses grasp poses
/// whose reach path would pass the hand through the object), and no arm
/// DOF but the elbow turns more than 10 degrees between keyframes (30 a
/// second): the arm solver tracks the nearest posture on its branch and
/// planning times each default path for its arm (measured: at most 7.7
/// degrees, drink_from_glass's wrist flexion; 9.6 with the path's own
/// timing, 48 with the iterative solver). The edited path keeps its own
/// timing and its wrist sweeps out at up to 1.3 m/s, so there the
/// bound is 20 degrees (measured: 17, the wrist's deviation as the elbow
/// straightens 18 degrees in a keyframe). The elbow's angle is the one the
/// wrist's distance from the shoulder forces, to 0.01 degree.
#[test]
fn no_hand_passes_through_its_object_and_no_arm_flips_on_the_way() {
    use grasp::Simulation;
    use grasp::ecs::components::{GlobalPose, GraspObject, Hand, Segment, SimClock, Skeleton};
    use grasp::geometry::signed_distance;
    let files = CATALOGUE
        .iter()
        .map(|c| c.0)
        .chain(["two_hands.ron", "edited_reach_path.ron"]);
    for file in files {
        let mut sim = Simulation::new(&load(file));
        let mut deepest = 0f32;
        while sim.world.resource::<SimClock>().tick < sim.total_ticks {
            sim.step();
            let w = &sim.world;
            for &e in &sim.hands {
                let (hand, skel) = (w.get::<Hand>(e).unwrap(), w.get::<Skeleton>(e).unwrap());
                let object = w.get::<GraspObject>(hand.object).unwrap();
                let opose = w.get::<GlobalPose>(hand.object).unwrap().0;
                for &s in skel.segments() {
                    let seg = &skel.model.segments[w.get::<Segment>(s).unwrap().index];
                    let pose = w.get::<GlobalPose>(s).unwrap().0;
                    deepest = deepest.max(-signed_distance(&seg.shape, &pose, &object.shape, &opose));
                }
            }
        }
        assert!(deepest <= 0.0005, "{file}: a segment {} mm inside", deepest * 1e3);
        // Planning tracks every default path as SolveIk will, so no arm
        // misses on one; an edited path is the scene's own, taken as given.
        for h in &sim.report().hands {
            println!("{file} {}: arm miss {:?}", h.name, h.arm_miss);
            if file != "edited_reach_path.ron" {
                assert!(h.arm_miss.is_none(), "{file} {}: {:?}", h.name, h.arm_miss);
            }
        }
        for (name, seq) in sim.sequences() {
            let yaw = seq.skeleton.dof_index("shoulder_yaw").unwrap();
            assert!(seq.skeleton.dof(yaw).max < 90f32.to_radians() && seq.skeleton.dof(yaw).min > -90f32.to_radians());
            let ((step, which), elbow) = arm_steps(&seq);
            println!("{file} {name}: {which} turns {} deg", step.to_degrees());
            let bound = if file == "edited_reach_path.ron" { 20.0 } else { 10.0 };
            assert!(
                step.to_degrees() <= bound,
                "{file} {name}: {which} turns {} deg between keyframes",
                step.to_degrees()
            );
            assert!(
                elbow.to_degrees() < 0.01,
                "{file} {name}: elbow {} deg off",
                elbow.to_degrees()
            );
        }
    }
}
