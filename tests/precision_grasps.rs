//! Pad opposition end to end (thesis 4.2.3): the precision algorithm's pinch,
//! the virtual fingers as entities, what touches and what must not, the pinch
//! alignment, and the task deciding between power and precision for one glass.

mod common;
use bevy_ecs::system::RunSystemOnce;
use common::{FailureKind, Outcome, hand, load, load_text, run, scene_path, sequence};
use grasp::Simulation;
use grasp::ecs::components::{Skeleton, VfRole, VirtualFinger};
use grasp::io::HandReport;
use grasp::knowledge::{GraspKind, Level, Opposition, ThumbPosture, VfMember};
use grasp::model::{Digit, SkeletonModel};
use grasp::motion::StopCause;
use grasp::plan::GraspPlan;

/// Within this of the object a segment touches it, metres.
const TOUCH_M: f32 = 0.001;

fn digit_touches(h: &HandReport, digit: &str) -> bool {
    h.contacts
        .iter()
        .any(|c| c.segment.starts_with(&format!("{digit}_")) && c.distance_m <= TOUCH_M)
}

/// The checks for a pad grasp: grasped; the thumb and exactly the VF2
/// fingers touch within 1 mm; the palm and the other fingers do not;
/// penetration at most 0.5 mm; pinch alignment within 5 degrees; no joint
/// outside its limits at any keyframe.
fn assert_pad_grasp(sim: &Simulation, h: &HandReport, vf2: &[Digit]) {
    assert_eq!(h.outcome, Outcome::Grasped, "{}: {}", h.name, h.reason);
    assert_eq!(h.opposition, Some(Opposition::Pad));
    assert_eq!(h.grasp, Some(GraspKind::Precision));
    assert_eq!(h.thumb, Some(ThumbPosture::Abducted));
    assert_eq!(h.vf1, [VfMember::Digit(Digit::Thumb)]);
    assert_eq!(h.vf2, vf2.iter().map(|&d| VfMember::Digit(d)).collect::<Vec<_>>());
    assert!(digit_touches(h, "thumb"), "thumb touches: {:?}", h.contacts);
    for d in Digit::FINGERS {
        assert_eq!(
            digit_touches(h, &d.to_string()),
            vf2.contains(&d),
            "{d} touches iff in VF2 {vf2:?}: {:?}",
            h.contacts
        );
    }
    assert!(
        !h.contacts.iter().any(|c| c.segment == "palm"),
        "the palm stays off the object: {:?}",
        h.contacts
    );
    assert!(
        h.max_penetration_m <= 0.0005,
        "penetration {} mm",
        h.max_penetration_m * 1e3
    );
    let align = h.pinch_alignment_deg.expect("pad grasps report the pinch alignment");
    assert!(align <= 5.0, "pinch line {align} deg off the opposition vector");
    let depth = h.pinch_depth_m.expect("pinch depth");
    assert!(depth > 0.0, "the pinch lies below the palm: {depth}");
    assert_eq!(h.joint_limit_violations, 0);
    let seq = sequence(sim, &h.name);
    for k in &seq.keyframes {
        for (a, dof) in k.angles.iter().zip(seq.skeleton.dofs()) {
            assert!(
                *a >= dof.min - 1e-5 && *a <= dof.max + 1e-5,
                "{} = {a} outside [{}, {}] at t = {}",
                dof.name,
                dof.min,
                dof.max,
                k.time
            );
        }
    }
}

#[test]
fn moving_a_glass_pinches_it_with_thumb_index_and_middle() {
    let scene = load("move_glass.ron");
    let (sim, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.rule, "cylinder_precision_large_pad");
    assert_eq!(h.posture, "prismatic_3");
    assert_pad_grasp(&sim, h, &[Digit::Index, Digit::Middle]);
    // Each closing digit stopped on the object.
    for d in &h.digits {
        assert_eq!(d.stopped_by, Some(StopCause::Object), "{}", d.digit);
    }
}

#[test]
fn the_virtual_fingers_are_entities_the_later_systems_read() {
    let scene = load("move_glass.ron");
    let mut sim = Simulation::new(&scene);
    sim.step();
    let mut q = sim.world.query::<&VirtualFinger>();
    let vfs: Vec<VirtualFinger> = q.iter(&sim.world).cloned().collect();
    assert_eq!(vfs.len(), 2, "VF1 and VF2 (no VF3 in pad opposition)");
    let vf1 = vfs.iter().find(|v| v.role == VfRole::Vf1).unwrap();
    let vf2 = vfs.iter().find(|v| v.role == VfRole::Vf2).unwrap();
    assert_eq!(vf1.members, [VfMember::Digit(Digit::Thumb)]);
    assert_eq!(vf2.members.len(), 2);
    // The plan closes exactly the VF members.
    let plan = sim.world.query::<&GraspPlan>().single(&sim.world).unwrap();
    let members: Vec<_> = vf1
        .members
        .iter()
        .chain(&vf2.members)
        .filter_map(|m| m.digit())
        .collect();
    assert_eq!(plan.closing, members);
    assert!(plan.pinch.is_some(), "pad opposition plans a pinch");
}

/// Runs InferRules alone, lets `edit` change the virtual fingers it spawned,
/// then steps the schedule once: what SearchOpposition planned, and the hand's skeleton.
fn plan_after_editing_vfs(file: &str, edit: impl Fn(&mut VirtualFinger)) -> (GraspPlan, SkeletonModel) {
    let scene = load(file);
    let mut sim = Simulation::new(&scene);
    sim.world.run_system_once(grasp::systems::infer_rules).unwrap();
    for mut vf in sim.world.query::<&mut VirtualFinger>().iter_mut(&mut sim.world) {
        edit(&mut vf);
    }
    sim.step();
    let (plan, skel) = sim.world.query::<(&GraspPlan, &Skeleton)>().single(&sim.world).unwrap();
    (plan.clone(), (*skel.model).clone())
}

#[test]
fn editing_a_virtual_finger_changes_what_the_hand_closes() {
    // Pad: VF2 cut down to the index alone; the pinch and the closing follow.
    let (plan, _) = plan_after_editing_vfs("move_glass.ron", |vf| {
        if vf.role == VfRole::Vf2 {
            vf.members.retain(|m| *m == VfMember::Digit(Digit::Index));
        }
    });
    assert_eq!(plan.closing, [Digit::Thumb, Digit::Index]);
    let geometry = &plan.pinch.as_ref().unwrap().geometry;
    assert_eq!(geometry.vf2.len(), 1);
    assert_eq!(geometry.vf2[0].digit, Digit::Index);
    // Palm: VF3 is the thumb; emptied, the thumb neither shapes nor closes.
    let (plan, model) = plan_after_editing_vfs("lift_steel_cylinder.ron", |_| {});
    assert_eq!(
        plan.closing[..],
        [Digit::Index, Digit::Middle, Digit::Ring, Digit::Little, Digit::Thumb]
    );
    let thumb_shapes = |plan: &GraspPlan| {
        plan.preshape
            .iter()
            .any(|p| model.digit_of_dof(p.index) == Some(Digit::Thumb))
    };
    assert!(thumb_shapes(&plan));
    let (plan, _) = plan_after_editing_vfs("lift_steel_cylinder.ron", |vf| {
        if vf.role == VfRole::Vf3 {
            vf.members.clear();
        }
    });
    assert_eq!(
        plan.closing[..],
        [Digit::Index, Digit::Middle, Digit::Ring, Digit::Little]
    );
    assert!(!thumb_shapes(&plan));
}

#[test]
fn the_task_not_the_glass_decides_power_or_precision() {
    let drink = load("drink_from_glass.ron");
    let moving = load("move_glass.ron");
    assert_eq!(drink.objects[0].shape, moving.objects[0].shape, "the same glass");
    assert_eq!(drink.objects[0].pose, moving.objects[0].pose, "in the same place");
    let (_, a) = run(&drink);
    let (_, b) = run(&moving);
    let (a, b) = (hand(&a, "right"), hand(&b, "right"));
    assert_eq!(
        (a.outcome, a.opposition),
        (Outcome::Grasped, Some(Opposition::Palm)),
        "{}",
        a.reason
    );
    assert_eq!(a.grasp, Some(GraspKind::PowerThumbAbducted));
    assert!(
        a.contacts.iter().any(|c| c.segment == "palm"),
        "the palm holds the glass"
    );
    assert!(a.max_penetration_m <= 0.0005 && a.min_table_clearance_m >= 0.0);
    assert_eq!(
        (b.outcome, b.opposition),
        (Outcome::Grasped, Some(Opposition::Pad)),
        "{}",
        b.reason
    );
    assert!(!b.contacts.iter().any(|c| c.segment == "palm"));
}

#[test]
fn missing_mass_and_task_attributes_are_inferred_and_reported() {
    let text = std::fs::read_to_string(scene_path("move_glass.ron")).unwrap();
    let text = text
        .replace("            mass_kg: 0.25,\n", "")
        .replace("task: Goal(\"move_glass\")", "task: Attributes((precision: High))");
    let scene = load_text(&text);
    let (_, report) = run(&scene);
    let h = hand(&report, "right");
    // 2500 kg/m^3 x pi r^2 h of the glass's outer volume.
    let expected = 2500.0 * std::f32::consts::PI * 0.021 * 0.021 * 0.10;
    assert!((h.mass_kg - expected).abs() < 1e-3, "{} vs {expected}", h.mass_kg);
    assert_eq!(h.force, Some(Level::Low), "0.35 kg is below the Medium threshold");
    assert_eq!(h.precision, Some(Level::High), "given");
    assert_eq!(h.assumptions.len(), 2, "{:?}", h.assumptions);
    assert!(h.assumptions[0].contains("glass 2500"), "{:?}", h.assumptions);
    assert!(
        h.assumptions[1].starts_with("force Low inferred"),
        "{:?}",
        h.assumptions
    );
    assert_eq!(h.opposition, Some(Opposition::Pad));
}

#[test]
fn a_left_hand_pinches_the_mirrored_glass_too() {
    // Mirror the scene through z = 0: a left hand, the glass on its side.
    let text = std::fs::read_to_string(scene_path("move_glass.ron")).unwrap();
    let text = text
        .replace("side: Right", "side: Left")
        .replace("position_m: (0.38, 0.05, 0.06)", "position_m: (0.38, 0.05, -0.06)")
        .replace("shoulder_m: (0.0, 0.40, 0.18)", "shoulder_m: (0.0, 0.40, -0.18)")
        .replace("start_m: (0.26, 0.25)", "start_m: (0.26, -0.25)");
    let (sim, report) = run(&load_text(&text));
    let h = hand(&report, "right");
    assert_pad_grasp(&sim, h, &[Digit::Index, Digit::Middle]);
}

#[test]
fn turning_a_key_is_a_lateral_pinch_on_the_side_of_the_index() {
    let scene = load("turn_key.ron");
    let (sim, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Grasped, "{}", h.reason);
    assert_eq!(h.rule, "thin_flat_object_lateral_pinch");
    assert_eq!(
        (h.opposition, h.grasp),
        (Some(Opposition::Side), Some(GraspKind::LateralPinch))
    );
    assert_eq!(h.thumb, Some(ThumbPosture::Adducted));
    assert_eq!(h.vf1, [VfMember::Digit(Digit::Thumb)]);
    assert_eq!(h.vf2, [VfMember::DigitSide(Digit::Index)]);
    let touching = |seg: &str| h.contacts.iter().any(|c| c.segment == seg && c.distance_m <= TOUCH_M);
    assert!(
        touching("thumb_distal"),
        "the thumb pad presses the key: {:?}",
        h.contacts
    );
    assert!(
        touching("index_middle"),
        "on the index's middle phalanx: {:?}",
        h.contacts
    );
    for d in ["middle", "ring", "little"] {
        assert!(!digit_touches(h, d), "{d} stays off the key: {:?}", h.contacts);
    }
    assert!(!h.contacts.iter().any(|c| c.segment == "palm"));
    assert!(h.max_penetration_m <= 0.0005, "{} mm", h.max_penetration_m * 1e3);
    let align = h.pinch_alignment_deg.unwrap();
    assert!(align <= 5.0, "pinch line {align} deg off the key's normal");
    assert_eq!(h.joint_limit_violations, 0);
    // The contact is on the index's radial side: the point of the middle
    // phalanx nearest the key lies toward the thumb (-z of a right hand's
    // phalanx frame), not on its pad (-y) or its back.
    let world = &sim.world;
    let skel = world.get::<grasp::ecs::components::Skeleton>(sim.hands[0]).unwrap();
    let seg = skel.model.digits[grasp::model::Digit::Index.row()].segments[1];
    let seg_pose = world
        .get::<grasp::ecs::components::GlobalPose>(skel.segments()[seg])
        .unwrap()
        .0;
    let obj = &scene.objects[0];
    let p = grasp::geometry::proximity(&skel.model.segments[seg].shape, &seg_pose, &obj.shape, &obj.pose);
    let local = seg_pose.inverse().transform_point(p.point_a);
    assert!(
        local.z < -0.004 && local.z.abs() > local.y.abs(),
        "contact at {local} (phalanx frame)"
    );
}

#[test]
fn lifting_a_large_glass_puts_three_fingers_in_vf2() {
    let scene = load("lift_large_glass.ron");
    let (mut sim, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.rule, "cylinder_precision_large_pad");
    assert_eq!(h.posture, "prismatic_4");
    // A pad pinch from the side opens over the whole reach (only one whose
    // opening tips would sweep into the table is in shape before the approach).
    let plan = sim.world.query::<&GraspPlan>().single(&sim.world).unwrap();
    assert!(!plan.shaped_before_approach);
    assert_pad_grasp(&sim, h, &[Digit::Index, Digit::Middle, Digit::Ring]);
}

/// A pinch off the table: the fired rule and posture, the pad-grasp checks,
/// only the distal segments of the thumb and the VF2 fingers touching, each
/// stopped by the object, and no part of the hand below the table at any
/// keyframe.
fn assert_picked_off_the_table(file: &str, rule: &str, posture: &str, vf2: &[Digit]) {
    let scene = load(file);
    let (sim, report) = run(&scene);
    let h = hand(&report, "right");
    assert_eq!(h.rule, rule, "{file}");
    assert_eq!(h.posture, posture, "{file}");
    assert_pad_grasp(&sim, h, vf2);
    let tips: Vec<String> = std::iter::once(&Digit::Thumb)
        .chain(vf2)
        .map(|d| format!("{d}_distal"))
        .collect();
    for c in h.contacts.iter().filter(|c| c.distance_m <= TOUCH_M) {
        assert!(tips.contains(&c.segment), "{file}: {} touches", c.segment);
    }
    assert!(
        h.min_table_clearance_m >= 0.0,
        "{file}: table clearance {} m",
        h.min_table_clearance_m
    );
    for d in &h.digits {
        assert_eq!(d.stopped_by, Some(StopCause::Object), "{file}: {}", d.digit);
    }
}

#[test]
fn a_coin_is_picked_off_the_table_by_a_tip_pinch() {
    // 19 mm across, 2.5 mm thick, flat on the table.
    assert_picked_off_the_table(
        "pick_up_coin.ron",
        "small_thin_object_tip_pinch",
        "tip_pinch",
        &[Digit::Index],
    );
}

#[test]
fn a_pencil_lying_on_the_table_is_picked_up_by_a_tip_pinch() {
    // 7 mm across, lying on its side, turned 20 degrees.
    assert_picked_off_the_table(
        "pick_up_pencil.ron",
        "small_thin_object_tip_pinch",
        "tip_pinch",
        &[Digit::Index],
    );
}

#[test]
fn a_small_cube_is_picked_off_the_table_by_a_tripod() {
    // A 25 mm die, turned 15 degrees: VF2 of 2 by the palm-width quarters.
    assert_picked_off_the_table(
        "pick_up_small_cube.ron",
        "cube_pad_by_quarters",
        "tripod",
        &[Digit::Index, Digit::Middle],
    );
}

#[test]
fn a_glass_wider_than_the_pinch_can_open_fails_too_wide_and_says_why() {
    // 100 mm across in a child's hand (HL 0.13 m): the rules still choose a
    // pad grasp (precision, under 0.10 m), but no posture's pinch path opens
    // that wide, not even with the index alone (a larger hand's index and
    // thumb span it: one of HL 0.15 m, below the 5th percentile woman's
    // 0.165, takes it so).
    let text = std::fs::read_to_string(common::scene_path("move_glass.ron"))
        .unwrap()
        .replace("radius_m: 0.021", "radius_m: 0.05")
        .replace("hand_length_m: 0.19", "hand_length_m: 0.13")
        .replace("hand_breadth_m: 0.085", "hand_breadth_m: 0.059");
    let (_, report) = run(&load_text(&text));
    let h = hand(&report, "right");
    assert_eq!(h.opposition, Some(Opposition::Pad));
    assert_eq!(h.outcome, Outcome::Failed(FailureKind::TooWide), "{}", h.reason);
    assert!(h.reason.contains("widest pinch"), "{}", h.reason);
    assert!(
        h.contacts.iter().all(|c| c.distance_m > TOUCH_M),
        "nothing closed on it"
    );
    let adult = text
        .replace("hand_length_m: 0.13", "hand_length_m: 0.15")
        .replace("hand_breadth_m: 0.059", "hand_breadth_m: 0.068");
    let (_, report) = run(&load_text(&adult));
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Grasped, "{}", h.reason);
    assert_eq!(h.vf2, [VfMember::Digit(Digit::Index)]);
    assert!(
        digit_touches(h, "thumb") && digit_touches(h, "index"),
        "{:?}",
        h.contacts
    );
}
