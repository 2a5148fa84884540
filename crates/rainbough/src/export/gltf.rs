//! glTF 2.0 (`anim.glb`): the bark and the leaves as one skinned mesh whose
//! joints are the rod rings and the leaf plates, animated frame by frame,
//! and the water on the leaves as animated nodes (a pool of spheres, one
//! per drop, of the drop's volume; unused ones scaled to zero).
//!
//! glTF is y up, rainbough z up: a point (x, y, z) is written (x, z, -y),
//! a rotation q as c q c^-1 with c the quarter turn about x that does it.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DMat4, DQuat, DVec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::export::{ExportError, write_atomic};
use crate::rod::{Frame, RingId};
use crate::world::World;

/// The animation so far: per frame, the pose of every joint and the water.
#[derive(Clone, Debug, Default)]
pub struct GltfRecorder {
    times: Vec<f32>,
    /// Per frame, per joint: translation and rotation (glTF axes).
    joints: Vec<Vec<([f32; 3], [f32; 4])>>,
    /// Per frame: drop centres (glTF axes) and radii.
    drops: Vec<Vec<([f32; 3], f32)>>,
}

fn basis() -> DQuat {
    DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2)
}

fn to_gltf(p: DVec3) -> [f32; 3] {
    let q = basis() * p;
    [q.x as f32, q.y as f32, q.z as f32]
}

fn rot_to_gltf(r: DQuat) -> [f32; 4] {
    let c = basis();
    let q = (c * r * c.inverse()).normalize();
    [q.x as f32, q.y as f32, q.z as f32, q.w as f32]
}

/// Joint frames now: every ring, then every leaf.
fn joint_frames(world: &World) -> Vec<Frame> {
    let mut out: Vec<Frame> = (0..world.rods.ring_count())
        .map(|i| {
            world
                .rods
                .ring_frame(RingId(i as u32))
                .expect("ring in range")
        })
        .collect();
    out.extend(world.leaves.iter().map(|l| l.frame(&world.rods)));
    out
}

fn rest_joint_frames(world: &World) -> Vec<Frame> {
    let mut out: Vec<Frame> = (0..world.rods.ring_count())
        .map(|i| {
            world
                .rods
                .ring_rest_frame(RingId(i as u32))
                .expect("ring in range")
        })
        .collect();
    out.extend(world.leaves.iter().map(|l| l.rest_frame));
    out
}

impl GltfRecorder {
    /// Records the world's pose now.
    pub fn record(&mut self, world: &World) {
        self.times.push(world.time() as f32);
        self.joints.push(
            joint_frames(world)
                .iter()
                .map(|f| (to_gltf(f.origin), rot_to_gltf(f.rotation)))
                .collect(),
        );
        let theta = world.scene.water.theta();
        let mut drops = Vec::new();
        for (k, leaf) in world.leaves.iter().enumerate() {
            let template = &world.templates[leaf.template];
            let f = leaf.frame(&world.rods);
            for d in &world.leaves.waters()[k].drops {
                let (p, _, _, n) = crate::water::surface(template, d.position);
                let r = (3.0 * d.volume / (4.0 * std::f64::consts::PI)).cbrt();
                // The sphere's centre sits a little above the leaf, as a
                // cap of the contact angle would.
                let c = p + n * r * (1.0 - theta.cos()) * 0.5;
                drops.push((to_gltf(f.transform_point(c)), r as f32));
            }
        }
        self.drops.push(drops);
    }

    /// Frames recorded.
    #[must_use]
    pub fn frames(&self) -> usize {
        self.times.len()
    }
}

struct Bin {
    bytes: Vec<u8>,
}

impl Bin {
    fn view(
        &mut self,
        root: &mut json::Root,
        data: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while self.bytes.len() % 4 != 0 {
            self.bytes.push(0);
        }
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(data.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        root: &mut json::Root,
        data: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
        min_max: Option<(serde_json::Value, serde_json::Value)>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(root, data, target);
        let (min, max) = min_max.map_or((None, None), |(a, b)| (Some(a), Some(b)));
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}

fn f32s(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

fn bounds(points: &[[f32; 3]]) -> (serde_json::Value, serde_json::Value) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (serde_json::json!(lo), serde_json::json!(hi))
}

fn material(
    root: &mut json::Root,
    name: &str,
    rgba: [f32; 4],
    blend: bool,
) -> json::Index<json::Material> {
    root.push(json::Material {
        name: Some(name.into()),
        alpha_mode: Valid(if blend {
            json::material::AlphaMode::Blend
        } else {
            json::material::AlphaMode::Opaque
        }),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(rgba),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(if blend { 0.05 } else { 0.8 }),
            ..Default::default()
        },
        ..Default::default()
    })
}

/// Writes the recorded animation of `world` as a binary glTF to `path`.
pub fn write_glb(world: &World, rec: &GltfRecorder, path: &Path) -> Result<(), ExportError> {
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("rainbough {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin { bytes: Vec::new() };
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target as B;

    // Joints: one node per ring and per leaf, all children of one root node.
    let rest = rest_joint_frames(world);
    let rings = world.rods.ring_count();
    let mut joint_nodes = Vec::with_capacity(rest.len());
    for (j, f) in rest.iter().enumerate() {
        let name = if j < rings {
            format!("ring_{j}")
        } else {
            format!("leaf_{}", j - rings)
        };
        joint_nodes.push(root.push(json::Node {
            name: Some(name),
            translation: Some(to_gltf(f.origin)),
            rotation: Some(json::scene::UnitQuaternion(rot_to_gltf(f.rotation))),
            ..Default::default()
        }));
    }
    let inverse_bind: Vec<f32> = rest
        .iter()
        .flat_map(|f| {
            let c = basis();
            let m = DMat4::from_rotation_translation(c * f.rotation * c.inverse(), c * f.origin);
            m.inverse().as_mat4().to_cols_array()
        })
        .collect();
    let ibm = bin.accessor(
        &mut root,
        &f32s(inverse_bind),
        rest.len(),
        C::F32,
        T::Mat4,
        None,
        None,
    );
    let skin = root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm),
        joints: joint_nodes.clone(),
        name: Some("branch".into()),
        skeleton: None,
    });

    // The skinned mesh: bark (and file foliage), then every leaf.
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut joints: Vec<[u16; 4]> = Vec::new();
    let mut weights: Vec<[f32; 4]> = Vec::new();
    let mut primitives = Vec::new();
    let mut push_part = |root: &mut json::Root,
                         bin: &mut Bin,
                         pos: &[DVec3],
                         inf: &dyn Fn(usize) -> [(u16, f32); 2],
                         tris: &[[u32; 3]],
                         mat: json::Index<json::Material>|
     -> json::mesh::Primitive {
        let base = positions.len() as u32;
        for (i, p) in pos.iter().enumerate() {
            positions.push(to_gltf(*p));
            let [(a, wa), (b, wb)] = inf(i);
            // Unused joint slots name joint 0, as glTF asks.
            let (a, wa, b, wb) = if a == b {
                (a, wa + wb, 0, 0.0)
            } else {
                (a, wa, b, wb)
            };
            let (a, wa, b, wb) = if wa == 0.0 {
                (b, wb, 0, 0.0)
            } else {
                (a, wa, b, wb)
            };
            let b = if wb == 0.0 { 0 } else { b };
            joints.push([a, b, 0, 0]);
            weights.push([wa, wb, 0.0, 0.0]);
        }
        let idx: Vec<u8> = tris
            .iter()
            .flat_map(|t| t.iter().flat_map(|i| (i + base).to_le_bytes()))
            .collect();
        let indices = bin.accessor(
            root,
            &idx,
            tris.len() * 3,
            C::U32,
            T::Scalar,
            Some(B::ElementArrayBuffer),
            None,
        );
        json::mesh::Primitive {
            attributes: BTreeMap::new(),
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: Some(mat),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }
    };
    let bark_mat = material(&mut root, "bark", [0.32, 0.22, 0.14, 1.0], false);
    let leaf_mat = material(&mut root, "leaf", [0.18, 0.42, 0.12, 1.0], false);
    let water_mat = material(&mut root, "water", [0.8, 0.9, 1.0, 0.35], true);
    let ring_influences = |skin: &[[(RingId, f64); 2]], i: usize| {
        let [(a, wa), (b, wb)] = skin[i];
        [(a.0 as u16, wa as f32), (b.0 as u16, wb as f32)]
    };
    let bark_inf = world.bark_influences_rest();
    let bark_prim = push_part(
        &mut root,
        &mut bin,
        &bark_inf.0,
        &|i| ring_influences(&bark_inf.1, i),
        &bark_inf.2,
        bark_mat,
    );
    primitives.push(bark_prim);
    for (k, leaf) in world.leaves.iter().enumerate() {
        let t = &world.templates[leaf.template];
        let pos: Vec<DVec3> = t
            .mesh
            .positions
            .iter()
            .map(|p| leaf.rest_frame.transform_point(*p))
            .collect();
        let joint = (rings + k) as u16;
        let prim = push_part(
            &mut root,
            &mut bin,
            &pos,
            &|_| [(joint, 1.0), (0, 0.0)],
            &t.mesh.triangles,
            leaf_mat,
        );
        primitives.push(prim);
    }
    let n = positions.len();
    let mm = bounds(&positions);
    let pos_acc = bin.accessor(
        &mut root,
        &f32s(positions.iter().flatten().copied()),
        n,
        C::F32,
        T::Vec3,
        Some(B::ArrayBuffer),
        Some(mm),
    );
    let joint_bytes: Vec<u8> = joints
        .iter()
        .flatten()
        .flat_map(|j| j.to_le_bytes())
        .collect();
    let joint_acc = bin.accessor(
        &mut root,
        &joint_bytes,
        n,
        C::U16,
        T::Vec4,
        Some(B::ArrayBuffer),
        None,
    );
    let weight_acc = bin.accessor(
        &mut root,
        &f32s(weights.iter().flatten().copied()),
        n,
        C::F32,
        T::Vec4,
        Some(B::ArrayBuffer),
        None,
    );
    for p in &mut primitives {
        p.attributes
            .insert(Valid(json::mesh::Semantic::Positions), pos_acc);
        p.attributes
            .insert(Valid(json::mesh::Semantic::Joints(0)), joint_acc);
        p.attributes
            .insert(Valid(json::mesh::Semantic::Weights(0)), weight_acc);
    }
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("branch".into()),
        primitives,
        weights: None,
    });
    let skinned = root.push(json::Node {
        name: Some("branch".into()),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });

    // Water: a pool of spheres, as many as the most drops in a frame.
    let pool = rec.drops.iter().map(Vec::len).max().unwrap_or(0);
    let mut water_nodes = Vec::new();
    if pool > 0 {
        let (sp, st) = unit_sphere();
        let mm = bounds(&sp);
        let sp_acc = bin.accessor(
            &mut root,
            &f32s(sp.iter().flatten().copied()),
            sp.len(),
            C::F32,
            T::Vec3,
            Some(B::ArrayBuffer),
            Some(mm),
        );
        let idx: Vec<u8> = st.iter().flat_map(|i| i.to_le_bytes()).collect();
        let st_acc = bin.accessor(
            &mut root,
            &idx,
            st.len(),
            C::U16,
            T::Scalar,
            Some(B::ElementArrayBuffer),
            None,
        );
        let mut attributes = BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), sp_acc);
        let drop_mesh = root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some("drop".into()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(st_acc),
                material: Some(water_mat),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        });
        for i in 0..pool {
            water_nodes.push(root.push(json::Node {
                name: Some(format!("drop_{i}")),
                mesh: Some(drop_mesh),
                scale: Some([0.0; 3]),
                ..Default::default()
            }));
        }
    }

    // The animation: translation and rotation of every joint, translation
    // and scale of every drop node, one key per recorded frame.
    let frames = rec.frames();
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    if frames > 0 {
        let t0 = rec.times[0];
        let times: Vec<f32> = rec.times.iter().map(|t| t - t0).collect();
        let tmm = (
            serde_json::json!([times[0]]),
            serde_json::json!([times[frames - 1]]),
        );
        let input = bin.accessor(
            &mut root,
            &f32s(times.iter().copied()),
            frames,
            C::F32,
            T::Scalar,
            None,
            Some(tmm),
        );
        let mut channel =
            |root: &mut json::Root, bin: &mut Bin, node, path, data: Vec<f32>, type_| {
                let output = bin.accessor(root, &f32s(data), frames, C::F32, type_, None, None);
                samplers.push(json::animation::Sampler {
                    extensions: None,
                    extras: Default::default(),
                    input,
                    interpolation: Valid(json::animation::Interpolation::Linear),
                    output,
                });
                channels.push(json::animation::Channel {
                    sampler: json::Index::new(samplers.len() as u32 - 1),
                    target: json::animation::Target {
                        extensions: None,
                        extras: Default::default(),
                        node,
                        path: Valid(path),
                    },
                    extensions: None,
                    extras: Default::default(),
                });
            };
        use json::animation::Property as P;
        for (j, node) in joint_nodes.iter().enumerate() {
            let tr: Vec<f32> = rec.joints.iter().flat_map(|f| f[j].0).collect();
            let ro: Vec<f32> = rec.joints.iter().flat_map(|f| f[j].1).collect();
            channel(&mut root, &mut bin, *node, P::Translation, tr, T::Vec3);
            channel(&mut root, &mut bin, *node, P::Rotation, ro, T::Vec4);
        }
        for (i, node) in water_nodes.iter().enumerate() {
            let tr: Vec<f32> = rec
                .drops
                .iter()
                .flat_map(|f| f.get(i).map_or([0.0; 3], |d| d.0))
                .collect();
            let sc: Vec<f32> = rec
                .drops
                .iter()
                .flat_map(|f| f.get(i).map_or([0.0; 3], |d| [d.1; 3]))
                .collect();
            channel(&mut root, &mut bin, *node, P::Translation, tr, T::Vec3);
            channel(&mut root, &mut bin, *node, P::Scale, sc, T::Vec3);
        }
    }
    if !channels.is_empty() {
        root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some("rain".into()),
            samplers,
        });
    }
    let joints_root = root.push(json::Node {
        name: Some("skeleton".into()),
        children: Some(joint_nodes),
        ..Default::default()
    });
    let mut scene_nodes = vec![joints_root, skinned];
    scene_nodes.extend(water_nodes);
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(world.scene.name.clone()),
        nodes: scene_nodes,
    });
    root.scene = Some(scene);
    while bin.bytes.len() % 4 != 0 {
        bin.bytes.push(0);
    }
    root.push(json::Buffer {
        byte_length: USize64::from(bin.bytes.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let mut text = root.to_vec().expect("glTF serialises");
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.bytes.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(&(bin.bytes.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin.bytes);
    write_atomic(path, &glb)
}

/// A unit UV sphere: positions and triangle indices.
fn unit_sphere() -> (Vec<[f32; 3]>, Vec<u16>) {
    let (rings, segments) = (6u16, 10u16);
    let mut p = Vec::new();
    for k in 0..=rings {
        let phi = std::f32::consts::PI * f32::from(k) / f32::from(rings);
        for s in 0..segments {
            let psi = std::f32::consts::TAU * f32::from(s) / f32::from(segments);
            p.push([phi.sin() * psi.cos(), phi.cos(), phi.sin() * psi.sin()]);
        }
    }
    let at = |k: u16, s: u16| k * segments + s % segments;
    let mut t = Vec::new();
    for k in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (at(k, s), at(k, s + 1), at(k + 1, s), at(k + 1, s + 1));
            if k > 0 {
                t.extend([a, b, d]);
            }
            if k + 1 < rings {
                t.extend([a, d, c]);
            }
        }
    }
    (p, t)
}
