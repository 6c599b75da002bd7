//! Export to standard tools: the glTF 2.0 binary passes the Khronos
//! glTF-Validator and, read back with the gltf crate, its animation's last
//! frame puts the fingertips where the engine does.

mod common;
use common::{load, run};
use glam::{Quat, Vec3};
use grasp::Simulation;
use grasp::ecs::components::{GlobalPose, Hand, Recording, Skeleton};
use grasp::geometry::Pose;
use grasp::io::Sequence;
use grasp::model::Digit;
use std::path::{Path, PathBuf};
use std::process::Command;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grasp-export-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Installs the npm test tools under tests/js (the Khronos glTF-Validator
/// and three.js, package.json there) unless they are there already.
fn ensure_js_tools() -> PathBuf {
    let js = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js");
    let have = |m: &str| js.join("node_modules").join(m).join("package.json").exists();
    if !have("gltf-validator") || !have("three") {
        let status = Command::new("npm")
            .args(["install", "--no-audit", "--no-fund", "--no-package-lock"])
            .current_dir(&js)
            .status()
            .expect("npm runs (Node.js and npm check the glTF export)");
        assert!(status.success(), "npm install in tests/js failed");
    }
    js
}

/// Runs one of the tests/*.mjs scripts on `file`; its JSON output.
fn node_script(script: &str, file: &Path) -> serde_json::Value {
    let js = ensure_js_tools();
    let out = Command::new("node")
        .arg(js.parent().unwrap().join(script))
        .arg(file)
        .output()
        .expect("node runs");
    assert!(
        out.status.success(),
        "{script}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// World positions of the `<digit>_tip` nodes at the animation's last frame,
/// by forward kinematics over the glTF node tree read back with the gltf crate.
fn tips_at_last_frame(glb: &[u8]) -> Vec<(String, Vec3)> {
    let gltf = gltf::Gltf::from_slice(glb).unwrap();
    let blob = gltf.blob.as_deref().unwrap();
    let doc = &gltf.document;
    let n = doc.nodes().count();
    let mut local: Vec<Pose> = doc
        .nodes()
        .map(|node| {
            let (t, r, _) = node.transform().decomposed();
            Pose::new(Vec3::from(t), Quat::from_array(r))
        })
        .collect();
    let anim = doc.animations().next().expect("one animation");
    for ch in anim.channels() {
        let reader = ch.reader(|_| Some(blob));
        let i = ch.target().node().index();
        match reader.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Rotations(r) => {
                local[i].rotation = Quat::from_array(r.into_f32().last().unwrap());
            }
            gltf::animation::util::ReadOutputs::Translations(t) => {
                local[i].translation = Vec3::from(t.last().unwrap());
            }
            _ => panic!("only rotations and translations are animated"),
        }
    }
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let world = |mut i: usize| {
        let mut p = local[i];
        while let Some(up) = parent[i] {
            p = local[up].mul(&p);
            i = up;
        }
        p.translation
    };
    doc.nodes()
        .filter(|node| node.name().is_some_and(|s| s.ends_with("_tip")))
        .map(|node| (node.name().unwrap().to_string(), world(node.index())))
        .collect()
}

/// The engine's fingertips at the end of the run, from the World's joint
/// poses: (hand, tip node name, position); the names carry the hand's when
/// several hands moved.
fn engine_tips(sim: &Simulation) -> Vec<(String, String, Vec3)> {
    let moved: Vec<_> = sim
        .hands
        .iter()
        .filter(|&&h| !sim.world.get::<Recording>(h).unwrap().keyframes.is_empty())
        .collect();
    let mut out = Vec::new();
    for &&h in &moved {
        let skel = sim.world.get::<Skeleton>(h).unwrap();
        let hand = &sim.world.get::<Hand>(h).unwrap().name;
        for d in Digit::ALL {
            let chain = &skel.model.digits[d.row()];
            let distal = sim.world.get::<GlobalPose>(skel.joints()[chain.joints[2]]).unwrap().0;
            let tip = if moved.len() > 1 {
                format!("{hand}_{d}_tip")
            } else {
                format!("{d}_tip")
            };
            out.push((hand.clone(), tip, distal.transform_point(chain.tip)));
        }
    }
    out
}

#[test]
fn the_glb_passes_the_khronos_validator_and_ends_where_the_engine_does() {
    for file in ["lift_steel_cylinder.ron", "move_glass.ron", "two_hands.ron"] {
        let (sim, _) = run(&load(file));
        let seqs: Vec<Sequence> = sim.sequences().into_iter().map(|(_, s)| s).collect();
        let objects = sim.objects();
        let glb = grasp::io::to_glb_with_objects(&seqs.iter().collect::<Vec<_>>(), &objects);
        let path = temp_dir("glb").join(file.replace(".ron", ".glb"));
        std::fs::write(&path, &glb).unwrap();
        let report = node_script("gltf_validate.mjs", &path);
        assert_eq!(report["numErrors"], 0, "{file}: {}", report["messages"]);
        assert_eq!(report["numWarnings"], 0, "{file}: {}", report["messages"]);
        // Fingertips of every hand at the last frame, against the engine's, 1 mm:
        // read back with the gltf crate ...
        let expected = engine_tips(&sim);
        let tips = tips_at_last_frame(&glb);
        assert_eq!(tips.len(), expected.len(), "{file}: a tip node per digit per hand");
        for ((name, got), (_, want_name, want)) in tips.iter().zip(&expected) {
            assert_eq!(name, want_name);
            assert!(
                (*got - *want).length() <= 0.001,
                "{file} {name}: glTF {got} vs engine {want}"
            );
        }
        // Every object of the scene is in it, also ones no moving hand grasps.
        let doc = gltf::Gltf::from_slice(&glb).unwrap();
        for o in &load(file).objects {
            assert!(
                doc.nodes()
                    .any(|n| n.name() == Some(o.name.as_str()) && n.mesh().is_some()),
                "{file}: object {} is in the scene",
                o.name
            );
        }
        // ... and as three.js plays it.
        let three = node_script("three_load.mjs", &path);
        assert!(three["meshes"].as_u64().unwrap() >= 16, "{file}: {three}");
        for (hand, name, want) in &expected {
            let p = &three["hands"][hand.as_str()][name.as_str()];
            let got = Vec3::new(
                p[0].as_f64().unwrap() as f32,
                p[1].as_f64().unwrap() as f32,
                p[2].as_f64().unwrap() as f32,
            );
            assert!(
                (got - *want).length() <= 0.001,
                "{file} {hand} {name}: three.js {got} vs engine {want}"
            );
        }
    }
}

#[test]
fn the_cli_exports_a_sequence_and_run_writes_the_scene_glb() {
    let dir = temp_dir("cli");
    let grasp = common::grasp_cli;
    let out = grasp(&["run", "-o", dir.to_str().unwrap(), "--gltf"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene_glb = std::fs::read(dir.join("scene.glb")).unwrap();
    assert_eq!(&scene_glb[..4], b"glTF");
    let seq = dir.join("right.seq.ron");
    let exported = dir.join("right.glb");
    let out = grasp(&["export", seq.to_str().unwrap(), "-o", exported.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&exported).unwrap(), scene_glb, "one hand: the same file");
    let bvh = dir.join("right.bvh");
    let out = grasp(&["export", seq.to_str().unwrap(), "-o", bvh.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        std::fs::read_to_string(&bvh)
            .unwrap()
            .starts_with("HIERARCHY\nROOT right")
    );
    // Two skeletons do not fit one BVH file.
    let two = dir.join("two.bvh");
    let out = grasp(&[
        "export",
        seq.to_str().unwrap(),
        seq.to_str().unwrap(),
        "-o",
        two.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!two.exists());
    // An unknown format is refused by name and nothing is written.
    let bad = dir.join("right.fbx");
    let out = grasp(&["export", seq.to_str().unwrap(), "-o", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
    assert!(!bad.exists());
}

#[test]
fn the_bvh_parses_back_with_the_same_joints_frames_and_end_pose() {
    for file in ["lift_steel_cylinder.ron", "turn_key.ron"] {
        let (sim, _) = run(&load(file));
        let (_, seq) = sim.sequences().into_iter().next().unwrap();
        let text = grasp::io::to_bvh(&seq);
        let bvh = bvh_anim::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        let m = &seq.skeleton;
        assert_eq!(
            bvh.joints().count(),
            m.joints.len() + 1,
            "{file}: the root and every joint"
        );
        assert_eq!(
            bvh.frames().count(),
            seq.keyframes.len(),
            "{file}: a frame per keyframe"
        );
        let dt = seq.keyframes[1].time - seq.keyframes[0].time;
        assert!((bvh.frame_time().as_secs_f32() - dt).abs() < 1e-5);
        // The last frame's rotations are the last keyframe's, within 0.1 degree.
        let last = seq.keyframes.last().unwrap();
        let frame = bvh.frames().last().unwrap();
        for joint in bvh.joints().skip(1) {
            let name = joint.data().name().to_string();
            let j = m
                .joint_index(&name)
                .unwrap_or_else(|| panic!("{file}: unknown joint {name}"));
            let ch = joint.data().channels();
            assert_eq!(ch.len(), 3);
            let deg = |k: usize| frame.get(&ch[k]).unwrap().to_radians();
            let got = Quat::from_euler(glam::EulerRot::ZXY, deg(0), deg(1), deg(2));
            let want = m.joints[j].local_pose(m.joint_angles(j, &last.angles)).rotation;
            let off = got.angle_between(want).to_degrees();
            assert!(off <= 0.1, "{file} {name}: {off} degrees off");
            // Offsets as in the skeleton.
            let o = joint.data().offset();
            assert!((Vec3::new(o.x, o.y, o.z) - m.joints[j].offset).length() < 1e-5);
        }
        // Forward kinematics over the file with BVH's own convention (each
        // joint turned by Rz * Rx * Ry of its channels, in degrees, offsets in
        // the parent's frame) puts the End Sites on the engine's fingertips.
        let mut world: Vec<(glam::Mat3, Vec3)> = Vec::new();
        let mut tips = Vec::new();
        for joint in bvh.joints() {
            let d = joint.data();
            let ch = d.channels();
            let val = |k: usize| frame.get(&ch[k]).unwrap().to_radians();
            let (rot_at, pos) = if d.is_root() {
                let p = Vec3::new(
                    *frame.get(&ch[0]).unwrap(),
                    *frame.get(&ch[1]).unwrap(),
                    *frame.get(&ch[2]).unwrap(),
                );
                (3, p)
            } else {
                (0, Vec3::ZERO)
            };
            let local = glam::Mat3::from_rotation_z(val(rot_at))
                * glam::Mat3::from_rotation_x(val(rot_at + 1))
                * glam::Mat3::from_rotation_y(val(rot_at + 2));
            let o = d.offset();
            let offset = Vec3::new(o.x, o.y, o.z);
            let (r, p) = match d.parent_index() {
                Some(parent) => {
                    let (pr, pp) = world[parent];
                    (pr * local, pp + pr * offset)
                }
                None => (local, pos + offset),
            };
            world.push((r, p));
            if let Some(e) = d.end_site() {
                tips.push(p + r * Vec3::new(e.x, e.y, e.z));
            }
        }
        let mut poses = Vec::new();
        m.joint_poses(
            &Pose::new(last.root_translation, seq.base.rotation),
            &last.angles,
            &mut poses,
        );
        assert_eq!(tips.len(), 5, "{file}: an End Site per fingertip");
        for c in &m.digits {
            let want = m.tip_position(c.digit, &poses);
            let d = tips.iter().map(|t| (*t - want).length()).fold(f32::INFINITY, f32::min);
            assert!(
                d < 1e-4,
                "{file}: the {} tip {want} is {d} m from every End Site",
                c.digit
            );
        }
        // The root carries the shoulder position.
        let root = bvh.joints().next().unwrap();
        let p: Vec<f32> = root.data().channels()[..3]
            .iter()
            .map(|c| *frame.get(c).unwrap())
            .collect();
        assert!((Vec3::from_slice(&p) - last.root_translation).length() < 1e-5);
    }
}

#[test]
fn a_bvh_of_an_uneven_sequence_has_even_frames_ending_at_its_end() {
    let (sim, _) = run(&load("lift_steel_cylinder.ron"));
    let (_, seq) = sim.sequences().into_iter().next().unwrap();
    // 2.04 s at 10 keyframes per second: the last interval is short.
    let uneven = seq.stretched(2.04).resampled(10.0);
    let bvh = bvh_anim::from_str(&grasp::io::to_bvh(&uneven)).unwrap();
    let frames = bvh.frames().count();
    let dt = bvh.frame_time().as_secs_f32();
    assert!(
        ((frames - 1) as f32 * dt - uneven.duration()).abs() < 1e-4,
        "{frames} frames of {dt} s for {} s",
        uneven.duration()
    );
}
