//! From a [`VdbGrid`] (OpenVDB's tree, values in their own type) to brume's brick [`Grid`]
//! (f32 or f16 values): leaves become bricks (inactive values kept, as OpenVDB reports them),
//! tiles stay tiles at every level, the background and the index→world map carry over.

use super::{LeafValues, Value, ValueType, VdbGrid};
use crate::grid::{Grid, GridBuilder, Storage, Transform};
use crate::{Error, Result};
use std::path::Path;

/// Which number of a value becomes the brume grid's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// Scalars as they are (bool and mask: 0 or 1); vectors are refused.
    Scalar,
    /// One component (0, 1, 2) of a vector grid.
    Axis(usize),
}

fn scalar(v: &Value, c: Component) -> f32 {
    match (v, c) {
        (Value::Scalar(x), _) => *x as f32,
        (Value::Int(i), _) => *i as f32,
        (Value::Bool(b), _) => f32::from(u8::from(*b)),
        (Value::Vec3(a), Component::Axis(k)) => a[k.min(2)] as f32,
        (Value::Vec3(a), Component::Scalar) => a[0] as f32,
    }
}

/// Convert `g` into a brume grid.
pub fn to_grid(g: &VdbGrid, component: Component, storage: Storage) -> Result<Grid> {
    let transform = Transform::from_affine(g.index_to_world)?;
    let mut b = GridBuilder::new(&g.name, scalar(&g.background, component), transform);
    let background = scalar(&g.background, component);
    for t in g.tiles() {
        // Tiles that hold the background change no value: keep the grid's bounds tight.
        let v = scalar(&t.value, component);
        if v.to_bits() != background.to_bits() {
            b.fill_tile(t.origin, t.edge as i32, v);
        }
    }
    let mut buf = [0f32; 512];
    for leaf in g.leaves() {
        match (&leaf.values, component) {
            (LeafValues::F32(v), _) => buf.copy_from_slice(&v[..512]),
            (LeafValues::Vec3f(v), Component::Axis(k)) => {
                for (o, x) in buf.iter_mut().zip(v.iter()) {
                    *o = x[k.min(2)];
                }
            }
            (vals, _) => {
                for (i, o) in buf.iter_mut().enumerate() {
                    *o = scalar(&vals.get(i), component);
                }
            }
        }
        b.set_leaf(leaf.origin, &buf);
    }
    let grid = b.build(storage);
    if storage == Storage::F16 {
        let (lo, hi) = grid.value_range();
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::Invalid(format!(
                "grid `{}`: values exceed the half-float range (±65504); use storage = \"f32\"",
                g.name
            )));
        }
    }
    Ok(grid)
}

/// Load scalar grid `name` of the `.vdb` file `path` as a brume grid.
pub fn load_grid(path: &Path, name: &str, storage: Storage) -> Result<Grid> {
    let file = super::VdbFile::open(path)?;
    let g = file.read_grid(name)?;
    if matches!(g.value_type, ValueType::Vec3s | ValueType::Vec3d) {
        return Err(Error::format(
            path,
            format!(
                "grid `{name}` holds vectors; brume renders scalar grids (density, temperature, …)"
            ),
        ));
    }
    to_grid(&g, Component::Scalar, storage)
}
