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
            let err = SceneError::new_err(text);
            let v = err.value(py);
            let _ = v.setattr("key", key);
            let _ = v.setattr("line", line);
            let _ = v.setattr(
                "file",
                if from_dict {
                    None
                } else {
                    Some(file.display().to_string())
                },
            );
            let _ = v.setattr("message", message);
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
        e @ (brume::Error::Format { .. } | brume::Error::Image { .. }) => {
            FormatError::new_err(e.to_string())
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
    Ok(())
}
