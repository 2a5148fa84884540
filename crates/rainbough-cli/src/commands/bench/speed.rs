//! `rainbough bench table1` and `bench tree`: frames per second.

use anyhow::Context as _;
use rainbough::bench::speed::{
    DENSITY_DEFINITION, FrameRate, FrameRateOptions, TABLE1_PAPER_FPS, Table1Cell, frame_rate,
    peak_memory_bytes, table1_cell, tree_scene,
};
use rainbough::leaf::{MAX_RESOLUTION, MIN_RESOLUTION};
use rainbough::rod::Integrator;
use rainbough::scene::{MAX_LEAVES, Preset};
use rainbough::world::StageTimings;
use serde::Serialize;

use crate::args::{Table1Bench, TreeBench, WindowArgs};
use crate::bad_input;
use crate::commands::{on_pool, set_threads};
use crate::output::{set_simulated, simulated_bar};

/// The timing window, the preset, and the worker threads started.
fn window(w: &WindowArgs, preset: Option<Preset>) -> anyhow::Result<FrameRateOptions> {
    let options = FrameRateOptions {
        preset,
        ..FrameRateOptions::try_from(w)?
    };
    set_threads(w.threads)?;
    Ok(options)
}

fn stage_line(t: &StageTimings) -> String {
    format!(
        "rain {:.3}, collide {:.3}, impacts {:.3}, water {:.3}, forces {:.3}, rods {:.3}, refit {:.3}, maps {:.3} ms",
        t.rain * 1e3,
        t.collide * 1e3,
        t.impacts * 1e3,
        t.water * 1e3,
        t.forces * 1e3,
        t.integrate * 1e3,
        t.refit * 1e3,
        t.maps * 1e3
    )
}

/// One cell of the `bench table1` JSON: the cell and the parts of its
/// detail that the table shows.
#[derive(Serialize)]
struct CellReport<'a> {
    scene: &'a str,
    resolution: usize,
    density: f64,
    fps: f64,
    paper_fps: Option<f64>,
    ratio: Option<f64>,
    integrator: Integrator,
    rod_substeps_per_frame: f64,
    rod_dt: f64,
    stages_per_frame_s: &'a StageTimings,
}

impl<'a> From<&'a Table1Cell> for CellReport<'a> {
    fn from(c: &'a Table1Cell) -> Self {
        Self {
            scene: &c.scene,
            resolution: c.resolution,
            density: c.density,
            fps: c.fps,
            paper_fps: c.paper_fps,
            ratio: c.ratio,
            integrator: c.detail.integrator,
            rod_substeps_per_frame: c.detail.rod_substeps_per_frame,
            rod_dt: c.detail.rod_dt,
            stages_per_frame_s: &c.detail.stages_per_frame,
        }
    }
}

/// The JSON line of `bench table1`.
#[derive(Serialize)]
struct Table1Report<'a> {
    cells: Vec<CellReport<'a>>,
    threads: usize,
    preset: Preset,
    definition: &'static str,
}

pub fn table1(args: &Table1Bench) -> anyhow::Result<()> {
    for s in &args.scenes {
        if !TABLE1_PAPER_FPS.iter().any(|c| c.0 == s) {
            return Err(bad_input(format!(
                "--scenes: no Table 1 scene {s:?} (expected table1-1, table1-2 or table1-3)"
            )));
        }
    }
    for &r in &args.resolutions {
        if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&r) {
            return Err(bad_input(format!(
                "--resolutions: {r} is outside {MIN_RESOLUTION}..={MAX_RESOLUTION}"
            )));
        }
    }
    for &d in &args.densities {
        if !(d.is_finite() && d >= 0.0) {
            return Err(bad_input(format!(
                "--densities: {d} is not a rate >= 0 drops per second"
            )));
        }
    }
    let options = window(&args.window, Some(args.preset))?;
    let threads = rayon::current_num_threads();
    let (from, to) = (options.warmup_s, options.warmup_s + options.measure_s);
    out!(
        "Table 1, {} preset, {threads} threads; {DENSITY_DEFINITION}",
        args.preset.name()
    );
    out!("frames of 1/30 s timed from simulated second {from} to {to}");
    out!(
        "{:<9} {:>5} {:>7} {:>10} {:>9} {:>8} {:>9}",
        "scene",
        "res",
        "density",
        "fps",
        "paper",
        "ratio",
        "substeps"
    );
    let mut cells = Vec::new();
    for scene in &args.scenes {
        for &res in &args.resolutions {
            for &density in &args.densities {
                let bar = simulated_bar(to, &format!("{scene} {res} {density}"));
                let cell = on_pool(|| {
                    table1_cell(scene, res, density, &options, |t| {
                        set_simulated(&bar, t);
                    })
                })
                .with_context(|| {
                    format!("Table 1 cell {scene}, resolution {res}, density {density}")
                })?;
                bar.finish_and_clear();
                out!(
                    "{:<9} {:>5} {:>7} {:>10.1} {:>9} {:>8} {:>9.0}",
                    cell.scene,
                    cell.resolution,
                    cell.density,
                    cell.fps,
                    cell.paper_fps.map_or("-".into(), |p| format!("{p:.2}")),
                    cell.ratio.map_or("-".into(), |r| format!("{r:.0}x")),
                    cell.detail.rod_substeps_per_frame
                );
                out!(
                    "    per frame: {}",
                    stage_line(&cell.detail.stages_per_frame)
                );
                cells.push(cell);
            }
        }
    }
    if args.window.json {
        crate::output::json(&Table1Report {
            cells: cells.iter().map(CellReport::from).collect(),
            threads,
            preset: args.preset,
            definition: DENSITY_DEFINITION,
        });
    }
    Ok(())
}

/// The JSON line of `bench tree`.
#[derive(Serialize)]
struct TreeReport<'a> {
    #[serde(flatten)]
    result: &'a FrameRate,
    peak_memory_bytes: Option<u64>,
    threads: usize,
    definition: &'static str,
}

pub fn tree(args: &TreeBench) -> anyhow::Result<()> {
    if args.leaves == 0 || args.leaves > MAX_LEAVES {
        return Err(bad_input(format!(
            "--leaves {}: expected 1 to {MAX_LEAVES}",
            args.leaves
        )));
    }
    if !(args.density.is_finite() && args.density >= 0.0) {
        return Err(bad_input(format!(
            "--density {}: expected drops per second >= 0",
            args.density
        )));
    }
    if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&args.resolution) {
        return Err(bad_input(format!(
            "--resolution {}: expected {MIN_RESOLUTION}..={MAX_RESOLUTION}",
            args.resolution
        )));
    }
    let options = window(&args.window, args.preset)?;
    let scene = tree_scene(args.leaves)?;
    let (from, to) = (options.warmup_s, options.warmup_s + options.measure_s);
    let bar = simulated_bar(to, "tree");
    let r = on_pool(|| {
        frame_rate(
            &scene,
            "built-in scene tree",
            args.resolution,
            args.density,
            &options,
            |t| set_simulated(&bar, t),
        )
    })
    .context("tree benchmark")?;
    bar.finish_and_clear();
    let peak = peak_memory_bytes();
    let threads = rayon::current_num_threads();
    out!(
        "tree: {} leaves at {} cells a side, {} drops per second, {} preset, {}, {threads} threads",
        r.leaves,
        r.resolution,
        r.density,
        r.preset.name(),
        r.integrator.name()
    );
    out!("  {DENSITY_DEFINITION}");
    out!(
        "  {:.1} frames per second ({} frames of 1/30 s in {:.2} s, simulated seconds {from} to {to})",
        r.fps,
        r.frames,
        r.wall_s
    );
    out!(
        "  peak memory {}",
        peak.map_or("unknown".into(), |b| format!(
            "{:.1} MiB",
            b as f64 / (1 << 20) as f64
        ))
    );
    out!("  per frame: {}", stage_line(&r.stages_per_frame));
    out!(
        "  {:.1} impacts per frame, {} drops on leaves at the end, {:.0} rod substeps per frame",
        r.impacts_per_frame,
        r.drops_on_leaves,
        r.rod_substeps_per_frame
    );
    if args.window.json {
        crate::output::json(&TreeReport {
            result: &r,
            peak_memory_bytes: peak,
            threads,
            definition: DENSITY_DEFINITION,
        });
    }
    Ok(())
}
