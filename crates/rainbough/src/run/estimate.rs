//! What a run will take: its peak memory and the bytes it will write, from
//! the built world and what the run is asked to write.
//!
//! Both are models with measured constants (bytes per vertex of each
//! format, per pixel of each picture, per frame of each record), so that
//! a user can see before a long run whether it fits. Checked against
//! measured runs of three differently shaped scenes (`tests/estimate.rs`
//! in the command line's tests): the default branch, the 1,000-leaf tree
//! and 20 leaves of 74,000 mesh vertices each; each figure within a
//! factor of 2. Memory is the peak of the largest process of the run:
//! rainbough itself or one of the tools it starts (ffmpeg for the video
//! and the plot PNGs, POV-Ray), which is what `time -v` reports as the
//! run's maximum resident set.

use serde::{Deserialize, Serialize};

use super::RunOptions;
use crate::world::{World, WorldCounts};

/// A run's expected peak memory and disk use.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Peak resident memory of the largest process of the run, bytes.
    pub memory_bytes: u64,
    /// Bytes of every file the run writes.
    pub disk_bytes: u64,
    /// The disk bytes by output, largest first.
    pub disk_parts: Vec<(String, u64)>,
}

/// What a run writes beyond its [`RunOptions`]: the video (`Some` with the
/// frame size when made) and whether ffmpeg makes PNG copies of the plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extras {
    /// rain.mp4 and rain.gif from frames of this size.
    pub video: Option<(u32, u32)>,
    /// PNG copies of the plots.
    pub plot_pngs: bool,
    /// POV-Ray renders the scenes into frames of this size.
    pub povray: Option<(u32, u32)>,
}

const MIB: f64 = 1024.0 * 1024.0;

/// Bytes of an OBJ line per vertex (`v` and `vt`) and the face line for
/// `vertices` vertices (indices of about log10 V + 0.5 digits, twice).
fn obj_bytes(vertices: f64, faces: f64) -> f64 {
    let digits = vertices.max(1.0).log10() + 0.5;
    vertices * (30.0 + 21.0) + faces * (6.0 + 6.0 * digits)
}

impl Extras {
    /// What `rainbough run` makes by default besides its [`RunOptions`]:
    /// the video of the preview frames at `size`, the plot PNGs.
    #[must_use]
    pub fn default_run(size: (u32, u32)) -> Self {
        Self {
            video: Some(size),
            plot_pngs: true,
            povray: None,
        }
    }
}

/// The estimate for `world` run with `options` and `extras`.
#[must_use]
pub fn estimate(world: &World, options: &RunOptions, extras: Extras) -> Estimate {
    estimate_with(world, &world.counts(), options, extras)
}

/// The estimate of what `rainbough run` does with the scene's defaults:
/// preview frames at the camera's size, their video, the scene's outputs.
#[must_use]
pub fn default_run(world: &World) -> Estimate {
    let cam = &world.scene.camera;
    let size = (cam.width, cam.height);
    let options = RunOptions {
        preview: Some(size),
        ..RunOptions::of_scene(&world.scene, std::path::PathBuf::new())
    };
    estimate_with(world, &world.counts(), &options, Extras::default_run(size))
}

fn estimate_with(world: &World, c: &WorldCounts, options: &RunOptions, extras: Extras) -> Estimate {
    let frames = world.frame_count() as f64;
    let leaves = c.leaves as f64;
    let (bark_v, bark_f) = (
        (world.bark.vertex_count() + world.foliage.vertex_count()) as f64,
        (world.bark.triangle_count() + world.foliage.triangle_count()) as f64,
    );
    let (leaf_v, leaf_f) = (c.vertices as f64 - bark_v, c.facets as f64 - bark_f);
    let (all_v, all_f) = (c.vertices as f64, c.facets as f64);
    let joints = (c.rings + c.leaves) as f64;
    let mut parts: Vec<(String, f64)> = Vec::new();
    // Per frame.
    if options.obj_every > 0 {
        let n = (frames / options.obj_every as f64).floor();
        parts.push(("frames/*.obj".into(), n * obj_bytes(all_v, all_f)));
    }
    let picture = options.preview.or(extras.povray);
    if let Some((w, h)) = picture {
        // Measured: 0.10 B a pixel (default branch, 800 x 600), 0.39 (the
        // tree, which fills more of the frame).
        let fill = if leaves > 100.0 { 0.4 } else { 0.12 };
        parts.push((
            "frames/*.png".into(),
            (frames + 1.0) * f64::from(w) * f64::from(h) * fill,
        ));
    }
    let textures: f64 = world
        .templates
        .iter()
        .map(|t| (t.params.resolution * t.params.resolution) as f64)
        .sum();
    if options.pov {
        // mesh2 text: vertices, normals, uvs, faces; the water caps add
        // about 25 kB a wet leaf; every wet leaf writes its texture each
        // frame (about 1.4 bytes a texel as PNG), here taken as all.
        let per_texel = textures / world.templates.len().max(1) as f64;
        parts.push((
            "pov/".into(),
            (frames + 1.0) * (all_v * 105.0 + all_f * 20.0 + leaves * (25e3 + 1.4 * per_texel)),
        ));
    }
    if options.gltf {
        parts.push((
            "anim.glb".into(),
            leaf_v * 73.0
                + leaf_f * 12.0
                + bark_v * 56.0
                + bark_f * 12.0
                + (frames + 1.0) * joints * 28.0
                + textures * 2.0,
        ));
    }
    if options.usd {
        parts.push((
            "anim.usda + textures/".into(),
            leaf_v * 60.0
                + leaf_f * 22.0
                + (frames + 1.0) * (bark_v * 36.0 + joints * 110.0)
                + textures * 2.0,
        ));
    }
    // The records: 150 bytes and one displacement per leaf a frame.
    parts.push((
        "summary.json".into(),
        4e3 + frames * (700.0 + leaves * 22.0),
    ));
    parts.push((
        "plots/".into(),
        30e3 + frames * (200.0 + leaves * 60.0) * if extras.plot_pngs { 1.3 } else { 1.0 },
    ));
    if let Some((w, h)) = extras.video {
        // Measured: H.264 about 0.007 B a pixel a frame; the GIF about
        // 12 kB a frame at 15 frames per second and 400 pixels wide.
        let px = f64::from(w) * f64::from(h);
        parts.push(("rain.mp4".into(), frames * px * 0.007));
        parts.push(("rain.gif".into(), frames * 0.5 * 12e3));
    }
    let disk: f64 = parts.iter().map(|p| p.1).sum();
    // Memory of rainbough itself: the world (its meshes twice over, the
    // textures, the rods and their factorisation), what accumulates (the
    // records, the animation), the pictures, and the largest file, built
    // in memory before it is written.
    // Leaves of a kind share one mesh; only the files hold every leaf's.
    let (kind_v, kind_f) = world.templates.iter().fold((0.0, 0.0), |(v, f), t| {
        (
            v + t.mesh.vertex_count() as f64,
            f + t.mesh.triangle_count() as f64,
        )
    });
    let world_bytes = 8.0 * MIB
        + (bark_v + kind_v) * 160.0
        + (bark_f + kind_f) * 90.0
        + textures * 40.0
        + c.nodes as f64 * 1500.0
        + c.springs as f64 * 200.0
        + leaves * 4e3;
    let records = frames * (300.0 + leaves * 16.0)
        + if options.gltf || options.usd {
            (frames + 1.0) * (joints * 56.0 + if options.usd { bark_v * 24.0 } else { 0.0 })
        } else {
            0.0
        };
    let pictures = picture.map_or(0.0, |(w, h)| f64::from(w) * f64::from(h) * 24.0);
    let largest_file = parts
        .iter()
        .filter(|p| {
            matches!(
                p.0.as_str(),
                "anim.glb" | "anim.usda + textures/" | "summary.json"
            )
        })
        .map(|p| p.1)
        .chain(options.obj_every.gt(&0).then(|| obj_bytes(all_v, all_f)))
        .fold(0.0, f64::max);
    // Text and buffers grow by doubling, and a copy is made as they grow:
    // up to 2.5 times the file at once.
    let own = world_bytes + records + pictures + 2.5 * largest_file;
    // The tools: ffmpeg's H.264 encoder (measured 71, 183 and 365 MiB at
    // 320 x 240, 800 x 600 and 1600 x 1200), its SVG decoder (66 MiB);
    // POV-Ray holds the scene's meshes.
    let ffmpeg_video = extras.video.map_or(0.0, |(w, h)| {
        60.0 * MIB + 160.0 * f64::from(w) * f64::from(h)
    });
    let ffmpeg_svg = if extras.plot_pngs { 66.0 * MIB } else { 0.0 };
    let povray = extras
        .povray
        .map_or(0.0, |_| 30.0 * MIB + all_v * 200.0 + all_f * 60.0);
    let memory = own.max(ffmpeg_video).max(ffmpeg_svg).max(povray);
    parts.sort_by(|a, b| b.1.total_cmp(&a.1));
    Estimate {
        memory_bytes: memory as u64,
        disk_bytes: disk as u64,
        disk_parts: parts.into_iter().map(|(n, b)| (n, b as u64)).collect(),
    }
}
