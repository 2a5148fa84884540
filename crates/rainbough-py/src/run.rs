//! `rainbough.run`: the command line's `run`, from Python. The same
//! library calls in the same order as `rainbough run`: build, claim the
//! output folder (removing what its earlier run wrote), the frame loop with its outputs (summary.json,
//! timings.json, frames, anim.glb, plots), PNG plots and the video through
//! ffmpeg where it is installed, POV-Ray renders on request.

use std::path::PathBuf;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use rainbough::render::pov::Quality;
use rainbough::render::preview::SoftwarePreview;
use rainbough::render::tools;
use rainbough::run::folder::{OutputFolder, RunManifest, RunStatus};
use rainbough::run::plot::PLOTS;
use rainbough::run::{RunOptions, run_in};
use rainbough::world::World as RWorld;

use crate::convert::serde_to_py;
use crate::scene::Scene;
use crate::world::{in_pool, thread_pool};
use crate::{run_error, world_error};

/// Runs `scene` for its duration (or `duration` seconds) and writes what
/// `rainbough run` writes into `out`; returns the summary dict
/// (summary.json). `render`: "preview" (the built-in renderer),
/// "povray" (POV-Ray scenes in pov/, rendered when POV-Ray is installed)
/// or "none"; `video`: make rain.mp4 and rain.gif with ffmpeg.
#[pyfunction]
#[pyo3(signature = (scene, out, duration = None, seed = None, render = "preview", video = true, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scene: &Scene,
    out: PathBuf,
    duration: Option<f64>,
    seed: Option<u64>,
    render: &str,
    video: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (preview, pov) = match render {
        "preview" => (true, false),
        "povray" => (false, true),
        "none" => (false, false),
        _ => {
            return Err(PyValueError::new_err(format!(
                "render = {render:?}: expected \"preview\", \"povray\" or \"none\" \
                 (the GPU preview is the command line's, built with --features gpu)"
            )));
        }
    };
    let mut s = scene.inner.clone();
    if let Some(d) = duration {
        s.simulation.duration = d;
    }
    if let Some(seed) = seed {
        s.simulation.seed = seed;
    }
    let pool = thread_pool(threads)?;
    let origin = scene.origin.clone();
    let mut world = py
        .detach(|| in_pool(pool.as_ref(), || RWorld::build(&s, &origin)))
        .map_err(world_error)?;
    if out.exists() && !out.is_dir() {
        return Err(PyValueError::new_err(format!(
            "output folder {} is a file; give a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(&out).map_err(|e| {
        PyOSError::new_err(format!(
            "output folder {} cannot be written: {e}",
            out.display()
        ))
    })?;
    let manifest = RunManifest::new(&s.name, s.simulation.seed, world.frame_count(), Vec::new());
    let (mut folder, _) =
        OutputFolder::claim(&out, manifest).map_err(|e| PyOSError::new_err(e.to_string()))?;
    let size = (s.camera.width, s.camera.height);
    let options = RunOptions {
        pov,
        preview: preview.then_some(size),
        ..RunOptions::of_scene(&s, out.clone())
    };
    let summary = py
        .detach(|| {
            in_pool(pool.as_ref(), || {
                run_in(
                    &mut world,
                    &mut folder,
                    &options,
                    &mut SoftwarePreview,
                    None,
                    |_, _| std::ops::ControlFlow::Continue(()),
                )
            })
        })
        .map_err(run_error)?
        .summary;
    let tool = |e: tools::ToolError| PyRuntimeError::new_err(e.to_string());
    let io = |e: rainbough::export::ExportError| PyOSError::new_err(e.to_string());
    let ffmpeg = tools::available("ffmpeg");
    let after = py.detach(|| -> PyResult<()> {
        if ffmpeg {
            for name in PLOTS {
                folder
                    .will_write(&format!("plots/{name}.png"))
                    .map_err(io)?;
                let svg = out.join("plots").join(format!("{name}.svg"));
                tools::svg_to_png(&svg, &svg.with_extension("png")).map_err(tool)?;
            }
        }
        let mut first = Some(0);
        if pov {
            for (n, _) in rainbough::render::pov_scenes(&out) {
                folder
                    .will_write(&format!("frames/frame_{n:05}.png"))
                    .map_err(io)?;
            }
            let jobs = std::thread::available_parallelism().map_or(1, usize::from);
            let options = rainbough::render::PovrayOptions {
                jobs,
                width: size.0,
                height: size.1,
                quality: Quality::Draft,
                shard: None,
            };
            let report = rainbough::render::render_frames(&out, options, |_, _| {}, &|| false)
                .map_err(tool)?;
            first = report.first_frame;
        }
        if video && ffmpeg && (preview || pov) {
            folder.will_write("rain.mp4").map_err(io)?;
            folder.will_write("rain.gif").map_err(io)?;
            tools::video(&out, first.unwrap_or(0), s.simulation.frame_rate).map_err(tool)?;
        }
        Ok(())
    });
    let (status, error) = match &after {
        Ok(()) => (RunStatus::Complete, None),
        Err(e) => (RunStatus::Failed, Some(e.to_string())),
    };
    folder
        .finish(status, error)
        .map_err(|e| PyOSError::new_err(e.to_string()))?;
    after?;
    serde_to_py(py, &summary)
}
