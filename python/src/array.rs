//! `brume.from_numpy(data, origin, spacing, storage, max_memory)`: a numpy array as a brume
//! grid, built by the library's array source (`brume::grid::array`), the same code that builds
//! the grid of a `{"type": "array", ...}` source in `load_dict`. Returned as a [`Volume`], so
//! the grid the renderer sees can be read back (`to_numpy`, `probe`, `sample`, `leaves`): the
//! round trip.
//!
//! Memory: the Python half asks [`check_memory`] whether the copies of the arrays fit the budget
//! (from their shapes, before any copy is made); the library then checks the grid it builds
//! against the same budget, before allocating it.

use crate::volume::Volume;
use crate::{guard, memory_error, to_py};
use brume::grid::array::{load_checked, ArrayData, ArrayRef};
use brume::grid::budget::{parse_size, MemoryBudget};
use brume::grid::policy::ValuePolicy;
use brume::grid::Storage;
use pyo3::buffer::PyBuffer;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// The budget of a load: `max_memory` (bytes), else the scene's `render.max_memory` (an integer
/// or a size such as `"512M"`; one that does not parse is left to the scene load to report),
/// else the machine's or the process's memory.
pub(crate) fn budget(
    max_memory: Option<u64>,
    scene_limit: Option<&Bound<'_, PyAny>>,
) -> MemoryBudget {
    let scene = scene_limit.and_then(|v| {
        v.extract::<u64>()
            .ok()
            .filter(|&b| b > 0)
            .or_else(|| v.extract::<String>().ok().and_then(|s| parse_size(&s).ok()))
    });
    max_memory
        .or(scene)
        .map_or_else(MemoryBudget::system_default, MemoryBudget::new)
}

/// Checks `(key, bytes)` items, held together, against the budget of a load (see [`budget`]),
/// raising `MemoryBudgetError` naming the first key that does not fit.
#[pyfunction]
#[pyo3(signature = (items, max_memory = None, scene_limit = None))]
pub fn check_memory(
    py: Python<'_>,
    items: Vec<(String, u64)>,
    max_memory: Option<u64>,
    scene_limit: Option<Bound<'_, PyAny>>,
) -> PyResult<()> {
    guard(|| {
        let mut b = budget(max_memory, scene_limit.as_ref());
        for (key, bytes) in items {
            if let Err(e) = b.check(&format!("copying array `{key}` to float32"), bytes) {
                let message = e.to_string();
                return Err(memory_error(
                    py,
                    format!("key `{key}`: {message}"),
                    &key,
                    None,
                    None,
                    message,
                ));
            }
            b.commit(bytes);
        }
        Ok(())
    })
}

/// The samples of a C-contiguous float32 buffer of `n` values (the Python half passes
/// `fortran_array.T`, x fastest), copied once.
pub(crate) fn samples(py: Python<'_>, data: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f32>> {
    let buf = PyBuffer::<f32>::get(data)
        .map_err(|e| PyTypeError::new_err(format!("data must be a float32 buffer: {e}")))?;
    if !buf.is_c_contiguous() || buf.item_count() != n {
        return Err(PyValueError::new_err(format!(
            "data must be a contiguous buffer of {n} float32 values, got {}",
            buf.item_count()
        )));
    }
    buf.to_vec(py)
}

/// A grid from `(shape, float32 buffer with x fastest)` (the Python half prepares them), with
/// sample `(i, j, k)` at `origin + spacing * (i, j, k)`; `storage` is `"f32"` or `"f16"`;
/// `max_memory` bounds the grid (default: the machine's or the process's memory).
#[pyfunction]
#[pyo3(signature = (shape, data, *, origin = [0.0; 3], spacing = [1.0; 3], storage = "f32", max_memory = None))]
pub fn array_volume(
    py: Python<'_>,
    shape: [usize; 3],
    data: &Bound<'_, PyAny>,
    origin: [f64; 3],
    spacing: [f64; 3],
    storage: &str,
    max_memory: Option<u64>,
) -> PyResult<Volume> {
    guard(|| {
        let storage = match storage {
            "f32" => Storage::F32,
            "f16" => Storage::F16,
            s => {
                return Err(PyValueError::new_err(format!(
                    "storage `{s}`: expected f32 or f16"
                )))
            }
        };
        let n = shape[0]
            .checked_mul(shape[1])
            .and_then(|v| v.checked_mul(shape[2]))
            .ok_or_else(|| PyValueError::new_err(format!("shape {shape:?} is too large")))?;
        let values = samples(py, data, n)?;
        let array = ArrayData::new(shape, values).map_err(|e| to_py(py, e, true))?;
        let r = ArrayRef {
            key: "array".into(),
            array: Some(Arc::new(array)),
        };
        let mut budget = budget(max_memory, None);
        let loaded = py
            .allow_threads(|| {
                load_checked(
                    "array",
                    &r,
                    origin,
                    spacing,
                    storage,
                    ValuePolicy::ANY,
                    "array",
                    Path::new("<numpy>"),
                    &mut budget,
                )
            })
            .map_err(|e| to_py(py, e, true))?;
        Ok(Volume::new(loaded.grid))
    })
}
