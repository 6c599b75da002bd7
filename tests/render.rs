//! Pictures: the PNG has the requested size, and the engine's fingertips and
//! the object's centre, projected with the renderer's own cameras, land on
//! pixels of the hand's and the object's colours in the final frame.

mod common;
use common::{load, run};
use glam::Vec3;
use grasp::ecs::components::{GlobalPose, Skeleton};
use grasp::io::{RenderOptions, View, is_hand_colour, is_object_colour, render};
use grasp::model::Digit;

#[test]
fn the_final_frame_shows_the_fingertips_on_the_hand_and_the_centre_on_the_object() {
    for file in [
        "lift_steel_cylinder.ron",
        "move_glass.ron",
        "pick_up_small_cube.ron",
        "turn_key.ron",
    ] {
        let scene = load(file);
        let (sim, _) = run(&scene);
        let (_, seq) = sim.sequences().into_iter().next().unwrap();
        let opts = RenderOptions {
            width: 640,
            height: 1440,
            times: vec![seq.duration()],
        };
        let pic = render(&seq, &opts).unwrap();
        let png = pic.png();
        let back = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((back.width(), back.height()), (640, 1440), "{file}");
        assert_eq!(pic.panels.iter().map(|p| p.view).collect::<Vec<_>>(), View::ALL);
        // The engine's fingertips, from the World at the end of the run.
        let h = sim.hands[0];
        let skel = sim.world.get::<Skeleton>(h).unwrap();
        let tips: Vec<Vec3> = Digit::ALL
            .iter()
            .map(|d| {
                let chain = &skel.model.digits[d.row()];
                let distal = sim.world.get::<GlobalPose>(skel.joints()[chain.joints[2]]).unwrap().0;
                distal.transform_point(chain.tip)
            })
            .collect();
        // Pixels of the PNG as written, decoded.
        let rgb = |p: glam::Vec2| {
            let c = back.pixel(p.x as u32, p.y as u32).unwrap().demultiply();
            [c.red(), c.green(), c.blue()]
        };
        let shows = |p: Vec3, colour: fn([u8; 3]) -> bool| {
            pic.panels
                .iter()
                .filter(|panel| colour(rgb(panel.camera.project(p))))
                .count()
        };
        for (d, tip) in Digit::ALL.iter().zip(&tips) {
            assert!(
                shows(*tip, is_hand_colour) >= 1,
                "{file}: {} tip {tip} is not on the hand",
                d
            );
        }
        let centre = scene.objects[0].pose.translation;
        assert!(
            shows(centre, is_object_colour) >= 1,
            "{file}: the object's centre is not on the object"
        );
        // And the picture is not all one colour: the background shows in each panel.
        for panel in &pic.panels {
            let corner = glam::Vec2::new(panel.rect.0 as f32 + 2.0, panel.rect.1 as f32 + 2.0);
            assert_eq!(rgb(corner), grasp::io::BACKGROUND_RGB, "{file}");
        }
    }
}

#[test]
fn the_cli_draws_a_strip_of_the_requested_size_and_refuses_a_bad_one() {
    let dir = std::env::temp_dir().join(format!("grasp-render-{}", std::process::id()));
    let grasp = common::grasp_cli;
    let out = grasp(&["run", "scenes/move_glass.ron", "-o", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let seq = dir.join("right.seq.ron");
    let png = dir.join("strip.png");
    let args = [
        "render",
        seq.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--strip",
        "3",
    ];
    let out = grasp(&[&args[..], &["--width", "900", "--height", "600"]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let pix = tiny_skia::Pixmap::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    assert_eq!((pix.width(), pix.height()), (900, 600));
    // A picture of no width is refused, by name, and nothing is written.
    let bad = dir.join("bad.png");
    let out = grasp(&[
        "render",
        seq.to_str().unwrap(),
        "-o",
        bad.to_str().unwrap(),
        "--width",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("0 x 1200"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!bad.exists());
    std::fs::remove_dir_all(&dir).ok();
}
