//! `rainbough run`: simulate a scene and write what it makes.

use std::path::Path;

use anyhow::Context as _;
use rainbough::render::FrameRenderer;
use rainbough::render::preview::SoftwarePreview;
use rainbough::render::tools;
use rainbough::run::{RunOptions, RunSummary, RunTimings};
use rainbough::scene::UsdFormat;

use super::render::{make_video, render_and_video};
use super::{build_world, load_scene, set_threads};
use crate::args::{RenderArg, RunArgs};
use crate::bad_input;
use crate::output::progress_bar;

/// The plots that get PNG copies.
const PLOTS: [&str; 3] = ["tip_displacement", "ledger", "drops_on_leaves"];

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    set_threads(args.threads)?;
    let render = args.render;
    let (mut scene, origin) = load_scene(&args.scene)?;
    if let Some(d) = args.duration {
        scene.simulation.duration = d;
    }
    if let Some(s) = args.seed {
        scene.simulation.seed = s;
    }
    let mut world = build_world(&scene, &origin)?;
    // --out is relative to the working directory; the scene's output.dir to
    // the scene file's folder.
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| scene.base_dir.join(&scene.output.dir));
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(bad_input(format!(
            "output folder {} is a file; give a folder",
            out_dir.display()
        )));
    }
    let size = args
        .pictures
        .size((scene.camera.width, scene.camera.height))?;
    check_writable(&out_dir)?;
    rainbough::run::clear_frames(&out_dir)?;
    let mut renderer = frame_renderer(render, size, args.quiet)?;
    let drawn = match render {
        RenderArg::Preview => true,
        RenderArg::Gpu => renderer.is_some(),
        RenderArg::Povray | RenderArg::None => false,
    };
    let options = RunOptions {
        out_dir: out_dir.clone(),
        obj_every: scene.output.obj_every,
        pov: render == RenderArg::Povray,
        gltf: scene.output.gltf,
        gltf_wet_textures: scene.output.gltf_wet_textures,
        usd: scene.output.usd != UsdFormat::Off,
        preview: drawn.then_some(size),
    };
    let bar = progress_bar(
        world.frame_count(),
        "{bar:40} frame {pos}/{len}  {per_sec}  eta {eta}  {msg}",
        args.quiet,
    );
    let frame_dt = world.frame_dt();
    let mut software = SoftwarePreview;
    let draw: &mut dyn FrameRenderer = match renderer.as_mut() {
        Some(r) => r.as_mut(),
        None => &mut software,
    };
    let (summary, timings) = rainbough::run::run_with(&mut world, &options, draw, |frame, _| {
        bar.set_position(frame);
        bar.set_message(format!("t = {:.2} s", frame as f64 * frame_dt));
    })
    .with_context(|| format!("running {origin}"))?;
    bar.finish_and_clear();
    if !args.quiet {
        report(&summary, &timings, &out_dir);
    }
    // PNG copies of the plots, through ffmpeg's SVG decoder.
    if tools::available("ffmpeg") {
        for name in PLOTS {
            let svg = out_dir.join("plots").join(format!("{name}.svg"));
            tools::svg_to_png(&svg, &svg.with_extension("png"))?;
        }
    } else if !args.quiet {
        eprintln!("note: the plots are SVG only; PNG copies need ffmpeg (apt-get install ffmpeg)");
    }
    if let Some(fps) = timings.preview_frames_per_second
        && !args.quiet
    {
        eprintln!(
            "preview: {} frames at {} x {} in frames/, {fps:.1} frames per second",
            summary.frames + 1,
            size.0,
            size.1
        );
    }
    let frame_rate = scene.simulation.frame_rate;
    match render {
        RenderArg::Povray => {
            render_and_video(&out_dir, &args.pictures, size, frame_rate, args.quiet)
        }
        RenderArg::Preview | RenderArg::Gpu if drawn && !args.pictures.no_video => {
            make_video(&out_dir, 0, frame_rate, args.quiet)
        }
        _ => Ok(()),
    }
}

/// An output folder that cannot be written is an error before the run.
fn check_writable(out_dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out_dir)
        .and_then(|()| {
            let probe = out_dir.join(".rainbough-write-test");
            std::fs::write(&probe, b"")?;
            std::fs::remove_file(&probe)
        })
        .map_err(|e| {
            bad_input(format!(
                "output folder {} cannot be written: {e}",
                out_dir.display()
            ))
        })
}

/// What the run did, on stderr.
fn report(summary: &RunSummary, timings: &RunTimings, out_dir: &Path) {
    let c = &summary.counts;
    eprintln!(
        "{}: {} frames ({:.2} s simulated) in {:.2} s, {:.1} frames/s; {} rods, {} leaves",
        summary.scene,
        summary.frames,
        summary.sim_time,
        timings.wall_s,
        timings.frames_per_second,
        c.rods,
        c.leaves
    );
    let (l, e) = (&summary.ledger, &summary.events);
    eprintln!(
        "rain: {} drops spawned ({:.3} mL), {} landed on leaves ({:.3} mL), {} splashed off wood, {} fell below, {} in the air",
        e.spawned,
        l.spawned * 1e6,
        e.landed,
        l.on_leaves * 1e6,
        e.splashed,
        e.fallen,
        summary.history.last().map_or(0, |h| h.drops_in_air)
    );
    match summary.settled_at_s {
        Some(t) => eprintln!(
            "at rest (every node below {} m/s) from t = {t:.2} s",
            summary.rest_speed_m_s
        ),
        None => eprintln!(
            "still moving at the end (a node above {} m/s)",
            summary.rest_speed_m_s
        ),
    }
    eprintln!(
        "wrote {}/summary.json, timings.json, frames/ and plots/",
        out_dir.display()
    );
}

/// The GPU preview for `--render gpu`: none (after saying why, with
/// everything else still written) when no Vulkan adapter answers; bad
/// input in a build without the `gpu` feature.
fn frame_renderer(
    render: RenderArg,
    size: (u32, u32),
    quiet: bool,
) -> anyhow::Result<Option<Box<dyn FrameRenderer>>> {
    if render != RenderArg::Gpu {
        return Ok(None);
    }
    #[cfg(feature = "gpu")]
    {
        match rainbough::render::gpu::GpuPreview::new(size.0, size.1) {
            Ok(gpu) => {
                if !quiet {
                    eprintln!("gpu preview on {}", gpu.adapter());
                }
                Ok(Some(Box::new(gpu)))
            }
            Err(e) => {
                eprintln!("warning: {e}; frames/ stays empty, everything else is written");
                Ok(None)
            }
        }
    }
    #[cfg(not(feature = "gpu"))]
    {
        let _ = (size, quiet);
        Err(bad_input(
            "--render gpu: this rainbough was built without the GPU preview; build it with \
             `cargo build --release --features gpu` (it needs a Vulkan driver: a GPU's, or \
             Mesa's software one, apt-get install mesa-vulkan-drivers), or use --render preview",
        ))
    }
}
