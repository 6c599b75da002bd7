//! The thesis's spline editor: a scene's reach-path control points replace the
//! default parabola; the wrist passes through each and the sequence records them.

mod common;
use common::{hand, load, scene_path, sequence};
use glam::Vec3;
use grasp::components::{GlobalPose, SimClock, Skeleton};
use grasp::simulation::Simulation;

/// Distance from `p` to the segment a-b, metres.
fn to_segment(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let d = b - a;
    let u = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * u - p).length()
}

/// Runs a scene; the simulation and its first hand's wrist position at every tick.
fn wrist_track(file: &str) -> (Simulation, Vec<Vec3>) {
    let mut sim = Simulation::new(&load(file));
    let mut wrist = Vec::new();
    while sim.world.resource::<SimClock>().tick < sim.total_ticks {
        sim.step();
        let skel = sim.world.get::<Skeleton>(sim.hands[0]).unwrap();
        let w = skel.joints[skel.model.wrist];
        wrist.push(sim.world.get::<GlobalPose>(w).unwrap().0.translation);
    }
    (sim, wrist)
}

/// How close a track of positions comes to `p`, metres.
fn closest(track: &[Vec3], p: Vec3) -> f32 {
    track
        .windows(2)
        .map(|s| to_segment(p, s[0], s[1]))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn the_wrist_passes_within_a_millimetre_of_each_control_point() {
    let (sim, wrist) = wrist_track("edited_reach_path.ron");
    let points = load("edited_reach_path.ron").hands[0].path.clone();
    assert_eq!(points.len(), 3);
    for p in &points {
        let d = closest(&wrist, *p);
        assert!(d <= 0.001, "control point {p}: the wrist passes {} mm away", d * 1e3);
    }
    let report = sim.report();
    assert_eq!(hand(&report, "right").outcome, "grasped");
    assert_eq!(
        sequence(&sim, "right").path,
        points,
        "the sequence records the control points"
    );
    // The same scene without them takes the parabola, far from the points.
    let (plain, parabola) = wrist_track("lift_steel_cylinder.ron");
    assert!(sequence(&plain, "right").path.is_empty());
    for p in &points {
        assert!(closest(&parabola, *p) > 0.02, "the default path misses {p}");
    }
}

#[test]
fn a_control_point_below_the_table_is_rejected_with_its_field() {
    let text = std::fs::read_to_string(scene_path("edited_reach_path.ron"))
        .unwrap()
        .replace("(0.36, 0.30, 0.24)", "(0.36, -0.02, 0.24)");
    let err = grasp::scene::Scene::from_ron(&text, "s.ron", grasp::scene::Libraries::embedded())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("hands[0].path_m[1]") && err.contains("above the table"),
        "{err}"
    );
}
