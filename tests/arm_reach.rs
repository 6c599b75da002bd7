//! The arm in its scenes (issue 14): every spot of the table a seated person
//! reaches is reached, tracking the shipped study never swings an arm DOF,
//! and an independent oracle
//! (random restarts of the damped-least-squares optimiser within the
//! limits) never finds a posture the closed-form solver says is not there.

mod common;
use common::{arm_steps, load_text, run, scene_path};
use glam::{Quat, Vec3};
use grasp::Simulation;
use grasp::batch::{BatchSpec, SplitMix64};
use grasp::geometry::Pose;
use grasp::io::Outcome;
use grasp::model::{ArmIk, Side, typical_adult, wrist_pose};

/// The shoulder of the issue's seated adult, world.
const SHOULDER: Vec3 = Vec3::new(0.0, 0.40, 0.18);

/// A median adult (HL 0.19, arm 0.30 + 0.25, shoulder 0.40 above the table)
/// lifting a standing steel bar (r 20 mm, 0.30 m) at (x, z) of the table,
/// the hand starting palm down at `start` (x, z); a left arm's world is the
/// right's mirrored in z.
fn bar_scene(side: &str, x: f32, z: f32, start: (f32, f32)) -> String {
    let m = if side == "Left" { -1.0 } else { 1.0 };
    format!(
        r#"(
    name: "bar_grid",
    duration_s: 2.0, reach_fraction: 0.6, tick_rate_hz: 60, keyframe_rate_hz: 30, apex_height_m: 0.25,
    objects: [(name: "bar", shape: Cylinder(radius_m: 0.02, height_m: 0.30), position_m: ({x}, 0.15, {}),
               mass_kg: 2.96, material: "steel")],
    hands: [(name: "hand", side: {side}, hand_length_m: 0.19, hand_breadth_m: 0.085, upper_arm_m: 0.30,
             forearm_m: 0.25, shoulder_m: ({}, {}, {}), start_m: ({}, {}), object: "bar",
             task: Goal("lift_steel_cylinder"))],
)"#,
        m * z,
        SHOULDER.x,
        SHOULDER.y,
        m * SHOULDER.z,
        start.0,
        m * start.1
    )
}

/// The bar on a 5 x 5 grid in front of the shoulder (0.25-0.45 m ahead,
/// 0.28 m medial to 0.12 m lateral), both sides, the hand starting at rest
/// beside the body at the table's edge (two rests, clear of every spot):
/// every spot whose bar centre is within 0.45 m of the shoulder is grasped
/// with no miss of the arm on the way. (From the catalogue's start, 7 cm
/// from the bar straight ahead, the resting hand lies where the bars of 9
/// spots stand.)
#[test]
fn every_spot_within_reach_of_the_shoulder_is_reached() {
    let mut table = String::new();
    let (mut near, mut grasped, mut runs) = (0, 0, 0);
    let mut missed = Vec::new();
    for side in ["Right", "Left"] {
        for start in [(0.05, 0.40), (0.12, 0.42)] {
            for i in 0..5 {
                for j in 0..5 {
                    let (x, z) = (0.25 + 0.05 * i as f32, SHOULDER.z - 0.28 + 0.10 * j as f32);
                    let (_, report) = run(&load_text(&bar_scene(side, x, z, start)));
                    let h = &report.hands[0];
                    let distance = Vec3::new(x, 0.15, z).distance(SHOULDER);
                    let at = format!("{side} from {start:?}: ({x:.2}, {z:.2}) {distance:.3} m");
                    table += &format!("{at}: {} {}\n", h.outcome, h.reason);
                    runs += 1;
                    grasped += usize::from(h.outcome == Outcome::Grasped);
                    if distance <= 0.45 {
                        near += 1;
                        if h.outcome != Outcome::Grasped || h.arm_miss.is_some() {
                            missed.push(format!("{at}: {} {} {:?}", h.outcome, h.reason, h.arm_miss));
                        }
                    }
                }
            }
        }
    }
    println!("{table}{grasped} of {runs} grasped, {near} within 0.45 m");
    assert!(missed.is_empty(), "within 0.45 m, not grasped:\n{}", missed.join("\n"));
    assert!(near >= 40, "{near} runs within 0.45 m");
}

/// The shipped study's hands (sizes, sides, bars and boxes) tracked in one
/// World: no arm DOF but the elbow turns more than 10 degrees between
/// keyframes (30 a second), the elbow's angle is the one the wrist's
/// distance forces, and no arm misses a target. Measured on these 64 hands
/// (and on the first 200 alike): 8.6 degrees, hand 29's wrist deviation;
/// 15.7 before planning timed each path for its arm (hand 61's wrist
/// deviation as the elbow straightened 11 degrees a keyframe into the
/// pre-grasp point).
#[test]
fn tracking_the_study_never_swings_an_arm_dof() {
    let path = scene_path("grasp_study.batch.ron");
    let spec = BatchSpec::from_ron(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    let ids: Vec<u32> = (0..64).collect();
    let mut sim = Simulation::new(&spec.scene(&ids).unwrap());
    sim.run();
    let report = sim.report();
    let mut worst = (0f32, String::new());
    for (name, seq) in sim.sequences() {
        let ((step, which), elbow) = arm_steps(&seq);
        assert!(
            elbow.to_degrees() < 0.01,
            "{name}: elbow {} deg off",
            elbow.to_degrees()
        );
        if step > worst.0 {
            worst = (step, format!("{name}: {which}"));
        }
    }
    println!("study: {} turns {} deg", worst.1, worst.0.to_degrees());
    assert!(
        worst.0.to_degrees() <= 10.0,
        "{} turns {} deg",
        worst.1,
        worst.0.to_degrees()
    );
    for h in &report.hands {
        assert!(h.arm_miss.is_none(), "{}: {:?}", h.name, h.arm_miss);
    }
}

/// Restarts of the oracle per target (`GRASP_ORACLE_RESTARTS`, default 2000).
fn restarts() -> usize {
    std::env::var("GRASP_ORACLE_RESTARTS").map_or(2000, |v| v.parse().expect("a count"))
}

/// Wrist targets on a grid over the table region in front of the shoulder
/// (0.20-0.50 m ahead, 0.30 m medial to 0.15 m lateral, 0.03-0.33 m above
/// the table), each in six orientations of a grasping hand (palm down,
/// palm medial or lateral, fingers turned in, pitched down, palm medial and
/// pitched), both sides. The oracle: damped least squares from random
/// postures within the limits; wherever one of its solves ends within
/// 0.1 mm and 0.05 degree of the target with every DOF at least 0.1 degree
/// inside its limits, the solver finds a posture too. (A match within 1 mm
/// and 1 degree, or one with a DOF at its limit, may be of a target just
/// outside the arm's reach, which an exact solver rightly refuses: on this
/// grid one is 0.54 degree past the wrist's deviation limit, one 0.04.)
#[test]
fn an_oracle_of_random_restarts_finds_nothing_the_solver_misses() {
    let restarts = restarts();
    let turns = [
        Quat::IDENTITY,
        Quat::from_rotation_x(90f32.to_radians()),
        Quat::from_rotation_x(-90f32.to_radians()),
        Quat::from_rotation_y(45f32.to_radians()),
        Quat::from_rotation_z(-35f32.to_radians()),
        Quat::from_rotation_x(90f32.to_radians()) * Quat::from_rotation_z(-30f32.to_radians()),
    ];
    let ik = ArmIk::default();
    let (mut agree, mut both, mut solver_only) = (0, 0, 0);
    for side in [Side::Right, Side::Left] {
        let model = typical_adult(side);
        let solver = model.arm_solver().unwrap();
        let lateral = if side == Side::Right { 1.0 } else { -1.0 };
        let base = Pose::from_translation(SHOULDER);
        let to_shoulder = solver.shoulder_frame(&base).inverse();
        let mut rng = SplitMix64::new(14);
        let mut q = model.neutral_state();
        for (i, j, k) in (0..4).flat_map(|i| (0..4).flat_map(move |j| (0..3).map(move |k| (i, j, k)))) {
            let p = Vec3::new(
                0.20 + 0.10 * i as f32,
                0.03 + 0.15 * k as f32,
                SHOULDER.z + lateral * (-0.30 + 0.15 * j as f32),
            );
            for (t, turn) in turns.iter().enumerate() {
                // A left hand's turns mirror a right hand's.
                let rotation = if side == Side::Right {
                    *turn
                } else {
                    Quat::from_xyzw(-turn.x, -turn.y, turn.z, turn.w)
                };
                let target = Pose::new(p, rotation);
                let solved = solver.reaches(&to_shoulder.mul(&target));
                let found = (0..restarts).any(|_| {
                    let start = solver.limits().map(|(lo, hi)| lo + (hi - lo) * rng.unit());
                    solver.write(&mut q, &start);
                    let _ = ik.solve(&model, &base, &mut q, &target);
                    let reached = wrist_pose(&model, &base, &q);
                    let inside = 0.1f32.to_radians();
                    let within = solver
                        .read(&q)
                        .iter()
                        .zip(solver.limits())
                        .all(|(a, (lo, hi))| (lo + inside..=hi - inside).contains(a));
                    let turn = 2.0
                        * (reached.rotation.inverse() * target.rotation)
                            .xyz()
                            .length()
                            .min(1.0)
                            .asin();
                    within && reached.translation.distance(target.translation) <= 1e-4 && turn <= 0.05f32.to_radians()
                });
                assert!(
                    !found || solved.is_ok(),
                    "{side:?} {p} turn {t}: the oracle found a posture, the solver: {solved:?}"
                );
                match (found, solved.is_ok()) {
                    (true, true) => both += 1,
                    (false, true) => solver_only += 1,
                    _ => agree += 1,
                }
            }
        }
    }
    println!(
        "oracle: {both} targets reached by both, {solver_only} by the solver alone, {agree} by neither ({restarts} restarts)"
    );
    // The grid is not trivial: some targets are reachable, some not.
    assert!(both > 50 && agree > 20, "{both} both, {agree} neither");
}

/// Where the tick-by-tick tracking would run the elbow into a part of its
/// feasible swivels that closes ahead (hands of the coverage study, whose
/// lying and yawed objects turn the hand far), planning keeps the elbow's
/// swivel for every tick of the reach (the plan's swivels) and SolveIk
/// takes it; where the arm cannot hold the orientations the shortest turn
/// passes through, the path's turn bends toward another (its
/// `via_rotation`): both occur, none misses a tick of its path, each arm
/// meets its grasp pose to 1 mm, and no arm DOF turns between keyframes
/// (two ticks) more than twice the tracking's largest swing of a tick
/// (today's worst: 11.3 degrees; the shipped study's paths, which the
/// tracking follows alone, stay under 10).
#[test]
fn a_reach_the_tracker_alone_would_miss_follows_its_planned_swivels() {
    use grasp::ecs::components::Phase;
    use grasp::plan::GraspPlan;
    let spec = common::batch_spec("coverage.batch.ron", 1000);
    let ids: Vec<u32> = (0..400).collect();
    let mut sim = Simulation::new(&spec.scene(&ids).unwrap());
    sim.step();
    let plan_of = |k: usize| {
        let e = sim.hands[k];
        let failed = matches!(sim.world.get::<Phase>(e), Some(Phase::Failed { .. }));
        sim.world.get::<GraspPlan>(e).filter(|_| !failed)
    };
    let planned: Vec<usize> = (0..ids.len())
        .filter(|&k| plan_of(k).is_some_and(|p| p.swivels.is_some() || p.trajectory.via_rotation.is_some()))
        .collect();
    let bent = planned
        .iter()
        .filter(|&&k| plan_of(k).is_some_and(|p| p.trajectory.via_rotation.is_some()))
        .count();
    sim.run();
    let report = sim.report();
    let sequences = sim.sequences();
    println!(
        "{} hands follow planned swivels or a bent turn ({bent} bent)",
        planned.len()
    );
    assert!(
        bent >= 1 && planned.len() > bent,
        "{} planned, {bent} bent",
        planned.len()
    );
    for k in planned {
        let r = &report.hands[k];
        assert!(r.arm_miss.is_none(), "{}: {:?}", r.name, r.arm_miss);
        assert!(
            r.wrist_position_error_m <= 0.001,
            "{}: {}",
            r.name,
            r.wrist_position_error_m
        );
        let seq = &sequences.iter().find(|(n, _)| *n == r.name).unwrap().1;
        let ((step, which), _) = arm_steps(seq);
        println!(
            "{}: {:?}, {which} turns {:.1} deg",
            r.name,
            r.outcome,
            step.to_degrees()
        );
        let bound = 2.0 * grasp::model::MAX_TRACKING_SWING_DEG;
        assert!(
            step.to_degrees() <= bound,
            "{}: {which} turns {} deg",
            r.name,
            step.to_degrees()
        );
    }
}
