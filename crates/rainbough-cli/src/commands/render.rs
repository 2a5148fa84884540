//! `rainbough render`: POV-Ray scenes into frames, frames into video.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use rainbough::render::{PovrayOptions, Shard, tools};
use rainbough::run::folder::{OutputFolder, RunStatus, read_manifest};
use rainbough::scene::CameraSection;

use crate::args::{EngineArg, PictureArgs, RenderArgs, check_size};
use crate::bad_input;
use crate::output::progress_bar;

pub fn render(args: &RenderArgs) -> anyhow::Result<()> {
    if !args.out.join("pov").is_dir() {
        return Err(bad_input(format!(
            "{} has no pov/ folder: make one with `rainbough run --render povray --out {}`",
            args.out.display(),
            args.out.display()
        )));
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(bad_input(format!(
            "--fps {}: expected a rate > 0",
            args.fps
        )));
    }
    let EngineArg::Povray = args.engine;
    let camera = CameraSection::default();
    let size = args.pictures.size((camera.width, camera.height))?;
    // A run's folder: refuse one whose simulation has not finished, and
    // put what this command writes into its manifest.
    let mut folder = match read_manifest(&args.out) {
        Ok(Some(m)) => {
            if matches!(m.status, RunStatus::Running | RunStatus::Interrupted) {
                return Err(bad_input(format!(
                    "the run in {} stopped at frame {} of {} (status {}): finish it with \
                     `rainbough resume {}` first",
                    args.out.display(),
                    m.frames_done,
                    m.frames_total,
                    m.status.name(),
                    args.out.display()
                )));
            }
            Some(OutputFolder::adopt(&args.out).map_err(|e| bad_input(e.to_string()))?)
        }
        Ok(None) => None,
        Err(e) => return Err(bad_input(e.to_string())),
    };
    if let Some(folder) = &mut folder {
        for (n, _) in rainbough::render::pov_scenes(&args.out) {
            folder.will_write(&format!("frames/frame_{n:05}.png"))?;
        }
        if !args.pictures.no_video {
            folder.will_write("rain.mp4")?;
            folder.will_write("rain.gif")?;
        }
    }
    let stop = super::run::stop_on_signals()?;
    let result = render_and_video(
        &args.out,
        &args.pictures,
        size,
        args.fps,
        args.quiet,
        &stop,
        args.shard,
    );
    if let Some(folder) = &mut folder {
        if args.shard.is_some() {
            // Other shards share the folder: list, do not tidy.
            folder.save()?;
        } else {
            folder.close()?;
        }
    }
    result
}

/// Renders the POV-Ray scenes in `out_dir`/pov/ at `size`, then the video.
pub fn render_and_video(
    out_dir: &Path,
    pictures: &PictureArgs,
    size: (u32, u32),
    fps: f64,
    quiet: bool,
    stop: &AtomicBool,
    shard: Option<Shard>,
) -> anyhow::Result<()> {
    check_size(size)?;
    let (width, height) = size;
    let quality = pictures.quality;
    let jobs = pictures.jobs();
    let bar = progress_bar(
        rainbough::render::pov_scenes(out_dir).len() as u64,
        "povray {bar:40} frame {pos}/{len}  {per_sec}  eta {eta}",
        quiet,
    );
    let stopped = || stop.load(Ordering::SeqCst);
    let options = PovrayOptions {
        jobs,
        width,
        height,
        quality,
        shard,
    };
    let report = rainbough::render::render_frames(
        out_dir,
        options,
        |d, _| bar.set_position(d as u64),
        &stopped,
    )
    .with_context(|| {
        format!(
            "rendering {} (the scenes are in {}/pov/; `rainbough render {}` renders them once POV-Ray is there)",
            out_dir.display(),
            out_dir.display(),
            out_dir.display()
        )
    })?;
    bar.finish_and_clear();
    if stopped() {
        return Err(anyhow::Error::new(super::run::Interrupted(format!(
            "interrupted: {} frames rendered, POV-Ray stopped; `rainbough render {}` renders the rest",
            report.rendered,
            out_dir.display()
        ))));
    }
    for w in &report.warnings {
        eprintln!("povray warning: {w}");
    }
    if !quiet {
        let share = shard.map_or(String::new(), |s| format!("shard {s}: "));
        eprintln!(
            "povray: {share}{} frames rendered at {width} x {height} ({} quality, {:.2} s per frame with {jobs} jobs), {} already there; frames in {}/frames/",
            report.rendered,
            quality.name(),
            report.seconds_per_frame,
            report.skipped,
            out_dir.display()
        );
    }
    if pictures.no_video {
        return Ok(());
    }
    if shard.is_some() && !rainbough::render::all_frames_rendered(out_dir) {
        if !quiet {
            eprintln!(
                "other shards' frames are still to come: the shard that finishes last (or \
                 `rainbough render {}`) makes the video",
                out_dir.display()
            );
        }
        return Ok(());
    }
    make_video(out_dir, report.first_frame.unwrap_or(0), fps, quiet)
}

/// rain.mp4 and rain.gif from frames/, or a note on how to get them.
pub fn make_video(out_dir: &Path, first: u64, fps: f64, quiet: bool) -> anyhow::Result<()> {
    if !tools::available("ffmpeg") {
        eprintln!(
            "no video: ffmpeg is not installed (on Debian or Ubuntu: apt-get install ffmpeg); the frames are in {}/frames/",
            out_dir.display()
        );
        return Ok(());
    }
    let made = tools::video(out_dir, first, fps)?;
    if !quiet {
        for m in made {
            eprintln!("wrote {}", m.display());
        }
    }
    Ok(())
}
