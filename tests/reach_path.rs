//! The default reach path adapts (issue 15, point 2): a scene's
//! `apex_height_m` is the least apex; a path whose ends lie higher rises
//! `grasp::motion::APEX_RISE_M` over the higher one, and the report gives
//! the height used.

mod common;
use common::{Outcome, hand, load};
use grasp::Simulation;
use grasp::batch::BatchSpec;
use grasp::ecs::components::{GlobalPose, SimClock, Skeleton};

/// A population spread over the table in front of the shoulder (0.25-0.42 m
/// ahead, 0.23 m medial to 0.07 m lateral), bars, glasses, cubes and boxes,
/// hands HL 0.165-0.205, both sides, the scene apex 0.25 m.
const WIDE: &str = r#"(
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

/// Five hands of that population whose grasp puts the pre-grasp point above
/// the scene's apex (four tall boxes, a glass; left and right): with a fixed
/// apex each was `unreachable` ("apex height 0.250 m must be above both ends
/// of the path"). Each now grasps, its report gives an apex above the
/// scene's, and the wrist's highest point over every tick is that apex
/// (within 1 mm above, 3 mm below: the ticks straddle it).
#[test]
fn a_path_to_a_high_grasp_rises_over_its_ends() {
    let spec = BatchSpec::from_ron(WIDE, "wide").unwrap();
    let ids = [22, 196, 210, 213, 229];
    let mut sim = Simulation::new(&spec.scene(&ids).unwrap());
    let mut highest = vec![f32::MIN; ids.len()];
    while sim.world.resource::<SimClock>().tick < sim.total_ticks {
        sim.step();
        for (top, &e) in highest.iter_mut().zip(&sim.hands) {
            let skel = sim.world.get::<Skeleton>(e).unwrap();
            let wrist = sim.world.get::<GlobalPose>(skel.joints()[skel.model.wrist]).unwrap();
            *top = top.max(wrist.0.translation.y);
        }
    }
    let report = sim.report();
    for (id, top) in ids.iter().zip(highest) {
        let h = hand(&report, &format!("hand_{id}"));
        assert_eq!(h.outcome, Outcome::Grasped, "hand_{id}: {}", h.reason);
        let apex = h.apex_height_m.expect("a planned hand reports its apex");
        assert!(apex > 0.25 + 0.005, "hand_{id}: apex {apex}");
        assert!(
            top <= apex + 0.001 && top >= apex - 0.003,
            "hand_{id}: wrist up to {top} m, apex {apex} m"
        );
    }
}

/// A scene's apex high enough over both ends is the one used.
#[test]
fn an_apex_above_the_ends_is_kept() {
    let sim_report = common::run(&load("lift_steel_cylinder.ron")).1;
    let h = hand(&sim_report, "right");
    assert_eq!(h.apex_height_m, Some(0.25));
}
