//! Volume files: `.vdb` through brume's own reader (values exactly as OpenVDB reports them),
//! NRRD and raw scans as brume grids. Arrays cross as `(bytes, shape, dtype)`; the Python half
//! wraps them in numpy.

use crate::{guard, to_py, BrumeError};
use brume::grid::{Grid, Storage};
use brume::vdb::{to_grid, Component, Value, ValueType};
use glam::{DAffine3, DVec3, IVec3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;
use std::sync::OnceLock;

/// `(bytes, shape, dtype)` of an array for the Python half.
type Array<'py> = (Bound<'py, PyBytes>, Vec<usize>, &'static str);

/// A 4×4 row-major matrix of an index→world affine map.
fn matrix(m: &DAffine3) -> [[f64; 4]; 4] {
    let (c, t) = (m.matrix3, m.translation);
    [
        [c.x_axis.x, c.y_axis.x, c.z_axis.x, t.x],
        [c.x_axis.y, c.y_axis.y, c.z_axis.y, t.y],
        [c.x_axis.z, c.y_axis.z, c.z_axis.z, t.z],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

fn ijk_list(bytes: &[u8]) -> PyResult<Vec<IVec3>> {
    if bytes.len() % 12 != 0 {
        return Err(PyValueError::new_err("ijk must be N×3 integers"));
    }
    Ok(bytes
        .chunks_exact(12)
        .map(|c| {
            let i = |k: usize| i32::from_ne_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            IVec3::new(i(0), i(4), i(8))
        })
        .collect())
}

fn point_list(bytes: &[u8]) -> PyResult<Vec<DVec3>> {
    if bytes.len() % 24 != 0 {
        return Err(PyValueError::new_err("points must be N×3 numbers"));
    }
    Ok(bytes
        .chunks_exact(24)
        .map(|c| {
            let f = |k: usize| f64::from_ne_bytes(std::array::from_fn(|b| c[k + b]));
            DVec3::new(f(0), f(8), f(16))
        })
        .collect())
}

/// Numpy dtype and components of a VDB value type.
fn layout(t: ValueType) -> (&'static str, usize) {
    match t {
        ValueType::Float | ValueType::Half => ("float32", 1),
        ValueType::Double => ("float64", 1),
        ValueType::Int32 => ("int32", 1),
        ValueType::Int64 => ("int64", 1),
        ValueType::Bool | ValueType::Mask => ("bool", 1),
        ValueType::Vec3s => ("float32", 3),
        ValueType::Vec3d => ("float64", 3),
    }
}

/// Appends `v` in the layout of `t`.
fn push(v: Value, t: ValueType, out: &mut Vec<u8>) {
    let num = |x: f64, out: &mut Vec<u8>| match layout(t).0 {
        "float32" => out.extend_from_slice(&(x as f32).to_ne_bytes()),
        _ => out.extend_from_slice(&x.to_ne_bytes()),
    };
    match (v, t) {
        (Value::Scalar(x), _) => num(x, out),
        (Value::Int(i), ValueType::Int32) => out.extend_from_slice(&(i as i32).to_ne_bytes()),
        (Value::Int(i), _) => out.extend_from_slice(&i.to_ne_bytes()),
        (Value::Bool(b), _) => out.push(u8::from(b)),
        (Value::Vec3(a), _) => a.iter().for_each(|&x| num(x, out)),
    }
}

/// A `.vdb` file opened by brume's reader: header and grid descriptors (grids decoded on
/// demand).
#[pyclass(module = "brume._brume", frozen)]
pub struct VdbFile {
    inner: brume::vdb::VdbFile,
}

#[pyfunction]
pub fn vdb_open(py: Python<'_>, path: PathBuf) -> PyResult<VdbFile> {
    guard(|| {
        let inner = py
            .allow_threads(|| brume::vdb::VdbFile::open(&path))
            .map_err(|e| to_py(py, e, false))?;
        Ok(VdbFile { inner })
    })
}

#[pymethods]
impl VdbFile {
    #[getter]
    fn path(&self) -> String {
        self.inner.path().display().to_string()
    }
    #[getter]
    fn file_version(&self) -> u32 {
        self.inner.file_version()
    }
    /// `"major.minor"` of the OpenVDB library that wrote the file.
    #[getter]
    fn library_version(&self) -> String {
        let (a, b) = self.inner.library_version();
        format!("{a}.{b}")
    }
    /// The grid names, in file order.
    fn grid_names(&self) -> Vec<String> {
        self.inner
            .grids()
            .iter()
            .map(|d| d.display_name())
            .collect()
    }
    /// What `brume info --json` prints for this file, as JSON text (decodes every grid).
    fn info_json(&self, py: Python<'_>) -> PyResult<String> {
        guard(|| {
            let path = self.inner.path().to_path_buf();
            let v = py
                .allow_threads(|| brume::vdb::info::vdb_info(&path))
                .map_err(|e| to_py(py, e, false))?;
            Ok(v.to_string())
        })
    }
    /// Decode grid `name`.
    fn grid(&self, py: Python<'_>, name: &str) -> PyResult<VdbGrid> {
        guard(|| {
            let g = py
                .allow_threads(|| self.inner.read_grid(name))
                .map_err(|e| to_py(py, e, false))?;
            Ok(VdbGrid {
                inner: g,
                sampled: OnceLock::new(),
            })
        })
    }
}

/// One decoded VDB grid.
#[pyclass(module = "brume._brume", frozen)]
pub struct VdbGrid {
    inner: brume::vdb::VdbGrid,
    /// brume grids (one per component) for trilinear sampling, built on first use.
    sampled: OnceLock<Vec<Grid>>,
}

#[pymethods]
impl VdbGrid {
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    /// `float`, `half`, `double`, `int32`, `int64`, `bool`, `mask`, `vec3s` or `vec3d`.
    #[getter]
    fn value_type(&self) -> String {
        self.inner.value_type.to_string()
    }
    /// numpy dtype name of the values (`float32`, `float64`, `int32`, `int64`, `bool`).
    #[getter]
    fn dtype(&self) -> &'static str {
        layout(self.inner.value_type).0
    }
    /// 1 for scalar grids, 3 for vector grids.
    #[getter]
    fn components(&self) -> usize {
        layout(self.inner.value_type).1
    }
    #[getter]
    fn grid_class(&self) -> String {
        self.inner.class.clone()
    }
    #[getter]
    fn saved_as_half(&self) -> bool {
        self.inner.saved_as_half
    }
    /// The background value as text (as `brume info` prints it).
    #[getter]
    fn background(&self) -> String {
        self.inner.background.to_string()
    }
    /// The index→world map as a 4×4 row-major matrix.
    #[getter]
    fn index_to_world(&self) -> [[f64; 4]; 4] {
        matrix(&self.inner.index_to_world)
    }
    /// Inclusive index bounds of the active voxels and tiles, or None.
    #[getter]
    fn index_bbox(&self) -> Option<([i32; 3], [i32; 3])> {
        self.inner
            .index_bbox()
            .map(|(a, b)| (a.to_array(), b.to_array()))
    }
    #[getter]
    fn active_voxel_count(&self) -> u64 {
        self.inner.active_voxel_count()
    }
    #[getter]
    fn leaf_count(&self) -> usize {
        self.inner.leaf_count()
    }
    /// The values over the active bounding box, `[i, j, k]` = voxel `bbox_min + (i, j, k)`
    /// (inactive voxels, tiles and the background as OpenVDB reports them), x slowest.
    fn dense<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        guard(|| {
            let g = &self.inner;
            let (dtype, comps) = layout(g.value_type);
            let Some((lo, hi)) = g.index_bbox() else {
                let shape = if comps == 1 {
                    vec![0, 0, 0]
                } else {
                    vec![0, 0, 0, 3]
                };
                return Ok((PyBytes::new(py, &[]), shape, dtype));
            };
            let n = (hi - lo + IVec3::ONE).as_i64vec3();
            let count = n.x.checked_mul(n.y).and_then(|v| v.checked_mul(n.z));
            if count.map_or(true, |c| c > 1 << 31) {
                return Err(BrumeError::new_err(format!(
                    "grid `{}`: the active bounding box ({}×{}×{}) is too large for a dense array; use leaves()",
                    g.name, n.x, n.y, n.z
                )));
            }
            let bytes = py.allow_threads(|| {
                let mut out = Vec::new();
                for i in lo.x..=hi.x {
                    for j in lo.y..=hi.y {
                        for k in lo.z..=hi.z {
                            push(g.value(IVec3::new(i, j, k)).0, g.value_type, &mut out);
                        }
                    }
                }
                out
            });
            let mut shape = vec![n.x as usize, n.y as usize, n.z as usize];
            if comps == 3 {
                shape.push(3);
            }
            Ok((PyBytes::new(py, &bytes), shape, dtype))
        })
    }
    /// The leaves: origins (N×3 int32), values (N×8×8×8, `[x, y, z]` offsets) and active
    /// masks (N×8×8×8 bool, as uint8 bytes).
    fn leaves<'py>(&self, py: Python<'py>) -> PyResult<(Array<'py>, Array<'py>, Array<'py>)> {
        guard(|| {
            let g = &self.inner;
            let (dtype, comps) = layout(g.value_type);
            let (origins, values, active) = py.allow_threads(|| {
                let (mut o, mut v, mut a) = (Vec::new(), Vec::new(), Vec::new());
                for leaf in g.leaves() {
                    leaf.origin
                        .to_array()
                        .iter()
                        .for_each(|c| o.extend_from_slice(&c.to_ne_bytes()));
                    for i in 0..512 {
                        push(leaf.value(i), g.value_type, &mut v);
                        a.push(u8::from(leaf.is_active(i)));
                    }
                }
                (o, v, a)
            });
            let n = g.leaf_count();
            let mut vshape = vec![n, 8, 8, 8];
            if comps == 3 {
                vshape.push(3);
            }
            Ok((
                (PyBytes::new(py, &origins), vec![n, 3], "int32"),
                (PyBytes::new(py, &values), vshape, dtype),
                (PyBytes::new(py, &active), vec![n, 8, 8, 8], "bool"),
            ))
        })
    }
    /// Values at index points (N×3 int32 bytes), as OpenVDB reports them, and their active
    /// states.
    fn probe<'py>(&self, py: Python<'py>, ijk: &[u8]) -> PyResult<(Array<'py>, Array<'py>)> {
        guard(|| {
            let g = &self.inner;
            let pts = ijk_list(ijk)?;
            let (dtype, comps) = layout(g.value_type);
            let (mut v, mut a) = (Vec::new(), Vec::new());
            for p in &pts {
                let (val, act) = g.value(*p);
                push(val, g.value_type, &mut v);
                a.push(u8::from(act));
            }
            let mut shape = vec![pts.len()];
            if comps == 3 {
                shape.push(3);
            }
            Ok((
                (PyBytes::new(py, &v), shape, dtype),
                (PyBytes::new(py, &a), vec![pts.len()], "bool"),
            ))
        })
    }
    /// Trilinear values at world points (N×3 float64 bytes), as brume renders them (float32;
    /// vector grids per component); NaN where a coordinate is NaN or infinite.
    fn sample<'py>(&self, py: Python<'py>, points: &[u8]) -> PyResult<Array<'py>> {
        guard(|| {
            let g = &self.inner;
            let pts = point_list(points)?;
            if self.sampled.get().is_none() {
                let comps: Vec<Component> = if layout(g.value_type).1 == 3 {
                    (0..3).map(Component::Axis).collect()
                } else {
                    vec![Component::Scalar]
                };
                let grids = py
                    .allow_threads(|| {
                        comps
                            .into_iter()
                            .map(|c| to_grid(g, c, Storage::F32))
                            .collect::<brume::Result<Vec<_>>>()
                    })
                    .map_err(|e| to_py(py, e, false))?;
                let _ = self.sampled.set(grids);
            }
            let grids = self.sampled.get().map(Vec::as_slice).unwrap_or_default();
            let bytes = sample_bytes(py, grids, &pts);
            let mut shape = vec![pts.len()];
            if grids.len() == 3 {
                shape.push(3);
            }
            Ok((PyBytes::new(py, &bytes), shape, "float32"))
        })
    }
}

/// Trilinear values at `pts`; NaN at a point with a NaN or infinite coordinate (not a point:
/// the background there would look like empty space).
fn sample_bytes(py: Python<'_>, grids: &[Grid], pts: &[DVec3]) -> Vec<u8> {
    py.allow_threads(|| {
        let mut out = Vec::with_capacity(pts.len() * grids.len() * 4);
        for p in pts {
            for g in grids {
                let v = if p.is_finite() {
                    g.sample_world(*p)
                } else {
                    f32::NAN
                };
                out.extend_from_slice(&v.to_ne_bytes());
            }
        }
        out
    })
}

/// A scalar volume loaded as a brume grid (NRRD, raw): float32 values, background 0.
#[pyclass(module = "brume._brume", frozen)]
pub struct Volume {
    inner: Grid,
}

impl Volume {
    pub(crate) fn new(inner: Grid) -> Self {
        Volume { inner }
    }
}

#[pyfunction]
pub fn nrrd_open(py: Python<'_>, path: PathBuf) -> PyResult<Volume> {
    guard(|| {
        let g = py
            .allow_threads(|| brume::grid::nrrd::load(&path, "data"))
            .map_err(|e| to_py(py, e, false))?;
        Ok(Volume { inner: g })
    })
}

#[pyfunction]
#[pyo3(signature = (path, dims, kind, *, endian = "little", spacing = [1.0; 3], origin = [0.0; 3], header_bytes = 0))]
#[allow(clippy::too_many_arguments)]
pub fn raw_open(
    py: Python<'_>,
    path: PathBuf,
    dims: [usize; 3],
    kind: &str,
    endian: &str,
    spacing: [f64; 3],
    origin: [f64; 3],
    header_bytes: u64,
) -> PyResult<Volume> {
    use brume::grid::raw::{Endian, RawDesc, ScalarKind};
    guard(|| {
        let kind = match kind {
            "u8" => ScalarKind::U8,
            "i8" => ScalarKind::I8,
            "u16" => ScalarKind::U16,
            "i16" => ScalarKind::I16,
            "u32" => ScalarKind::U32,
            "i32" => ScalarKind::I32,
            "f32" => ScalarKind::F32,
            "f64" => ScalarKind::F64,
            k => {
                return Err(PyValueError::new_err(format!(
                    "kind `{k}`: expected u8, i8, u16, i16, u32, i32, f32 or f64"
                )))
            }
        };
        let endian = match endian {
            "little" => Endian::Little,
            "big" => Endian::Big,
            e => {
                return Err(PyValueError::new_err(format!(
                    "endian `{e}`: expected little or big"
                )))
            }
        };
        let desc = RawDesc {
            path,
            dims,
            kind,
            endian,
            spacing,
            origin,
            header_bytes,
        };
        let g = py
            .allow_threads(|| desc.load("data"))
            .map_err(|e| to_py(py, e, false))?;
        Ok(Volume { inner: g })
    })
}

#[pymethods]
impl Volume {
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    #[getter]
    fn index_to_world(&self) -> [[f64; 4]; 4] {
        matrix(self.inner.transform().index_to_world())
    }
    /// Inclusive index bounds of the stored bricks, or None when every value is 0.
    #[getter]
    fn index_bbox(&self) -> Option<([i32; 3], [i32; 3])> {
        self.inner
            .index_bbox()
            .map(|(a, b)| (a.to_array(), b.to_array()))
    }
    /// `(min, max)` of the stored values.
    #[getter]
    fn value_range(&self) -> (f32, f32) {
        self.inner.value_range()
    }
    /// Values over `index_bbox`, `[i, j, k]` = voxel `bbox_min + (i, j, k)`.
    fn dense<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        guard(|| {
            let g = &self.inner;
            let Some((lo, hi)) = g.index_bbox() else {
                return Ok((PyBytes::new(py, &[]), vec![0, 0, 0], "float32"));
            };
            let n = hi - lo + IVec3::ONE;
            let bytes = py.allow_threads(|| {
                let mut out = Vec::with_capacity((n.x * n.y * n.z) as usize * 4);
                for i in lo.x..=hi.x {
                    for j in lo.y..=hi.y {
                        for k in lo.z..=hi.z {
                            out.extend_from_slice(&g.value(IVec3::new(i, j, k)).to_ne_bytes());
                        }
                    }
                }
                out
            });
            Ok((
                PyBytes::new(py, &bytes),
                vec![n.x as usize, n.y as usize, n.z as usize],
                "float32",
            ))
        })
    }
    /// The non-background 8³ blocks: origins (N×3 int32) and values (N×8×8×8, `[x, y, z]`).
    fn leaves<'py>(&self, py: Python<'py>) -> PyResult<(Array<'py>, Array<'py>)> {
        guard(|| {
            let g = &self.inner;
            let bg = g.background();
            let (o, v, n) = py.allow_threads(|| {
                let (mut o, mut v, mut n) = (Vec::new(), Vec::new(), 0usize);
                let Some((lo, hi)) = g.index_bbox() else {
                    return (o, v, n);
                };
                let (blo, bhi) = (
                    lo.div_euclid(IVec3::splat(8)),
                    hi.div_euclid(IVec3::splat(8)),
                );
                let mut block = Vec::with_capacity(512);
                for bx in blo.x..=bhi.x {
                    for by in blo.y..=bhi.y {
                        for bz in blo.z..=bhi.z {
                            let org = IVec3::new(bx, by, bz) * 8;
                            block.clear();
                            for i in 0..512 {
                                let d = IVec3::new(i >> 6, (i >> 3) & 7, i & 7);
                                block.push(g.value(org + d));
                            }
                            if block.iter().all(|x| x.to_bits() == bg.to_bits()) {
                                continue;
                            }
                            n += 1;
                            org.to_array()
                                .iter()
                                .for_each(|c| o.extend_from_slice(&c.to_ne_bytes()));
                            block
                                .iter()
                                .for_each(|x| v.extend_from_slice(&x.to_ne_bytes()));
                        }
                    }
                }
                (o, v, n)
            });
            Ok((
                (PyBytes::new(py, &o), vec![n, 3], "int32"),
                (PyBytes::new(py, &v), vec![n, 8, 8, 8], "float32"),
            ))
        })
    }
    /// Values at index points (N×3 int32 bytes).
    fn probe<'py>(&self, py: Python<'py>, ijk: &[u8]) -> PyResult<Array<'py>> {
        guard(|| {
            let pts = ijk_list(ijk)?;
            let bytes: Vec<u8> = pts
                .iter()
                .flat_map(|p| self.inner.value(*p).to_ne_bytes())
                .collect();
            Ok((PyBytes::new(py, &bytes), vec![pts.len()], "float32"))
        })
    }
    /// Trilinear values at world points (N×3 float64 bytes); NaN where a coordinate is NaN or
    /// infinite.
    fn sample<'py>(&self, py: Python<'py>, points: &[u8]) -> PyResult<Array<'py>> {
        guard(|| {
            let pts = point_list(points)?;
            let bytes = sample_bytes(py, std::slice::from_ref(&self.inner), &pts);
            Ok((PyBytes::new(py, &bytes), vec![pts.len()], "float32"))
        })
    }
}
