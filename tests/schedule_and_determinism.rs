//! The schedule builds with ambiguity detection as an error; a scene run twice
//! gives identical bytes, and so does any tiling of its hands; a schedule run
//! visits the current tile only; SolveIk's skip of an arm that meets its
//! target is exact; keyframes are evenly spaced; the reach passes its apex.

mod common;
use common::*;
use grasp::Simulation;
use grasp::ecs::components::{
    GlobalPose, Hand, HandState, IkMet, IkStatus, Phase, Recording, SimClock, Skeleton, WristTarget,
};
use grasp::ecs::{HandTiles, TILE_HANDS};
use grasp::geometry::Pose;
use grasp::plan::GraspPlan;
use grasp::systems::build_schedule;

#[test]
fn schedule_builds_without_ambiguities() {
    let mut world = bevy_ecs::world::World::new();
    let mut schedule = build_schedule();
    schedule.initialize(&mut world).expect("no ambiguous systems");
}

#[test]
fn same_scene_same_bytes() {
    let dir = std::env::temp_dir().join(format!("grasp-det-{}", std::process::id()));
    let scene = load("two_hands.ron");
    let mut outs = Vec::new();
    for k in 0..2 {
        let out = dir.join(format!("run{k}"));
        grasp::cli::run_scene(&scene, &out, true, true).unwrap();
        let read = |f: &str| std::fs::read(out.join(f)).unwrap();
        outs.push([
            read("report.ron"),
            read("report.json"),
            read("right.seq.ron"),
            read("left_small.seq.ron"),
            read("scene.glb"),
        ]);
    }
    assert!(outs[0] == outs[1], "outputs differ between runs");
    // Pad and side grasps (the pinch search, the dry-run closing) too.
    for name in [
        "move_glass.ron",
        "turn_key.ron",
        "pick_up_coin.ron",
        "pick_up_small_cube.ron",
    ] {
        let scene = load(name);
        let runs: Vec<[Vec<u8>; 2]> = (0..2)
            .map(|k| {
                let out = dir.join(format!("{name}-{k}"));
                grasp::cli::run_scene(&scene, &out, false, false).unwrap();
                [
                    std::fs::read(out.join("report.ron")).unwrap(),
                    std::fs::read(out.join("right.seq.ron")).unwrap(),
                ]
            })
            .collect();
        assert!(runs[0] == runs[1], "{name}: outputs differ between runs");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn keyframes_are_evenly_spaced_and_span_the_duration() {
    let scene = load("lift_steel_cylinder.ron");
    let (sim, report) = run(&scene);
    let seq = sequence(&sim, "right");
    let dt = 1.0 / 30.0;
    for w in seq.keyframes.windows(2) {
        assert!(
            (w[1].time - w[0].time - dt).abs() < 1e-4,
            "{} -> {}",
            w[0].time,
            w[1].time
        );
    }
    assert_eq!(seq.keyframes.len(), 61);
    assert!((report.hands[0].duration_s - 2.0).abs() < 1e-4);
}

#[test]
fn wrist_path_passes_the_apex_height() {
    let scene = load("lift_steel_cylinder.ron");
    let mut sim = Simulation::new(&scene);
    sim.step();
    let tr = {
        let mut q = sim.world.query::<(&Hand, &GraspPlan)>();
        q.iter(&sim.world).next().unwrap().1.trajectory.clone()
    };
    let clock = *sim.world.resource::<SimClock>();
    let ticks = (clock.reach_s / clock.dt).round() as usize;
    let top = (0..=ticks)
        .map(|i| tr.pose_at(i as f32 * clock.dt).translation.y)
        .fold(f32::MIN, f32::max);
    assert!(
        (top - scene.apex_height_m).abs() < 0.001,
        "apex {top} vs {}",
        scene.apex_height_m
    );
    assert!((tr.pose_at(clock.reach_s).translation - tr.spline.knots.last().unwrap().position).length() < 1e-6);
}

/// The report and every sequence, as bytes.
fn outputs(sim: &Simulation) -> (String, Vec<String>) {
    let sequences = sim.sequences().iter().map(|(_, s)| s.to_ron()).collect();
    (sim.report().to_ron(), sequences)
}

fn study(ids: &[u32]) -> grasp::io::Scene {
    let path = scene_path("grasp_study.batch.ron");
    let spec = grasp::batch::BatchSpec::from_ron(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    spec.scene(ids).unwrap()
}

/// Every joint and segment of every hand sits where its hand's base and
/// state vector put it (forward kinematics), to 1e-6 m and 1e-6 in the
/// rotation quaternion.
fn assert_poses_follow_state(sim: &Simulation, what: &str) {
    let w = &sim.world;
    for &e in &sim.hands {
        let skel = w.get::<Skeleton>(e).unwrap();
        let base = w.get::<Hand>(e).unwrap().base;
        let q = &w.get::<HandState>(e).unwrap().0;
        let mut joints = Vec::new();
        skel.model.joint_poses(&base, q, &mut joints);
        let segments = (0..skel.segments().len()).map(|s| skel.model.segment_pose(s, &joints));
        let want: Vec<Pose> = joints.iter().copied().chain(segments).collect();
        for (&entity, want) in skel.joints().iter().chain(skel.segments()).zip(&want) {
            let have = w.get::<GlobalPose>(entity).unwrap().0;
            let off = (have.translation - want.translation).length();
            assert!(off < 1e-6, "{what}: hand {e}: an entity is {off} m from its pose");
            let turn = (have.rotation - want.rotation).length();
            assert!(
                turn < 1e-6,
                "{what}: hand {e}: an entity is turned from its pose ({turn})"
            );
        }
    }
}

/// A tick runs the schedule once per tile of hands: however the hands are
/// tiled (one by one, in sevens, sixteens, the default 64, all at once), the
/// reports and sequences are the same bytes, and every joint and segment
/// ends where its hand's state puts it. The study's 70 hands (two default
/// tiles), and a scene with a hand that fails (out of reach) beside two
/// that grasp.
#[test]
fn tiling_the_hands_changes_nothing_but_the_speed() {
    let ids: Vec<u32> = (0..70).collect();
    for scene in [study(&ids), load("two_hands.ron")] {
        let tiled = |size: usize| {
            let mut sim = Simulation::new(&scene);
            sim.set_tile_hands(size);
            sim.run();
            assert_poses_follow_state(&sim, &format!("{} in tiles of {size}", scene.name));
            outputs(&sim)
        };
        let whole = tiled(usize::MAX);
        for size in [1, 7, 16, TILE_HANDS] {
            assert!(tiled(size) == whole, "{}: tiles of {size} differ", scene.name);
        }
    }
}

/// A hand changed between ticks (its state, its base) is propagated on the
/// next tick, whichever tile it is in: here the third of three tiles, a hand
/// that failed planning, so no system but PropagatePoses touches it.
#[test]
fn a_hand_changed_between_ticks_is_propagated_in_any_tile() {
    let mut sim = Simulation::new(&load("two_hands.ron"));
    sim.set_tile_hands(1);
    for _ in 0..3 {
        sim.step();
    }
    let e = sim.hands[2];
    assert!(matches!(sim.world.get::<Phase>(e), Some(Phase::Failed { .. })));
    assert_poses_follow_state(&sim, "before");
    let i = sim
        .world
        .get::<Skeleton>(e)
        .unwrap()
        .model
        .dof_index("index_mcp_flex")
        .unwrap();
    sim.world.get_mut::<HandState>(e).unwrap().0[i] += 0.3;
    sim.step();
    assert_poses_follow_state(&sim, "after the state changed");
    sim.world.get_mut::<Hand>(e).unwrap().base.translation.y += 0.05;
    sim.step();
    assert_poses_follow_state(&sim, "after the base moved");
}
/// Stepping the schedule by hand: a run visits the selected tile's hands
/// only, and the tiles split the hands in order, each once. Planning first
/// (InferRules, SearchOpposition), then the per-tick stages: running tile 0
/// alone moves its hands along their reach and records their keyframes, and
/// leaves every other hand as it was.
#[test]
fn a_schedule_run_visits_the_current_tile_only() {
    let mut sim = Simulation::new(&study(&[0, 1, 2, 3, 4]));
    let hands = sim.hands.clone();
    let twice = hands.iter().chain(&hands).copied();
    let tiles = HandTiles::new(twice, 2);
    assert_eq!(tiles.count(), 3, "5 hands (each once) in tiles of 2");
    sim.world.insert_resource(tiles);
    let mut visited = Vec::new();
    for tile in [1, 0, 2] {
        sim.world.resource_mut::<HandTiles>().select(tile);
        let members = sim.world.resource::<HandTiles>().current().to_vec();
        assert_eq!(members, hands[tile * 2..(tile * 2 + 2).min(5)]);
        sim.schedule.run(&mut sim.world);
        visited.extend(members);
        for &h in &hands {
            let planned = sim.world.get::<GraspPlan>(h).is_some();
            assert_eq!(planned, visited.contains(&h), "hand {h} after tile {tile}");
        }
    }
    // What the per-tick stages change: the state, the wrist target, keyframes.
    let snapshot = |sim: &Simulation, h| {
        let w = &sim.world;
        (
            w.get::<HandState>(h).unwrap().0.clone(),
            w.get::<WristTarget>(h).unwrap().time,
            w.get::<Recording>(h).unwrap().keyframes.len(),
        )
    };
    let before: Vec<_> = hands.iter().map(|&h| snapshot(&sim, h)).collect();
    sim.world.resource_mut::<HandTiles>().select(0);
    for _ in 0..12 {
        sim.world.resource_mut::<SimClock>().tick += 1;
        sim.schedule.run(&mut sim.world);
    }
    for (k, (&h, was)) in hands.iter().zip(&before).enumerate() {
        let now = snapshot(&sim, h);
        if k < 2 {
            assert!(
                now.0 != was.0 && now.1 > was.1 && now.2 > was.2,
                "hand {k} of tile 0 moved on"
            );
        } else {
            assert!(now == *was, "hand {k}, outside tile 0, was left as it was");
        }
    }
}

/// SolveIk skips a hand whose arm already meets its target (IkStatus.met):
/// the skip changes nothing, because a solve from those arm angles toward
/// that target keeps the swivel and the branch and gives the same angles
/// (to 1e-5 rad: the target is their own forward kinematics, rounded) and a
/// residual under 1e-5 m, as the status holds. Checked before every tick the
/// skip is about to happen on (the digits closing, then holding).
#[test]
fn a_holding_arm_is_not_solved_again_and_need_not_be() {
    let scene = load("lift_steel_cylinder.ron");
    let mut sim = Simulation::new(&scene);
    let e = sim.hands[0];
    let mut skipped = 0;
    while sim.world.resource::<SimClock>().tick < sim.total_ticks {
        sim.step();
        let w = &sim.world;
        let Some(target) = w.get::<WristTarget>(e) else {
            continue;
        };
        let status = *w.get::<IkStatus>(e).unwrap();
        let base = w.get::<Hand>(e).unwrap().base;
        let skel = w.get::<Skeleton>(e).unwrap();
        let state = &w.get::<HandState>(e).unwrap().0;
        // The next tick's FollowTrajectory may move the target first.
        let next = if *w.get::<Phase>(e).unwrap() == Phase::Reaching {
            continue;
        } else {
            target.pose
        };
        if status.met != Some(IkMet::new(next, base, state, skel.model.arm_dofs().end)) {
            continue;
        }
        skipped += 1;
        let solver = skel.model.arm_solver().unwrap();
        let frame = solver.shoulder_frame(&base);
        let last = solver.read(state);
        let again = solver.solve_near(&frame.inverse().mul(&next), &last).expect("met");
        assert_eq!(again.branch, solver.posture(&last).branch);
        for (a, b) in again.angles.iter().zip(&last) {
            assert!((a - b).abs() < 1e-5, "an angle moved {} rad", a - b);
        }
        let reached = frame.mul(&solver.forward(&again.angles));
        assert!(reached.translation.distance(next.translation) < 1e-5);
        assert!(status.position_error_m < 1e-5, "residual {} m", status.position_error_m);
    }
    assert_eq!(*sim.world.get::<Phase>(e).unwrap(), Phase::Holding);
    assert!(skipped >= 30, "the arm was skipped on {skipped} ticks");
}
