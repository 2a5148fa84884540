//! The look of the glTF: leaf, bark and water materials with their
//! textures, the camera and the lights.

use super::*;

pub(super) fn texture_info(index: json::Index<json::Texture>) -> json::texture::Info {
    json::texture::Info {
        index,
        tex_coord: 0,
        extensions: None,
        extras: Default::default(),
    }
}

/// The textures and materials of the file, built as they are needed.
pub(super) struct Looks {
    pub(super) sampler: Option<json::Index<json::texture::Sampler>>,
}

impl Looks {
    /// A PNG texture stored in the binary chunk.
    pub(super) fn texture(
        &mut self,
        root: &mut json::Root,
        bin: &mut Bin,
        name: &str,
        img: &RgbaImage,
    ) -> json::Index<json::Texture> {
        let sampler = *self.sampler.get_or_insert_with(|| {
            root.push(json::texture::Sampler {
                mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
                min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
                name: None,
                // The outline lies inside the texture space: clamping keeps
                // the edge texels from bleeding across.
                wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
                wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
                extensions: None,
                extras: Default::default(),
            })
        });
        let view = bin.view(root, &png_bytes(img), None);
        let image = root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType("image/png".into())),
            name: Some(name.into()),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        root.push(json::Texture {
            name: Some(name.into()),
            sampler: Some(sampler),
            source: image,
            extensions: None,
            extras: Default::default(),
        })
    }

    /// A leaf's material: colour and outline from `colour`, veins from
    /// `normal`.
    pub(super) fn leaf(
        &mut self,
        root: &mut json::Root,
        bin: &mut Bin,
        name: &str,
        colour: &RgbaImage,
        normal: json::Index<json::Texture>,
    ) -> json::Index<json::Material> {
        let colour = self.texture(root, bin, &format!("{name}_colour"), colour);
        root.push(json::Material {
            name: Some(name.into()),
            alpha_mode: Valid(json::material::AlphaMode::Mask),
            alpha_cutoff: Some(json::material::AlphaCutoff(ALPHA_CUTOFF)),
            double_sided: true,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_texture: Some(texture_info(colour)),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.6),
                ..Default::default()
            },
            normal_texture: Some(json::material::NormalTexture {
                index: normal,
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            ..Default::default()
        })
    }
}

pub(super) fn bark_material(root: &mut json::Root) -> json::Index<json::Material> {
    let [r, g, b] = BARK_COLOUR;
    root.push(json::Material {
        name: Some("bark".into()),
        alpha_mode: Valid(json::material::AlphaMode::Opaque),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([r, g, b, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(BARK_ROUGHNESS),
            ..Default::default()
        },
        ..Default::default()
    })
}

/// Water: clear, smooth, fully transmissive, ior 1.33, with the volume of
/// a drop so that importers refract through it rather than treating it as
/// a thin sheet.
pub(super) fn water_material(root: &mut json::Root) -> json::Index<json::Material> {
    use json::extensions::material as ext;
    root.push(json::Material {
        name: Some("water".into()),
        alpha_mode: Valid(json::material::AlphaMode::Opaque),
        double_sided: false,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([1.0; 4]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.0),
            ..Default::default()
        },
        extensions: Some(ext::Material {
            transmission: Some(ext::Transmission {
                transmission_factor: ext::TransmissionFactor(1.0),
                transmission_texture: None,
                extras: Default::default(),
            }),
            ior: Some(ext::Ior {
                ior: ext::IndexOfRefraction(WATER_IOR),
                extras: Default::default(),
            }),
            volume: Some(ext::Volume {
                thickness_factor: ext::ThicknessFactor(WATER_THICKNESS),
                thickness_texture: None,
                // The extension's default, infinity, serialises as null;
                // clear water absorbs little over metres, and a white
                // attenuation colour absorbs nothing at any distance.
                attenuation_distance: ext::AttenuationDistance(WATER_ATTENUATION_DISTANCE),
                attenuation_color: ext::AttenuationColor::default(),
                extras: Default::default(),
            }),
        }),
        ..Default::default()
    })
}

/// The scene's camera as a glTF camera node: position, look-at, field of
/// view (the scene gives it horizontally, glTF vertically) and aspect.
pub(super) fn camera_node(root: &mut json::Root, world: &World) -> json::Index<json::Node> {
    let (eye, look, fov_deg) = crate::render::frame::camera_pose(world);
    let cam = &world.scene.camera;
    let aspect = f64::from(cam.width) / f64::from(cam.height.max(1));
    let yfov = 2.0 * ((0.5 * fov_deg.to_radians()).tan() / aspect).atan();
    let size = (world.rest_bounds().1 - world.rest_bounds().0).length();
    let camera = root.push(json::Camera {
        name: Some("camera".into()),
        orthographic: None,
        perspective: Some(json::camera::Perspective {
            aspect_ratio: Some(aspect as f32),
            yfov: yfov as f32,
            zfar: None,
            // A thousandth of the scene's size, so drops close to the lens
            // are not clipped while depth stays precise.
            znear: (1e-3 * size.max(0.05)) as f32,
            extensions: None,
            extras: Default::default(),
        }),
        type_: Valid(json::camera::Type::Perspective),
        extensions: None,
        extras: Default::default(),
    });
    root.push(json::Node {
        name: Some("camera".into()),
        camera: Some(camera),
        translation: Some(to_gltf(eye)),
        rotation: Some(json::scene::UnitQuaternion(look_to_gltf(look_rotation(
            eye, look,
        )))),
        ..Default::default()
    })
}

/// The scene's lights, each a directional light (see [`LIGHT_LUX`])
/// placed where the scene puts it and shining toward the camera's
/// target.
pub(super) fn light_nodes(root: &mut json::Root, world: &World) -> Vec<json::Index<json::Node>> {
    use json::extensions::scene::khr_lights_punctual as punctual;
    let (_, look, _) = crate::render::frame::camera_pose(world);
    let mut lights = Vec::new();
    let mut nodes = Vec::new();
    for (i, l) in world.scene.lights.iter().enumerate() {
        let p = DVec3::from_array(l.position);
        lights.push(punctual::Light {
            color: l.colour.map(|c| c as f32),
            extensions: None,
            extras: Default::default(),
            intensity: LIGHT_LUX,
            name: Some(format!("light_{i}")),
            range: None,
            spot: None,
            type_: Valid(punctual::Type::Directional),
        });
        nodes.push(root.push(json::Node {
            name: Some(format!("light_{i}")),
            translation: Some(to_gltf(p)),
            rotation: Some(json::scene::UnitQuaternion(look_to_gltf(look_rotation(
                p, look,
            )))),
            extensions: Some(json::extensions::scene::Node {
                khr_lights_punctual: Some(punctual::KhrLightsPunctual {
                    light: json::Index::new(i as u32),
                }),
            }),
            ..Default::default()
        }));
    }
    if !lights.is_empty() {
        root.extensions
            .get_or_insert_with(Default::default)
            .khr_lights_punctual = Some(json::extensions::root::KhrLightsPunctual { lights });
    }
    nodes
}
