//! The GPU preview renderer (cargo feature `gpu`): the look of the software
//! preview ([`super::preview`]), drawn with wgpu on any Vulkan adapter, a
//! GPU or, headless on a machine without one, Mesa's software Vulkan
//! (lavapipe, Debian package `mesa-vulkan-drivers`). The same renderer
//! draws the interactive viewer's window: it can start on a device the
//! viewer made for its window ([`GpuPreview::with_device`]), draw a frame
//! from any camera ([`GpuPreview::draw`]) and copy it into a window's
//! texture ([`GpuPreview::blit`]).
//!
//! A frame is taken from the world in one go ([`GpuFrame::of`]: the
//! geometry in world coordinates and the leaves' wet textures) and drawn
//! from it, so the viewer takes it on the simulation's thread and draws it
//! on the window's.
//!
//! Passes per frame: a shadow mask (the solid triangles pressed onto the
//! ground along the light), the sky and ground, bark and foliage, the
//! leaves with their wet textures of the frame, the water on the leaves
//! blended over them, and the rain streaks. The frame is read back as an
//! RGB image.

use glam::DVec3;
use image::{Rgb, RgbImage, RgbaImage};
use wgpu::util::DeviceExt;

mod blit;
mod frame;
mod targets;

pub use frame::GpuFrame;
use targets::{Targets, padded_row};

use super::frame::{Camera, ViewCamera};
use crate::world::World;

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

/// What [`GpuPreview::draw`] draws of a frame (the viewer's toggles):
/// everything by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layers {
    /// The bark and the mesh file's foliage.
    pub bark: bool,
    /// The leaves.
    pub leaves: bool,
    /// The leaves' wet textures (off: the dry texture).
    pub wet: bool,
    /// The water on the leaves.
    pub water: bool,
    /// The rain streaks.
    pub streaks: bool,
    /// A leaf drawn with a glow over it (the viewer's selection).
    pub selected: Option<usize>,
}

impl Default for Layers {
    fn default() -> Self {
        Self {
            bark: true,
            leaves: true,
            wet: true,
            water: true,
            streaks: true,
            selected: None,
        }
    }
}

/// A wgpu renderer of the GPU preview's frames, headless or for a window.
pub struct GpuPreview {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    targets: Targets,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    texture_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    white: wgpu::BindGroup,
    solid: wgpu::RenderPipeline,
    leaf: wgpu::RenderPipeline,
    water: wgpu::RenderPipeline,
    streak: wgpu::RenderPipeline,
    highlight: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    background: wgpu::RenderPipeline,
    /// Each leaf kind's dry texture, uploaded once.
    dry: Vec<Option<wgpu::BindGroup>>,
    /// The copy into a window's texture, made for its format on first use.
    blit: Option<blit::Blit>,
    /// The last frame's uploads, drawn again while the frame is the same.
    uploaded: Option<Uploaded>,
    /// Each leaf's wet texture, rewritten each frame it is wet.
    wet: Vec<Option<(wgpu::Texture, wgpu::BindGroup)>>,
}

/// What a frame put on the GPU: kept while the same frame is drawn again
/// (a camera moving over a paused simulation, or one slower than the
/// display).
struct Uploaded {
    serial: u64,
    layers: Layers,
    /// Each leaf's mesh, shadow and wet texture.
    leaves: Vec<LeafUpload>,
    solid: Option<wgpu::Buffer>,
    bark_shadow: Option<wgpu::Buffer>,
    water: Option<wgpu::Buffer>,
    streaks: Option<wgpu::Buffer>,
}

type LeafUpload = (
    Option<wgpu::Buffer>,
    Option<wgpu::Buffer>,
    Option<wgpu::BindGroup>,
);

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
        let name = adapter_name(&adapter);
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
                .map_err(|e| GpuError::Device {
                    adapter: name.clone(),
                    reason: e.to_string(),
                })?;
        Ok(Self::with_device(device, queue, name, width, height))
    }

    /// The renderer on a device made elsewhere (the viewer's, which also
    /// presents to its window), for `width` x `height` frames; `adapter`
    /// names the adapter in messages.
    #[must_use]
    pub fn with_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        adapter: String,
        width: u32,
        height: u32,
    ) -> Self {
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
        let highlight = pipeline(
            "fs_highlight",
            TriangleList,
            COLOUR,
            Some(premultiplied),
            // Seen through whatever is in front of it, so a selection is
            // never lost behind a branch.
            Some((false, Always)),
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
        let targets = Targets::new(&device, &texture_layout, &sampler, width, height);
        let mut white_img = RgbaImage::new(1, 1);
        white_img.put_pixel(0, 0, image::Rgba([255; 4]));
        Self {
            white: Self::group_of(&device, &queue, &texture_layout, &sampler, &white_img),
            device,
            queue,
            adapter,
            targets,
            globals,
            globals_group,
            texture_layout,
            sampler,
            solid,
            leaf,
            water,
            streak,
            highlight,
            shadow,
            background,
            dry: Vec::new(),
            blit: None,
            uploaded: None,
            wet: Vec::new(),
        }
    }

    /// The adapter's name and kind (for example llvmpipe, a CPU).
    #[must_use]
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// The size of the frames, pixels.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// Draws `width` x `height` frames from now on (a resized window).
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != self.size() {
            self.targets = Targets::new(
                &self.device,
                &self.texture_layout,
                &self.sampler,
                width,
                height,
            );
        }
    }

    /// Uploads the dry texture of each of the world's leaf kinds (once for
    /// a world; [`GpuPreview::render_frame`] does it when needed).
    pub fn load_leaf_kinds(&mut self, world: &World) {
        self.dry = world
            .templates
            .iter()
            .map(|t| {
                Some(Self::group_of(
                    &self.device,
                    &self.queue,
                    &self.texture_layout,
                    &self.sampler,
                    &t.textures.dry,
                ))
            })
            .collect();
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

    fn buffer(&self, mesh: &frame::Mesh) -> Option<wgpu::Buffer> {
        (mesh.count > 0).then(|| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: None,
                    contents: &mesh.bytes,
                    usage: wgpu::BufferUsages::VERTEX,
                })
        })
    }

    /// Renders the world as it is now from the scene's camera.
    pub fn render_frame(&mut self, world: &World) -> Result<RgbImage, GpuError> {
        if self.dry.len() != world.templates.len() {
            self.load_leaf_kinds(world);
        }
        self.draw(
            &GpuFrame::of(world),
            &ViewCamera::of_scene(world),
            Layers::default(),
        );
        self.read_back()
    }

    /// Draws `layers` of `frame` from `camera` into the renderer's frame (read it with
    /// [`GpuPreview::read_back`], or copy it to a window with
    /// [`GpuPreview::blit`]). The leaf kinds must be loaded
    /// ([`GpuPreview::load_leaf_kinds`]).
    pub fn draw(&mut self, frame: &GpuFrame, camera: &ViewCamera, layers: Layers) {
        let (width, height) = self.size();
        let cam = Camera::looking(camera, frame.bounds, width, height);
        let v4 = |v: DVec3, w: f64| [v.x, v.y, v.z, w];
        let globals: Vec<u8> = [
            v4(cam.eye, 1.0),
            v4(cam.right, 0.0),
            v4(cam.up, 0.0),
            v4(cam.forward, 0.0),
            [cam.tan_h, cam.tan_v, cam.near, frame.floor],
            v4(frame.light, 0.0),
            v4(frame.centre, frame.size),
            [f64::from(width), f64::from(height), 0.0, 0.0],
        ]
        .iter()
        .flatten()
        .flat_map(|&x| (x as f32).to_le_bytes())
        .collect();
        self.queue.write_buffer(&self.globals, 0, &globals);
        if self
            .uploaded
            .as_ref()
            .is_none_or(|u| u.serial != frame.serial || u.layers != layers)
        {
            self.uploaded = Some(self.upload(frame, layers));
        }
        let Some(Uploaded {
            leaves,
            solid: solid_buf,
            bark_shadow: bark_shadow_buf,
            water: water_buf,
            streaks: streak_buf,
            ..
        }) = &self.uploaded
        else {
            return;
        };
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        let mask_view = self
            .targets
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
                pass.draw(0..frame.bark_shadow.count, 0..1);
            }
            for (leaf, (_, shadow, _)) in frame.leaves.iter().zip(leaves) {
                // The outline cuts the shadow, as in the software preview.
                let dry = self.dry.get(leaf.template).and_then(Option::as_ref);
                if let (Some(b), Some(dry)) = (shadow, dry) {
                    pass.set_bind_group(1, dry, &[]);
                    pass.set_vertex_buffer(0, b.slice(..));
                    pass.draw(0..leaf.shadow.count, 0..1);
                }
            }
        }
        let colour_view = self
            .targets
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
                    view: &self.targets.depth,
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
            pass.set_bind_group(1, &self.targets.mask_group, &[]);
            pass.draw(0..3, 0..1);
            if let Some(b) = &solid_buf {
                pass.set_pipeline(&self.solid);
                pass.set_bind_group(1, &self.white, &[]);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..frame.solid.count, 0..1);
            }
            pass.set_pipeline(&self.leaf);
            for (leaf, (mesh, _, wet)) in frame.leaves.iter().zip(leaves) {
                let dry = self.dry.get(leaf.template).and_then(Option::as_ref);
                if let (Some(b), Some(g)) = (mesh, wet.as_ref().or(dry)) {
                    pass.set_bind_group(1, g, &[]);
                    pass.set_vertex_buffer(0, b.slice(..));
                    pass.draw(0..leaf.mesh.count, 0..1);
                }
            }
            pass.set_bind_group(1, &self.white, &[]);
            if let Some(k) = layers.selected
                && let (Some((Some(b), _, _)), Some(leaf)) = (leaves.get(k), frame.leaves.get(k))
                && let Some(dry) = self.dry.get(leaf.template).and_then(Option::as_ref)
            {
                pass.set_pipeline(&self.highlight);
                pass.set_bind_group(1, dry, &[]);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..leaf.mesh.count, 0..1);
                pass.set_bind_group(1, &self.white, &[]);
            }
            if let Some(b) = &water_buf {
                pass.set_pipeline(&self.water);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..frame.water.count, 0..1);
            }
            if let Some(b) = &streak_buf {
                pass.set_pipeline(&self.streak);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..frame.streaks.count, 0..1);
            }
        }
        self.queue.submit([enc.finish()]);
    }

    /// The buffers and wet textures of `layers` of `frame`.
    fn upload(&mut self, frame: &GpuFrame, layers: Layers) -> Uploaded {
        let no_leaves: &[frame::LeafFrame] = &[];
        let shown = if layers.leaves {
            &frame.leaves[..]
        } else {
            no_leaves
        };
        let leaves = shown
            .iter()
            .enumerate()
            .map(|(k, leaf)| {
                let wet = leaf
                    .wet
                    .as_ref()
                    .filter(|_| layers.wet)
                    .map(|img| self.wet_texture(k, img));
                (self.buffer(&leaf.mesh), self.buffer(&leaf.shadow), wet)
            })
            .collect();
        let shown = |on: bool, mesh| if on { self.buffer(mesh) } else { None };
        Uploaded {
            serial: frame.serial,
            layers,
            leaves,
            solid: shown(layers.bark, &frame.solid),
            bark_shadow: shown(layers.bark, &frame.bark_shadow),
            water: shown(layers.water, &frame.water),
            streaks: shown(layers.streaks, &frame.streaks),
        }
    }

    /// Leaf `k`'s wet texture holding `img`: written into the leaf's own
    /// texture, made the first time (and again at a new size), so a frame
    /// makes no new textures.
    fn wet_texture(&mut self, k: usize, img: &RgbaImage) -> wgpu::BindGroup {
        if self.wet.len() <= k {
            self.wet.resize_with(k + 1, || None);
        }
        let size = wgpu::Extent3d {
            width: img.width(),
            height: img.height(),
            depth_or_array_layers: 1,
        };
        if self.wet[k].as_ref().is_none_or(|(t, _)| t.size() != size) {
            let texture = self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("wet leaf"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: COLOUR,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &self.texture_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(
                            &texture.create_view(&wgpu::TextureViewDescriptor::default()),
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&self.sampler),
                    },
                ],
            });
            self.wet[k] = Some((texture, group));
        }
        let (texture, group) = self.wet[k].as_ref().expect("made above");
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            img.as_raw(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * img.width()),
                rows_per_image: Some(img.height()),
            },
            size,
        );
        group.clone()
    }

    /// The last frame drawn, read back from the GPU as an RGB image.
    pub fn read_back(&self) -> Result<RgbImage, GpuError> {
        let Targets {
            width,
            height,
            colour,
            readback,
            ..
        } = &self.targets;
        let (width, height) = (*width, *height);
        let padded = padded_row(width);
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: colour,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let slice = readback.slice(..);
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
        let mut img = RgbImage::new(width, height);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            for y in 0..height {
                let row = &data[(y * padded) as usize..];
                for x in 0..width {
                    let p = &row[(x * 4) as usize..(x * 4 + 3) as usize];
                    img.put_pixel(x, y, Rgb([p[0], p[1], p[2]]));
                }
            }
        }
        readback.unmap();
        Ok(img)
    }

    /// Records into `encoder` a copy of the last frame drawn onto `target`,
    /// a view of a texture of the frame's size in `format` (a window's
    /// surface texture). The pixels' values are copied as they are: give
    /// a view without an sRGB encoding (the frame already holds the
    /// preview's display colours).
    pub fn blit(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
    ) {
        if self.blit.as_ref().is_none_or(|b| b.format != format) {
            self.blit = Some(blit::Blit::new(&self.device, format));
        }
        let view = self
            .targets
            .colour
            .create_view(&wgpu::TextureViewDescriptor::default());
        if let Some(b) = &self.blit {
            b.record(&self.device, encoder, &view, target);
        }
    }
}

/// An adapter's name and kind, for messages.
#[must_use]
pub fn adapter_name(adapter: &wgpu::Adapter) -> String {
    let info = adapter.get_info();
    format!("{} ({:?})", info.name, info.device_type)
}

impl super::FrameRenderer for GpuPreview {
    fn draw(&mut self, world: &World, width: u32, height: u32) -> Result<RgbImage, String> {
        if (width, height) != self.size() {
            let (w, h) = self.size();
            return Err(format!(
                "the GPU preview was started for {w} x {h} frames, not {width} x {height}"
            ));
        }
        self.render_frame(world).map_err(|e| e.to_string())
    }
}
