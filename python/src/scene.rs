//! Scenes from files (TOML or pbrt-v4) and from Python dicts. A dict is converted to a TOML
//! value, written as TOML text and loaded with `scene::load_str_with_arrays`: the same parse →
//! validate → build path as a file, so the same checks and the same image.

use crate::{guard, to_py, SceneError};
use brume::grid::array::{ArrayData, Arrays};
use brume::scene::LoadOptions;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;

/// A built, immutable scene, ready to render (`brume.render(scene, ...)`).
#[pyclass(module = "brume._brume", frozen)]
pub struct Scene {
    pub(crate) inner: Arc<brume::scene::Scene>,
    /// Warnings from a lenient pbrt-v4 load.
    #[pyo3(get)]
    warnings: Vec<String>,
}

#[pymethods]
impl Scene {
    /// The scene's name (default output `NAME.exr`).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    /// `(width, height)` in pixels.
    #[getter]
    fn resolution(&self) -> (u32, u32) {
        (self.inner.width, self.inner.height)
    }
    /// Samples per pixel from the scene's `[render]` table.
    #[getter]
    fn spp(&self) -> u32 {
        self.inner.spp
    }
    /// Seed from the scene's `[render]` table.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    /// The file the scene was read from (for a dict: `<base_dir>/dict.toml`).
    #[getter]
    fn source(&self) -> String {
        self.inner.source.display().to_string()
    }
    fn __repr__(&self) -> String {
        format!(
            "<brume.Scene '{}' {}×{}, {} media, {} lights>",
            self.inner.name,
            self.inner.width,
            self.inner.height,
            self.inner.media.len(),
            self.inner.lights.len()
        )
    }
}

fn options(max_memory: Option<u64>, sanitize: bool) -> LoadOptions {
    LoadOptions {
        max_memory,
        sanitize,
    }
}

/// Read, validate and build a scene file: brume TOML, or pbrt-v4 when the extension is `.pbrt`.
#[pyfunction]
#[pyo3(signature = (path, *, pbrt_lenient = false, max_memory = None, sanitize = false))]
pub fn load_file(
    py: Python<'_>,
    path: PathBuf,
    pbrt_lenient: bool,
    max_memory: Option<u64>,
    sanitize: bool,
) -> PyResult<Scene> {
    guard(|| {
        let is_pbrt = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("pbrt"));
        let loaded = py.allow_threads(|| {
            if is_pbrt {
                brume::scene::Scene::load_pbrt(&path, pbrt_lenient).map(|l| (l.scene, l.warnings))
            } else {
                brume::scene::load_with(&path, &options(max_memory, sanitize))
                    .map(|(s, _)| (s, Vec::new()))
            }
        });
        let (scene, warnings) = loaded.map_err(|e| to_py(py, e, false))?;
        Ok(Scene {
            inner: Arc::new(scene),
            warnings,
        })
    })
}

/// A scene from a dict of the TOML structure. `arrays` maps the keys that `type = "array"` grid
/// sources name to `(shape, buffer)`: C-contiguous float32 samples, x fastest (the Python half
/// prepares them, after [`crate::array::check_memory`]). Relative paths in the dict resolve
/// against `base_dir` (default: the current folder).
#[pyfunction]
#[pyo3(signature = (scene, arrays, base_dir = None, *, max_memory = None, sanitize = false))]
pub fn load_dict(
    py: Python<'_>,
    scene: &Bound<'_, PyDict>,
    arrays: &Bound<'_, PyDict>,
    base_dir: Option<PathBuf>,
    max_memory: Option<u64>,
    sanitize: bool,
) -> PyResult<Scene> {
    guard(|| {
        let value = to_toml(scene.as_any(), "", &mut Vec::new())?;
        let text = toml::to_string(&value)
            .map_err(|e| SceneError::new_err(format!("the dict cannot be written as TOML: {e}")))?;
        let mut table = Arrays::new();
        for (k, v) in arrays.iter() {
            let key: String = k.extract()?;
            let (shape, data): ([usize; 3], Bound<'_, PyAny>) = v.extract()?;
            let named = |message: String| scene_error(&key, message);
            let n = shape[0]
                .checked_mul(shape[1])
                .and_then(|v| v.checked_mul(shape[2]))
                .ok_or_else(|| named(format!("shape {shape:?} is too large")))?;
            let values = crate::array::samples(py, &data, n).map_err(|e| named(e.to_string()))?;
            let data = ArrayData::new(shape, values).map_err(|e| named(e.to_string()))?;
            table.insert(key, data);
        }
        let file = base_dir
            .unwrap_or_else(|| PathBuf::from("."))
            .join("dict.toml");
        let opts = options(max_memory, sanitize);
        let (scene, _) = py
            .allow_threads(|| brume::scene::load_str_with_arrays(&text, &file, &opts, &table))
            .map_err(|e| to_py(py, e, true))?;
        Ok(Scene {
            inner: Arc::new(scene),
            warnings: Vec::new(),
        })
    })
}

fn scene_error(key: &str, message: String) -> PyErr {
    Python::with_gil(|py| {
        let text = if key.is_empty() {
            message.clone()
        } else {
            format!("key `{key}`: {message}")
        };
        let err = SceneError::new_err(text);
        let v = err.value(py);
        let _ = v.setattr("key", key);
        let _ = v.setattr("line", py.None());
        let _ = v.setattr("file", py.None());
        let _ = v.setattr("message", message);
        err
    })
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// Deepest nesting of dicts and lists a dict scene may have (a scene file needs a handful of
/// levels; the limit keeps the conversion's recursion far from the end of the stack).
pub(crate) const MAX_DEPTH: usize = 64;

/// A Python value as a TOML value; `path` is its key path for messages, `open` the dicts and
/// lists being converted around it (a value among them is a cycle).
fn to_toml(v: &Bound<'_, PyAny>, path: &str, open: &mut Vec<usize>) -> PyResult<toml::Value> {
    let container = v.is_instance_of::<PyDict>()
        || v.is_instance_of::<PyList>()
        || v.is_instance_of::<PyTuple>();
    if container {
        let id = v.as_ptr() as usize;
        if open.contains(&id) {
            return Err(scene_error(
                path,
                "contains itself (a dict or list that holds itself cannot be written in a scene)"
                    .into(),
            ));
        }
        if open.len() >= MAX_DEPTH {
            return Err(scene_error(
                path,
                format!("nested more than {MAX_DEPTH} dicts and lists deep"),
            ));
        }
        open.push(id);
        let out = container_to_toml(v, path, open);
        open.pop();
        return out;
    }
    scalar_to_toml(v, path, open)
}

fn container_to_toml(
    v: &Bound<'_, PyAny>,
    path: &str,
    open: &mut Vec<usize>,
) -> PyResult<toml::Value> {
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, item) in d.iter() {
            let Ok(key) = k.downcast::<PyString>() else {
                return Err(scene_error(
                    path,
                    format!("keys must be strings, got {}", k.repr()?),
                ));
            };
            let key = key.to_str()?.to_string();
            if item.is_none() {
                // None means "not given" (TOML has no null).
                continue;
            }
            let value = to_toml(&item, &join(path, &key), open)?;
            t.insert(key, value);
        }
        return Ok(toml::Value::Table(t));
    }
    let mut out = Vec::new();
    for (i, item) in v.try_iter()?.enumerate() {
        out.push(to_toml(&item?, &format!("{path}[{i}]"), open)?);
    }
    Ok(toml::Value::Array(out))
}

fn scalar_to_toml(
    v: &Bound<'_, PyAny>,
    path: &str,
    open: &mut Vec<usize>,
) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            scene_error(
                path,
                format!(
                    "integer {} does not fit 64 bits",
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ),
            )
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.downcast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_string()));
    }
    // os.PathLike (pathlib.Path) → its string.
    if v.hasattr("__fspath__")? {
        let p: PathBuf = v.extract()?;
        return Ok(toml::Value::String(p.display().to_string()));
    }
    // numpy scalars and other numbers: integers by __index__, reals by __float__.
    if v.hasattr("__index__")? {
        if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
            return Ok(toml::Value::Integer(i));
        }
    }
    if v.hasattr("tolist")? {
        // A numpy array outside a grid source (a position, a colour).
        // Its list counts as one more level (an object array holding itself gives a new
        // list each time: the depth limit ends that).
        open.push(0);
        let out = to_toml(&v.call_method0("tolist")?, path, open);
        open.pop();
        return out;
    }
    if v.hasattr("__float__")? {
        return Ok(toml::Value::Float(v.call_method0("__float__")?.extract()?));
    }
    Err(scene_error(
        path,
        format!(
            "cannot be written in a scene: {} (expected a dict, list, str, number or bool)",
            v.get_type().name()?
        ),
    ))
}
