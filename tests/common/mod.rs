//! Shared helpers for the system-level tests: load a scene, step the schedule.
#![allow(dead_code)]

use grasp::Simulation;
use grasp::io::Scene;
use grasp::io::Sequence;
#[allow(unused_imports)]
pub(crate) use grasp::io::{FailureKind, Outcome};
use grasp::io::{HandReport, Report};
use std::path::Path;

/// Runs the `grasp` binary with `args`; its exit status and output.
pub(crate) fn grasp_cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .output()
        .expect("the grasp binary runs")
}

/// An empty scratch directory of this test binary and process:
/// `$TMPDIR/grasp-<binary>-<pid>-<name>`, emptied if it was there.
pub(crate) fn fresh_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "grasp-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in `dir`, sorted.
pub(crate) fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

pub(crate) fn scene_path(name: &str) -> String {
    format!("{}/scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn load(name: &str) -> Scene {
    Scene::load(Path::new(&scene_path(name)), None, None).expect("scene loads")
}

pub(crate) fn load_text(text: &str) -> Scene {
    Scene::from_ron(text, "inline.ron", grasp::io::Libraries::embedded()).expect("scene validates")
}

/// Runs a scene to the end and returns the simulation for inspection.
pub(crate) fn run(scene: &Scene) -> (Simulation, Report) {
    let mut sim = Simulation::new(scene);
    sim.run();
    let report = sim.report();
    (sim, report)
}

pub(crate) fn hand<'a>(report: &'a Report, name: &str) -> &'a HandReport {
    report.hands.iter().find(|h| h.name == name).expect("hand in report")
}

pub(crate) fn sequence(sim: &Simulation, name: &str) -> Sequence {
    sim.sequences()
        .into_iter()
        .find(|(n, _)| n == name)
        .expect("sequence")
        .1
}

/// The steel-cylinder scene with its task replaced.
pub(crate) fn steel_cylinder_with_task(task: &str) -> Scene {
    let text = std::fs::read_to_string(scene_path("lift_steel_cylinder.ron")).unwrap();
    load_text(&text.replace("task: Goal(\"lift_steel_cylinder\")", task))
}

/// What every grasp must keep, whatever its kind: no segment more than 0.5 mm
/// inside the object or below the table at any keyframe, no joint outside its
/// limits, and the arm at its last target to 1 mm.
pub(crate) fn assert_clean(h: &HandReport, what: &str) {
    assert!(
        h.max_penetration_m <= 0.0005,
        "{what}: {} mm into the object or the table",
        h.max_penetration_m * 1e3
    );
    assert!(
        h.min_table_clearance_m >= -0.0005,
        "{what}: {} mm below the table",
        -h.min_table_clearance_m * 1e3
    );
    assert_eq!(h.joint_limit_violations, 0, "{what}: joints outside their limits");
    assert!(
        h.wrist_position_error_m < 0.001,
        "{what}: IK residual {} m",
        h.wrist_position_error_m
    );
}

/// The most an arm DOF other than the elbow turns between consecutive
/// keyframes of `seq`, radians, with the DOF's name; and the largest gap
/// between the elbow's angle and the one its shoulder-to-wrist distance
/// forces (the elbow has no choice: its change is the path's, so it is
/// checked against the path, not against a bound).
pub(crate) fn arm_steps(seq: &Sequence) -> ((f32, String), f32) {
    let m = &seq.skeleton;
    let solver = m.arm_solver().expect("an S-R-S arm");
    let names = grasp::model::ARM_DOF_NAMES;
    let mut worst = (0f32, String::new());
    for w in seq.keyframes.windows(2) {
        let (a, b) = (solver.read(&w[0].angles), solver.read(&w[1].angles));
        for k in (0..7).filter(|&k| k != 3) {
            let d = (b[k] - a[k]).abs();
            if d > worst.0 {
                worst = (d, format!("{} at {:.3} s", names[k], w[1].time));
            }
        }
    }
    let chain = m.arm_chain().unwrap();
    let (l1, l2) = (chain.upper_arm.length(), chain.forearm.length());
    let elbow_gap = seq
        .keyframes
        .iter()
        .map(|k| {
            let q = solver.read(&k.angles);
            let d = solver.forward(&q).translation.length();
            let forced = ((d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0).acos();
            (q[3] - forced).abs()
        })
        .fold(0f32, f32::max);
    (worst, elbow_gap)
}

/// The shipped batch spec `name` (under scenes/) with `count` hands instead
/// of its own.
pub(crate) fn batch_spec(name: &str, count: u32) -> grasp::batch::BatchSpec {
    let path = scene_path(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut spec = grasp::batch::BatchSpec::from_ron(&text, &path).unwrap();
    spec.count = count;
    spec
}

/// A population spread over the table in front of the shoulder (0.25-0.42 m
/// ahead, 0.23 m medial to 0.07 m lateral), bars, glasses, cubes and boxes,
/// hands HL 0.165-0.205, both sides, the scene apex 0.25 m.
pub(crate) const WIDE_POPULATION: &str = r#"(
    version: 1, name: "wide", seed: 15, count: 400,
    timing: (duration_s: 2.0, reach_fraction: 0.6, tick_rate_hz: 60, keyframe_rate_hz: 30, apex_height_m: 0.25),
    hands: (
        sides: [Right, Left],
        hand_length_m: (min: 0.165, max: 0.205), hand_breadth_m: (min: 0.071, max: 0.097),
        upper_arm_m: (min: 0.28, max: 0.33), forearm_m: (min: 0.24, max: 0.27),
        shoulder_m: (0.0, 0.40, 0.18), start_m: (0.28, 0.22),
    ),
    objects: [
        (shape: Cylinder(radius_m: (min: 0.015, max: 0.025), height_m: (min: 0.20, max: 0.32)),
         x_m: (min: 0.25, max: 0.42), z_m: (min: -0.05, max: 0.25), material: "steel", tasks: ["lift_steel_cylinder"]),
        (shape: Cylinder(radius_m: (min: 0.015, max: 0.035), height_m: (min: 0.08, max: 0.14)),
         x_m: (min: 0.25, max: 0.42), z_m: (min: -0.05, max: 0.25), material: "glass", tasks: ["drink_from_glass", "move_glass"]),
        (shape: Cuboid(x_m: (min: 0.015, max: 0.04), y_m: (min: 0.015, max: 0.04), z_m: (min: 0.015, max: 0.04)),
         x_m: (min: 0.25, max: 0.42), z_m: (min: -0.05, max: 0.25), yaw_deg: (min: -45, max: 45), material: "plastic", tasks: ["pick_up_small_cube"]),
        (shape: Cuboid(x_m: (min: 0.04, max: 0.06), y_m: (min: 0.14, max: 0.18), z_m: (min: 0.04, max: 0.06)),
         x_m: (min: 0.25, max: 0.42), z_m: (min: -0.05, max: 0.25), yaw_deg: (min: -45, max: 45), material: "wood", tasks: ["lift_heavy_box"]),
    ],
)"#;
