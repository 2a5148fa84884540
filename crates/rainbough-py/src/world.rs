//! `rainbough.World`: a scene built into a simulation, stepped frame by
//! frame from Python. Each frame is the library's `World::step_frame`
//! followed by the same record the command line's run keeps
//! ([`RunRecorder`]), so the same scene and seed give the same bits as
//! `rainbough run`, and `summary()` is its `summary.json` so far. The GIL
//! is released while stepping; arrays are copies.

use std::path::PathBuf;

use glam::DVec3;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyIndexError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rainbough::export::{world_obj, write_atomic};
use rainbough::run::RunRecorder;
use rainbough::world::{World as RWorld, WorldError};

use crate::convert::{serde_to_py, vec3_array};
use crate::scene::Scene;
use crate::world_error;

/// A worker pool of `threads` threads, or none for rayon's global pool
/// (one thread per core). Results do not depend on it.
pub fn thread_pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(PyValueError::new_err(
            "threads = 0: give at least one thread",
        )),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| PyOSError::new_err(format!("cannot start {n} threads: {e}"))),
    }
}

/// Runs `f` on a worker of `pool`, or of the global pool, so that its
/// parallel loops start there rather than being handed over from the
/// calling thread one by one.
pub fn in_pool<T: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(f),
        None => rayon::scope(|_| f()),
    }
}

/// A scene built into a simulation. `World(scene, seed=None,
/// threads=None)`: the seed overrides the scene's `simulation.seed`;
/// `threads` sizes this world's worker pool (default: one per core).
#[pyclass(module = "rainbough", name = "World")]
pub struct World {
    world: RWorld,
    recorder: RunRecorder,
    pool: Option<rayon::ThreadPool>,
    /// How errors name the scene.
    origin: String,
}

impl World {
    /// Steps `frames` frames, releasing the GIL for each and checking for
    /// Ctrl-C between them.
    fn advance(&mut self, py: Python<'_>, frames: u64) -> PyResult<()> {
        for _ in 0..frames {
            let (world, recorder, pool) = (&mut self.world, &mut self.recorder, &self.pool);
            py.detach(|| {
                in_pool(pool.as_ref(), || -> Result<(), WorldError> {
                    world.step_frame()?;
                    recorder.record(world);
                    Ok(())
                })
            })
            .map_err(world_error)?;
            py.check_signals()?;
        }
        Ok(())
    }
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (scene, seed = None, threads = None))]
    fn new(
        py: Python<'_>,
        scene: &Scene,
        seed: Option<u64>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let mut s = scene.inner.clone();
        if let Some(seed) = seed {
            s.simulation.seed = seed;
        }
        let pool = thread_pool(threads)?;
        let origin = &scene.origin;
        let world = py
            .detach(|| in_pool(pool.as_ref(), || RWorld::build(&s, origin)))
            .map_err(world_error)?;
        let recorder = RunRecorder::new(&world);
        Ok(Self {
            world,
            recorder,
            pool,
            origin: origin.clone(),
        })
    }

    /// Advances one frame (the scene's `simulation.steps_per_frame` steps).
    fn step_frame(&mut self, py: Python<'_>) -> PyResult<()> {
        self.advance(py, 1)
    }

    /// Advances `n_frames` frames.
    #[pyo3(signature = (n_frames = 1))]
    fn step(&mut self, py: Python<'_>, n_frames: u64) -> PyResult<()> {
        self.advance(py, n_frames)
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.world.time()
    }

    /// Frames stepped.
    #[getter]
    fn frame(&self) -> u64 {
        self.world.frame
    }

    /// Length of a frame, s.
    #[getter]
    fn frame_dt(&self) -> f64 {
        self.world.frame_dt()
    }

    /// Frames the scene's `simulation.duration` asks for (what `rainbough
    /// run` steps).
    #[getter]
    fn frame_count(&self) -> u64 {
        self.world.frame_count()
    }

    /// The seed the world was built with.
    #[getter]
    fn seed(&self) -> u64 {
        self.world.scene.simulation.seed
    }

    /// The scene the world was built from (a copy, seed applied).
    #[getter]
    fn scene(&self) -> Scene {
        Scene {
            inner: self.world.scene.clone(),
            origin: self.origin.clone(),
        }
    }

    /// Things worth telling about the scene (the run goes on).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.world.warnings.clone()
    }

    /// Rod nodes' positions now (leaf nodes included), `(nodes, 3)`, m.
    fn node_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3_array(py, self.world.rods.positions())
    }

    /// Rod nodes' velocities now, `(nodes, 3)`, m/s.
    fn node_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3_array(py, self.world.rods.velocities())
    }

    /// Rod nodes' rest positions, `(nodes, 3)`, m.
    fn rest_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3_array(py, self.world.rods.rest_positions())
    }

    /// Rod nodes' masses, `(nodes,)`, kg.
    fn node_masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.world.rods.masses())
    }

    /// Each leaf apex now, `(leaves, 3)`, m.
    fn leaf_apices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3_array(py, &self.world.leaf_apices())
    }

    /// Each leaf apex's distance from where it was when the world was
    /// built, `(leaves,)`, m: summary.json's `leaf_tip_displacement`.
    fn leaf_tip_displacement<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.recorder.leaf_tip_displacement(&self.world))
    }

    /// The drops on the leaves, as a dict of arrays with one row per drop:
    /// `leaf` `(m,)` int64, `position` `(m, 3)` m (world axes, on the
    /// leaf's surface), `volume` `(m,)` m^3, `state` `(m,)` str
    /// (`resting`, `moving`, `hanging`).
    fn drops_on_leaves<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let drops = self.world.leaf_drops();
        let d = PyDict::new(py);
        let leaf: Vec<i64> = drops.iter().map(|x| x.leaf as i64).collect();
        let position: Vec<DVec3> = drops.iter().map(|x| x.position).collect();
        let volume: Vec<f64> = drops.iter().map(|x| x.volume).collect();
        let state: Vec<String> = drops
            .iter()
            .map(|x| {
                serde_json::to_value(x.state)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default()
            })
            .collect();
        d.set_item("leaf", PyArray1::from_vec(py, leaf))?;
        d.set_item("position", vec3_array(py, &position)?)?;
        d.set_item("volume", PyArray1::from_vec(py, volume))?;
        let numpy = py.import("numpy")?;
        d.set_item("state", numpy.call_method1("array", (state, "U7"))?)?;
        Ok(d)
    }

    /// The drops in the air, as a dict of arrays: `position` `(k, 3)` m,
    /// `velocity` `(k, 3)` m/s, `diameter` `(k,)` m, `volume` `(k,)` m^3.
    fn drops_in_air<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let drops = &self.world.rain.drops;
        let d = PyDict::new(py);
        d.set_item("position", vec3_array(py, &drops.position)?)?;
        d.set_item("velocity", vec3_array(py, &drops.velocity)?)?;
        d.set_item("diameter", PyArray1::from_slice(py, &drops.diameter))?;
        let volume: Vec<f64> = (0..drops.len()).map(|i| drops.volume(i)).collect();
        d.set_item("volume", PyArray1::from_vec(py, volume))?;
        Ok(d)
    }

    /// Where the water is now, m^3: summary.json's `ledger` (`spawned`,
    /// `in_air`, `on_leaves`, `hanging`, `splashed`, `fallen`).
    fn ledger<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.world.ledger)
    }

    /// Counts of drops so far: summary.json's `events`.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.world.events)
    }

    /// Wall time spent in each stage of the step so far, s: timings.json's
    /// `stages`.
    fn stage_timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.world.timings)
    }

    /// What the world is made of: summary.json's `counts`.
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.world.counts())
    }

    /// Kinetic energy of the rods and leaves now, J.
    fn kinetic_energy(&self) -> f64 {
        self.world.kinetic_energy()
    }

    /// Largest node speed now, m/s.
    fn max_speed(&self) -> f64 {
        self.world.max_speed()
    }

    /// Hands `impulse` (N s, three numbers, world axes, z up) to leaf
    /// `leaf` now, at its centre, as the scene's scripted pokes do.
    fn poke(&mut self, leaf: i64, impulse: [f64; 3]) -> PyResult<()> {
        let n = self.world.leaves.len();
        let Some(k) = usize::try_from(leaf).ok().filter(|&k| k < n) else {
            return Err(PyIndexError::new_err(format!(
                "leaf {leaf}: the world has {n} leaves (0 to {})",
                n.saturating_sub(1)
            )));
        };
        if impulse.iter().any(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "impulse {impulse:?}: expected three finite numbers, N s"
            )));
        }
        self.world
            .poke(k, DVec3::from_array(impulse))
            .map_err(world_error)
    }

    /// The summary of the frames stepped so far: the dict `rainbough run`
    /// writes as summary.json.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.recorder.summary(&self.world))
    }

    /// Writes the deformed bark, foliage and leaves now as OBJ (z up,
    /// metres), as `rainbough run` writes `frames/frame_NNNNN.obj`.
    fn write_frame_obj(&self, path: PathBuf) -> PyResult<()> {
        write_atomic(&path, world_obj(&self.world).as_bytes())
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "<rainbough.World {:?}, frame {}, t = {:.4} s, {} leaves, {} nodes>",
            self.world.scene.name,
            self.world.frame,
            self.world.time(),
            self.world.leaves.len(),
            self.world.rods.node_count()
        )
    }
}
