//! `rainbough.Scene`: a scene file in Python, its fields read and set by
//! dotted path (`scene.set("rain.peak_rain_rate_mm_h", 80)`) or as
//! attributes (`scene.rain.peak_rain_rate_mm_h = 80`). A set goes through
//! the same serde types and [`rainbough::scene::Scene::validate`] as a
//! scene file, so a bad value is refused with the library's message and
//! leaves the scene as it was.

use std::path::PathBuf;

use pyo3::exceptions::{PyAttributeError, PyIndexError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use rainbough::mesh::{MeshImport, Unit, UpAxis};
use rainbough::scene::{BranchSource, MeshBranch, Scene as RScene, builtin};
use rainbough::world::World as RWorld;

use crate::convert::{from_py, to_py};
use crate::{scene_error, world_error};

/// One step of a field path: a table's key or a list's index.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Parses `rain.peak_rain_rate_mm_h`, `leaves[0].count` or
/// `leaves.0.count`.
fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && rest.is_empty() {
            return Err(format!("{path:?} is not a field path (an empty part)"));
        }
        if !key.is_empty() {
            steps.push(match key.parse::<usize>() {
                Ok(i) => Step::Index(i),
                Err(_) => Step::Key(key.to_string()),
            });
        }
        while let Some(r) = rest.strip_prefix('[') {
            let Some(end) = r.find(']') else {
                return Err(format!("{path:?} is not a field path (an unclosed `[`)"));
            };
            let i = r[..end]
                .parse::<usize>()
                .map_err(|_| format!("{path:?} is not a field path (`[{}]`)", &r[..end]))?;
            steps.push(Step::Index(i));
            rest = &r[end + 1..];
        }
        if !rest.is_empty() {
            return Err(format!("{path:?} is not a field path (`{rest}`)"));
        }
    }
    Ok(steps)
}

/// The canonical name of a path, as the library's messages write it
/// (`simulation.pokes[0].time`).
fn path_name(steps: &[Step]) -> String {
    let mut s = String::new();
    for step in steps {
        match step {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Why a path names nothing.
struct NoField(String);

/// The value at `steps` in `root`.
fn lookup<'a>(root: &'a mut Value, steps: &[Step]) -> Result<&'a mut Value, NoField> {
    let mut at = root;
    for (n, step) in steps.iter().enumerate() {
        let here = if n == 0 {
            "the scene".to_string()
        } else {
            path_name(&steps[..n])
        };
        let name = path_name(&steps[..=n]);
        at = match (step, at) {
            (Step::Key(k), Value::Object(m)) => {
                let fields: Vec<String> = m.keys().cloned().collect();
                match m.get_mut(k) {
                    Some(v) => v,
                    None => {
                        return Err(NoField(format!(
                            "no scene field {name}: {here} has {}",
                            fields.join(", ")
                        )));
                    }
                }
            }
            (Step::Index(i), Value::Array(a)) => {
                let len = a.len();
                match a.get_mut(*i) {
                    Some(v) => v,
                    None => {
                        return Err(NoField(format!(
                            "no scene field {name}: {here} has {len} entries"
                        )));
                    }
                }
            }
            (_, Value::Null) => {
                return Err(NoField(format!(
                    "no scene field {name}: {here} is None (set it whole, as a dict)"
                )));
            }
            (_, v) => {
                let kind = match v {
                    Value::Array(_) => "a list (index it with [i])",
                    Value::Object(_) => "a table (name a field)",
                    _ => "a value",
                };
                return Err(NoField(format!("no scene field {name}: {here} is {kind}")));
            }
        };
    }
    Ok(at)
}

/// Serde speaks Rust; users read numbers (as the library's scene parser
/// says it).
fn plain(message: &str) -> String {
    message
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected u64", "expected a whole number >= 0")
        .replace("expected u32", "expected a whole number >= 0")
        .replace("expected f64", "expected a number")
}

/// A scene to simulate: a built-in, a file, TOML text or a bare mesh.
/// Fields read and set as attributes (`scene.rain.peak_rain_rate_mm_h`)
/// or by path (`scene.get(...)`, `scene.set(...)`).
#[pyclass(module = "rainbough", name = "Scene", from_py_object)]
#[derive(Clone)]
pub struct Scene {
    pub inner: RScene,
    /// How errors name the scene ("built-in scene default", a file).
    pub origin: String,
}

impl Scene {
    fn json(&self) -> Value {
        serde_json::to_value(&self.inner).expect("scenes serialise")
    }

    /// The value at `path`, or why there is none.
    fn value_at(&self, path: &str) -> Result<Value, NoField> {
        let steps = parse_path(path).map_err(NoField)?;
        let mut root = self.json();
        lookup(&mut root, &steps).cloned()
    }

    /// Sets several fields and validates once; on any error the scene is
    /// unchanged. A path that names nothing is an `AttributeError` when
    /// `missing_is_attribute` (attribute syntax), else a `ValueError`.
    pub fn set_many(
        &mut self,
        fields: &[(String, Value)],
        missing_is_attribute: bool,
    ) -> PyResult<()> {
        let mut root = self.json();
        let mut names = Vec::new();
        for (path, value) in fields {
            let steps = parse_path(path).map_err(PyValueError::new_err)?;
            if steps.is_empty() {
                return Err(PyValueError::new_err("an empty field path"));
            }
            let slot = lookup(&mut root, &steps).map_err(|NoField(m)| {
                if missing_is_attribute {
                    PyAttributeError::new_err(m)
                } else {
                    PyValueError::new_err(m)
                }
            })?;
            *slot = value.clone();
            names.push((path_name(&steps), value));
        }
        let mut scene: RScene = serde_json::from_value(root).map_err(|e| {
            let what: Vec<String> = names.iter().map(|(n, v)| format!("{n} = {v}")).collect();
            PyValueError::new_err(format!(
                "{}: {}: {}",
                self.origin,
                what.join(", "),
                plain(&e.to_string())
            ))
        })?;
        scene.base_dir = self.inner.base_dir.clone();
        scene.validate(&self.origin).map_err(scene_error)?;
        self.inner = scene;
        Ok(())
    }

    /// A field as Python: a table or a list of tables as a live
    /// [`SceneField`], anything else as a plain value.
    fn field<'py>(
        slf: &Bound<'py, Self>,
        path: String,
        value: &Value,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let live = match value {
            Value::Object(_) => true,
            Value::Array(a) => a.iter().any(|v| matches!(v, Value::Object(_))),
            _ => false,
        };
        if live {
            Ok(Bound::new(
                py,
                SceneField {
                    scene: slf.clone().unbind(),
                    path,
                },
            )?
            .into_any())
        } else {
            to_py(py, value)
        }
    }
}

#[pymethods]
impl Scene {
    /// A built-in scene (see `rainbough.builtins()`).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: builtin::builtin(name).map_err(scene_error)?,
            origin: format!("built-in scene {name}"),
        })
    }

    /// A scene file (TOML); its relative paths start from its folder.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: RScene::load(&path).map_err(scene_error)?,
            origin: path.display().to_string(),
        })
    }

    /// A scene from TOML text; `origin` names it in errors, `base_dir` is
    /// where its relative paths start (the working directory by default).
    #[staticmethod]
    #[pyo3(signature = (text, origin = "scene text", base_dir = None))]
    fn from_toml(text: &str, origin: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let mut inner = RScene::from_toml(text, origin).map_err(scene_error)?;
        if let Some(dir) = base_dir {
            inner.base_dir = dir;
        }
        Ok(Self {
            inner,
            origin: origin.to_string(),
        })
    }

    /// A bare branch mesh (OBJ) with the default scene's leaves and
    /// settings, as `rainbough run --mesh PATH --up UP --unit UNIT`.
    #[staticmethod]
    #[pyo3(signature = (path, up = "y", unit = "m"))]
    fn mesh(path: PathBuf, up: &str, unit: &str) -> PyResult<Self> {
        let up = match up {
            "y" => UpAxis::Y,
            "z" => UpAxis::Z,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "up = {up:?}: expected \"y\" or \"z\""
                )));
            }
        };
        let unit = match unit {
            "m" => Unit::M,
            "cm" => Unit::Cm,
            "mm" => Unit::Mm,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "unit = {unit:?}: expected \"m\", \"cm\" or \"mm\""
                )));
            }
        };
        let mut inner = builtin::builtin("default").map_err(scene_error)?;
        inner.name = path
            .file_stem()
            .map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
        inner.branch.source = BranchSource::Mesh(MeshBranch {
            file: path.clone(),
            import: MeshImport {
                up,
                unit,
                ..MeshImport::default()
            },
            skeleton: Default::default(),
        });
        Ok(Self {
            inner,
            origin: path.display().to_string(),
        })
    }

    /// How errors name the scene.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// Builds the scene and returns what it builds: the dict that
    /// `rainbough validate --json` prints (scene, rods, petioles, rings,
    /// nodes, springs, back_springs, leaves, vertices, facets, grid_sizes,
    /// memory_estimate_bytes, disk_estimate_bytes). Raises `ValueError` for a bad scene.
    fn validate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (scene, origin) = (&self.inner, &self.origin);
        let (counts, sag_free, estimate) = py
            .detach(|| {
                RWorld::build(scene, origin).map(|w| {
                    (
                        w.counts(),
                        w.sag_free,
                        rainbough::run::estimate::default_run(&w),
                    )
                })
            })
            .map_err(world_error)?;
        let mut v = serde_json::to_value(&counts).expect("counts serialise");
        v["scene"] = Value::String(self.inner.name.clone());
        // The keys of `validate --json`: the start and its prestress.
        v["start"] = Value::String(self.inner.simulation.start.name().to_string());
        v["max_prestrain"] = serde_json::json!(sag_free.map(|r| r.max_prestrain));
        v["removed_sag_m"] = serde_json::json!(sag_free.map(|r| r.removed_sag));
        v["memory_estimate_bytes"] = serde_json::json!(estimate.memory_bytes);
        v["disk_estimate_bytes"] = serde_json::json!(estimate.disk_bytes);
        to_py(py, &v)
    }

    /// The scene as TOML text (`Scene.from_toml` reads it back).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Every field as nested dicts and lists (a copy).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json())
    }

    /// The value of the field at a dotted path (`"rain.peak_rain_rate_mm_h"`,
    /// `"leaves[0].count"`), as plain Python (a copy).
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = self
            .value_at(path)
            .map_err(|NoField(m)| PyValueError::new_err(m))?;
        to_py(py, &v)
    }

    /// Sets the field at a dotted path and validates the scene; a bad value
    /// raises `ValueError` naming the field and what it expects, and leaves
    /// the scene unchanged.
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_many(&[(path.to_string(), from_py(value)?)], false)
    }

    /// Sets several fields (a dict of dotted path to value) and validates
    /// once, so fields that must change together can.
    fn update(&mut self, fields: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut list = Vec::new();
        for (k, v) in fields.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("update takes a dict of field path to value"))?;
            list.push((k, from_py(&v)?));
        }
        self.set_many(&list, false)
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "<rainbough.Scene {:?} ({}), {} leaves>",
            self.inner.name,
            self.origin,
            self.inner.leaf_count()
        )
    }

    fn __getattr__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if name.starts_with('_') {
            return Err(PyAttributeError::new_err(name.to_string()));
        }
        let v = slf
            .borrow()
            .value_at(name)
            .map_err(|NoField(m)| PyAttributeError::new_err(m))?;
        Self::field(slf, name.to_string(), &v)
    }

    fn __setattr__(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_many(&[(name.to_string(), from_py(value)?)], true)
    }
}

/// A table or list of tables inside a scene, live: reading a field reads
/// the scene now, setting one sets (and validates) the scene.
#[pyclass(module = "rainbough", name = "SceneField")]
pub struct SceneField {
    scene: Py<Scene>,
    path: String,
}

impl SceneField {
    fn child(&self, key: &Bound<'_, PyAny>) -> PyResult<String> {
        if let Ok(i) = key.extract::<isize>() {
            let n = self.len(key.py())? as isize;
            let j = if i < 0 { i + n } else { i };
            if !(0..n).contains(&j) {
                return Err(PyIndexError::new_err(format!(
                    "{}[{i}]: {} has {n} entries",
                    self.path, self.path
                )));
            }
            return Ok(format!("{}[{j}]", self.path));
        }
        let k: String = key
            .extract()
            .map_err(|_| PyKeyError::new_err("a scene field is indexed by a name or a number"))?;
        Ok(format!("{}.{k}", self.path))
    }

    fn value(&self, py: Python<'_>) -> PyResult<Value> {
        self.scene
            .borrow(py)
            .value_at(&self.path)
            .map_err(|NoField(m)| PyAttributeError::new_err(m))
    }

    fn len(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(match self.value(py)? {
            Value::Array(a) => a.len(),
            Value::Object(m) => m.len(),
            _ => 0,
        })
    }

    fn get_path<'py>(&self, py: Python<'py>, path: String) -> PyResult<Bound<'py, PyAny>> {
        let scene = self.scene.bind(py);
        let v = scene
            .borrow()
            .value_at(&path)
            .map_err(|NoField(m)| PyAttributeError::new_err(m))?;
        Scene::field(scene, path, &v)
    }

    fn set_path(&self, py: Python<'_>, path: String, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let value = from_py(value)?;
        self.scene.borrow_mut(py).set_many(&[(path, value)], true)
    }
}

#[pymethods]
impl SceneField {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if name.starts_with('_') {
            return Err(PyAttributeError::new_err(name.to_string()));
        }
        self.get_path(py, format!("{}.{name}", self.path))
    }

    fn __setattr__(&self, py: Python<'_>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_path(py, format!("{}.{name}", self.path), value)
    }

    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let path = self.child(key)?;
        self.get_path(py, path)
    }

    fn __setitem__(
        &self,
        py: Python<'_>,
        key: &Bound<'_, PyAny>,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let path = self.child(key)?;
        self.set_path(py, path, value)
    }

    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        self.len(py)
    }

    /// The fields of this table, for `dir()` and tab completion.
    fn __dir__(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        Ok(match self.value(py)? {
            Value::Object(m) => m.keys().cloned().collect(),
            _ => Vec::new(),
        })
    }

    /// This table or list as plain dicts and lists (a copy).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.value(py)?;
        to_py(py, &v)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("<scene field {}: {}>", self.path, self.value(py)?))
    }
}
