//! The thesis's spline editor: a scene's reach-path control points replace the
//! default parabola; the wrist passes through each and the sequence records them.

mod common;
use common::{Outcome, hand, load, load_text, scene_path, sequence};
use glam::Vec3;
use grasp::Simulation;
use grasp::ecs::components::{GlobalPose, SimClock, Skeleton};
use grasp::io::{Libraries, Scene};

/// Runs a scene; the simulation and its first hand's wrist position at every tick.
fn wrist_track(scene: &Scene) -> (Simulation, Vec<Vec3>) {
    let mut sim = Simulation::new(scene);
    let mut wrist = Vec::new();
    while sim.world.resource::<SimClock>().tick < sim.total_ticks {
        sim.step();
        let skel = sim.world.get::<Skeleton>(sim.hands[0]).unwrap();
        let w = skel.joints()[skel.model.wrist];
        wrist.push(sim.world.get::<GlobalPose>(w).unwrap().0.translation);
    }
    (sim, wrist)
}

/// How close a track of tick positions comes to `p`, metres.
fn closest(track: &[Vec3], p: Vec3) -> f32 {
    track.iter().map(|q| (*q - p).length()).fold(f32::INFINITY, f32::min)
}

/// The shipped scene with other control points.
fn with_path(points: &str) -> Scene {
    let text = std::fs::read_to_string(scene_path("edited_reach_path.ron")).unwrap();
    let start = text.find("path_m: [").unwrap();
    let end = start + text[start..].find(']').unwrap() + 1;
    load_text(&format!("{}path_m: [{points}]{}", &text[..start], &text[end..]))
}

#[test]
fn the_wrist_passes_within_a_millimetre_of_each_control_point() {
    let shipped = load("edited_reach_path.ron");
    let other = with_path("(0.24, 0.30, 0.34), (0.46, 0.34, 0.12)");
    let tight = with_path("(0.30, 0.12, 0.30), (0.32, 0.22, 0.26), (0.40, 0.20, 0.12), (0.44, 0.22, 0.06)");
    // Through the bar's axis: no grasp's hand clears it.
    let through = with_path("(0.30, 0.18, 0.30), (0.42, 0.15, 0.02)");
    let paths = [
        ("shipped", &shipped),
        ("other", &other),
        ("tight", &tight),
        ("through", &through),
    ];
    for (name, scene) in paths {
        let points = scene.hands[0].path.clone();
        let (sim, wrist) = wrist_track(scene);
        for p in &points {
            let d = closest(&wrist, *p);
            assert!(
                d <= 0.001,
                "{name}: control point {p}: the wrist passes {} mm away",
                d * 1e3
            );
        }
        let report = sim.report();
        let h = hand(&report, "right");
        if name == "through" {
            // Planning takes a grasp whose hand the path carries clear of
            // the bar where there is one (the tight points sweep the
            // thumb through the bar for the grasp it would take on a
            // default path, not for the one it takes); here there is
            // none, so the path is taken as given: the hand closes on
            // the bar, and the report says it penetrated.
            assert_eq!(h.outcome, Outcome::Failed(grasp::io::FailureKind::Penetrated), "{name}");
            assert!(h.reason.contains("into the object"), "{name}: {}", h.reason);
            assert!(h.max_penetration_m > 0.01, "{name}: {}", h.max_penetration_m);
        } else {
            assert_eq!(h.outcome, Outcome::Grasped, "{name}: {}", h.reason);
        }
        let miss = h.path_miss_m.expect("an edited path reports its miss");
        assert!(miss <= 0.001, "{name}: reported miss {miss} m");
        assert_eq!(
            sequence(&sim, "right").path,
            points,
            "{name}: the sequence records the control points"
        );
    }
    // The same scene without them takes the parabola, far from the points.
    let (plain, parabola) = wrist_track(&load("lift_steel_cylinder.ron"));
    assert!(sequence(&plain, "right").path.is_empty());
    assert_eq!(hand(&plain.report(), "right").path_miss_m, None);
    for p in &shipped.hands[0].path {
        assert!(closest(&parabola, *p) > 0.02, "the default path misses {p}");
    }
}

#[test]
fn control_points_below_the_table_or_out_of_reach_are_rejected_with_their_field() {
    let text = std::fs::read_to_string(scene_path("edited_reach_path.ron")).unwrap();
    let load_err = |t: &str| {
        Scene::from_ron(t, "s.ron", Libraries::embedded())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let err = load_err(&text.replace("(0.36, 0.30, 0.24)", "(0.36, -0.02, 0.24)"));
    assert!(
        err.contains("hands[0].path_m[1]") && err.contains("above the table"),
        "{err}"
    );
    let err = load_err(&text.replace("(0.40, 0.26, 0.14)", "(2.0, 1.0, 2.0)"));
    assert!(
        err.contains("hands[0].path_m[2]") && err.contains("beyond the arm's reach"),
        "{err}"
    );
}
