//! A scene's size is bounded before any work (ticks, hands, objects,
//! hand-ticks, keyframes, each limit named in its error), validation is
//! linear in the object count, and a hand's sequence carries only the objects
//! it could touch, so output grows linearly with the hands.

mod common;
use common::*;
use grasp::io::{Libraries, MAX_HAND_TICKS, MAX_HANDS, MAX_OBJECTS, MAX_SCENE_KEYFRAMES, MAX_TICKS, Scene};

/// A scene of `hands` right hands in a row along z, 1 m apart, each with a
/// steel bar 0.42 m ahead of its shoulder, plus `extra_objects` cubes in rows
/// far behind them; `timing` replaces the default timing line.
fn row_scene(hands: usize, extra_objects: usize, timing: &str) -> String {
    let mut objects = String::new();
    let mut hand_list = String::new();
    for i in 0..hands {
        let z = i as f32;
        objects += &format!(
            "(name: \"bar{i}\", shape: Cylinder(radius_m: 0.02, height_m: 0.30), position_m: (0.42, 0.15, {z}), mass_kg: 2.96, material: \"steel\"),\n"
        );
        hand_list += &format!(
            "(name: \"h{i}\", side: Right, hand_length_m: 0.19, hand_breadth_m: 0.085, upper_arm_m: 0.30, forearm_m: 0.25, \
             shoulder_m: (0.0, 0.40, {}), start_m: (0.28, {}), object: \"bar{i}\", task: Goal(\"lift_steel_cylinder\")),\n",
            z + 0.16,
            z + 0.2
        );
    }
    for k in 0..extra_objects {
        objects += &format!(
            "(name: \"cube{k}\", shape: Cuboid(size_m: (0.02, 0.02, 0.02)), position_m: ({}, 0.01, {}), mass_kg: 0.01),\n",
            -5.0 - (k / 1000) as f32 * 0.05,
            (k % 1000) as f32 * 0.05
        );
    }
    format!("(name: \"row\", {timing} apex_height_m: 0.25, objects: [{objects}], hands: [{hand_list}])")
}

const TIMING: &str = "duration_s: 2.0, tick_rate_hz: 60, keyframe_rate_hz: 30,";

fn refused(text: &str) -> String {
    match Scene::from_ron(text, "row.ron", Libraries::embedded()) {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn overflowing_and_oversized_timings_are_refused_with_the_limit() {
    // 1e20 s used to overflow the tick count to 0 and "run" with outcome
    // `planning`; 3.4e38 Hz makes the product infinite.
    for timing in [
        "duration_s: 1e20, tick_rate_hz: 60, keyframe_rate_hz: 30,",
        "duration_s: 2.0, tick_rate_hz: 3.4e38, keyframe_rate_hz: 1.7e38,",
        "duration_s: 2.0, tick_rate_hz: 1e6, keyframe_rate_hz: 1e6,",
        "duration_s: 1e6, tick_rate_hz: 60, keyframe_rate_hz: 30,",
    ] {
        let e = refused(&row_scene(1, 0, timing));
        assert!(e.starts_with("row.ron: duration_s: "), "{timing}: {e}");
        assert!(e.contains(&format!("at most {MAX_TICKS} ticks")), "{timing}: {e}");
    }
    // The largest accepted tick count runs to its end (ticks counted, not stepped).
    let ok = Scene::from_ron(
        &row_scene(1, 0, "duration_s: 16666.0, tick_rate_hz: 60, keyframe_rate_hz: 1,"),
        "row.ron",
        Libraries::embedded(),
    );
    assert!(ok.is_ok(), "{:?}", ok.err());
}

#[test]
fn hand_object_hand_tick_and_keyframe_counts_are_bounded() {
    let e = refused(&row_scene(MAX_HANDS + 1, 0, TIMING));
    assert!(e.contains(&format!("row.ron: hands: at most {MAX_HANDS} hands")), "{e}");
    let e = refused(&row_scene(1, MAX_OBJECTS, TIMING));
    assert!(
        e.contains(&format!("row.ron: objects: at most {MAX_OBJECTS} objects")),
        "{e}"
    );
    // 1,000 hands x 200,001 ticks: within the tick limit, over the hand-ticks.
    let e = refused(&row_scene(
        1000,
        0,
        "duration_s: 200.0, tick_rate_hz: 1000, keyframe_rate_hz: 1,",
    ));
    assert!(e.contains(&format!("exceed the {MAX_HAND_TICKS} hand-ticks")), "{e}");
    // 1,000 hands x 36,001 keyframes: within the hand-ticks, over the keyframes.
    let e = refused(&row_scene(
        1000,
        0,
        "duration_s: 600.0, tick_rate_hz: 60, keyframe_rate_hz: 60,",
    ));
    assert!(
        e.contains("row.ron: keyframe_rate_hz: 1000 hands x 36001 keyframes")
            && e.contains(&format!("{MAX_SCENE_KEYFRAMES} keyframes")),
        "{e}"
    );
}

#[test]
fn validation_is_linear_in_the_objects() {
    // Names were checked against every earlier object (quadratic: 40,000
    // objects took 3.2 s, 900,000 did not finish in a minute). At the limit
    // the check still finds the one duplicate, named by its index.
    let mut text = row_scene(1, MAX_OBJECTS - 2, TIMING);
    let scene = Scene::from_ron(&text, "row.ron", Libraries::embedded()).expect("validates");
    assert_eq!(scene.objects.len(), MAX_OBJECTS - 1);
    let last = format!("cube{}", MAX_OBJECTS - 3);
    text = text.replacen(&format!("\"{last}\""), "\"cube7\"", 1);
    let e = refused(&text);
    assert_eq!(
        e,
        format!(
            "row.ron: objects[{}].name: duplicate object name \"cube7\"",
            MAX_OBJECTS - 2
        )
    );
}

#[test]
fn sequences_carry_only_the_objects_their_hand_can_touch() {
    // Three hands 1 m apart, 300 cubes 5 m behind them: each sequence holds
    // its own bar and nothing else (the next bar is 1 m away, beyond an arm's
    // 0.75 m reach plus the bar's bounding radius).
    let (sim, report) = run(&load_text(&row_scene(3, 300, TIMING)));
    assert!(report.hands.iter().all(|h| h.outcome == Outcome::Grasped));
    for (i, (name, seq)) in sim.sequences().iter().enumerate() {
        let names: Vec<&str> = seq.objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, [format!("bar{i}")], "{name}");
    }
    // The two-hands scene: each hand's own bar, not the other person's bar
    // 0.8 m across nor the box 1.6 m away.
    let (sim, _) = run(&load("two_hands.ron"));
    for (name, own) in [("right", "bar_right"), ("left_small", "bar_left")] {
        let seq = sequence(&sim, name);
        let names: Vec<&str> = seq.objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, [own], "{name}");
    }
    // An object within reach of the hand beside its own stays in its sequence.
    let text = row_scene(1, 0, TIMING).replace(
        "objects: [",
        "objects: [(name: \"near\", shape: Cuboid(size_m: (0.04, 0.04, 0.04)), position_m: (0.30, 0.02, -0.20), mass_kg: 0.1),",
    );
    let (sim, _) = run(&load_text(&text));
    let names: Vec<String> = sequence(&sim, "h0").objects.iter().map(|o| o.name.clone()).collect();
    assert_eq!(names, ["bar0", "near"]);
}
