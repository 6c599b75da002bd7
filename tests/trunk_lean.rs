//! The seated trunk leans (issue 15: grasp whatever a person could reach):
//! a grasp pose the arm cannot meet from where the shoulder sits is met
//! with the trunk leaned toward it, the least of 10, 20, 30 degrees, the
//! shoulder carried forward and down as the hand travels; the report says
//! how far, and the keyframes carry the moving shoulder.

mod common;
use common::{Outcome, batch_spec, hand, load, run, sequence};
use grasp::Simulation;
use grasp::batch::BatchSpec;
use grasp::model::{TRUNK_PER_UPPER_ARM, Trunk};

fn coverage() -> BatchSpec {
    batch_spec("coverage.batch.ron", 1000)
}

/// Coverage hands, both sides, pad and palm grasps, that lean 10 and 20
/// degrees and with the trunk fixed are not grasped.
const LEANING: [u32; 6] = [69, 141, 359, 568, 667, 970];

/// Each of [`LEANING`] is grasped with the trunk leaned 10 or 20 degrees
/// (within 0.01 degree): the report's shoulder shift puts the leaned
/// shoulder on the trunk's arc about the hip (its length from the upper arm), its chord
/// that lean's, toward the object's side of the shoulder; the first
/// keyframe's root is the scene's shoulder, the last
/// is moved by the shift (to 1e-5 m), the root never moves back toward
/// the shoulder's seat by more than 0.1 mm on the way, and the arm met the
/// grasp pose on every tick (no miss; arrival residual under 0.1 mm and
/// 0.5 degree).
#[test]
fn a_grasp_beyond_the_arm_is_reached_with_the_trunk_leaned() {
    let spec = coverage();
    let scene = spec.scene(&LEANING).unwrap();
    let sides: std::collections::BTreeSet<_> = scene.hands.iter().map(|h| format!("{:?}", h.side)).collect();
    assert_eq!(sides.len(), 2, "both sides: {sides:?}");
    let (sim, report) = run(&scene);
    let kinds: std::collections::BTreeSet<_> = report.hands.iter().map(|r| format!("{:?}", r.opposition)).collect();
    assert!(kinds.len() >= 2, "pad and palm: {kinds:?}");
    for (id, h) in LEANING.iter().zip(&scene.hands) {
        let name = format!("hand_{id}");
        let r = hand(&report, &name);
        assert_eq!(r.outcome, Outcome::Grasped, "{name}: {}", r.reason);
        let lean = r.trunk_lean_deg.expect("a planned hand reports its lean");
        assert!(
            [10.0, 20.0].iter().any(|l| (lean - l).abs() < 0.01),
            "{name}: lean {lean} deg"
        );
        let shift = glam::Vec3::from_array(r.shoulder_shift_m.unwrap());
        // Where the lean carried the shoulder lies on the trunk's arc about
        // the hip, its chord the lean's.
        let length = TRUNK_PER_UPPER_ARM * h.arm.upper_arm;
        let hip = h.base.translation - glam::Vec3::Y * length;
        assert!(
            ((h.base.translation + shift).distance(hip) - length).abs() < 1e-4,
            "{name}: {shift}"
        );
        let chord = 2.0 * length * (0.5 * lean.to_radians()).sin();
        assert!((shift.length() - chord).abs() < 1e-4, "{name}: {shift}");
        assert_eq!(h.trunk, Trunk::of(h.arm.upper_arm, 30.0));
        let object = scene.objects[h.object].pose.translation - h.base.translation;
        assert!(
            shift.x * object.x + shift.z * object.z > 0.0,
            "{name}: leans toward its object"
        );
        let seq = sequence(&sim, &name);
        let roots: Vec<glam::Vec3> = seq.keyframes.iter().map(|k| k.root_translation).collect();
        assert!(roots[0].distance(h.base.translation) < 1e-6, "{name}: starts upright");
        let end = h.base.translation + shift;
        assert!(roots[roots.len() - 1].distance(end) < 1e-5, "{name}: ends leaned");
        let out = roots.iter().map(|p| p.distance(h.base.translation));
        let mut furthest = 0.0f32;
        for d in out {
            assert!(d >= furthest - 1e-4, "{name}: the shoulder went back");
            furthest = furthest.max(d);
        }
        let (pos, ang) = (r.wrist_position_error_m, r.wrist_angle_error_deg);
        assert!(pos < 1e-4 && ang < 0.5, "{name}: arrival residual {pos} m, {ang} deg");
        assert!(r.arm_miss.is_none(), "{name}: {:?}", r.arm_miss);
    }
}

/// The same hands with the trunk fixed (`max_lean_deg: 0`, the thesis's
/// shoulder) are not grasped, and say so; none leans.
#[test]
fn with_the_trunk_fixed_the_same_hands_are_not_grasped() {
    let mut spec = coverage();
    spec.hands.max_lean_deg = 0.0;
    let (_, report) = run(&spec.scene(&LEANING).unwrap());
    for id in LEANING {
        let r = hand(&report, &format!("hand_{id}"));
        assert_ne!(r.outcome, Outcome::Grasped, "hand_{id}");
        assert!(!r.reason.is_empty(), "hand_{id} says why");
        assert!(r.trunk_lean_deg.is_none_or(|l| l == 0.0), "hand_{id}");
    }
}

/// A hand leans only for a grasp pose its arm cannot meet upright: in the
/// catalogue scenes and the two-hand scene (whose third hand, 1.4 m from
/// its object, stays unreachable), a grasping hand reporting no lean keeps
/// its root on the scene's shoulder in every keyframe; one that leans (the
/// pencil's and the small cube's best poses lie just beyond the upright
/// arm, 10 degrees of lean away) has a last keyframe whose wrist pose no
/// upright arm posture meets.
#[test]
fn a_hand_leans_only_where_the_upright_arm_does_not_reach() {
    let (mut leaned, mut grasped) = (0, 0);
    for name in [
        "lift_steel_cylinder.ron",
        "pick_up_coin.ron",
        "pick_up_small_cube.ron",
        "pick_up_pencil.ron",
        "turn_key.ron",
        "two_hands.ron",
    ] {
        let scene = load(name);
        let mut sim = Simulation::new(&scene);
        sim.run();
        let report = sim.report();
        for h in &scene.hands {
            let r = hand(&report, &h.name);
            if r.outcome != Outcome::Grasped {
                // two_hands' "overreach", 1.4 m away: no lean reaches it.
                assert!(r.reason.contains("arm reach"), "{name} {}: {}", h.name, r.reason);
                continue;
            }
            grasped += 1;
            let seq = sequence(&sim, &h.name);
            let lean = r.trunk_lean_deg.unwrap();
            if lean == 0.0 {
                assert!(
                    seq.keyframes.iter().all(|k| k.root_translation == h.base.translation),
                    "{name} {}",
                    h.name
                );
                continue;
            }
            leaned += 1;
            let last = seq.keyframes.last().unwrap();
            let wrist = grasp::model::wrist_pose(&seq.skeleton, &last_base(&seq, last), &last.angles);
            let solver = seq.skeleton.arm_solver().unwrap();
            let upright = solver.shoulder_frame(&h.base).inverse().mul(&wrist);
            assert!(
                solver.reaches(&upright).is_err(),
                "{name} {}: leaned {lean} deg",
                h.name
            );
        }
    }
    assert_eq!(grasped, 7);
    assert!(leaned >= 1, "the leaning branch is checked");
}

/// A keyframe's base: its root translation, the sequence's orientation.
fn last_base(seq: &grasp::io::Sequence, k: &grasp::io::Keyframe) -> grasp::geometry::Pose {
    grasp::geometry::Pose::new(k.root_translation, seq.base.rotation)
}
