//! Export to standard tools: the glTF 2.0 binary passes the Khronos
//! glTF-Validator and, read back with the gltf crate, its animation's last
//! frame puts the fingertips where the engine does.

mod common;
use common::{load, run};
use glam::{Quat, Vec3};
use grasp::components::{GlobalPose, Hand, Recording, Skeleton};
use grasp::pose::Pose;
use grasp::sequence::Sequence;
use grasp::simulation::Simulation;
use grasp::skeleton::Digit;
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
            let distal = sim.world.get::<GlobalPose>(skel.joints[chain.joints[2]]).unwrap().0;
            let tip = if moved.len() > 1 {
                format!("{hand}_{}_tip", d.name())
            } else {
                format!("{}_tip", d.name())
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
        let glb = grasp::export::to_glb(&seqs.iter().collect::<Vec<_>>());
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
    let bin = env!("CARGO_BIN_EXE_grasp");
    let out = Command::new(bin)
        .args(["run", "-o", dir.to_str().unwrap(), "--gltf"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene_glb = std::fs::read(dir.join("scene.glb")).unwrap();
    assert_eq!(&scene_glb[..4], b"glTF");
    let seq = dir.join("right.seq.ron");
    let exported = dir.join("right.glb");
    let out = Command::new(bin)
        .args(["export", seq.to_str().unwrap(), "-o", exported.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&exported).unwrap(), scene_glb, "one hand: the same file");
    // An unknown format is refused by name and nothing is written.
    let bad = dir.join("right.fbx");
    let out = Command::new(bin)
        .args(["export", seq.to_str().unwrap(), "-o", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
    assert!(!bad.exists());
}
