//! `brume._brume`: the native half of the Python package `brume`. The bindings only translate:
//! Python values to the library's inputs (a dict becomes TOML text that goes through the same
//! parse → validate → build path as a file), the library's outputs to bytes and lists that the
//! Python half (`python/brume/`) turns into numpy arrays, and the library's errors to Python
//! exceptions. Every entry point runs under [`guard`], so a panic becomes a `BrumeError` instead
//! of taking the interpreter down.

mod array;
mod render;
mod scene;
mod volume;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    brume,
    BrumeError,
    PyException,
    "Base class of brume's errors."
);
create_exception!(
    brume,
    SceneError,
    BrumeError,
    "A scene (file or dict) is malformed or out of range. Attributes: `key` (the key path, e.g. \
     `medium[0].sigma_a`, or \"\"), `line` (1-based, files only, else None), `file`, `message`."
);
create_exception!(
    brume,
    FormatError,
    BrumeError,
    "A data file (VDB, NRRD, raw, EXR) is malformed or unsupported."
);

/// `brume.MemoryBudgetError(BrumeError, MemoryError)`: what would not fit in the memory budget
/// (`max_memory`, `render.max_memory`, else the machine's or the process's memory), refused
/// before it is allocated — whatever the source (scene file, dict, array, VDB). Built at import
/// as a subclass of both (pyo3's `create_exception!` takes one base).
static MEMORY_BUDGET_ERROR: pyo3::sync::GILOnceCell<Py<pyo3::types::PyType>> =
    pyo3::sync::GILOnceCell::new();

fn memory_budget_type(py: Python<'_>) -> PyResult<&Bound<'_, pyo3::types::PyType>> {
    MEMORY_BUDGET_ERROR
        .get_or_try_init(py, || {
            let dict = pyo3::types::PyDict::new(py);
            dict.set_item("__module__", "brume")?;
            dict.set_item(
                "__doc__",
                "An input or film would not fit in the memory budget (max_memory, \
                 render.max_memory, else the machine's or the process's memory); refused before \
                 anything is allocated. A BrumeError and a MemoryError. Attributes as SceneError's \
                 (`key`, `line`, `file`, `message`; None when not about a scene).",
            )?;
            let bases = (
                py.get_type::<BrumeError>(),
                py.get_type::<pyo3::exceptions::PyMemoryError>(),
            );
            let t =
                py.get_type::<pyo3::types::PyType>()
                    .call1(("MemoryBudgetError", bases, dict))?;
            Ok(t.downcast_into::<pyo3::types::PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// Whether a library message is a memory-budget refusal: the phrases of
/// `brume::grid::budget::MemoryBudget::check` and of the VDB reader's own budget.
pub(crate) fn is_over_budget(message: &str) -> bool {
    [
        "more than the memory budget of",
        "more than the machine's memory of",
        "more than the process's memory limit",
        "more than the address space of",
    ]
    .iter()
    .any(|p| message.contains(p))
}

/// A library message with the CLI's flags in its hints named as this module's keyword
/// arguments.
fn pythonic(s: String) -> String {
    s.replace("raise --max-memory", "raise max_memory")
        .replace("pass --sanitize", "pass sanitize=True")
}

/// A `MemoryBudgetError` with `text` and SceneError's attributes.
pub(crate) fn memory_error(
    py: Python<'_>,
    text: String,
    key: &str,
    line: Option<usize>,
    file: Option<String>,
    message: String,
) -> PyErr {
    let fix = pythonic;
    let err = match memory_budget_type(py) {
        Ok(t) => PyErr::from_type(t.clone(), fix(text)),
        Err(e) => return e,
    };
    let v = err.value(py);
    let _ = v.setattr("key", key);
    let _ = v.setattr("line", line);
    let _ = v.setattr("file", file);
    let _ = v.setattr("message", fix(message));
    err
}

/// The Python exception for a library error. Scene errors carry `key`, `line`, `file` and
/// `message`; `from_dict` drops the line (it would count lines of generated text).
pub(crate) fn to_py(py: Python<'_>, e: brume::Error, from_dict: bool) -> PyErr {
    match e {
        brume::Error::Scene {
            file,
            line,
            key,
            message,
        } => {
            let line = if from_dict { None } else { line };
            let file_name = (!from_dict).then(|| file.display().to_string());
            let text = match (from_dict, key.is_empty()) {
                (true, true) => message.clone(),
                (true, false) => format!("key `{key}`: {message}"),
                (false, _) => brume::Error::Scene {
                    file: file.clone(),
                    line,
                    key: key.clone(),
                    message: message.clone(),
                }
                .to_string(),
            };
            if is_over_budget(&message) {
                return memory_error(py, text, &key, line, file_name, message);
            }
            let err = SceneError::new_err(pythonic(text));
            let v = err.value(py);
            let _ = v.setattr("key", key);
            let _ = v.setattr("line", line);
            let _ = v.setattr("file", file_name);
            let _ = v.setattr("message", pythonic(message));
            err
        }
        brume::Error::Io {
            path,
            error: source,
        } => {
            let kind = source.kind();
            let text = format!("{}: {source}", path.display());
            match kind {
                std::io::ErrorKind::NotFound => {
                    pyo3::exceptions::PyFileNotFoundError::new_err(text)
                }
                std::io::ErrorKind::PermissionDenied => {
                    pyo3::exceptions::PyPermissionError::new_err(text)
                }
                _ => pyo3::exceptions::PyOSError::new_err(text),
            }
        }
        brume::Error::Format { path, message } if is_over_budget(&message) => {
            let file = path.display().to_string();
            memory_error(
                py,
                format!("{file}: {message}"),
                "",
                None,
                Some(file),
                message,
            )
        }
        brume::Error::Invalid(message) if is_over_budget(&message) => {
            memory_error(py, message.clone(), "", None, None, message)
        }
        e @ (brume::Error::Format { .. } | brume::Error::Image { .. }) => {
            FormatError::new_err(pythonic(e.to_string()))
        }
        e @ brume::Error::Invalid(_) => BrumeError::new_err(e.to_string()),
    }
}

/// Runs `f`, turning a panic into a `BrumeError` (a bug in brume, never a crash of Python).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(BrumeError::new_err(format!(
            "internal error (a bug in brume, please report it): {}",
            panic_message(&p)
        ))),
    }
}

pub(crate) fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

#[pymodule]
fn _brume(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("BrumeError", py.get_type::<BrumeError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("MemoryBudgetError", memory_budget_type(py)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "AOV_NAMES",
        brume::film::layers::AOV_NAMES.iter().collect::<Vec<_>>(),
    )?;
    m.add_class::<scene::Scene>()?;
    m.add_function(wrap_pyfunction!(scene::load_file, m)?)?;
    m.add_function(wrap_pyfunction!(scene::load_dict, m)?)?;
    m.add_class::<render::RenderOutput>()?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_class::<volume::VdbFile>()?;
    m.add_class::<volume::VdbGrid>()?;
    m.add_class::<volume::Volume>()?;
    m.add_function(wrap_pyfunction!(volume::vdb_open, m)?)?;
    m.add_function(wrap_pyfunction!(volume::nrrd_open, m)?)?;
    m.add_function(wrap_pyfunction!(volume::raw_open, m)?)?;
    m.add_function(wrap_pyfunction!(array::array_volume, m)?)?;
    m.add_function(wrap_pyfunction!(array::check_memory, m)?)?;
    Ok(())
}
