//! `brume.from_numpy(data, origin, spacing, storage)`: a numpy array as a brume grid, built by
//! the library's array source (`brume::grid::array`), the same code that builds the grid of a
//! `{"type": "array", ...}` source in `load_dict`. Returned as a [`Volume`], so the grid the
//! renderer sees can be read back (`to_numpy`, `probe`, `sample`, `leaves`): the round trip.

use crate::volume::Volume;
use crate::{guard, to_py};
use brume::grid::array::{load_checked, ArrayData, ArrayRef};
use brume::grid::budget::MemoryBudget;
use brume::grid::policy::ValuePolicy;
use brume::grid::Storage;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// A grid from `(shape, float32 bytes with x fastest)` (the Python half prepares them), with
/// sample `(i, j, k)` at `origin + spacing * (i, j, k)`; `storage` is `"f32"` or `"f16"`.
#[pyfunction]
#[pyo3(signature = (shape, data, *, origin = [0.0; 3], spacing = [1.0; 3], storage = "f32"))]
pub fn array_volume(
    py: Python<'_>,
    shape: [usize; 3],
    data: &[u8],
    origin: [f64; 3],
    spacing: [f64; 3],
    storage: &str,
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
        if data.len() % 4 != 0 {
            return Err(PyValueError::new_err("data must be float32 bytes"));
        }
        let values: Vec<f32> = data
            .chunks_exact(4)
            .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let array = ArrayData::new(shape, values).map_err(|e| to_py(py, e, true))?;
        let r = ArrayRef {
            key: "array".into(),
            array: Some(Arc::new(array)),
        };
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
                    &mut MemoryBudget::unlimited(),
                )
            })
            .map_err(|e| to_py(py, e, true))?;
        Ok(Volume::new(loaded.grid))
    })
}
