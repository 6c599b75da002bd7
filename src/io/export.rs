//! Export of sequences to standard tools (thesis 6.2.6: "ported into an
//! animation package"): glTF 2.0 binary (`.glb`) for Blender, three.js and
//! game engines, and BVH (`.bvh`), the motion-capture text format.
//!
//! glTF: one node per joint, named as in the skeleton (prefixed by the hand's
//! name when a scene has several hands), nested as the joint
//! hierarchy under a node per hand placed at its shoulder frame; a unit mesh
//! (sphere, box, cylinder) scaled onto every ellipsoid segment, the palm and
//! each object; a `<digit>_tip` node at every fingertip; one animation with a
//! rotation channel per joint and a translation channel for each hand's root,
//! sampled at the keyframes (LINEAR). Metres, +Y up, right-handed, as glTF wants.

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::io::sequence::Sequence;
use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::{Checked, USize64};
use std::collections::BTreeMap;

/// Colour of the hand and arm segments (linear RGBA).
pub const SKIN_RGBA: [f32; 4] = [0.80, 0.55, 0.42, 1.0];
/// Colour of the objects (linear RGBA).
pub const OBJECT_RGBA: [f32; 4] = [0.20, 0.35, 0.80, 1.0];
/// Subdivisions of the unit sphere (rings) and of round meshes (segments).
pub const SPHERE_RINGS: usize = 12;
pub const ROUND_SEGMENTS: usize = 24;

/// A triangle mesh with per-vertex normals.
#[derive(Default)]
struct UnitMesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u16>,
}

fn sphere() -> UnitMesh {
    let (rings, segs) = (SPHERE_RINGS, ROUND_SEGMENTS);
    let mut m = UnitMesh::default();
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segs {
            let theta = std::f32::consts::TAU * s as f32 / segs as f32;
            let p = [phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin()];
            m.positions.push(p);
            m.normals.push(p);
        }
    }
    let row = (segs + 1) as u16;
    for r in 0..rings as u16 {
        for s in 0..segs as u16 {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            m.indices.extend_from_slice(&[a, a + 1, b, b, a + 1, b + 1]);
        }
    }
    m
}

/// Faces of the unit box (-1..1), each with its own normal.
fn cube() -> UnitMesh {
    let mut m = UnitMesh::default();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = m.positions.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b * sign;
                m.positions.push(p);
                m.normals.push(n);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

/// The unit cylinder: radius 1 about y, y from -1 to 1, with caps.
fn cylinder() -> UnitMesh {
    let segs = ROUND_SEGMENTS;
    let mut m = UnitMesh::default();
    for s in 0..=segs {
        let t = std::f32::consts::TAU * s as f32 / segs as f32;
        let (x, z) = (t.cos(), -t.sin());
        for y in [-1.0, 1.0] {
            m.positions.push([x, y, z]);
            m.normals.push([x, 0.0, z]);
        }
    }
    for s in 0..segs as u16 {
        let (a, b) = (2 * s, 2 * s + 2);
        m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
    }
    for y in [-1.0f32, 1.0] {
        let centre = m.positions.len() as u16;
        m.positions.push([0.0, y, 0.0]);
        m.normals.push([0.0, y, 0.0]);
        for s in 0..=segs {
            let t = std::f32::consts::TAU * s as f32 / segs as f32;
            m.positions.push([t.cos(), y, -t.sin()]);
            m.normals.push([0.0, y, 0.0]);
        }
        for s in 0..segs as u16 {
            let (a, b) = (centre + 1 + s, centre + 2 + s);
            if y > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

/// Which unit mesh draws a shape, and the scale that fits it.
fn mesh_for(shape: &ContactShape) -> (usize, Vec3) {
    match *shape {
        ContactShape::Ellipsoid { semi_axes } => (0, semi_axes),
        ContactShape::Sphere { radius } => (0, Vec3::splat(radius)),
        ContactShape::RoundBox { half_extents, radius } => (1, half_extents + Vec3::splat(radius)),
        ContactShape::Cuboid { half_extents } => (1, half_extents),
        ContactShape::Cylinder { radius, half_height } => (2, Vec3::new(radius, half_height, radius)),
    }
}

/// Builds the binary buffer and its views and accessors.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: Option<json::buffer::Target>) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    fn accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// Float vectors of `n` components, with per-component bounds when asked.
    fn floats(
        &mut self,
        data: &[f32],
        n: usize,
        type_: json::accessor::Type,
        bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let b = bounds.then(|| {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for c in data.chunks(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            (lo, hi)
        });
        self.accessor(view, data.len() / n, json::accessor::ComponentType::F32, type_, b)
    }

    fn mesh(&mut self, m: &UnitMesh, material: json::Index<json::Material>, name: &str) -> json::Index<json::Mesh> {
        use json::accessor::Type;
        use json::buffer::Target;
        let flat = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<f32>>();
        let pos = self.floats(&flat(&m.positions), 3, Type::Vec3, true, Some(Target::ArrayBuffer));
        let nor = self.floats(&flat(&m.normals), 3, Type::Vec3, false, Some(Target::ArrayBuffer));
        let bytes: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(Target::ElementArrayBuffer));
        let idx = self.accessor(
            view,
            m.indices.len(),
            json::accessor::ComponentType::U16,
            Type::Scalar,
            None,
        );
        let attributes = BTreeMap::from([
            (Checked::Valid(json::mesh::Semantic::Positions), pos),
            (Checked::Valid(json::mesh::Semantic::Normals), nor),
        ]);
        self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name.into()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(idx),
                material: Some(material),
                mode: Checked::Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    fn material(&mut self, name: &str, rgba: [f32; 4]) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.into()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.7),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    fn node(
        &mut self,
        name: &str,
        pose: &Pose,
        scale: Option<Vec3>,
        mesh: Option<json::Index<json::Mesh>>,
    ) -> json::Index<json::Node> {
        self.root.push(json::Node {
            name: Some(name.into()),
            translation: Some(pose.translation.to_array()),
            rotation: Some(json::scene::UnitQuaternion(pose.rotation.normalize().to_array())),
            scale: scale.map(|s| s.to_array()),
            mesh,
            ..Default::default()
        })
    }
}

/// The sequences (one per hand of a scene, sharing its objects) as one glTF
/// 2.0 binary: every hand, every object the sequences name (once), one
/// animation.
pub fn to_glb(sequences: &[&Sequence]) -> Vec<u8> {
    use json::accessor::Type;
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("grasp {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".into(),
                ..Default::default()
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };
    let materials = [b.material("skin", SKIN_RGBA), b.material("object", OBJECT_RGBA)];
    let unit = [sphere(), cube(), cylinder()];
    let names = ["unit_sphere", "unit_box", "unit_cylinder"];
    // Meshes by (material, unit shape), made when first used.
    let mut meshes: [[Option<json::Index<json::Mesh>>; 3]; 2] = Default::default();
    let mut mesh = |b: &mut Builder, material: usize, shape: usize| {
        *meshes[material][shape].get_or_insert_with(|| {
            let name = format!("{}_{}", names[shape], ["skin", "object"][material]);
            b.mesh(&unit[shape], materials[material], &name)
        })
    };
    let mut scene_nodes = Vec::new();
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    let mut objects_done: Vec<&str> = Vec::new();
    // Node names are the skeleton's; with several hands, prefixed by the
    // hand's name so every name stays unique.
    let several = sequences.len() > 1;
    for seq in sequences {
        let name = |n: &str| {
            if several {
                format!("{}_{n}", seq.hand)
            } else {
                n.to_string()
            }
        };
        let m = &seq.skeleton;
        let first = &seq.keyframes[0];
        // The hand's root: the shoulder frame, moving with the root translation.
        let root = b.node(
            &seq.hand,
            &Pose::new(first.root_translation, seq.base.rotation),
            None,
            None,
        );
        scene_nodes.push(root);
        let mut joint_nodes = Vec::with_capacity(m.joints.len());
        for (j, def) in m.joints.iter().enumerate() {
            let pose = def.local_pose(m.joint_angles(j, &first.angles));
            joint_nodes.push(b.node(&name(&def.name), &pose, None, None));
        }
        let (tree, roots) = m.joint_tree();
        let mut children: Vec<Vec<json::Index<json::Node>>> = tree
            .iter()
            .map(|c| c.iter().map(|&k| joint_nodes[k]).collect())
            .collect();
        let root_children = roots.iter().map(|&k| joint_nodes[k]).collect();
        for seg in &m.segments {
            let (shape, scale) = mesh_for(&seg.shape);
            let m = mesh(&mut b, 0, shape);
            let n = b.node(&name(&seg.name), &seg.local, Some(scale), Some(m));
            children[seg.joint].push(n);
        }
        for chain in &m.digits {
            let n = b.node(
                &name(&format!("{}_tip", chain.digit)),
                &Pose::from_translation(chain.tip),
                None,
                None,
            );
            children[chain.joints[2]].push(n);
        }
        for (j, c) in children.into_iter().enumerate() {
            if !c.is_empty() {
                b.root.nodes[joint_nodes[j].value()].children = Some(c);
            }
        }
        b.root.nodes[root.value()].children = Some(root_children);

        // The animation: keyframe times, a rotation track per joint, the root's translation.
        let times: Vec<f32> = seq.keyframes.iter().map(|k| k.time).collect();
        let input = b.floats(&times, 1, Type::Scalar, true, None);
        let mut track = |b: &mut Builder, node, data: Vec<f32>, n, property| {
            let type_ = if n == 4 { Type::Vec4 } else { Type::Vec3 };
            let output = b.floats(&data, n, type_, false, None);
            let sampler = json::Index::push(
                &mut samplers,
                json::animation::Sampler {
                    extensions: None,
                    extras: Default::default(),
                    input,
                    interpolation: Checked::Valid(json::animation::Interpolation::Linear),
                    output,
                },
            );
            channels.push(json::animation::Channel {
                sampler,
                target: json::animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node,
                    path: Checked::Valid(property),
                },
                extensions: None,
                extras: Default::default(),
            });
        };
        for (j, def) in m.joints.iter().enumerate() {
            if def.dofs.is_empty() {
                continue;
            }
            let mut data = Vec::with_capacity(4 * seq.keyframes.len());
            let mut last = Quat::IDENTITY;
            for (k, key) in seq.keyframes.iter().enumerate() {
                let mut r = def.local_pose(m.joint_angles(j, &key.angles)).rotation.normalize();
                // Keep neighbouring samples in one hemisphere, so a player's
                // linear blend takes the short way.
                if k > 0 && last.dot(r) < 0.0 {
                    r = -r;
                }
                last = r;
                data.extend_from_slice(&r.to_array());
            }
            track(&mut b, joint_nodes[j], data, 4, json::animation::Property::Rotation);
        }
        let data: Vec<f32> = seq
            .keyframes
            .iter()
            .flat_map(|k| k.root_translation.to_array())
            .collect();
        track(&mut b, root, data, 3, json::animation::Property::Translation);

        for o in &seq.objects {
            if objects_done.contains(&o.name.as_str()) {
                continue;
            }
            objects_done.push(&o.name);
            let (shape, scale) = mesh_for(&o.shape);
            let m = mesh(&mut b, 1, shape);
            scene_nodes.push(b.node(&o.name, &o.pose, Some(scale), Some(m)));
        }
    }
    b.root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some("grasp".into()),
        samplers,
    });
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("grasp".into()),
        nodes: scene_nodes,
    });
    b.root.scene = Some(scene);
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let mut text = json::serialize::to_vec(&b.root).expect("glTF JSON serialises");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: text.into(),
        bin: Some(b.bin.into()),
    };
    glb.to_vec().expect("GLB writes to memory")
}

/// Frames per second of a BVH file when a sequence has a single keyframe.
pub const BVH_DEFAULT_FPS: f32 = 30.0;

/// The sequence as BVH: a ROOT at the shoulder frame (position and rotation
/// channels) and a JOINT per skeleton joint with its offset and Z, X, Y
/// rotation channels (degrees; the joint's whole local rotation, rest and
/// DOFs), an End Site at each fingertip; evenly spaced frames about the
/// sequence's keyframe interval, the first and last at its ends. Metres.
pub fn to_bvh(seq: &Sequence) -> String {
    use std::fmt::Write;
    let m = &seq.skeleton;
    let (children, roots) = m.joint_tree();
    let tip_of = |j: usize| m.digits.iter().find(|c| c.joints[2] == j).map(|c| c.tip);
    let mut out = String::from("HIERARCHY\n");
    let v = |p: Vec3| format!("{:.6} {:.6} {:.6}", p.x, p.y, p.z);
    let first = &seq.keyframes[0];
    let _ = writeln!(out, "ROOT {}\n{{", seq.hand);
    // The root's position is all in its channels.
    let _ = writeln!(out, "\tOFFSET 0.000000 0.000000 0.000000");
    let _ = writeln!(
        out,
        "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    );
    // Depth-first, children in skeleton order; the frame values follow the
    // same order. An explicit stack: (joint, depth, whether it is being closed).
    let mut order = Vec::with_capacity(m.joints.len());
    let mut stack: Vec<(usize, usize, bool)> = roots.iter().rev().map(|&r| (r, 1, false)).collect();
    while let Some((j, depth, closing)) = stack.pop() {
        let pad = "\t".repeat(depth);
        if closing {
            if children[j].is_empty() {
                let tip = tip_of(j).unwrap_or(Vec3::ZERO);
                let _ = writeln!(out, "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {}\n{pad}\t}}", v(tip));
            }
            let _ = writeln!(out, "{pad}}}");
            continue;
        }
        order.push(j);
        let _ = writeln!(out, "{pad}JOINT {}\n{pad}{{", m.joints[j].name);
        let _ = writeln!(out, "{pad}\tOFFSET {}", v(m.joints[j].offset));
        let _ = writeln!(out, "{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation");
        stack.push((j, depth, true));
        stack.extend(children[j].iter().rev().map(|&c| (c, depth + 1, false)));
    }
    out.push_str("}\n");

    // BVH frames are evenly spaced: about the first keyframe interval, set
    // so the last frame falls exactly on the sequence's end.
    let step = match seq.keyframes.get(1) {
        Some(k) if k.time > first.time => k.time - first.time,
        _ => 1.0 / BVH_DEFAULT_FPS,
    };
    let span = seq.duration() - first.time;
    let frames = (span / step).round().max(1.0) as usize + 1;
    let frame_time = if span > 0.0 { span / (frames - 1) as f32 } else { step };
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {frame_time:.6}");
    let zxy = |q: Quat| {
        let (z, x, y) = q.to_euler(glam::EulerRot::ZXY);
        format!("{:.6} {:.6} {:.6}", z.to_degrees(), x.to_degrees(), y.to_degrees())
    };
    for k in 0..frames {
        let t = (first.time + k as f32 * frame_time).min(seq.duration());
        let s = seq.sample(if k + 1 == frames { seq.duration() } else { t });
        let mut line = format!("{} {}", v(s.root_translation), zxy(seq.base.rotation));
        for &j in &order {
            line.push(' ');
            line.push_str(&zxy(s.rotations[j]));
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}
