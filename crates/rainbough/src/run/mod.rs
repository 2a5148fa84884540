//! Running a world frame by frame and writing what it did: the deformed
//! meshes per frame (`frames/frame_NNNNN.obj`), POV-Ray scenes per frame
//! (`pov/`, on request), `summary.json` (deterministic: the same scene and
//! seed give the same bytes), `timings.json` (wall-clock stage timings,
//! which are not), the plots (`plots/*.svg`, [`plot`]) and the animation
//! for other tools: `anim.glb` and `anim.usda` with its `textures/`.

pub mod checkpoint;
pub mod estimate;
pub mod folder;
pub mod plot;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::export::recording::Recording;
use crate::export::world_obj;
use crate::files::ExportError;
use crate::scene::ResolvedModel;
use crate::water::{WaterEvents, WaterLedger};
use crate::world::{StageTimings, World, WorldCounts, WorldError};
use checkpoint::{CHECKPOINT_FILE, Checkpoint};
use folder::{FolderError, OutputFolder, RunManifest, RunStatus};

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
    /// The output folder's manifest is not one of ours.
    #[error(transparent)]
    Folder(#[from] FolderError),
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
    /// Save a checkpoint every this many simulated seconds (and at an
    /// interrupt); 0 never (`output.checkpoint_every`).
    pub checkpoint_every: f64,
}

impl RunOptions {
    /// What the scene's `[output]` asks for, into `out_dir`, without
    /// pictures or POV-Ray scenes.
    #[must_use]
    pub fn of_scene(scene: &crate::scene::Scene, out_dir: PathBuf) -> Self {
        let o = &scene.output;
        Self {
            out_dir,
            obj_every: o.obj_every,
            pov: false,
            gltf: o.gltf,
            gltf_wet_textures: o.gltf_wet_textures,
            usd: o.usd != crate::scene::UsdFormat::Off,
            preview: None,
            checkpoint_every: o.checkpoint_every,
        }
    }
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
    /// How the run ended: complete, interrupted (the figures describe the
    /// frames simulated) or failed (`error` says why).
    #[serde(default)]
    pub status: RunStatus,
    /// Why the run failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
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
#[derive(Clone, Debug, Serialize, Deserialize)]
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
            status: RunStatus::Complete,
            error: None,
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

/// How a run ended, and what it wrote.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Complete, or interrupted.
    pub status: RunStatus,
    /// What `summary.json` holds.
    pub summary: RunSummary,
    /// What `timings.json` holds.
    pub timings: RunTimings,
}

/// Runs the world for its scene's duration into `options.out_dir`, which
/// it claims ([`OutputFolder::claim`]); `progress(frame, total)` is called
/// after each frame.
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
    let manifest = RunManifest::new(
        &world.scene.name,
        world.scene.simulation.seed,
        world.frame_count(),
        Vec::new(),
    );
    let (mut folder, _) = OutputFolder::claim(&options.out_dir, manifest)?;
    let outcome = run_in(world, &mut folder, options, renderer, None, |f, t| {
        progress(f, t);
        ControlFlow::Continue(())
    })?;
    folder.finish(outcome.status, None)?;
    Ok((outcome.summary, outcome.timings))
}

/// The frames of a run, into a claimed (or reopened) `folder`: from the
/// start, or from `resume`, a checkpoint of the same scene (the world must
/// be built from [`Checkpoint::scene`]). After each frame,
/// `progress(frame, total)` says whether to go on: on `Break` the run
/// stops there as interrupted, writing its summary (status
/// "interrupted"), timings, plots, animation and a checkpoint to resume
/// from. A failure of the world writes a summary with status "failed" and
/// the error, and ends the folder as failed. The caller ends the folder
/// ([`OutputFolder::finish`]) after what it writes itself.
pub fn run_in(
    world: &mut World,
    folder: &mut OutputFolder,
    options: &RunOptions,
    renderer: &mut dyn crate::render::FrameRenderer,
    resume: Option<Checkpoint>,
    mut progress: impl FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<RunOutcome, RunError> {
    let total = world.frame_count();
    let start = Instant::now();
    let mut frames = Frames {
        options,
        renderer,
        preview_wall: 0.0,
        previewed: 0,
    };
    let animate = options.gltf || options.usd;
    let (mut recorder, mut animation) = match resume {
        Some(cp) => {
            world.restore(cp.world).map_err(|reason| {
                RunError::Folder(FolderError::Manifest {
                    path: folder.path(CHECKPOINT_FILE).display().to_string(),
                    reason: format!("does not fit the scene: {reason}"),
                })
            })?;
            (cp.recorder, cp.animation)
        }
        None => {
            let recorder = RunRecorder::new(world);
            let mut animation = Recording::new(options.usd);
            if animate {
                animation.record(world);
            }
            // Frame 0: the rest pose before the first step.
            frames.write(world, folder)?;
            (recorder, animation)
        }
    };
    let checkpoint_frames = (options.checkpoint_every > 0.0)
        .then(|| ((options.checkpoint_every / world.frame_dt()).round() as u64).max(1));
    let mut sim_wall = 0.0;
    let mut stepped = 0u64;
    let mut status = RunStatus::Complete;
    while world.frame < total {
        let t = Instant::now();
        if let Err(e) = world.step_frame() {
            let mut summary = recorder.into_summary(world);
            summary.status = RunStatus::Failed;
            summary.error = Some(e.to_string());
            write_json(folder, "summary.json", &summary)?;
            folder.finish(RunStatus::Failed, Some(e.to_string()))?;
            return Err(e.into());
        }
        sim_wall += t.elapsed().as_secs_f64();
        stepped += 1;
        recorder.record(world);
        if animate {
            animation.record(world);
        }
        frames.write(world, folder)?;
        folder.set_frames_done(world.frame);
        let stop = progress(world.frame, total).is_break() && world.frame < total;
        if stop || checkpoint_frames.is_some_and(|n| world.frame % n == 0 && world.frame < total) {
            save_checkpoint(world, folder, &recorder, &animation)?;
        }
        if stop {
            status = RunStatus::Interrupted;
            break;
        }
    }
    let mut summary = recorder.into_summary(world);
    summary.status = status;
    if options.gltf {
        summary.interchange.push(GLTF_FILE.into());
    }
    if options.usd {
        summary.interchange.push(USD_FILE.into());
    }
    let timings = RunTimings {
        wall_s: start.elapsed().as_secs_f64(),
        stages: world.timings,
        frames_per_second: stepped as f64 / sim_wall.max(f64::MIN_POSITIVE),
        preview_frames_per_second: (frames.previewed > 0)
            .then(|| frames.previewed as f64 / frames.preview_wall.max(f64::MIN_POSITIVE)),
    };
    write_json(folder, "summary.json", &summary)?;
    write_json(folder, "timings.json", &timings)?;
    for name in plot::PLOTS {
        folder.will_write(&format!("plots/{name}.svg"))?;
    }
    plot::write_plots(&summary, &folder.path("plots"))?;
    if options.gltf {
        let path = folder.path(GLTF_FILE);
        folder.will_write(GLTF_FILE)?;
        crate::export::gltf::write_glb(world, &animation, options.gltf_wet_textures, &path)?;
    }
    if options.usd {
        let dir = folder.dir().to_path_buf();
        crate::export::usd::write_usda(world, &animation, &dir, USD_FILE, &mut |p| {
            folder.will_write_path(p)
        })?;
    }
    if status == RunStatus::Complete {
        remove_checkpoint(folder)?;
    }
    folder.save()?;
    Ok(RunOutcome {
        status,
        summary,
        timings,
    })
}

/// The per-frame files: POV-Ray scenes, preview pictures, meshes.
struct Frames<'a> {
    options: &'a RunOptions,
    renderer: &'a mut dyn crate::render::FrameRenderer,
    preview_wall: f64,
    previewed: u64,
}

impl Frames<'_> {
    fn write(&mut self, world: &World, folder: &mut OutputFolder) -> Result<(), RunError> {
        let frame = world.frame;
        if self.options.pov {
            let dir = folder.path("pov");
            crate::render::pov::write_frame(world, &dir, &mut |p| folder.will_write_path(p))?;
        }
        if let Some((w, h)) = self.options.preview {
            let t = Instant::now();
            let name = format!("frames/frame_{frame:05}.png");
            let img = self
                .renderer
                .draw(world, w, h)
                .map_err(|reason| RunError::Draw { frame, reason })?;
            folder.will_write(&name)?;
            crate::render::preview::write_image(&img, &folder.path(&name))?;
            self.preview_wall += t.elapsed().as_secs_f64();
            self.previewed += 1;
        }
        let every = self.options.obj_every as u64;
        if every > 0 && frame > 0 && frame % every == 0 {
            let name = format!("frames/frame_{frame:05}.obj");
            folder.write(&name, world_obj(world).as_bytes())?;
        }
        Ok(())
    }
}

fn write_json(
    folder: &mut OutputFolder,
    name: &str,
    value: &impl Serialize,
) -> Result<(), ExportError> {
    let json = serde_json::to_string_pretty(value).expect("results serialise");
    folder.write(name, json.as_bytes())
}

/// Saves the run's state to `checkpoint.bin`, atomically.
fn save_checkpoint(
    world: &World,
    folder: &mut OutputFolder,
    recorder: &RunRecorder,
    animation: &Recording,
) -> Result<(), RunError> {
    let cp = Checkpoint {
        scene_toml: world.scene.to_toml(),
        base_dir: absolute(&world.scene.base_dir),
        world: world.state(),
        recorder: recorder.clone(),
        animation: animation.clone(),
    };
    folder.write(CHECKPOINT_FILE, &cp.to_bytes())?;
    folder.save()?;
    Ok(())
}

fn remove_checkpoint(folder: &OutputFolder) -> Result<(), ExportError> {
    let path = folder.path(CHECKPOINT_FILE);
    match std::fs::remove_file(&path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(reason) => Err(ExportError {
            path: path.display().to_string(),
            reason,
        }),
    }
}

/// `path` from the root, so a resume from another working folder finds the
/// scene's meshes.
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}
