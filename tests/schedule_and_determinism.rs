//! The schedule builds with ambiguity detection as an error; a scene run twice
//! gives identical bytes, and so does any tiling of its hands; a schedule run
//! visits the current tile only; SolveIk's skip of an arm that meets its
//! target is exact; keyframes are evenly spaced; the reach passes its apex.

mod common;
use common::*;
use grasp::components::{GraspPlan, Hand, HandState, IkMet, IkStatus, Phase, SimClock, Skeleton, WristTarget};
use grasp::ik::{ArmIk, RESTARTS_DEG};
use grasp::simulation::Simulation;
use grasp::systems::{HandTiles, TILE_HANDS, build_schedule};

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

/// A tick runs the schedule once per tile of hands: however the hands are
/// tiled (one by one, in sevens, the default, all at once), the reports and
/// sequences are the same bytes. The study's 40 hands, and a scene with a
/// hand that fails (out of reach) beside two that grasp.
#[test]
fn tiling_the_hands_changes_nothing_but_the_speed() {
    let path = scene_path("grasp_study.batch.ron");
    let spec = grasp::batch::BatchSpec::from_ron(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    let ids: Vec<u32> = (0..40).collect();
    for scene in [spec.scene(&ids).unwrap(), load("two_hands.ron")] {
        let tiled = |size: usize| {
            let mut sim = Simulation::new(&scene);
            sim.set_tile_hands(size);
            sim.run();
            outputs(&sim)
        };
        let whole = tiled(usize::MAX);
        for size in [1, 7, TILE_HANDS] {
            assert!(tiled(size) == whole, "{}: tiles of {size} differ", scene.name);
        }
    }
}

/// Stepping the schedule by hand: a run visits the selected tile's hands
/// only, and the tiles split the hands in order, each once.
#[test]
fn a_schedule_run_visits_the_current_tile_only() {
    let path = scene_path("grasp_study.batch.ron");
    let spec = grasp::batch::BatchSpec::from_ron(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    let scene = spec.scene(&[0, 1, 2, 3, 4]).unwrap();
    let mut sim = Simulation::new(&scene);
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
}

/// SolveIk skips a hand whose arm already meets its target (IkStatus.met):
/// the skip is exact, because a solve from those arm angles toward that
/// target starts converged (0 iterations), leaves every angle as it is and
/// gives the residual the status holds.
#[test]
fn a_holding_arm_is_not_solved_again_and_need_not_be() {
    let scene = load("lift_steel_cylinder.ron");
    let mut sim = Simulation::new(&scene);
    sim.run();
    let e = sim.hands[0];
    let w = &sim.world;
    assert_eq!(*w.get::<Phase>(e).unwrap(), Phase::Holding);
    let status = *w.get::<IkStatus>(e).unwrap();
    let target = w.get::<WristTarget>(e).unwrap().pose;
    let base = w.get::<Hand>(e).unwrap().base;
    let skel = w.get::<Skeleton>(e).unwrap();
    let state = w.get::<HandState>(e).unwrap().0.clone();
    let arm_dofs = skel.model.arm_dofs().end;
    let met = status.met.expect("the holding arm meets its target");
    assert_eq!(met, IkMet::new(target, base, &state, arm_dofs), "and SolveIk skips it");
    let mut q = state.clone();
    let r = ArmIk::default()
        .solve_with_restarts(&skel.model, &base, &mut q, &target, &RESTARTS_DEG)
        .expect("converged");
    assert_eq!(r.iterations, 0);
    assert_eq!(q, state, "no angle moves");
    assert_eq!(r.position_error_m, status.position_error_m);
    assert_eq!(r.angle_error_rad, status.angle_error_rad);
    assert!(r.position_error_m < 1e-3, "residual {} m", r.position_error_m);
}
