//! The `rainbough` Python module: scenes, worlds stepped frame by frame
//! with numpy views of their state, and the command line's run. A thin
//! layer over the library: it converts arguments and results and maps
//! errors; nothing physical is computed here. `python/README.md`
//! documents the Python API.

mod convert;
mod run;
mod scene;
mod world;

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use rainbough::run::RunError;
use rainbough::scene::SceneError;
use rainbough::world::WorldError;

create_exception!(
    rainbough,
    SimulationError,
    PyRuntimeError,
    "The simulation failed: it became unstable (a non-finite state or a spring strained past 50 %)."
);

/// A scene error as a Python exception: an unreadable file is an
/// `OSError`, everything else (parse errors, bad values, unknown names) a
/// `ValueError`, with the library's message.
pub(crate) fn scene_error(e: SceneError) -> PyErr {
    match e {
        SceneError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A world error: bad input is a `ValueError`, a failed simulation a
/// [`SimulationError`].
pub(crate) fn world_error(e: WorldError) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        SimulationError::new_err(e.to_string())
    }
}

/// A run error: the world's as [`world_error`], a file that could not be
/// written an `OSError`, a renderer's failure a `RuntimeError`.
pub(crate) fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::World(w) => world_error(w),
        RunError::Export(x) => PyOSError::new_err(x.to_string()),
        RunError::Draw { .. } => PyRuntimeError::new_err(e.to_string()),
        RunError::Folder(f) => match f {
            rainbough::run::folder::FolderError::Manifest { .. } => {
                PyValueError::new_err(f.to_string())
            }
            rainbough::run::folder::FolderError::Io(_) => PyOSError::new_err(f.to_string()),
        },
    }
}

/// The built-in scenes: a dict of name to description.
#[pyfunction]
fn builtins(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    for (name, about) in rainbough::scene::builtin::BUILTIN {
        d.set_item(name, about)?;
    }
    Ok(d)
}

#[pymodule]
fn _rainbough(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::SceneField>()?;
    m.add_class::<world::World>()?;
    m.add_function(wrap_pyfunction!(builtins, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    Ok(())
}
