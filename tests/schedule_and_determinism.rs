//! The schedule builds with ambiguity detection as an error; a scene run twice
//! gives identical bytes; keyframes are evenly spaced; the reach passes its apex.

mod common;
use common::*;
use grasp::components::{GraspPlan, Hand, SimClock};
use grasp::simulation::Simulation;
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
