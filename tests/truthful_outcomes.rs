//! A grasp is what the report says (issue 15, point 5): `grasped` only when
//! every virtual finger's member (the palm of a palm grasp, the thumb, every
//! VF2 finger) ends within 1 mm of the object, no segment went more than
//! 0.5 mm into the object or the table at any tick and no joint left its
//! limits; a hand that closes short says which member and how far. Power
//! grasps bring the palm onto the object (point 4): planning closes each
//! palm candidate's digits in a dry run and refuses one that would not hold.

mod common;
use common::{Outcome, WIDE_POPULATION, batch_spec, hand};
use grasp::Simulation;
use grasp::batch::BatchSpec;
use grasp::io::HandReport;

/// The report's member name of a contact segment ("index_distal" -> "index").
fn member(segment: &str) -> &str {
    segment.split('_').next().unwrap_or(segment)
}

/// The members a hand's grasp needs on the object, as contact prefixes.
fn members(r: &HandReport) -> Vec<String> {
    r.vf1
        .iter()
        .chain(&r.vf2)
        .chain(&r.vf3)
        .map(|m| m.to_string().trim_end_matches("_side").to_string())
        .collect()
}

/// Whether member `m` has a segment within 1 mm of the object at the end.
fn on_object(r: &HandReport, m: &str) -> bool {
    r.contacts
        .iter()
        .any(|c| member(&c.segment) == m && c.distance_m <= 0.001)
}

/// The shipped study's population at `count` hands.
fn study(count: u32) -> BatchSpec {
    batch_spec("grasp_study.batch.ron", count)
}

/// 120 hands of the wide population (bars, glasses, cubes and boxes over
/// the table, both sides, HL 0.165-0.205): every `grasped` hand has every
/// member within 1 mm, at most 0.5 mm penetration and no limit violation;
/// every `not_held` hand that names a member ("the ring finger ends 35.1 mm
/// from the object") has that member off the object (since pinches fall
/// back on fewer fingers none does here; `a_finger_left_off_is_named`
/// makes one).
#[test]
fn grasped_means_every_member_on_the_object() {
    let spec = BatchSpec::from_ron(WIDE_POPULATION, "wide").unwrap();
    let ids: Vec<u32> = (0..120).collect();
    let mut sim = Simulation::new(&spec.scene(&ids).unwrap());
    sim.run();
    let report = sim.report();
    let (mut grasped, mut short) = (0, 0);
    for r in &report.hands {
        match r.outcome {
            Outcome::Grasped => {
                grasped += 1;
                for m in members(r) {
                    assert!(on_object(r, &m), "{}: {m} is off the object: {:?}", r.name, r.contacts);
                }
                assert!(
                    r.max_penetration_m <= 5e-4,
                    "{}: {} m deep",
                    r.name,
                    r.max_penetration_m
                );
                assert_eq!(r.joint_limit_violations, 0, "{}", r.name);
            }
            Outcome::Failed(grasp::io::FailureKind::NotHeld) if r.reason.starts_with("the ") => {
                let named = r.reason["the ".len()..].split(' ').next().unwrap();
                if members(r).iter().any(|m| m == named) {
                    short += 1;
                    assert!(!on_object(r, named), "{}: {} but {:?}", r.name, r.reason, r.contacts);
                }
            }
            _ => {}
        }
    }
    println!("wide: {grasped} grasped, {short} closing short");
    assert!(grasped >= 40, "{grasped} grasped, {short} short");
}

/// A pinch whose closing leaves a finger off is never handed to the
/// runtime: glasses pinched with four fingers by a knowledge base that
/// offers no narrower VF2 (the pad rule's VF2 all four fingers, one
/// posture), whose ring and little fingers cannot reach, are refused at
/// planning, `blocked`, "not every digit of the pinch closes on the object"
/// (at least 2 of the 3; none `not_held`). Where the runtime's closing does
/// leave one off (the object moved 1 cm after planning: the catalogue's
/// large glass and small cube), the hand is `not_held`, the reason naming
/// that member, which is indeed more than 1 mm off the object, the thumb and
/// index on it.
#[test]
fn a_finger_left_off_is_named() {
    use grasp::ecs::components::GlobalPose;
    use grasp::io::FailureKind;
    use grasp::knowledge::VfMapping;
    let ids = [68, 144, 322];
    let mut scene = batch_spec("coverage.batch.ron", 1000).scene(&ids).unwrap();
    let rule = scene
        .knowledge
        .rules
        .iter_mut()
        .find(|r| r.name == "cylinder_precision_large_pad")
        .unwrap();
    rule.then.vf2 = VfMapping::AllFingers;
    rule.then.postures = vec!["prismatic_5".into()];
    let mut sim = Simulation::new(&scene);
    sim.run();
    let report = sim.report();
    let mut refused = 0;
    for id in ids {
        let r = hand(&report, &format!("hand_{id}"));
        assert_eq!(r.vf2.len(), 4, "hand_{id}");
        assert!(r.vf2_of_rule.is_empty(), "hand_{id}: no narrower VF2 to take");
        assert_ne!(
            r.outcome,
            Outcome::Failed(FailureKind::NotHeld),
            "hand_{id}: {}",
            r.reason
        );
        if r.outcome == Outcome::Failed(FailureKind::Blocked)
            && r.reason.contains("not every digit of the pinch closes on the object")
        {
            refused += 1;
        }
    }
    assert!(refused >= 2, "{refused} of {} refused at planning", ids.len());
    for (file, moved) in [
        ("lift_large_glass.ron", -glam::Vec3::Z * 0.01),
        ("pick_up_small_cube.ron", -glam::Vec3::X * 0.01),
    ] {
        let mut sim = Simulation::new(&common::load(file));
        sim.step();
        sim.world.get_mut::<GlobalPose>(sim.objects[0]).unwrap().0.translation += moved;
        sim.run();
        let report = sim.report();
        let r = &report.hands[0];
        assert_eq!(r.outcome, Outcome::Failed(FailureKind::NotHeld), "{file}: {}", r.reason);
        let named = r
            .reason
            .strip_prefix("the ")
            .and_then(|s| s.split(' ').next())
            .unwrap_or("");
        assert!(members(r).iter().any(|m| m == named), "{file}: {}", r.reason);
        assert!(!on_object(r, named), "{file}: {} but {:?}", r.reason, r.contacts);
        assert!(
            on_object(r, "thumb") && on_object(r, "index"),
            "{file}: {:?}",
            r.contacts
        );
    }
}

/// Thick bars (r 23-25 mm) in small hands: the proximal phalanges lie lower
/// than the palm, so planning used to back the wrist off and the palm ended
/// 1.0-1.5 mm from the bar. Now the fingers extend at the MCP (within its
/// limits) and the palm stays on: each grasps with the palm within 1 mm.
#[test]
fn a_thick_bar_takes_the_palm() {
    let ids = [19, 23, 67, 143, 150];
    let mut sim = Simulation::new(&study(200).scene(&ids).unwrap());
    sim.run();
    let report = sim.report();
    for id in ids {
        let r = hand(&report, &format!("hand_{id}"));
        assert_eq!(r.outcome, Outcome::Grasped, "hand_{id}: {}", r.reason);
        let palm = r.contacts.iter().find(|c| c.segment == "palm").map(|c| c.distance_m);
        assert!(palm.is_some_and(|d| d <= 0.001), "hand_{id}: palm {palm:?}");
        assert_eq!(r.joint_limit_violations, 0);
    }
}

/// A palm on the end of a bar (the `axial` pair of a 20 mm bar, hand 258 of
/// the shipped study at 1,000 hands) closes with the thumb 15 mm off; the
/// search goes on round the bar and takes it on its side, palm, thumb and
/// fingers within 1 mm. A thin hammer handle lying on the table (r 9.4 mm,
/// hand 52 of the coverage study) taken from above has the fingers stop on
/// the table before they reach it: planning's dry run refuses those
/// candidates ("the grasp would not hold", naming the fingers and the
/// table), where the hand would end with the palm alone on the handle.
#[test]
fn a_palm_grasp_that_would_not_hold_is_refused() {
    let mut sim = Simulation::new(&study(1000).scene(&[258]).unwrap());
    sim.run();
    let r = &sim.report().hands[0];
    assert_eq!(r.outcome, Outcome::Grasped, "{}", r.reason);
    assert_eq!(r.opposition_pair, Some(grasp::geometry::PairId::RadialAcross));
    for m in members(r).iter().map(String::as_str).chain(["palm"]) {
        assert!(on_object(r, m), "{m} is off the object: {:?}", r.contacts);
    }
    let mut sim = Simulation::new(&batch_spec("coverage.batch.ron", 1000).scene(&[52]).unwrap());
    sim.run();
    let r = &sim.report().hands[0];
    assert_ne!(r.outcome, Outcome::Grasped);
    assert!(
        r.reason
            .contains("radial_across: the grasp would not hold: the index stops on table"),
        "{}",
        r.reason
    );
}

/// A hammer lying across the resting hand's fingers, and a second hand
/// resting clear of its own: the first is `blocked` and says that it starts
/// inside the object (21.8 mm, measured), before any search; the second
/// grasps as before, one failing hand stopping nothing.
#[test]
fn a_hand_that_starts_inside_its_object_says_so() {
    let hammer = |name: &str, z: f32| {
        format!(
            "(name: {name:?}, shape: Cylinder(radius_m: 0.021, height_m: 0.197),
              position_m: (0.2633, 0.021, {z}), rotation_deg: (90.0, 22.16, 0.0), material: Some(\"wood\"))"
        )
    };
    let resting = |name: &str, side: &str, object: &str, z: f32| {
        format!(
            "(name: {name:?}, side: {side}, hand_length_m: 0.175, hand_breadth_m: 0.082,
              upper_arm_m: 0.313, forearm_m: 0.251, shoulder_m: (0.0, 0.4, {}), start_m: (0.15, {z}),
              object: {object:?}, task: Goal(\"hold_hammer\"))",
            z.signum() * 0.18
        )
    };
    let text = format!(
        "(name: \"starts_inside\", duration_s: 2.0, reach_fraction: 0.6, tick_rate_hz: 60, keyframe_rate_hz: 30,
          apex_height_m: 0.25, objects: [{}, {}], hands: [{}, {}])",
        hammer("under", -0.29),
        hammer("clear", 0.20),
        resting("resting_on_it", "Left", "under", -0.4),
        resting("beside_it", "Right", "clear", 0.4),
    );
    let (_, report) = common::run(&common::load_text(&text));
    let r = hand(&report, "resting_on_it");
    assert_eq!(r.outcome, Outcome::Failed(common::FailureKind::Blocked), "{}", r.reason);
    assert!(
        r.reason.starts_with("the hand starts ") && r.reason.contains("mm inside the object"),
        "{}",
        r.reason
    );
    let depth_mm: f32 = r.reason["the hand starts ".len()..]
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(f32::NAN);
    assert!((20.0..=23.0).contains(&depth_mm), "{}", r.reason);
    let r = hand(&report, "beside_it");
    assert_eq!(r.outcome, Outcome::Grasped, "{}", r.reason);
}

/// Planning judges each candidate's closing from the state the hand will
/// arrive in (Preshape replayed over the reach, its refusals included):
/// for every catalogue scene's hands and coverage hands of every kind
/// (pad and palm, both sides, a lying pencil, a coin, a leaning reach, a
/// glass's prismatic pinch), the hand's state on the last tick of its
/// reach is the plan's `arrival`, every digit DOF within 1e-5 rad.
#[test]
fn each_hand_arrives_in_the_state_planning_closed_it_from() {
    use grasp::ecs::components::{HandState, Phase, SimClock, Skeleton};
    use grasp::plan::GraspPlan;
    let coverage = batch_spec("coverage.batch.ron", 1000);
    let mut scenes: Vec<grasp::io::Scene> = [
        "lift_steel_cylinder.ron",
        "pick_up_coin.ron",
        "pick_up_pencil.ron",
        "pick_up_small_cube.ron",
        "turn_key.ron",
        "hold_hammer.ron",
        "lift_large_glass.ron",
        "two_hands.ron",
    ]
    .iter()
    .map(|n| common::load(n))
    .collect();
    scenes.push(coverage.scene(&[18, 22, 48, 65, 145, 325, 359, 667]).unwrap());
    let mut checked = 0;
    for scene in &scenes {
        let mut sim = Simulation::new(scene);
        let mut last_reaching: Vec<Option<Vec<f32>>> = vec![None; sim.hands.len()];
        while sim.world.resource::<SimClock>().tick < sim.total_ticks {
            sim.step();
            for (last, &e) in last_reaching.iter_mut().zip(&sim.hands) {
                if *sim.world.get::<Phase>(e).unwrap() == Phase::Reaching {
                    *last = Some(sim.world.get::<HandState>(e).unwrap().0.clone());
                }
            }
        }
        for (last, &e) in last_reaching.iter().zip(&sim.hands) {
            let Some(plan) = sim.world.get::<GraspPlan>(e) else {
                continue;
            };
            let digits = sim.world.get::<Skeleton>(e).unwrap().model.digit_dof_range();
            let planned = plan.arrival.as_ref().expect("a default path's arrival is replayed");
            let arrived = last.as_ref().expect("the hand reached");
            for i in digits {
                assert!(
                    (planned[i] - arrived[i]).abs() < 1e-5,
                    "{}: DOF {i} planned {} arrived {}",
                    scene.name,
                    planned[i],
                    arrived[i]
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 17, "{checked} hands checked");
}
