//! Speed benchmarks: the paper's Table 1 (SPEC.md section 10) and a whole
//! tree. A frame is 1/30 s of simulated time with everything the paper's
//! frame includes: rain, collisions, impacts, the rods (all substeps), the
//! water on the leaves (flow, merging, hanging) and the height, normal and
//! wetness maps of every leaf brought up to date for rendering. Writing
//! files and drawing images are not part of it.

use std::time::Instant;

use serde::Serialize;

use crate::rain::Schedule;
use crate::rod::Integrator;
use crate::scene::builtin::builtin;
use crate::scene::{Preset, Scene};
use crate::world::{StageTimings, World, WorldError};

/// What "drop density" means in every figure of these benchmarks.
pub const DENSITY_DEFINITION: &str = "drop density: raindrops spawned per simulated second over \
     the scene's footprint (its rest bounds seen from above, plus the rain's margin), at a \
     constant rate (Poisson counts per step), sizes from the scene's distribution";

/// The paper's Table 1: scene, leaf texture resolution, frames per second
/// at drop densities 20 and 200 (2.6 GHz dual-core CPU).
pub const TABLE1_PAPER_FPS: [(&str, usize, f64, f64); 9] = [
    ("table1-1", 128, 10.72, 4.16),
    ("table1-1", 256, 5.49, 1.03),
    ("table1-1", 512, 1.43, 0.18),
    ("table1-2", 128, 13.57, 5.28),
    ("table1-2", 256, 5.91, 1.89),
    ("table1-2", 512, 1.52, 0.19),
    ("table1-3", 128, 10.33, 3.59),
    ("table1-3", 256, 4.15, 0.58),
    ("table1-3", 512, 1.07, 0.13),
];

/// The paper's frames per second for a cell of Table 1, if it has one.
#[must_use]
pub fn paper_fps(scene: &str, resolution: usize, density: f64) -> Option<f64> {
    TABLE1_PAPER_FPS
        .iter()
        .find(|c| c.0 == scene && c.1 == resolution)
        .and_then(|c| {
            if density == 20.0 {
                Some(c.2)
            } else if density == 200.0 {
                Some(c.3)
            } else {
                None
            }
        })
}

/// How a frame-rate measurement runs.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameRateOptions {
    /// Simulated seconds run before timing starts (water gathers), s.
    pub warmup_s: f64,
    /// Simulated seconds timed, s.
    pub measure_s: f64,
    /// Preset to run under (default: the scene's own).
    pub preset: Option<Preset>,
    /// Rod integrator (default: the preset's).
    pub integrator: Option<Integrator>,
    /// Steps a frame (default: the scene's, [`Scene::steps_per_frame`]).
    pub steps_per_frame: Option<usize>,
}

impl Default for FrameRateOptions {
    fn default() -> Self {
        Self {
            warmup_s: 2.0,
            measure_s: 8.0,
            preset: None,
            integrator: None,
            steps_per_frame: None,
        }
    }
}

/// One measured frame rate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameRate {
    /// Scene.
    pub scene: String,
    /// Leaf texture resolution (cells a side).
    pub resolution: usize,
    /// Drop density (see [`DENSITY_DEFINITION`]), drops per second.
    pub density: f64,
    /// Leaves.
    pub leaves: usize,
    /// Preset run.
    pub preset: Preset,
    /// Rod integrator run.
    pub integrator: Integrator,
    /// Frames per wall-clock second over the timed window.
    pub fps: f64,
    /// Frames timed.
    pub frames: u64,
    /// Wall time of the timed window, s.
    pub wall_s: f64,
    /// Wall time per frame of each stage of [`World::step`], s.
    pub stages_per_frame: StageTimings,
    /// Rod substeps per frame, mean.
    pub rod_substeps_per_frame: f64,
    /// The rod step actually taken, s: the frame over its mean substeps
    /// (explicit integrators substep below the scene's steps).
    pub rod_dt: f64,
    /// Drops that hit something per frame, mean.
    pub impacts_per_frame: f64,
    /// Drops on the leaves at the end.
    pub drops_on_leaves: usize,
}

/// Sets a scene's leaf texture resolution and a constant drop density.
pub fn configure(scene: &mut Scene, resolution: usize, density: f64) {
    for kind in &mut scene.leaves {
        kind.resolution = resolution;
    }
    let rain = &mut scene.rain;
    rain.enabled = density > 0.0;
    rain.schedule = Some(Schedule::DropCount);
    rain.peak_drops_per_s = density;
    // A normal curve this wide is flat to 1e-20 over any run.
    rain.spread = 1e9;
    rain.perturbation = 0.0;
}

/// Runs `scene` at leaf resolution `resolution` and drop density `density`
/// and times its frames from `warmup_s` to `warmup_s + measure_s`
/// simulated seconds. `progress` hears the simulated time after each
/// frame.
pub fn frame_rate(
    scene: &Scene,
    origin: &str,
    resolution: usize,
    density: f64,
    options: &FrameRateOptions,
    mut progress: impl FnMut(f64),
) -> Result<FrameRate, WorldError> {
    let mut scene = scene.clone();
    configure(&mut scene, resolution, density);
    if let Some(p) = options.preset {
        scene.preset = p;
    }
    if let Some(i) = options.integrator {
        scene.model.integrator = Some(i);
    }
    if let Some(s) = options.steps_per_frame {
        scene.simulation.steps_per_frame = Some(s);
    }
    scene.simulation.duration = options.warmup_s + options.measure_s;
    let mut world = World::build(&scene, origin)?;
    let frame = world.frame_dt();
    while world.time() < options.warmup_s - 0.5 * frame {
        world.step_frame()?;
        progress(world.time());
    }
    world.timings = StageTimings::default();
    let (substeps0, impacts0) = (world.rod_substeps, world.events.impacts);
    let end = options.warmup_s + options.measure_s - 0.5 * frame;
    let mut frames = 0u64;
    let start = Instant::now();
    while world.time() < end {
        world.step_frame()?;
        frames += 1;
        progress(world.time());
    }
    let wall_s = start.elapsed().as_secs_f64();
    let per = |x: f64| x / frames.max(1) as f64;
    let t = world.timings;
    Ok(FrameRate {
        scene: scene.name.clone(),
        resolution,
        density,
        leaves: world.leaves.len(),
        preset: world.model.preset,
        integrator: world.model.integrator,
        fps: frames as f64 / wall_s,
        frames,
        wall_s,
        stages_per_frame: StageTimings {
            rain: per(t.rain),
            collide: per(t.collide),
            impacts: per(t.impacts),
            water: per(t.water),
            forces: per(t.forces),
            integrate: per(t.integrate),
            refit: per(t.refit),
            maps: per(t.maps),
        },
        rod_substeps_per_frame: per((world.rod_substeps - substeps0) as f64),
        rod_dt: frame / per((world.rod_substeps - substeps0) as f64).max(1.0),
        impacts_per_frame: per((world.events.impacts - impacts0) as f64),
        drops_on_leaves: world.leaves.drop_count(),
    })
}

/// A cell of the Table 1 benchmark: the measurement, the paper's figure and
/// the ratio.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table1Cell {
    /// Scene.
    pub scene: String,
    /// Leaf texture resolution.
    pub resolution: usize,
    /// Drop density, drops per second.
    pub density: f64,
    /// Our frames per second.
    pub fps: f64,
    /// The paper's.
    pub paper_fps: Option<f64>,
    /// Ours over the paper's.
    pub ratio: Option<f64>,
    /// The whole measurement.
    pub detail: FrameRate,
}

/// Measures one cell of Table 1.
pub fn table1_cell(
    scene: &str,
    resolution: usize,
    density: f64,
    options: &FrameRateOptions,
    progress: impl FnMut(f64),
) -> Result<Table1Cell, WorldError> {
    let s = builtin(scene)?;
    let r = frame_rate(
        &s,
        &format!("built-in scene {scene}"),
        resolution,
        density,
        options,
        progress,
    )?;
    let paper = paper_fps(scene, resolution, density);
    Ok(Table1Cell {
        scene: scene.to_string(),
        resolution,
        density,
        fps: r.fps,
        paper_fps: paper,
        ratio: paper.map(|p| r.fps / p),
        detail: r,
    })
}

/// The process's peak resident memory so far, bytes (Linux; none
/// elsewhere).
#[must_use]
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The built-in `tree` with `leaves` leaves.
pub fn tree_scene(leaves: usize) -> Result<Scene, WorldError> {
    let mut scene = builtin("tree")?;
    scene.leaves[0].count = leaves;
    Ok(scene)
}
