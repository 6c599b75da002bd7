//! glTF 2.0 binary (`.glb`) with gltf-json and the gltf crate's GLB writer.

use super::mesh::{UnitMesh, cube, cylinder, mesh_for, sphere};
use crate::geometry::pose::Pose;
use crate::io::sequence::{Sequence, SequenceObject};
use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::{Checked, USize64};
use std::collections::BTreeMap;

/// Colour of the hand and arm segments (linear RGBA).
pub const SKIN_RGBA: [f32; 4] = [0.80, 0.55, 0.42, 1.0];
/// Colour of the objects (linear RGBA).
pub const OBJECT_RGBA: [f32; 4] = [0.20, 0.35, 0.80, 1.0];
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
    to_glb_with_objects(sequences, &[])
}

/// As [`to_glb`], adding the `objects` no sequence names (a scene's objects
/// out of every hand's reach), after the sequences' own.
pub fn to_glb_with_objects<'s>(sequences: &[&'s Sequence], objects: &'s [SequenceObject]) -> Vec<u8> {
    let mut w = GlbWriter::new();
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
        let (root, joint_nodes) = w.hand(seq, &name);
        w.animate(seq, root, &joint_nodes);
        w.objects(&seq.objects);
    }
    w.objects(objects);
    w.finish()
}

/// A glTF document being written: the buffer, the meshes made so far, the
/// scene's top nodes and the animation's channels.
struct GlbWriter<'s> {
    b: Builder,
    /// Skin, object.
    materials: [json::Index<json::Material>; 2],
    /// Sphere, box, cylinder.
    unit: [UnitMesh; 3],
    /// Meshes by (material, unit shape), made when first used.
    meshes: [[Option<json::Index<json::Mesh>>; 3]; 2],
    scene_nodes: Vec<json::Index<json::Node>>,
    channels: Vec<json::animation::Channel>,
    samplers: Vec<json::animation::Sampler>,
    objects_done: std::collections::HashSet<&'s str>,
}

/// Names of the unit meshes and of the materials, as the file names them.
const UNIT_NAMES: [&str; 3] = ["unit_sphere", "unit_box", "unit_cylinder"];
const MATERIAL_NAMES: [&str; 2] = ["skin", "object"];

impl<'s> GlbWriter<'s> {
    fn new() -> GlbWriter<'s> {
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
        let materials = [
            b.material(MATERIAL_NAMES[0], SKIN_RGBA),
            b.material(MATERIAL_NAMES[1], OBJECT_RGBA),
        ];
        GlbWriter {
            b,
            materials,
            unit: [sphere(), cube(), cylinder()],
            meshes: Default::default(),
            scene_nodes: Vec::new(),
            channels: Vec::new(),
            samplers: Vec::new(),
            objects_done: std::collections::HashSet::new(),
        }
    }

    /// The mesh of unit `shape` in `material`, made on first use.
    fn mesh(&mut self, material: usize, shape: usize) -> json::Index<json::Mesh> {
        let (b, unit, materials) = (&mut self.b, &self.unit, &self.materials);
        *self.meshes[material][shape].get_or_insert_with(|| {
            let name = format!("{}_{}", UNIT_NAMES[shape], MATERIAL_NAMES[material]);
            b.mesh(&unit[shape], materials[material], &name)
        })
    }

    /// A hand's nodes: its root at the shoulder frame (moving with the root
    /// translation), a node per joint nested as the skeleton, each segment's
    /// mesh under its joint and a tip node under each distal joint. Returns
    /// the root and the joint nodes.
    fn hand(
        &mut self,
        seq: &Sequence,
        name: &dyn Fn(&str) -> String,
    ) -> (json::Index<json::Node>, Vec<json::Index<json::Node>>) {
        let m = &seq.skeleton;
        let first = &seq.keyframes[0];
        let root = self.b.node(
            &seq.hand,
            &Pose::new(first.root_translation, seq.base.rotation),
            None,
            None,
        );
        self.scene_nodes.push(root);
        let mut joint_nodes = Vec::with_capacity(m.joints.len());
        for (j, def) in m.joints.iter().enumerate() {
            let pose = def.local_pose(m.joint_angles(j, &first.angles));
            joint_nodes.push(self.b.node(&name(&def.name), &pose, None, None));
        }
        let (tree, roots) = m.joint_tree();
        let mut children: Vec<Vec<json::Index<json::Node>>> = tree
            .iter()
            .map(|c| c.iter().map(|&k| joint_nodes[k]).collect())
            .collect();
        let root_children = roots.iter().map(|&k| joint_nodes[k]).collect();
        for seg in &m.segments {
            let (shape, scale) = mesh_for(&seg.shape);
            let mesh = self.mesh(0, shape);
            let n = self.b.node(&name(&seg.name), &seg.local, Some(scale), Some(mesh));
            children[seg.joint].push(n);
        }
        for chain in &m.digits {
            let n = self.b.node(
                &name(&format!("{}_tip", chain.digit)),
                &Pose::from_translation(chain.tip),
                None,
                None,
            );
            children[chain.joints[2]].push(n);
        }
        for (j, c) in children.into_iter().enumerate() {
            if !c.is_empty() {
                self.b.root.nodes[joint_nodes[j].value()].children = Some(c);
            }
        }
        self.b.root.nodes[root.value()].children = Some(root_children);
        (root, joint_nodes)
    }

    /// The hand's animation: the keyframe times, a rotation track per joint
    /// with DOFs, the root's translation.
    fn animate(&mut self, seq: &Sequence, root: json::Index<json::Node>, joint_nodes: &[json::Index<json::Node>]) {
        use json::accessor::Type;
        use json::animation::Property;
        let m = &seq.skeleton;
        let times: Vec<f32> = seq.keyframes.iter().map(|k| k.time).collect();
        let input = self.b.floats(&times, 1, Type::Scalar, true, None);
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
            self.track(input, joint_nodes[j], &data, Type::Vec4, Property::Rotation);
        }
        let data: Vec<f32> = seq
            .keyframes
            .iter()
            .flat_map(|k| k.root_translation.to_array())
            .collect();
        self.track(input, root, &data, Type::Vec3, Property::Translation);
    }

    /// One animation channel: `node`'s `property` sampled at the times `input`.
    fn track(
        &mut self,
        input: json::Index<json::Accessor>,
        node: json::Index<json::Node>,
        data: &[f32],
        type_: json::accessor::Type,
        property: json::animation::Property,
    ) {
        let n = if type_ == json::accessor::Type::Vec4 { 4 } else { 3 };
        let output = self.b.floats(data, n, type_, false, None);
        let sampler = json::Index::push(
            &mut self.samplers,
            json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Checked::Valid(json::animation::Interpolation::Linear),
                output,
            },
        );
        self.channels.push(json::animation::Channel {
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
    }

    /// A node for each of the objects not written yet.
    fn objects(&mut self, objects: &'s [SequenceObject]) {
        for o in objects {
            if !self.objects_done.insert(&o.name) {
                continue;
            }
            let (shape, scale) = mesh_for(&o.shape);
            let mesh = self.mesh(1, shape);
            let node = self.b.node(&o.name, &o.pose, Some(scale), Some(mesh));
            self.scene_nodes.push(node);
        }
    }

    /// The animation, the scene and the buffer, as a GLB file.
    fn finish(self) -> Vec<u8> {
        let mut b = self.b;
        b.root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels: self.channels,
            name: Some("grasp".into()),
            samplers: self.samplers,
        });
        let scene = b.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: Some("grasp".into()),
            nodes: self.scene_nodes,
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
}
