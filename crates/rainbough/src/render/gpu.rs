//! The GPU preview renderer (cargo feature `gpu`): the look of the software
//! preview ([`super::preview`]), drawn with wgpu on any Vulkan adapter, a
//! GPU or, headless on a machine without one, Mesa's software Vulkan
//! (lavapipe, Debian package `mesa-vulkan-drivers`). The same renderer is
//! meant to drive an interactive viewer.
//!
//! Passes per frame: a shadow mask (the solid triangles pressed onto the
//! ground along the light), the sky and ground, bark and foliage, the
//! leaves with their wet textures of the frame, the water on the leaves
//! blended over them, and the rain streaks. The frame is read back as an
//! RGB image.

use glam::DVec3;
use image::{Rgb, RgbImage, RgbaImage};
use wgpu::util::DeviceExt;

use super::pov::{leaf_texture, leaf_water_mesh};
use super::preview::{Camera, lighting};
use crate::world::{LeafId, World};

/// Why the GPU renderer cannot start.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No Vulkan adapter.
    #[error(
        "no Vulkan adapter for the GPU preview ({0}); install a GPU driver, or Mesa's \
         software Vulkan: apt-get install mesa-vulkan-drivers; or use --render preview"
    )]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the Vulkan adapter {adapter} refused a device: {reason}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// Cause.
        reason: String,
    },
    /// Reading the frame back failed.
    #[error("reading the frame back from the GPU failed: {0}")]
    Readback(String),
}

const COLOUR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const MASK: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// Bytes of a vertex: position, texture coordinates, colour (f32 each).
const VERTEX_BYTES: u64 = 9 * 4;

#[derive(Default)]
struct Mesh {
    bytes: Vec<u8>,
    count: u32,
}

impl Mesh {
    fn push(&mut self, p: DVec3, uv: [f64; 2], colour: [f64; 4]) {
        for v in p
            .to_array()
            .into_iter()
            .chain(uv)
            .chain(colour)
            .map(|x| x as f32)
        {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        self.count += 1;
    }

    fn triangle(&mut self, p: [DVec3; 3], uv: [[f64; 2]; 3], colour: [f64; 4]) {
        for k in 0..3 {
            self.push(p[k], uv[k], colour);
        }
    }
}

/// A headless wgpu renderer of a fixed frame size.
pub struct GpuPreview {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    width: u32,
    height: u32,
    colour: wgpu::Texture,
    depth: wgpu::TextureView,
    mask: wgpu::Texture,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    texture_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    white: wgpu::BindGroup,
    mask_group: wgpu::BindGroup,
    solid: wgpu::RenderPipeline,
    leaf: wgpu::RenderPipeline,
    water: wgpu::RenderPipeline,
    streak: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    background: wgpu::RenderPipeline,
    readback: wgpu::Buffer,
    /// Each leaf kind's dry texture, uploaded once.
    dry: Vec<Option<wgpu::BindGroup>>,
}

impl GpuPreview {
    /// Starts wgpu on the first Vulkan adapter for `width` x `height`
    /// frames.
    pub fn new(width: u32, height: u32) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let name = format!("{} ({:?})", info.name, info.device_type);
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
                .map_err(|e| GpuError::Device {
                    adapter: name.clone(),
                    reason: e.to_string(),
                })?;
        let target = |format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let colour = target(
            COLOUR,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = target(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mask = target(
            MASK,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: 8 * 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        // Nearest texels, as the software preview samples them.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&globals_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gpu.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("gpu.wgsl").into()),
        });
        let vertex_layout = Some(wgpu::VertexBufferLayout {
            array_stride: VERTEX_BYTES,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x2, 2 => Float32x4],
        });
        let premultiplied = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::OVER,
        };
        let pipeline = |fs: &str,
                        topology: wgpu::PrimitiveTopology,
                        format: wgpu::TextureFormat,
                        blend: Option<wgpu::BlendState>,
                        depth: Option<(bool, wgpu::CompareFunction)>,
                        vertices: bool| {
            let buffers = if vertices {
                std::slice::from_ref(&vertex_layout)
            } else {
                &[]
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(fs),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(if vertices { "vs_main" } else { "vs_background" }),
                    compilation_options: Default::default(),
                    buffers,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: wgpu::PrimitiveState {
                    topology,
                    ..Default::default()
                },
                depth_stencil: depth.map(|(write, compare)| wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(write),
                    depth_compare: Some(compare),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction::{Always, Less};
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        let solid = pipeline(
            "fs_solid",
            TriangleList,
            COLOUR,
            None,
            Some((true, Less)),
            true,
        );
        let leaf = pipeline(
            "fs_leaf",
            TriangleList,
            COLOUR,
            None,
            Some((true, Less)),
            true,
        );
        let water = pipeline(
            "fs_water",
            TriangleList,
            COLOUR,
            Some(premultiplied),
            Some((false, Less)),
            true,
        );
        let streak = pipeline(
            "fs_streak",
            LineList,
            COLOUR,
            Some(premultiplied),
            Some((false, Less)),
            true,
        );
        let shadow = pipeline("fs_shadow", TriangleList, MASK, None, None, true);
        let background = pipeline(
            "fs_background",
            TriangleList,
            COLOUR,
            None,
            Some((true, Always)),
            false,
        );
        let padded = (width * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut white_img = RgbaImage::new(1, 1);
        white_img.put_pixel(0, 0, image::Rgba([255; 4]));
        let this = Self {
            white: Self::group_of(&device, &queue, &texture_layout, &sampler, &white_img),
            mask_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &texture_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(
                            &mask.create_view(&wgpu::TextureViewDescriptor::default()),
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&sampler),
                    },
                ],
            }),
            device,
            queue,
            adapter: name,
            width,
            height,
            colour,
            depth,
            mask,
            globals,
            globals_group,
            texture_layout,
            sampler,
            solid,
            leaf,
            water,
            streak,
            shadow,
            background,
            readback,
            dry: Vec::new(),
        };
        Ok(this)
    }

    /// The adapter's name and kind (for example llvmpipe, a CPU).
    #[must_use]
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    fn group_of(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        img: &RgbaImage,
    ) -> wgpu::BindGroup {
        let texture = device.create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width: img.width(),
                    height: img.height(),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: COLOUR,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            img.as_raw(),
        );
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(
                        &texture.create_view(&wgpu::TextureViewDescriptor::default()),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        })
    }

    fn buffer(&self, mesh: &Mesh) -> Option<wgpu::Buffer> {
        (mesh.count > 0).then(|| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: None,
                    contents: &mesh.bytes,
                    usage: wgpu::BufferUsages::VERTEX,
                })
        })
    }

    /// Renders the world as it is now.
    pub fn render_frame(&mut self, world: &World) -> Result<RgbImage, GpuError> {
        let cam = Camera::new(world, self.width, self.height);
        let (light, floor, centre, size) = lighting(world);
        let v4 = |v: DVec3, w: f64| [v.x, v.y, v.z, w];
        let globals: Vec<u8> = [
            v4(cam.eye, 1.0),
            v4(cam.right, 0.0),
            v4(cam.up, 0.0),
            v4(cam.forward, 0.0),
            [cam.tan_h, cam.tan_v, cam.near, floor],
            v4(light, 0.0),
            v4(centre, size),
            [f64::from(self.width), f64::from(self.height), 0.0, 0.0],
        ]
        .iter()
        .flatten()
        .flat_map(|&x| (x as f32).to_le_bytes())
        .collect();
        self.queue.write_buffer(&self.globals, 0, &globals);
        if self.dry.len() != world.templates.len() {
            self.dry = world.templates.iter().map(|_| None).collect();
        }
        // Geometry of the frame.
        let (mut bark, mut foliage) = (Vec::new(), Vec::new());
        world.deformed_bark(&mut bark, &mut foliage);
        let mut solid = Mesh::default();
        let mut bark_shadow = Mesh::default();
        let press = |p: DVec3| p - light * ((p.z - floor) / light.z.max(1e-3));
        let no_uv = [[0.0; 2]; 3];
        for tri in &world.bark.triangles {
            let p = tri.map(|i| bark[i as usize]);
            solid.triangle(p, no_uv, [0.36, 0.25, 0.16, 1.0]);
            bark_shadow.triangle(p.map(press), no_uv, [1.0; 4]);
        }
        for tri in &world.foliage.triangles {
            let p = tri.map(|i| foliage[i as usize]);
            solid.triangle(p, no_uv, [0.2, 0.4, 0.12, 1.0]);
        }
        let mut leaves = Vec::with_capacity(world.leaves.len());
        let mut pos = Vec::new();
        for (k, leaf) in world.leaves.iter().enumerate() {
            let template = &world.templates[leaf.template];
            leaf.world_mesh(&world.rods, template, &mut pos);
            let (mut mesh, mut shadow) = (Mesh::default(), Mesh::default());
            for tri in &template.mesh.triangles {
                let uv = tri.map(|i| template.mesh.uvs[i as usize]);
                let p = tri.map(|i| pos[i as usize]);
                mesh.triangle(p, uv, [1.0; 4]);
                shadow.triangle(p.map(press), uv, [1.0; 4]);
            }
            if self.dry[leaf.template].is_none() {
                self.dry[leaf.template] = Some(Self::group_of(
                    &self.device,
                    &self.queue,
                    &self.texture_layout,
                    &self.sampler,
                    &template.textures.dry,
                ));
            }
            let lw = world.leaves.water(LeafId::new(k));
            let group = (lw.is_wet()).then(|| {
                Self::group_of(
                    &self.device,
                    &self.queue,
                    &self.texture_layout,
                    &self.sampler,
                    &leaf_texture(world, k),
                )
            });
            leaves.push((self.buffer(&mesh), self.buffer(&shadow), mesh.count, group));
        }
        let mut water = Mesh::default();
        for k in 0..world.leaves.len() {
            if world.leaves.water(LeafId::new(k)).drops.is_empty() {
                continue;
            }
            let (pts, tris) = leaf_water_mesh(world, k);
            for tri in tris {
                water.triangle(tri.map(|i| pts[i as usize]), no_uv, [1.0; 4]);
            }
        }
        let mut streaks = Mesh::default();
        let drops = &world.rain.drops;
        for i in 0..drops.len() {
            // Tail `a` transparent, head `b` (the drop) at full strength:
            // a wedge, as the software preview draws it.
            let (a, b, _) = drops.streak(i, world.scene.rain.shutter);
            streaks.push(a, [0.0; 2], [1.0, 1.0, 1.0, 0.0]);
            streaks.push(b, [0.0; 2], [1.0; 4]);
        }
        let (solid_buf, bark_shadow_buf) = (self.buffer(&solid), self.buffer(&bark_shadow));
        let (water_buf, streak_buf) = (self.buffer(&water), self.buffer(&streaks));

        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        let mask_view = self
            .mask
            .create_view(&wgpu::TextureViewDescriptor::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow mask"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &mask_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.shadow);
            pass.set_bind_group(0, &self.globals_group, &[]);
            if let Some(b) = &bark_shadow_buf {
                pass.set_bind_group(1, &self.white, &[]);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..bark_shadow.count, 0..1);
            }
            for (k, leaf) in world.leaves.iter().enumerate() {
                // The outline cuts the shadow, as in the software preview.
                let (_, shadow, count, _) = &leaves[k];
                if let (Some(b), Some(dry)) = (shadow, &self.dry[leaf.template]) {
                    pass.set_bind_group(1, dry, &[]);
                    pass.set_vertex_buffer(0, b.slice(..));
                    pass.draw(0..*count, 0..1);
                }
            }
        }
        let colour_view = self
            .colour
            .create_view(&wgpu::TextureViewDescriptor::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &colour_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.globals_group, &[]);
            pass.set_pipeline(&self.background);
            pass.set_bind_group(1, &self.mask_group, &[]);
            pass.draw(0..3, 0..1);
            if let Some(b) = &solid_buf {
                pass.set_pipeline(&self.solid);
                pass.set_bind_group(1, &self.white, &[]);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..solid.count, 0..1);
            }
            pass.set_pipeline(&self.leaf);
            for (k, leaf) in world.leaves.iter().enumerate() {
                let (mesh, _, count, group) = &leaves[k];
                let group = group.as_ref().or(self.dry[leaf.template].as_ref());
                if let (Some(b), Some(g)) = (mesh, group) {
                    pass.set_bind_group(1, g, &[]);
                    pass.set_vertex_buffer(0, b.slice(..));
                    pass.draw(0..*count, 0..1);
                }
            }
            pass.set_bind_group(1, &self.white, &[]);
            if let Some(b) = &water_buf {
                pass.set_pipeline(&self.water);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..water.count, 0..1);
            }
            if let Some(b) = &streak_buf {
                pass.set_pipeline(&self.streak);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..streaks.count, 0..1);
            }
        }
        let padded = (self.width * 4).div_ceil(256) * 256;
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.colour,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let mut img = RgbImage::new(self.width, self.height);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            for y in 0..self.height {
                let row = &data[(y * padded) as usize..];
                for x in 0..self.width {
                    let p = &row[(x * 4) as usize..(x * 4 + 3) as usize];
                    img.put_pixel(x, y, Rgb([p[0], p[1], p[2]]));
                }
            }
        }
        self.readback.unmap();
        Ok(img)
    }
}

impl super::FrameRenderer for GpuPreview {
    fn draw(&mut self, world: &World, width: u32, height: u32) -> Result<RgbImage, String> {
        if (width, height) != (self.width, self.height) {
            return Err(format!(
                "the GPU preview was started for {} x {} frames, not {width} x {height}",
                self.width, self.height
            ));
        }
        self.render_frame(world).map_err(|e| e.to_string())
    }
}
