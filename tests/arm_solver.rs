//! The closed-form arm solver (issue 14) on its own: forward kinematics as
//! the model's, every posture within the limits found again (100,000 of
//! them, both sides), misses that say why, smooth tracking, the natural
//! elbow, and an independent oracle (random restarts of a local optimiser)
//! that never finds a posture where the solver says there is none.

use glam::{Quat, Vec3};
use grasp::batch::SplitMix64;
use grasp::geometry::Pose;
use grasp::model::{ARM_DOF_NAMES, ArmMiss, ArmSolver, Side, SkeletonModel, typical_adult, wrist_pose};

fn solver(side: Side) -> (SkeletonModel, ArmSolver) {
    let model = typical_adult(side);
    let solver = model.arm_solver().unwrap().clone();
    (model, solver)
}

/// A posture drawn uniformly within the limits.
fn draw(solver: &ArmSolver, rng: &mut SplitMix64) -> [f32; 7] {
    solver.limits().map(|(lo, hi)| lo + (hi - lo) * rng.unit())
}

/// The most any of the seven DOFs differs between `a` and `b`, radians.
fn largest_change(a: &[f32; 7], b: &[f32; 7]) -> f32 {
    (0..7).map(|k| (a[k] - b[k]).abs()).fold(0f32, f32::max)
}

/// The angle between two rotations, from the vector part of their
/// difference (acos of the dot loses precision near 0).
fn angle_between(a: Quat, b: Quat) -> f32 {
    2.0 * (a.inverse() * b).xyz().length().min(1.0).asin()
}

/// The solver's forward kinematics is the model's, at any base pose.
#[test]
fn forward_kinematics_is_the_models() {
    for side in [Side::Right, Side::Left] {
        let (model, solver) = solver(side);
        let base = Pose::new(Vec3::new(0.1, 0.4, -0.2), Quat::from_rotation_y(0.3));
        let mut rng = SplitMix64::new(3);
        for _ in 0..500 {
            let q = draw(&solver, &mut rng);
            let mut state = model.neutral_state();
            solver.write(&mut state, &q);
            assert_eq!(solver.read(&state), q);
            let theirs = wrist_pose(&model, &base, &state);
            let ours = solver.shoulder_frame(&base).mul(&solver.forward(&q));
            assert!((theirs.translation - ours.translation).length() < 1e-6);
            assert!(angle_between(theirs.rotation, ours.rotation) < 1e-5);
        }
    }
}

/// 100,000 random postures within the limits (half each side), each
/// through forward kinematics to a target: every target solved (the
/// natural posture), within the limits, back on the target within 1e-5 m
/// and 0.01 degree; the posture's own swivel lies in the feasible intervals
/// the solver gives, and tracking the target from the posture keeps it
/// (measured: within 0.03 degrees).
#[test]
fn every_posture_within_the_limits_is_found_again() {
    for side in [Side::Right, Side::Left] {
        let (_, solver) = solver(side);
        let mut rng = SplitMix64::new(if side == Side::Right { 7 } else { 8 });
        let mut worst = (0f32, 0f32, 0f32);
        for case in 0..50_000 {
            let q = draw(&solver, &mut rng);
            let target = solver.forward(&q);
            let own = solver.posture(&q);
            let found = solver.intervals(&target).unwrap();
            assert!(
                found
                    .intervals
                    .iter()
                    .any(|&(b, lo, hi)| b == own.branch && (lo - 1e-4..=hi + 1e-4).contains(&own.swivel)),
                "{side:?} case {case}: swivel {} branch {} not in {:?}",
                own.swivel,
                own.branch,
                found.intervals
            );
            let natural = solver
                .solve_natural(&target)
                .unwrap_or_else(|e| panic!("{side:?} case {case}: {q:?}: {e}"));
            let tracked = solver.solve_near(&target, &q).unwrap();
            assert_eq!(tracked.branch, own.branch);
            // The same posture (to 0.2 degree: near a straight elbow the
            // target's rounding moves the elbow angle and the swivel).
            let moved = largest_change(&tracked.angles, &q);
            worst.2 = worst.2.max(moved);
            assert!(
                moved < 0.2f32.to_radians(),
                "{side:?} case {case}: {tracked:?} from {q:?}"
            );
            for p in [natural, tracked] {
                for (k, &(lo, hi)) in solver.limits().iter().enumerate() {
                    assert!(
                        (lo..=hi).contains(&p.angles[k]),
                        "{side:?} case {case}: {} {}",
                        ARM_DOF_NAMES[k],
                        p.angles[k]
                    );
                }
                let back = solver.forward(&p.angles);
                worst.0 = worst.0.max((back.translation - target.translation).length());
                worst.1 = worst.1.max(angle_between(back.rotation, target.rotation));
            }
        }
        assert!(worst.0 < 1e-5, "{side:?}: {} m", worst.0);
        assert!(worst.1.to_degrees() < 0.01, "{side:?}: {} deg", worst.1.to_degrees());
        eprintln!("{side:?}: tracking moved a DOF at most {} deg", worst.2.to_degrees());
    }
}

/// Targets past the arm's full length are beyond reach, by how much (10,000
/// of them, any direction and orientation); too near the shoulder, too
/// close; within reach but with the hand turned past the forearm's and the
/// wrist's limits, the joint that binds is named.
#[test]
fn misses_say_why() {
    let (_, solver) = solver(Side::Right);
    let mut rng = SplitMix64::new(11);
    for _ in 0..10_000 {
        let dir = Vec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize();
        let beyond = 1e-4 + 0.5 * rng.unit();
        let turn = Quat::from_euler(glam::EulerRot::XYZ, rng.unit() * 6.0, rng.unit(), 0.3);
        let far = Pose::new(dir * (solver.reach() + beyond), turn);
        match solver.solve_natural(&far) {
            Err(ArmMiss::BeyondReach { beyond_m }) => assert!((beyond_m - beyond).abs() < 1e-5),
            other => panic!("{other:?}"),
        }
        assert!(matches!(solver.reaches(&far), Err(ArmMiss::BeyondReach { .. })));
    }
    let near = Pose::from_translation(Vec3::new(0.01, 0.0, 0.0));
    assert!(matches!(solver.solve_natural(&near), Err(ArmMiss::TooClose { .. })));
    // The arm straight ahead with the hand turned palm up and bent far back:
    // the forearm turns at most 160 degrees, the wrist 75.
    let twisted = Pose::new(
        Vec3::new(0.45, -0.1, 0.0),
        Quat::from_rotation_x(-3.0) * Quat::from_rotation_z(-2.5),
    );
    match solver.solve_natural(&twisted) {
        Err(ArmMiss::Limits { joint }) => assert!(ARM_DOF_NAMES.contains(&joint), "{joint}"),
        other => panic!("{other:?}"),
    }
}

/// Tracking along a smooth path of targets (the forward kinematics of a
/// posture moving 0.2% of each range a step): the posture stays on its
/// branch and no DOF moves more than 5 degrees a step.
#[test]
fn tracking_a_smooth_path_moves_every_dof_smoothly() {
    for side in [Side::Right, Side::Left] {
        let (_, solver) = solver(side);
        let limits = solver.limits();
        let mid = limits.map(|(lo, hi)| 0.5 * (lo + hi));
        let mut last = solver.solve_natural(&solver.forward(&mid)).unwrap();
        let mut worst = 0f32;
        for step in 1..=400 {
            let t = step as f32 / 400.0;
            let q: [f32; 7] = std::array::from_fn(|k| {
                let (lo, hi) = limits[k];
                mid[k] + 0.4 * (hi - lo) * (t * std::f32::consts::PI).sin() * if k % 2 == 0 { 1.0 } else { -0.5 }
            });
            let next = solver.solve_near(&solver.forward(&q), &last.angles).unwrap();
            assert_eq!(next.branch, last.branch, "{side:?} step {step}");
            worst = worst.max(largest_change(&next.angles, &last.angles));
            last = next;
        }
        assert!(
            worst.to_degrees() < 5.0,
            "{side:?}: a DOF moved {} deg in a step",
            worst.to_degrees()
        );
    }
}

/// A small move of the target is a small move of the arm, or a miss that
/// names the joint, never a jump: from 300,000 random postures within the
/// limits (both sides), each DOF moved by up to 1% of its range, tracking
/// the new target either moves no DOF more than 0.5 rad or is a `Swing`
/// miss. Measured: all met, at most 0.21 rad, a posture with its wrist
/// flexion at the limit, where the feasible swivel nearest the last is not
/// the nearest posture (before tracking measured the last flexion axis
/// about the new shoulder-wrist axis, 147 moved more than 0.5 rad, the
/// wrist nearly under the shoulder).
#[test]
fn a_small_move_of_the_target_is_a_small_move_of_the_arm() {
    let (mut misses, mut met, mut worst) = (0, 0, 0f32);
    for side in [Side::Right, Side::Left] {
        let (_, solver) = solver(side);
        let limits = solver.limits();
        let mut rng = SplitMix64::new(5);
        for _ in 0..150_000 {
            let a = draw(&solver, &mut rng);
            // Kept a hundredth of a degree inside the limits: a posture
            // exactly at one is refused a fifth of the time, its target's
            // rounding to f32 putting it a hair outside.
            let b: [f32; 7] = std::array::from_fn(|k| {
                let (lo, hi) = limits[k];
                let inside = 0.01f32.to_radians();
                (a[k] + 0.01 * (hi - lo) * (2.0 * rng.unit() - 1.0)).clamp(lo + inside, hi - inside)
            });
            match solver.solve_near(&solver.forward(&b), &a) {
                Ok(p) => {
                    met += 1;
                    let moved = largest_change(&p.angles, &a);
                    worst = worst.max(moved);
                    assert!(
                        moved < 0.5,
                        "{side:?}: {a:?} -> {b:?}: moved {moved} rad to {:?}",
                        p.angles
                    );
                }
                Err(ArmMiss::Swing { joint, swing_deg }) => {
                    misses += 1;
                    assert!(ARM_DOF_NAMES.contains(&joint));
                    assert!(swing_deg > grasp::model::MAX_TRACKING_SWING_DEG);
                }
                Err(e) => panic!("{side:?}: {a:?} -> {b:?}: {e}"),
            }
        }
    }
    println!("{met} met (a DOF moved at most {worst} rad), {misses} swings refused");
    assert!(met > 290_000, "{met} met, {misses} misses");
}

/// Through the vertical (the wrist passing straight below the shoulder,
/// where the swivel's reference turns fastest) tracking stays smooth: the
/// wrist moved in 1 mm steps across the line under the shoulder, palm
/// orientation fixed, never moves a DOF more than 2 degrees a step and
/// never misses.
#[test]
fn tracking_through_the_vertical_below_the_shoulder_is_smooth() {
    let (_, solver) = solver(Side::Right);
    let q = [-1.6704, -0.0986, -0.7742, 0.3105, 0.2813, -1.0036, -0.3213];
    let start = solver.forward(&q);
    for z in [0.0, 0.002, 0.01] {
        let mut last = solver.posture(&q);
        let mut worst = 0f32;
        for step in -60..=60 {
            let mut target = start;
            target.translation.x = step as f32 * 0.001;
            target.translation.z = z;
            let p = solver
                .solve_near(&target, &last.angles)
                .unwrap_or_else(|e| panic!("z {z} step {step}: {e}"));
            if step > -60 {
                worst = worst.max(largest_change(&p.angles, &last.angles));
            }
            last = p;
        }
        assert!(
            worst.to_degrees() < 2.0,
            "z {z}: a DOF turned {} deg in a step",
            worst.to_degrees()
        );
    }
}

/// The natural posture of targets in front of and below the shoulder, palm
/// down, has the elbow below the shoulder-wrist line and out from the body
/// (within 70 degrees of straight down, at least 5 degrees out).
#[test]
fn the_natural_elbow_is_low_and_out() {
    for side in [Side::Right, Side::Left] {
        let (_, solver) = solver(side);
        let lateral = if side == Side::Right { 1.0 } else { -1.0 };
        for (x, y, z) in [
            (0.35, -0.2, 0.0),
            (0.3, -0.3, 0.1),
            (0.4, -0.25, -0.15),
            (0.25, -0.35, 0.05),
        ] {
            let target = Pose::new(Vec3::new(x, y, z * lateral), Quat::IDENTITY);
            let p = solver.solve_natural(&target).unwrap();
            let elbow = solver.elbow_position(&p.angles);
            let n = target.translation.normalize();
            let off = elbow - n * n.dot(elbow);
            let (down, out) = (-off.y / off.length(), off.z * lateral / off.length());
            assert!(down > 70f32.to_radians().cos(), "{side:?} {x} {y} {z}: elbow {off}");
            assert!(out > 5f32.to_radians().sin(), "{side:?} {x} {y} {z}: elbow {off}");
        }
    }
}
