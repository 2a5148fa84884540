//! Rendering: POV-Ray 3.7 scenes of each frame ([`pov`]), the `povray`
//! and `ffmpeg` tools that turn them into frames and video ([`tools`]).

/// Draws frames of a world: the software preview, or the GPU preview.
pub trait FrameRenderer {
    /// The world as it is now, `width` x `height`.
    fn draw(
        &mut self,
        world: &crate::world::World,
        width: u32,
        height: u32,
    ) -> Result<image::RgbImage, String>;
}

pub mod frame;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod pov;
pub mod preview;
pub mod tools;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

pub use frame::{FrameScene, ViewCamera, WaterLook};
use pov::Quality;
use tools::ToolError;

/// The narrowest or lowest picture the renderers draw, pixels (the scene's
/// `camera.width` and `camera.height` have the same range).
pub const MIN_PIXELS: u32 = 16;
/// The widest or tallest picture the renderers draw, pixels.
pub const MAX_PIXELS: u32 = 16384;

/// A share of a render for one of several workers: the frames whose
/// place in the sorted list of scenes is `index` modulo `count` (so shares
/// do not depend on what is already rendered), written `K/N` with `K` from
/// 1 to `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which share, from 0.
    pub index: usize,
    /// Of how many.
    pub count: usize,
}

/// Most shares a render may be split into.
pub const MAX_SHARDS: usize = 100_000;

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad =
            || format!("{s:?}: expected K/N, the K-th of N shares, 1 <= K <= N <= {MAX_SHARDS}");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if !(1..=n).contains(&k) || n > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Self {
            index: k - 1,
            count: n,
        })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

/// How [`render_frames`] runs POV-Ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PovrayOptions {
    /// POV-Ray processes at once.
    pub jobs: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Draft or final.
    pub quality: Quality,
    /// Only this share of the frames (all without).
    pub shard: Option<Shard>,
}

/// What [`render_frames`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderReport {
    /// Frames rendered now.
    pub rendered: usize,
    /// Frames that already had their image (a resumed render).
    pub skipped: usize,
    /// Wall seconds per rendered frame (all jobs together).
    pub seconds_per_frame: f64,
    /// POV-Ray's warnings about the scenes, with their frame.
    pub warnings: Vec<String>,
    /// Number of the first frame.
    pub first_frame: Option<u64>,
}

/// Whether every scene in `out_dir/pov/` has its frame in `frames/`.
#[must_use]
pub fn all_frames_rendered(out_dir: &Path) -> bool {
    let frames = out_dir.join("frames");
    pov_scenes(out_dir)
        .iter()
        .all(|(n, _)| frames.join(format!("frame_{n:05}.png")).exists())
}

/// The `pov/frame_NNNNN.pov` scenes in `out_dir`, by frame number.
pub fn pov_scenes(out_dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut out: Vec<(u64, PathBuf)> = std::fs::read_dir(out_dir.join("pov"))
        .map(|entries| {
            entries
                .flatten()
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let n = name.strip_prefix("frame_")?.strip_suffix(".pov")?;
                    Some((n.parse().ok()?, e.path()))
                })
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// Renders every `pov/frame_NNNNN.pov` of `out_dir` (of the options'
/// shard) that has no `frames/frame_NNNNN.png` yet with POV-Ray, `jobs` at
/// a time;
/// `progress(done, total)` is called as frames finish. Stops at the first
/// frame POV-Ray fails on, naming it; when `stop()` turns true, starts no
/// more frames and stops the POV-Ray processes running (their frames are
/// left unrendered, for the next render).
pub fn render_frames(
    out_dir: &Path,
    options: PovrayOptions,
    progress: impl Fn(usize, usize) + Sync,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<RenderReport, ToolError> {
    let PovrayOptions {
        jobs,
        width,
        height,
        quality,
        shard,
    } = options;
    let scenes = pov_scenes(out_dir);
    let frames = out_dir.join("frames");
    let mine: Vec<&(u64, PathBuf)> = scenes
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| i % s.count == s.index))
        .map(|(_, s)| s)
        .collect();
    let todo: Vec<&(u64, PathBuf)> = mine
        .iter()
        .copied()
        .filter(|(n, _)| !frames.join(format!("frame_{n:05}.png")).exists())
        .collect();
    let mut report = RenderReport {
        skipped: mine.len() - todo.len(),
        first_frame: scenes.first().map(|s| s.0),
        ..RenderReport::default()
    };
    if todo.is_empty() {
        return Ok(report);
    }
    if !tools::available("povray") {
        return Err(ToolError::Missing {
            program: "povray",
            package: "povray",
        });
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let failure: Mutex<Option<ToolError>> = Mutex::new(None);
    let warnings: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= todo.len() || failure.lock().expect("no poison").is_some() || stop() {
                        return;
                    }
                    let (n, scene) = todo[k];
                    let png = frames.join(format!("frame_{n:05}.png"));
                    match tools::povray(scene, &png, width, height, quality, stop) {
                        Ok(r) => {
                            warnings
                                .lock()
                                .expect("no poison")
                                .extend(r.warnings.into_iter().map(|w| format!("frame {n}: {w}")));
                            let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                            progress(d, todo.len());
                        }
                        Err(_) if stop() => return,
                        Err(e) => {
                            failure.lock().expect("no poison").get_or_insert(e);
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("no poison") {
        return Err(e);
    }
    report.rendered = done.into_inner();
    report.seconds_per_frame = start.elapsed().as_secs_f64() / report.rendered.max(1) as f64;
    report.warnings = warnings.into_inner().expect("no poison");
    Ok(report)
}
