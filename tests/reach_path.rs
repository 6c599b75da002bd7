//! The default reach path adapts (issue 15, point 2): a scene's
//! `apex_height_m` is the least apex; a path whose ends lie higher rises
//! `grasp::motion::APEX_RISE_M` over the higher one, and the report gives
//! the height used.

mod common;
use common::{Outcome, hand, load};
use grasp::Simulation;
use grasp::ecs::components::{GlobalPose, SimClock, Skeleton};

/// Two hands of the coverage study (left and right) whose pinch of a
/// standing pencil puts the pre-grasp point above the scene's apex (with a
/// fixed apex such a candidate failed the plan: "apex height 0.250 m must be
/// above both ends of the path"; the wide population's glasses that needed
/// it before are now all taken lower). Each grasps, its report gives an
/// apex above the scene's, and the wrist's highest point over every tick is
/// that apex (within 1 mm above, 3 mm below: the ticks straddle it).
#[test]
fn a_path_to_a_high_grasp_rises_over_its_ends() {
    let spec = common::batch_spec("coverage.batch.ron", 1000);
    let ids = [2, 187];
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
