//! glTF 2.0 (`anim.glb`) that carries the look: the bark and the leaves
//! as one skinned mesh whose joints are the rod rings and the leaf plates,
//! animated frame by frame; each kind of leaf with its dry colour texture,
//! the outline in its alpha (`alphaMode: MASK`) and its normal map, the
//! bark with its colour and roughness; the water on the leaves as animated
//! nodes sharing one drop mesh (a pool of spheres, one per drop, of the
//! drop's volume; unused ones scaled to zero), of a glass-like water
//! material (KHR_materials_transmission, KHR_materials_ior 1.33,
//! KHR_materials_volume); the scene's camera and its lights
//! (KHR_lights_punctual); the frame rate in the scene's `extras`.
//!
//! The drop pool is nodes, not EXT_mesh_gpu_instancing: that extension's
//! per-instance transforms are accessors, which a glTF animation cannot
//! drive, so instanced drops could not move. The nodes share one mesh, so
//! an importer keeps one copy of its data.
//!
//! glTF is y up, rainbough z up: a point (x, y, z) is written (x, z, -y),
//! a rotation q as c q c^-1 with c the quarter turn about x that does it.

mod look;

use look::{Looks, bark_material, camera_node, light_nodes, water_material};

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DMat3, DMat4, DQuat, DVec3};
use gltf_json as json;
use image::RgbaImage;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::export::recording::{Recording, rest_joint_frames};
use crate::files::{ExportError, write_atomic};
use crate::rod::RingId;
use crate::world::World;

/// Index of refraction of water (20 C, visible light).
pub const WATER_IOR: f32 = 1.33;

/// Illuminance of a scene light, lux. POV-Ray's lights do not fade with
/// distance, so each is written as a directional light; a white
/// Lambertian surface under irradiance pi W/m^2 has radiance 1 W/(m^2 sr),
/// the display white a POV-Ray light of colour 1 gives it, and glTF counts
/// 683 lm per W.
pub const LIGHT_LUX: f32 = std::f32::consts::PI * 683.0;

/// Colour of the bark, linear RGB, as the POV-Ray frames draw it.
pub const BARK_COLOUR: [f32; 3] = [0.32, 0.22, 0.14];

/// Roughness of the bark: a matte, barely glossy surface.
pub const BARK_ROUGHNESS: f32 = 0.85;

/// Alpha below which a leaf texel is outside the outline.
const ALPHA_CUTOFF: f32 = 0.5;

/// Thickness of the water material's volume, m: the diameter of a typical
/// 2 mm drop (KHR_materials_volume asks for the mesh's mean thickness).
const WATER_THICKNESS: f32 = 0.002;

/// Attenuation distance of the water material, m (with a white
/// attenuation colour it changes nothing; see `water_material`).
const WATER_ATTENUATION_DISTANCE: f32 = 100.0;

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

/// The rotation of a camera or light node whose rainbough rotation is `r`:
/// unlike a joint, whose local frame is its own, a glTF camera or light
/// looks down its local -z with its local y up, so only the world side
/// turns.
fn look_to_gltf(r: DQuat) -> [f32; 4] {
    let q = (basis() * r).normalize();
    [q.x as f32, q.y as f32, q.z as f32, q.w as f32]
}

/// The rotation of a camera (or a light) at `eye` looking at `target`,
/// z up: its local -z toward the target and its local y up, as glTF and
/// USD cameras look (rainbough axes).
#[must_use]
pub fn look_rotation(eye: DVec3, target: DVec3) -> DQuat {
    let forward = (target - eye).normalize_or(DVec3::Y);
    let right = forward.cross(DVec3::Z).try_normalize().unwrap_or(DVec3::X);
    let up = right.cross(forward);
    DQuat::from_mat3(&DMat3::from_cols(right, up, -forward))
}

/// Vertex normals, area-weighted over the triangles around each vertex.
fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let f = (b - a).cross(c - a);
        for i in t {
            n[*i as usize] += f;
        }
    }
    n.into_iter().map(|v| v.normalize_or(DVec3::Z)).collect()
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

/// Encodes an image as PNG bytes.
pub(crate) fn png_bytes(img: &RgbaImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .expect("PNG encodes into memory");
    bytes
}

/// Vertex tangents for normal maps: the direction of increasing u on the
/// surface, made orthogonal to the normal, and in `w` the handedness
/// (+1 where increasing v turns the same way as `n x t`). A vertex whose
/// triangles have no UV gradient gets any unit vector across its normal.
fn vertex_tangents(
    positions: &[DVec3],
    uvs: &[[f64; 2]],
    normals: &[DVec3],
    triangles: &[[u32; 3]],
) -> Vec<[f64; 4]> {
    let mut tu = vec![DVec3::ZERO; positions.len()];
    let mut tv = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let (uv, p) = (
            |i: usize| uvs.get(i).copied().unwrap_or([0.0; 2]),
            positions,
        );
        let (e1, e2) = (p[b] - p[a], p[c] - p[a]);
        let (d1, d2) = (
            [uv(b)[0] - uv(a)[0], uv(b)[1] - uv(a)[1]],
            [uv(c)[0] - uv(a)[0], uv(c)[1] - uv(a)[1]],
        );
        let det = d1[0] * d2[1] - d2[0] * d1[1];
        if det == 0.0 {
            continue;
        }
        let su = (e1 * d2[1] - e2 * d1[1]) / det;
        let sv = (e2 * d1[0] - e1 * d2[0]) / det;
        for i in [a, b, c] {
            tu[i] += su;
            tv[i] += sv;
        }
    }
    normals
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let t = (tu[i] - *n * n.dot(tu[i]))
                .try_normalize()
                .unwrap_or_else(|| n.any_orthonormal_vector());
            let w = if n.cross(t).dot(tv[i]) < 0.0 {
                -1.0
            } else {
                1.0
            };
            [t.x, t.y, t.z, w]
        })
        .collect()
}

/// Writes the recorded animation of `world` as a binary glTF to `path`.
/// With `wet_textures`, every leaf gets its own colour texture with the
/// wet look it has now (the run's end).
pub fn write_glb(
    world: &World,
    rec: &Recording,
    wet_textures: bool,
    path: &Path,
) -> Result<(), ExportError> {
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
    let mut normals: Vec<[f32; 3]> = Vec::new();
    let mut tangents: Vec<[f32; 4]> = Vec::new();
    let mut uvs: Vec<[f32; 2]> = Vec::new();
    let mut joints: Vec<[u16; 4]> = Vec::new();
    let mut weights: Vec<[f32; 4]> = Vec::new();
    let mut primitives = Vec::new();
    let mut push_part = |root: &mut json::Root,
                         bin: &mut Bin,
                         pos: &[DVec3],
                         uv: &[[f64; 2]],
                         inf: &dyn Fn(usize) -> [(u16, f32); 2],
                         tris: &[[u32; 3]],
                         mat: json::Index<json::Material>|
     -> json::mesh::Primitive {
        let base = positions.len() as u32;
        let nor = vertex_normals(pos, tris);
        let tan = vertex_tangents(pos, uv, &nor, tris);
        for (i, p) in pos.iter().enumerate() {
            positions.push(to_gltf(*p));
            normals.push(to_gltf(nor[i]));
            let [tx, ty, tz, w] = tan[i];
            let [tx, ty, tz] = to_gltf(DVec3::new(tx, ty, tz));
            tangents.push([tx, ty, tz, w as f32]);
            let [u, v] = uv.get(i).copied().unwrap_or([0.0, 0.0]);
            uvs.push([u as f32, v as f32]);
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
    let bark_mat = bark_material(&mut root);
    let water_mat = water_material(&mut root);
    let mut looks = Looks { sampler: None };
    // Per kind of leaf: its normal map, and (dry look) its material.
    let mut kinds = Vec::with_capacity(world.templates.len());
    for (t, template) in world.templates.iter().enumerate() {
        let normal = looks.texture(
            &mut root,
            &mut bin,
            &format!("leaf_kind_{t}_normal"),
            &template.textures.normal,
        );
        let dry = (!wet_textures).then(|| {
            looks.leaf(
                &mut root,
                &mut bin,
                &format!("leaf_kind_{t}"),
                &template.textures.dry,
                normal,
            )
        });
        kinds.push((normal, dry));
    }
    let ring_influences = |skin: &[[(RingId, f64); 2]], i: usize| {
        let [(a, wa), (b, wb)] = skin[i];
        [(a.0 as u16, wa as f32), (b.0 as u16, wb as f32)]
    };
    let bark_inf = world.bark_influences_rest();
    let mut bark_uvs = world.bark.uvs.clone();
    if bark_uvs.len() != world.bark.positions.len() {
        bark_uvs = vec![[0.0; 2]; world.bark.positions.len()];
    }
    bark_uvs.extend_from_slice(&world.foliage.uvs);
    let bark_prim = push_part(
        &mut root,
        &mut bin,
        &bark_inf.0,
        &bark_uvs,
        &|i| ring_influences(&bark_inf.1, i),
        &bark_inf.2,
        bark_mat,
    );
    primitives.push(bark_prim);
    for (k, leaf) in world.leaves.iter().enumerate() {
        let t = &world.templates[leaf.template];
        let (normal, dry) = kinds[leaf.template];
        let mat = match dry {
            Some(m) => m,
            None => {
                let img = crate::render::frame::leaf_texture(world, k);
                looks.leaf(&mut root, &mut bin, &format!("leaf_{k}"), &img, normal)
            }
        };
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
            &t.mesh.uvs,
            &|_| [(joint, 1.0), (0, 0.0)],
            &t.mesh.triangles,
            mat,
        );
        primitives.push(prim);
    }
    let n = positions.len();
    let mm = bounds(&positions);
    // Vertex attributes: f32 arrays in the vertex buffer, one per vertex.
    let mut attribute = |root: &mut json::Root, data: Vec<u8>, ty: T, min_max| {
        bin.accessor(root, &data, n, C::F32, ty, Some(B::ArrayBuffer), min_max)
    };
    let pos_acc = attribute(
        &mut root,
        f32s(positions.iter().flatten().copied()),
        T::Vec3,
        Some(mm),
    );
    let nor_acc = attribute(
        &mut root,
        f32s(normals.iter().flatten().copied()),
        T::Vec3,
        None,
    );
    let tan_acc = attribute(
        &mut root,
        f32s(tangents.iter().flatten().copied()),
        T::Vec4,
        None,
    );
    let uv_acc = attribute(
        &mut root,
        f32s(uvs.iter().flatten().copied()),
        T::Vec2,
        None,
    );
    let weight_acc = attribute(
        &mut root,
        f32s(weights.iter().flatten().copied()),
        T::Vec4,
        None,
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
    for p in &mut primitives {
        use json::mesh::Semantic as S;
        p.attributes.insert(Valid(S::Positions), pos_acc);
        p.attributes.insert(Valid(S::Normals), nor_acc);
        p.attributes.insert(Valid(S::Tangents), tan_acc);
        p.attributes.insert(Valid(S::TexCoords(0)), uv_acc);
        p.attributes.insert(Valid(S::Joints(0)), joint_acc);
        p.attributes.insert(Valid(S::Weights(0)), weight_acc);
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
        // A unit sphere's normals are its points.
        let sn_acc = bin.accessor(
            &mut root,
            &f32s(sp.iter().flatten().copied()),
            sp.len(),
            C::F32,
            T::Vec3,
            Some(B::ArrayBuffer),
            None,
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
        attributes.insert(Valid(json::mesh::Semantic::Normals), sn_acc);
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
    let frames = rec.len();
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    if frames > 0 {
        let t0 = rec.times[0];
        let times: Vec<f32> = rec.times.iter().map(|t| (t - t0) as f32).collect();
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
            let tr: Vec<f32> = rec
                .joints
                .iter()
                .flat_map(|f| to_gltf(f[j].origin))
                .collect();
            let ro: Vec<f32> = rec
                .joints
                .iter()
                .flat_map(|f| rot_to_gltf(f[j].rotation))
                .collect();
            channel(&mut root, &mut bin, *node, P::Translation, tr, T::Vec3);
            channel(&mut root, &mut bin, *node, P::Rotation, ro, T::Vec4);
        }
        for (i, node) in water_nodes.iter().enumerate() {
            let tr: Vec<f32> = rec
                .drops
                .iter()
                .flat_map(|f| f.get(i).map_or([0.0; 3], |d| to_gltf(d.centre)))
                .collect();
            let sc: Vec<f32> = rec
                .drops
                .iter()
                .flat_map(|f| f.get(i).map_or([0.0; 3], |d| [d.radius as f32; 3]))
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
    let camera = camera_node(&mut root, world);
    let lights = light_nodes(&mut root, world);
    let mut scene_nodes = vec![joints_root, skinned, camera];
    scene_nodes.extend(lights);
    scene_nodes.extend(water_nodes);
    let extras = serde_json::value::to_raw_value(&serde_json::json!({
        "frame_rate": world.scene.simulation.frame_rate,
        "up": "rainbough is z up; this file is y up",
    }))
    .expect("extras serialise");
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Some(extras),
        name: Some(world.scene.name.clone()),
        nodes: scene_nodes,
    });
    root.scene = Some(scene);
    root.extensions_used = [
        "KHR_lights_punctual",
        "KHR_materials_ior",
        "KHR_materials_transmission",
        "KHR_materials_volume",
    ]
    .iter()
    .filter(|e| **e != "KHR_lights_punctual" || !world.scene.lights.is_empty())
    .map(|e| (*e).to_string())
    .collect();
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
