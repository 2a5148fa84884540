//! `rainbough.run`: the command line's `run`, from Python. The same
//! library calls in the same order as `rainbough run`: build, clear the
//! old frames, the frame loop with its outputs (summary.json,
//! timings.json, frames, anim.glb, plots), PNG plots and the video through
//! ffmpeg where it is installed, POV-Ray renders on request.

use std::path::PathBuf;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use rainbough::render::pov::Quality;
use rainbough::render::preview::SoftwarePreview;
use rainbough::render::tools;
use rainbough::run::{RunOptions, clear_frames, run_with};
use rainbough::scene::UsdFormat;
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
    clear_frames(&out).map_err(|e| PyOSError::new_err(e.to_string()))?;
    let size = (s.camera.width, s.camera.height);
    let options = RunOptions {
        out_dir: out.clone(),
        obj_every: s.output.obj_every,
        pov,
        gltf: s.output.gltf,
        gltf_wet_textures: s.output.gltf_wet_textures,
        usd: s.output.usd != UsdFormat::Off,
        preview: preview.then_some(size),
    };
    let (summary, _timings) = py
        .detach(|| {
            in_pool(pool.as_ref(), || {
                run_with(&mut world, &options, &mut SoftwarePreview, |_, _| {})
            })
        })
        .map_err(run_error)?;
    let tool = |e: tools::ToolError| PyRuntimeError::new_err(e.to_string());
    let ffmpeg = tools::available("ffmpeg");
    py.detach(|| -> PyResult<()> {
        if ffmpeg {
            for name in ["tip_displacement", "ledger", "drops_on_leaves"] {
                let svg = out.join("plots").join(format!("{name}.svg"));
                tools::svg_to_png(&svg, &svg.with_extension("png")).map_err(tool)?;
            }
        }
        let mut first = Some(0);
        if pov {
            let jobs = std::thread::available_parallelism().map_or(1, usize::from);
            let report = rainbough::render::render_frames(
                &out,
                jobs,
                size.0,
                size.1,
                Quality::Draft,
                |_, _| {},
            )
            .map_err(tool)?;
            first = report.first_frame;
        }
        if video && ffmpeg && (preview || pov) {
            tools::video(&out, first.unwrap_or(0), s.simulation.frame_rate).map_err(tool)?;
        }
        Ok(())
    })?;
    serde_to_py(py, &summary)
}
