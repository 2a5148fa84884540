//! `rainbough run`: simulate a scene and write what it makes.

use std::ops::ControlFlow;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use clap::Parser as _;
use rainbough::render::FrameRenderer;
use rainbough::render::preview::SoftwarePreview;
use rainbough::render::tools;
use rainbough::run::checkpoint::{CHECKPOINT_FILE, Checkpoint};
use rainbough::run::estimate::{Extras, estimate};
use rainbough::run::folder::{
    FolderError, MANIFEST_FILE, OutputFolder, RunManifest, RunStatus, read_manifest,
};
use rainbough::run::plot::PLOTS;
use rainbough::run::{RunOptions, RunSummary, RunTimings};
use rainbough::world::World;

use super::render::{make_video, render_and_video};
use super::{build_world, load_scene, on_pool, set_threads};
use crate::args::{Cli, Command, RenderArg, ResumeArgs, RunArgs};
use crate::bad_input;
use crate::output::{bytes, progress_bar};

/// Exit code of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT, as
/// shells report it).
pub const INTERRUPTED_EXIT: u8 = 130;

/// A run stopped by Ctrl-C or SIGTERM after writing what it simulated.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// Ctrl-C and SIGTERM set the returned flag; the run stops after the
/// frame it is on. A second one while the flag is set ends the process at
/// once with [`INTERRUPTED_EXIT`].
pub fn stop_on_signals() -> anyhow::Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as the previous signal
        // left it.
        signal_hook::flag::register_conditional_shutdown(
            signal,
            i32::from(INTERRUPTED_EXIT),
            Arc::clone(&flag),
        )
        .context("cannot watch for Ctrl-C")?;
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .context("cannot watch for Ctrl-C")?;
    }
    Ok(flag)
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    if args.export_only && args.render != RenderArg::Povray {
        return Err(bad_input(
            "--export-only writes POV-Ray scenes without rendering them: give --render povray",
        ));
    }
    let stop = stop_on_signals()?;
    set_threads(args.threads)?;
    let (mut scene, origin) = load_scene(&args.scene)?;
    if let Some(d) = args.duration {
        scene.simulation.duration = d;
    }
    if let Some(s) = args.seed {
        scene.simulation.seed = s;
    }
    let world = build_world(&scene, &origin)?;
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
    check_writable(&out_dir)?;
    check_estimates(&world, args, &out_dir)?;
    let manifest = RunManifest::new(
        &scene.name,
        scene.simulation.seed,
        world.frame_count(),
        std::env::args().skip(1).collect(),
    );
    let (folder, earlier) = OutputFolder::claim(&out_dir, manifest).map_err(folder_error)?;
    if let Some(m) = earlier
        && !args.quiet
        && !m.files.is_empty()
    {
        eprintln!(
            "replaced the earlier run in {} ({}, {}; {} files)",
            out_dir.display(),
            m.scene,
            m.status.name(),
            m.files.len()
        );
    }
    on_pool(|| go(world, folder, args, &origin, None, &stop))
}

pub fn resume(args: &ResumeArgs) -> anyhow::Result<()> {
    let stop = stop_on_signals()?;
    let out = &args.out;
    let manifest = read_manifest(out).map_err(folder_error)?.ok_or_else(|| {
        bad_input(format!(
            "{} holds no run (no {MANIFEST_FILE}); start one with `rainbough run --out {}`",
            out.display(),
            out.display()
        ))
    })?;
    match manifest.status {
        RunStatus::Running | RunStatus::Interrupted => {}
        RunStatus::Complete => {
            return Err(bad_input(format!(
                "the run in {} is complete ({} frames); nothing to resume",
                out.display(),
                manifest.frames_done
            )));
        }
        RunStatus::Failed => {
            return Err(bad_input(format!(
                "the run in {} failed ({}); resuming would fail again: fix the scene and run it again",
                out.display(),
                manifest.error.as_deref().unwrap_or("no reason recorded")
            )));
        }
    }
    let path = out.join(CHECKPOINT_FILE);
    if !path.exists() {
        return Err(bad_input(format!(
            "{} has no {CHECKPOINT_FILE}: the run stopped before its first checkpoint              (output.checkpoint_every); run it again",
            out.display()
        )));
    }
    let checkpoint = Checkpoint::read(&path).map_err(|e| bad_input(e.to_string()))?;
    // The rendering options are the original command's; the scene is the
    // checkpoint's (overrides applied).
    let mut argv = vec!["rainbough".to_string()];
    argv.extend(manifest.command.iter().cloned());
    let Ok(Cli {
        command: Command::Run(mut run_args),
    }) = Cli::try_parse_from(&argv)
    else {
        return Err(bad_input(format!(
            "{}: its command {:?} is not a `rainbough run`",
            out.join(MANIFEST_FILE).display(),
            manifest.command.join(" ")
        )));
    };
    run_args.out = Some(out.clone());
    run_args.quiet |= args.quiet;
    set_threads(run_args.threads)?;
    let origin = format!("the run in {}", out.display());
    let scene = checkpoint
        .scene(&origin)
        .map_err(|e| bad_input(e.to_string()))?;
    let world = build_world(&scene, &origin)?;
    let folder = OutputFolder::reopen(out).map_err(folder_error)?;
    if !run_args.quiet {
        eprintln!(
            "resuming {} at frame {} of {} (t = {:.2} s)",
            scene.name,
            checkpoint.world.frame(),
            world.frame_count(),
            checkpoint.world.frame() as f64 * world.frame_dt()
        );
    }
    on_pool(|| go(world, folder, &run_args, &origin, Some(checkpoint), &stop))
}

/// The frames of a run and what the command makes of them afterwards
/// (plot PNGs, POV-Ray frames, the video), from the start or a checkpoint.
fn go(
    mut world: World,
    mut folder: OutputFolder,
    args: &RunArgs,
    origin: &str,
    resume: Option<Checkpoint>,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let render = args.render;
    let scene = world.scene.clone();
    let out_dir = folder.dir().to_path_buf();
    let size = args
        .pictures
        .size((scene.camera.width, scene.camera.height))?;
    let mut renderer = frame_renderer(render, size, args.quiet)?;
    let drawn = match render {
        RenderArg::Preview => true,
        RenderArg::Gpu => renderer.is_some(),
        RenderArg::Povray | RenderArg::None => false,
    };
    let options = run_options(render, &scene, &out_dir, drawn.then_some(size));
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
    let outcome = rainbough::run::run_in(
        &mut world,
        &mut folder,
        &options,
        draw,
        resume,
        |frame, _| {
            bar.set_position(frame);
            bar.set_message(format!("t = {:.2} s", frame as f64 * frame_dt));
            if stop.load(Ordering::SeqCst) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )
    .with_context(|| format!("running {origin}"))?;
    bar.finish_and_clear();
    let (summary, timings) = (&outcome.summary, &outcome.timings);
    if outcome.status == RunStatus::Interrupted {
        folder
            .finish(RunStatus::Interrupted, None)
            .map_err(folder_error)?;
        return Err(anyhow::Error::new(Interrupted(format!(
            "interrupted at frame {} of {} (t = {:.2} s): wrote {}/summary.json (status \"interrupted\"), \
             timings.json, plots/, the animation and {CHECKPOINT_FILE}; go on with `rainbough resume {}`",
            summary.frames,
            world.frame_count(),
            summary.sim_time,
            out_dir.display(),
            out_dir.display()
        ))));
    }
    if !args.quiet {
        report(summary, timings, &out_dir);
        if let Some(fps) = timings.preview_frames_per_second {
            eprintln!(
                "preview: {} frames at {} x {} in frames/, {fps:.1} frames per second",
                summary.frames + 1,
                size.0,
                size.1
            );
        }
    }
    let after = afterwards(&mut folder, args, &scene, size, drawn, summary.frames, stop);
    match &after {
        Ok(()) => folder.finish(RunStatus::Complete, None),
        Err(e) => folder.finish(RunStatus::Failed, Some(format!("{e:#}"))),
    }
    .map_err(folder_error)?;
    after
}

/// What the command makes after the simulation: plot PNGs, the POV-Ray
/// frames, the video. Every file is in the folder's manifest before it is
/// written.
fn afterwards(
    folder: &mut OutputFolder,
    args: &RunArgs,
    scene: &rainbough::scene::Scene,
    size: (u32, u32),
    drawn: bool,
    frames: u64,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let out_dir = folder.dir().to_path_buf();
    let render = args.render;
    // PNG copies of the plots, through ffmpeg's SVG decoder.
    if tools::available("ffmpeg") {
        for name in PLOTS {
            folder.will_write(&format!("plots/{name}.png"))?;
            let svg = out_dir.join("plots").join(format!("{name}.svg"));
            tools::svg_to_png(&svg, &svg.with_extension("png"))?;
        }
    } else if !args.quiet {
        eprintln!("note: the plots are SVG only; PNG copies need ffmpeg (apt-get install ffmpeg)");
    }
    let video = !args.pictures.no_video && !args.export_only;
    if video {
        folder.will_write("rain.mp4")?;
        folder.will_write("rain.gif")?;
    }
    let frame_rate = scene.simulation.frame_rate;
    match render {
        RenderArg::Povray if args.export_only => {
            if !args.quiet {
                eprintln!(
                    "wrote {} POV-Ray scenes into {}/pov/; render them with `rainbough render {}`, \
                     or split over N workers with `rainbough render {} --shard K/N`",
                    frames + 1,
                    out_dir.display(),
                    out_dir.display(),
                    out_dir.display()
                );
            }
            Ok(())
        }
        RenderArg::Povray => {
            for (n, _) in rainbough::render::pov_scenes(&out_dir) {
                folder.will_write(&format!("frames/frame_{n:05}.png"))?;
            }
            folder.save()?;
            render_and_video(
                &out_dir,
                &args.pictures,
                size,
                frame_rate,
                args.quiet,
                stop,
                None,
            )
        }
        RenderArg::Preview | RenderArg::Gpu if drawn && video => {
            make_video(&out_dir, 0, frame_rate, args.quiet)
        }
        _ => Ok(()),
    }
}

/// What the run writes: the scene's outputs, POV-Ray scenes for
/// `--render povray`, preview frames of `preview` size.
fn run_options(
    render: RenderArg,
    scene: &rainbough::scene::Scene,
    out_dir: &Path,
    preview: Option<(u32, u32)>,
) -> RunOptions {
    RunOptions {
        pov: render == RenderArg::Povray,
        preview,
        ..RunOptions::of_scene(scene, out_dir.to_path_buf())
    }
}

/// Above this many bytes a run says how much it will write.
const WARN_DISK_BYTES: u64 = 10_000_000_000;

/// Says what the run will take; refuses a run whose outputs would not fit
/// on the output folder's file system.
fn check_estimates(world: &World, args: &RunArgs, out_dir: &Path) -> anyhow::Result<()> {
    let scene = &world.scene;
    let size = args
        .pictures
        .size((scene.camera.width, scene.camera.height))?;
    let render = args.render;
    let drawn = matches!(render, RenderArg::Preview | RenderArg::Gpu);
    let options = run_options(render, scene, out_dir, drawn.then_some(size));
    let extras = Extras {
        video: (render != RenderArg::None && !args.pictures.no_video).then_some(size),
        plot_pngs: tools::available("ffmpeg"),
        povray: (render == RenderArg::Povray).then_some(size),
    };
    let e = estimate(world, &options, extras);
    let largest = e
        .disk_parts
        .iter()
        .take(3)
        .map(|(name, b)| format!("{name} {}", bytes(*b)))
        .collect::<Vec<_>>()
        .join(", ");
    let change = "output.obj_every (0: no meshes), the leaves' mesh_rows and mesh_cols, \
                  simulation.duration or --duration, --render none";
    if let Ok(free) = fs4::available_space(out_dir)
        && e.disk_bytes > free
    {
        return Err(bad_input(format!(
            "this run would write about {} ({largest}) but {} has {} free; make it smaller: {change}",
            bytes(e.disk_bytes),
            out_dir.display(),
            bytes(free)
        )));
    }
    if e.disk_bytes > WARN_DISK_BYTES {
        eprintln!(
            "warning: this run will write about {} ({largest}); to write less, change {change}",
            bytes(e.disk_bytes)
        );
    }
    if !args.quiet {
        eprintln!(
            "estimates: peak memory {:.0} MiB, disk {} ({largest})",
            e.memory_bytes as f64 / f64::from(1 << 20),
            bytes(e.disk_bytes)
        );
    }
    Ok(())
}

/// A manifest or checkpoint problem is bad input (exit 2); a folder that
/// cannot be written is a failure.
fn folder_error(e: FolderError) -> anyhow::Error {
    match e {
        FolderError::Manifest { .. } => bad_input(e.to_string()),
        FolderError::Io(_) => anyhow::Error::new(e),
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
