//! Running a world frame by frame and writing what it did: the deformed
//! meshes per frame (`frames/frame_NNNNN.obj`), POV-Ray scenes per frame
//! (`pov/`, on request), `summary.json` (deterministic: the same scene and
//! seed give the same bytes), `timings.json` (wall-clock stage timings,
//! which are not), the plots (`plots/*.svg`, [`plot`]) and the animation
//! for other tools: `anim.glb` and `anim.usda` with its `textures/`.

pub mod plot;

use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::export::{ExportError, world_obj, write_atomic};
use crate::scene::ResolvedModel;
use crate::water::{WaterEvents, WaterLedger};
use crate::world::{StageTimings, World, WorldCounts, WorldError};

/// Most worker threads a run or a benchmark may ask for: more than any
/// machine has cores, and few enough that starting them is instant.
pub const MAX_THREADS: u64 = 1024;

/// Most renderer processes (POV-Ray) at once.
pub const MAX_JOBS: u64 = 1024;

/// A node slower than this counts as at rest, m/s: it moves 3 um in a
/// frame at 30 frames per second, far below what a frame can show.
pub const REST_SPEED: f64 = 1e-4;

/// The glTF file a run writes.
pub const GLTF_FILE: &str = "anim.glb";

/// The USD file a run writes.
pub const USD_FILE: &str = "anim.usda";

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The world failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// An output could not be written.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The frame renderer failed.
    #[error("drawing frame {frame} failed: {reason}")]
    Draw {
        /// Frame.
        frame: u64,
        /// Cause.
        reason: String,
    },
}

/// What to write.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Write meshes every this many frames (0: never).
    pub obj_every: usize,
    /// Write a POV-Ray scene of every frame into `pov/`.
    pub pov: bool,
    /// Write the animation as binary glTF (`anim.glb`).
    pub gltf: bool,
    /// Give the glTF's leaves the last frame's wet look
    /// (`output.gltf_wet_textures`).
    pub gltf_wet_textures: bool,
    /// Write the animation as USD text (`anim.usda` and `textures/`).
    pub usd: bool,
    /// Render every frame with the preview renderer into
    /// `frames/frame_NNNNN.png`, at this width and height.
    pub preview: Option<(u32, u32)>,
}

/// One frame's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame number (1 after the first step).
    pub frame: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Kinetic energy of rods and leaves, J.
    pub kinetic_energy: f64,
    /// Largest node speed, m/s.
    pub max_speed: f64,
    /// Displacement of each leaf's apex from its rest position, m.
    pub leaf_tip_displacement: Vec<f64>,
    /// Drops in the air.
    pub drops_in_air: usize,
    /// Drops on leaves (hanging ones included).
    pub drops_on_leaves: usize,
    /// Where the water is, m^3.
    pub ledger: WaterLedger,
}

/// The water a leaf caught and holds, at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeafWaterRecord {
    /// Drops that landed on it.
    pub caught: u64,
    /// Drops on it now, hanging ones included.
    pub drops: usize,
    /// Volume on it now (not hanging), m^3.
    pub on_leaf: f64,
    /// Volume hanging from its edge now, m^3.
    pub hanging: f64,
    /// Cells of its grid that water has wetted (its wet trace).
    pub wet_cells: usize,
}

/// What `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: String,
    /// Model choices.
    pub model: ResolvedModel,
    /// Seed.
    pub seed: u64,
    /// Counts.
    pub counts: WorldCounts,
    /// Warnings about the scene.
    pub warnings: Vec<String>,
    /// Where the water is at the end, m^3.
    pub ledger: WaterLedger,
    /// Largest relative imbalance of the ledger over the frames,
    /// `|spawned - held| / spawned`.
    pub ledger_max_residual: f64,
    /// Counts of drops and events.
    pub events: WaterEvents,
    /// The largest mass that hung from a leaf edge, kg.
    pub largest_hanging_mass_kg: f64,
    /// Per leaf, the water it caught and holds at the end.
    pub leaf_water: Vec<LeafWaterRecord>,
    /// Frames simulated.
    pub frames: u64,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Speed below which a node counts as at rest, m/s.
    pub rest_speed_m_s: f64,
    /// Time from which every node stayed slower than `rest_speed_m_s` to
    /// the end, s; none if it never settled.
    pub settled_at_s: Option<f64>,
    /// Per frame.
    pub history: Vec<FrameRecord>,
    /// The interchange files the run wrote into its folder (`anim.glb`,
    /// `anim.usda`), as the scene's `[output]` asked.
    #[serde(default)]
    pub interchange: Vec<String>,
}

/// What `timings.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunTimings {
    /// Wall time of the whole run, s.
    pub wall_s: f64,
    /// Per stage of `World::step`, s.
    pub stages: StageTimings,
    /// Frames per wall second (simulation only, output excluded).
    pub frames_per_second: f64,
    /// Frames the preview renderer drew and wrote per wall second, if it ran.
    pub preview_frames_per_second: Option<f64>,
}

/// The figures of a run as it goes: a [`FrameRecord`] after each frame,
/// and the [`RunSummary`] of the frames so far. [`run`] keeps one, and so
/// can a script that steps a world itself (the Python package does), so
/// both give the same summary for the same scene and seed.
#[derive(Clone, Debug)]
pub struct RunRecorder {
    /// Each leaf apex when the recorder was made (the rest pose, if made
    /// before the first step), m.
    rest_apices: Vec<DVec3>,
    history: Vec<FrameRecord>,
}

impl RunRecorder {
    /// Starts recording `world`; its leaf apices now are the rest positions
    /// that tip displacements are measured from.
    #[must_use]
    pub fn new(world: &World) -> Self {
        Self {
            rest_apices: world.leaf_apices(),
            history: Vec::with_capacity(world.frame_count() as usize),
        }
    }

    /// Each leaf apex's distance from its rest position now, m.
    #[must_use]
    pub fn leaf_tip_displacement(&self, world: &World) -> Vec<f64> {
        world
            .leaf_apices()
            .iter()
            .zip(&self.rest_apices)
            .map(|(a, b)| (*a - *b).length())
            .collect()
    }

    /// Records the frame `world` has just stepped.
    pub fn record(&mut self, world: &World) {
        self.history.push(FrameRecord {
            frame: world.frame,
            time: world.time(),
            kinetic_energy: world.kinetic_energy(),
            max_speed: world.max_speed(),
            leaf_tip_displacement: self.leaf_tip_displacement(world),
            drops_in_air: world.rain.drops.len(),
            drops_on_leaves: world.leaves.drop_count(),
            ledger: world.ledger,
        });
    }

    /// The frames recorded so far.
    #[must_use]
    pub fn history(&self) -> &[FrameRecord] {
        &self.history
    }

    /// The summary of the frames recorded so far.
    #[must_use]
    pub fn summary(&self, world: &World) -> RunSummary {
        self.clone().into_summary(world)
    }

    /// The summary of the frames recorded, taking the history.
    #[must_use]
    pub fn into_summary(self, world: &World) -> RunSummary {
        let history = self.history;
        let settled_at_s = {
            let mut at = None;
            for rec in history.iter().rev() {
                if rec.max_speed < REST_SPEED {
                    at = Some(rec.time);
                } else {
                    break;
                }
            }
            at
        };
        RunSummary {
            scene: world.scene.name.clone(),
            model: world.model.clone(),
            seed: world.scene.simulation.seed,
            counts: world.counts(),
            warnings: world.warnings.clone(),
            ledger: world.ledger,
            ledger_max_residual: history
                .iter()
                .map(|r| r.ledger.relative_residual().abs())
                .fold(0.0, f64::max),
            events: world.events,
            largest_hanging_mass_kg: world.largest_hanging_mass,
            leaf_water: world
                .leaves
                .waters()
                .iter()
                .zip(world.leaves.caught_counts())
                .map(|(w, c)| LeafWaterRecord {
                    caught: *c,
                    drops: w.drops.len(),
                    on_leaf: w.volume_on_leaf(),
                    hanging: w.volume_hanging(),
                    wet_cells: w.traced_cells(),
                })
                .collect(),
            frames: world.frame,
            sim_time: world.time(),
            rest_speed_m_s: REST_SPEED,
            settled_at_s,
            history,
            interchange: Vec::new(),
        }
    }
}

/// Removes the per-frame files an earlier run left in `out_dir`
/// (`frames/frame_NNNNN.obj` and `.png`, `pov/frame_NNNNN.pov` and the leaf
/// textures in `pov/tex/`), so the folder shows only this run's frames.
/// Other files are left alone.
pub fn clear_frames(out_dir: &std::path::Path) -> Result<(), ExportError> {
    let numbered = |name: &str, prefix: &str, suffixes: &[&str]| {
        name.strip_prefix(prefix).is_some_and(|r| {
            suffixes.iter().any(|s| {
                r.strip_suffix(s).is_some_and(|d| {
                    let d = d.rsplit('_').next().unwrap_or(d);
                    !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())
                })
            })
        })
    };
    for (sub, prefix, suffixes) in [
        ("frames", "frame_", &[".obj", ".png"][..]),
        ("pov", "frame_", &[".pov"][..]),
        ("pov/tex", "leaf_", &[".png"][..]),
        ("pov/tex", "kind_", &["_dry.png"][..]),
    ] {
        let dir = out_dir.join(sub);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let ours = if prefix == "kind_" {
                name.starts_with("kind_") && name.ends_with("_dry.png")
            } else {
                numbered(&name, prefix, suffixes)
            };
            if ours {
                std::fs::remove_file(entry.path()).map_err(|reason| ExportError {
                    path: entry.path().display().to_string(),
                    reason,
                })?;
            }
        }
    }
    Ok(())
}

/// Runs the world for its scene's duration; `progress(frame, total)` is
/// called after each frame.
pub fn run(
    world: &mut World,
    options: &RunOptions,
    progress: impl FnMut(u64, u64),
) -> Result<(RunSummary, RunTimings), RunError> {
    run_with(
        world,
        options,
        &mut crate::render::preview::SoftwarePreview,
        progress,
    )
}

/// [`run`], drawing the frames (when `options.preview` asks for them) with
/// `renderer`, for example the GPU preview.
pub fn run_with(
    world: &mut World,
    options: &RunOptions,
    renderer: &mut dyn crate::render::FrameRenderer,
    mut progress: impl FnMut(u64, u64),
) -> Result<(RunSummary, RunTimings), RunError> {
    let total = world.frame_count();
    let mut recorder = RunRecorder::new(world);
    let start = Instant::now();
    let mut sim_wall = 0.0;
    let frames_dir = options.out_dir.join("frames");
    if options.pov {
        // Frame 0: the rest pose before the first step.
        crate::render::pov::write_frame(world, &options.out_dir.join("pov"))?;
    }
    let animate = options.gltf || options.usd;
    let mut animation = crate::export::recording::Recording::new(options.usd);
    if animate {
        animation.record(world);
    }
    let mut preview_wall = 0.0;
    let mut previewed = 0u64;
    let mut preview = |world: &World| -> Result<(), RunError> {
        if let Some((w, h)) = options.preview {
            let t = Instant::now();
            let path = frames_dir.join(format!("frame_{:05}.png", world.frame));
            let img = renderer
                .draw(world, w, h)
                .map_err(|reason| RunError::Draw {
                    frame: world.frame,
                    reason,
                })?;
            crate::render::preview::write_image(&img, &path)?;
            preview_wall += t.elapsed().as_secs_f64();
            previewed += 1;
        }
        Ok(())
    };
    preview(world)?;
    for _ in 0..total {
        let t = Instant::now();
        world.step_frame()?;
        sim_wall += t.elapsed().as_secs_f64();
        recorder.record(world);
        if options.pov {
            crate::render::pov::write_frame(world, &options.out_dir.join("pov"))?;
        }
        if animate {
            animation.record(world);
        }
        preview(world)?;
        if options.obj_every > 0 && world.frame % options.obj_every as u64 == 0 {
            let path = frames_dir.join(format!("frame_{:05}.obj", world.frame));
            write_atomic(&path, world_obj(world).as_bytes())?;
        }
        progress(world.frame, total);
    }
    let mut summary = recorder.into_summary(world);
    if options.gltf {
        summary.interchange.push(GLTF_FILE.into());
    }
    if options.usd {
        summary.interchange.push(USD_FILE.into());
    }
    let timings = RunTimings {
        wall_s: start.elapsed().as_secs_f64(),
        stages: world.timings,
        frames_per_second: total as f64 / sim_wall.max(f64::MIN_POSITIVE),
        preview_frames_per_second: (previewed > 0)
            .then(|| previewed as f64 / preview_wall.max(f64::MIN_POSITIVE)),
    };
    let json = serde_json::to_string_pretty(&summary).expect("summaries serialise");
    write_atomic(&options.out_dir.join("summary.json"), json.as_bytes())?;
    let json = serde_json::to_string_pretty(&timings).expect("timings serialise");
    write_atomic(&options.out_dir.join("timings.json"), json.as_bytes())?;
    plot::write_plots(&summary, &options.out_dir.join("plots"))?;
    if options.gltf {
        crate::export::gltf::write_glb(
            world,
            &animation,
            options.gltf_wet_textures,
            &options.out_dir.join(GLTF_FILE),
        )?;
    }
    if options.usd {
        crate::export::usd::write_usda(world, &animation, &options.out_dir, USD_FILE)?;
    }
    Ok((summary, timings))
}
