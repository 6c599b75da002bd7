//! Property test over random valid scenes: whatever the hand, object, pose,
//! place and task, a run never panics and its report keeps the documented
//! invariants (README, "Limits and guarantees"):
//! - every hand ends `grasped` or failed with one of the documented kinds and
//!   a reason, never in a phase;
//! - every number in the report is finite;
//! - `grasped` means the grasp touches: a VF2 digit (and, for pad and side
//!   oppositions, the thumb) within 1 mm of the object at the end;
//! - `grasped` means clean: no segment more than 0.5 mm into the object or
//!   below the table top at any keyframe, no joint outside its limits, the
//!   wrist at its target within 1 mm.
//!
//! `GRASP_RANDOM_SCENES=N` sets the number of hands (default 200; each is its
//! own cell of one World, 3 m from the next); `GRASP_RANDOM_SEED=S` the seed;
//! `GRASP_RANDOM_DUMP=DIR` writes the scene there (all.ron) and each failing
//! hand's cell as a scene of its own.
//! README gives the command for a long run.

mod common;
use common::*;
use grasp::batch::SplitMix64;
use grasp::io::{HandReport, Scene};
use grasp::knowledge::{Opposition, VfMember};

type Rng = SplitMix64;

/// Uniform in [lo, hi).
fn uniform(rng: &mut Rng, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * rng.unit()
}

fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[rng.below(items.len())]
}

const LEVELS: [&str; 3] = ["Low", "Medium", "High"];

/// The embedded knowledge base's named goals (and "" for a task given by
/// attributes) and materials, which the cells draw from.
struct Vocabulary {
    goals: Vec<String>,
    materials: Vec<String>,
}

impl Vocabulary {
    fn embedded() -> Vocabulary {
        let kb = grasp::knowledge::KnowledgeBase::default_base();
        let mut goals: Vec<String> = kb.tasks.keys().cloned().collect();
        goals.push(String::new());
        Vocabulary {
            goals,
            materials: kb.inference.densities_kg_m3.keys().cloned().collect(),
        }
    }
}

/// Hand `i`'s object and hand entries: one cell of the scene, at z = 3 i.
fn cell(rng: &mut Rng, words: &Vocabulary, i: usize) -> (String, String) {
    // Cells 3 m apart in rows of 600 along z, rows 3 m apart along x, all
    // within the 1000 m a scene's coordinates may reach.
    let (x0, z0) = (3.0 * (i / 600) as f32, 3.0 * (i % 600) as f32 - 900.0);
    let left = rng.next_u64().is_multiple_of(2);
    let hl = uniform(rng, 0.15, 0.27);
    let hb = hl * uniform(rng, 0.42, 0.50);
    let (upper, fore) = (uniform(rng, 0.26, 0.34), uniform(rng, 0.22, 0.29));
    let sy = uniform(rng, 0.30, 0.50);
    // The object: a cylinder or a box, standing or lying, any yaw.
    let lying = rng.next_u64().is_multiple_of(3);
    let (shape, half_y) = if rng.next_u64().is_multiple_of(2) {
        let r = uniform(rng, 0.002, 0.06);
        let h = uniform(rng, 0.002, 0.35);
        (
            format!("Cylinder(radius_m: {r}, height_m: {h})"),
            if lying { r } else { h / 2.0 },
        )
    } else {
        let (x, y, z) = (
            uniform(rng, 0.003, 0.2),
            uniform(rng, 0.003, 0.2),
            uniform(rng, 0.003, 0.2),
        );
        (
            format!("Cuboid(size_m: ({x}, {y}, {z}))"),
            if lying { z / 2.0 } else { y / 2.0 },
        )
    };
    let rx = if lying { 90.0 } else { 0.0 };
    let yaw = uniform(rng, -90.0, 90.0);
    let ahead = uniform(rng, 0.20, 0.65);
    let side = if left { -1.0 } else { 1.0 };
    let across = side * uniform(rng, -0.30, 0.10);
    let mass = if rng.next_u64().is_multiple_of(2) {
        format!("mass_kg: {}, ", uniform(rng, 0.005, 3.0))
    } else {
        String::new()
    };
    let material = pick(rng, &words.materials);
    let object = format!(
        "(name: \"o{i}\", shape: {shape}, position_m: ({}, {half_y}, {}), rotation_deg: ({rx}, {yaw}, 0), {mass}material: \"{material}\"),\n",
        x0 + ahead,
        z0 + across
    );
    let goal = pick(rng, &words.goals).clone();
    let task = if goal.is_empty() {
        format!(
            "Attributes((force: {}, precision: {}))",
            pick(rng, &LEVELS),
            pick(rng, &LEVELS)
        )
    } else {
        format!("Goal(\"{goal}\")")
    };
    let hand = format!(
        "(name: \"h{i}\", side: {}, hand_length_m: {hl}, hand_breadth_m: {hb}, upper_arm_m: {upper}, forearm_m: {fore}, \
         shoulder_m: ({x0}, {sy}, {z0}), start_m: ({}, {}), object: \"o{i}\", task: {task}),\n",
        if left { "Left" } else { "Right" },
        x0 + 0.28,
        z0 + side * 0.04
    );
    (object, hand)
}

/// `n` random cells from `seed`.
fn random_cells(seed: u64, n: usize) -> Vec<(String, String)> {
    let mut rng = Rng::new(seed);
    let words = Vocabulary::embedded();
    (0..n).map(|i| cell(&mut rng, &words, i)).collect()
}

/// A scene of the cells.
fn scene_of<'a>(cells: impl IntoIterator<Item = &'a (String, String)>) -> String {
    let (mut objects, mut hands) = (String::new(), String::new());
    for (o, h) in cells {
        objects += o;
        hands += h;
    }
    format!(
        "(name: \"random\", duration_s: 2.0, tick_rate_hz: 60, keyframe_rate_hz: 30, apex_height_m: 0.25, \
         objects: [{objects}], hands: [{hands}])"
    )
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// The invariants one hand's report breaks, if any.
fn broken(h: &HandReport) -> Vec<String> {
    let mut out = Vec::new();
    let mut numbers = vec![
        h.mass_kg,
        h.max_penetration_m,
        h.min_table_clearance_m,
        h.wrist_position_error_m,
        h.wrist_angle_error_deg,
        h.duration_s,
    ];
    numbers.extend(h.contacts.iter().map(|c| c.distance_m));
    numbers.extend(
        [
            h.path_miss_m,
            h.pinch_alignment_deg,
            h.pinch_depth_m,
            h.pinch_path_fraction,
        ]
        .into_iter()
        .flatten(),
    );
    if !numbers.iter().all(|x| x.is_finite()) {
        out.push(format!("a number is not finite: {numbers:?}"));
    }
    match h.outcome {
        Outcome::Grasped => {}
        Outcome::Failed(_) if !h.reason.is_empty() => return out,
        other => {
            out.push(format!("ended {other} with reason {:?}", h.reason));
            return out;
        }
    }
    let touching = |m: &VfMember| {
        m.digit()
            .is_some_and(|d| h.contacts.iter().any(|c| c.segment.starts_with(&d.to_string())))
    };
    if !h.vf2.iter().any(touching) {
        out.push(format!("no VF2 digit {:?} touches: {:?}", h.vf2, h.contacts));
    }
    if matches!(h.opposition, Some(Opposition::Pad | Opposition::Side))
        && !h.contacts.iter().any(|c| c.segment.starts_with("thumb"))
    {
        out.push(format!(
            "a {:?} grasp without the thumb: {:?}",
            h.opposition, h.contacts
        ));
    }
    if h.max_penetration_m > 0.0005 || h.min_table_clearance_m < -0.0005 {
        out.push(format!(
            "{:.2} mm deep, {:.2} mm below the table",
            h.max_penetration_m * 1e3,
            -h.min_table_clearance_m * 1e3
        ));
    }
    if h.joint_limit_violations > 0 {
        out.push(format!("{} joint-limit violations", h.joint_limit_violations));
    }
    if h.wrist_position_error_m >= 0.001 {
        out.push(format!("IK residual {} m", h.wrist_position_error_m));
    }
    out
}

#[test]
fn random_valid_scenes_keep_the_report_invariants() {
    let n = env_or("GRASP_RANDOM_SCENES", 200) as usize;
    let seed = env_or("GRASP_RANDOM_SEED", 2026);
    let cells = random_cells(seed, n);
    let text = scene_of(&cells);
    if let Ok(dir) = std::env::var("GRASP_RANDOM_DUMP") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(format!("{dir}/all.ron"), &text).unwrap();
    }
    let scene = Scene::from_ron(&text, "random.ron", grasp::io::Libraries::embedded()).expect("a valid scene");
    let (_, report) = run(&scene);
    assert_eq!(report.hands.len(), n);
    let mut failures = Vec::new();
    let mut grasped = 0;
    for h in &report.hands {
        grasped += usize::from(h.outcome == Outcome::Grasped);
        let b = broken(h);
        if !b.is_empty() {
            // GRASP_RANDOM_DUMP=DIR writes each failing hand's cell as a scene.
            if let Ok(dir) = std::env::var("GRASP_RANDOM_DUMP") {
                let i: usize = h.name[1..].parse().unwrap();
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(format!("{dir}/{}.ron", h.name), scene_of([&cells[i]])).unwrap();
            }
            failures.push(format!(
                "{} ({}, {:?}, {}): {}",
                h.name,
                h.outcome,
                h.grasp,
                h.reason,
                b.join("; ")
            ));
        }
    }
    eprintln!("{grasped} of {n} hands grasped (seed {seed})");
    assert!(
        failures.is_empty(),
        "{} of {n} hands break an invariant:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
