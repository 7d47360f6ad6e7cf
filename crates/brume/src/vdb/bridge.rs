//! From a [`VdbGrid`] (OpenVDB's tree, values in their own type) to brume's brick [`Grid`]
//! (f32 or f16 values): leaves become bricks (inactive values kept, as OpenVDB reports them),
//! tiles stay tiles at every level, the background and the index→world map carry over.
//!
//! The checked entry points ([`to_grid_checked`], [`load_grid_checked`]) apply a value policy
//! to every leaf value, tile and the background ([`crate::grid::policy`]) and check the memory
//! estimate — decoded tree plus conversion, from the leaf and tile counts — against a budget
//! before building ([`crate::grid::budget`]).

use super::{LeafValues, Value, ValueType, VdbGrid};
use crate::grid::budget::{grid_bytes, MemoryBudget, BRICK_OVERHEAD_BYTES, BUILDER_LEAF_BYTES};
use crate::grid::policy::{Loaded, ValueCheck, ValuePolicy};
use crate::grid::{Grid, GridBuilder, Storage, Transform};
use crate::{Error, Result};
use glam::IVec3;
use std::path::{Path, PathBuf};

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

/// Index coordinates brume's grid addresses: |i| below this (lookups beyond read the
/// background). OpenVDB allows the full 32-bit range; content beyond this is refused.
pub const INDEX_LIMIT: i64 = 1_000_000_000;

/// Refuse a leaf or tile of `edge` voxels at `origin` that reaches |i| ≥ [`INDEX_LIMIT`].
fn check_reach(g: &VdbGrid, path: &Path, what: &str, origin: IVec3, edge: u32) -> Result<()> {
    let lo = origin.as_i64vec3();
    let hi = lo + i64::from(edge) - 1;
    if lo.min_element() > -INDEX_LIMIT && hi.max_element() < INDEX_LIMIT {
        return Ok(());
    }
    Err(Error::format(
        path,
        format!(
            "grid '{}': a {what} at index {:?} (edge {edge}) lies beyond the index range brume \
             addresses (|i| < {INDEX_LIMIT}); move the content closer to the index origin (and \
             the transform's translation with it)",
            g.name,
            origin.to_array()
        ),
    ))
}

/// Bytes per value of the decoded OpenVDB tree.
fn elem_bytes(t: ValueType) -> u64 {
    match t {
        ValueType::Bool | ValueType::Mask => 1,
        ValueType::Float | ValueType::Half | ValueType::Int32 => 4,
        ValueType::Double | ValueType::Int64 => 8,
        ValueType::Vec3s => 12,
        ValueType::Vec3d => 24,
    }
}

/// Convert `g` into a brume grid (every value accepted, no budget beyond the machine's RAM).
pub fn to_grid(g: &VdbGrid, component: Component, storage: Storage) -> Result<Grid> {
    let mut budget = MemoryBudget::system_default();
    let path = PathBuf::from(format!("grid '{}'", g.name));
    Ok(to_grid_checked(
        g,
        component,
        storage,
        &path,
        ValuePolicy::ANY,
        "data",
        &mut budget,
    )?
    .grid)
}

/// Convert `g`, checking every value, tile and the background against `policy` (`purpose`
/// names the use in messages) and, before building anything, the decoded tree plus the
/// conversion's estimated bytes (from the leaf and tile counts) against `budget`; `path` names
/// the file in messages. The grid's bytes are committed to `budget`.
pub fn to_grid_checked(
    g: &VdbGrid,
    component: Component,
    storage: Storage,
    path: &Path,
    policy: ValuePolicy,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let transform = Transform::from_affine(g.index_to_world)?;
    let mut check = ValueCheck::new(policy, storage);
    let raw_background = scalar(&g.background, component);
    let background = check.background(raw_background);
    // The estimate, from the topology alone.
    let leaves = g.leaf_count() as u64;
    let elem = elem_bytes(g.value_type);
    let (mut slots, mut tiles, mut consts) = (0u64, 0u64, 0u64);
    for t in g.tiles() {
        slots += 1;
        if scalar(&t.value, component).to_bits() != raw_background.to_bits() {
            check_reach(g, path, "tile", t.origin, t.edge)?;
            match t.edge {
                8 => consts += 1,
                e => tiles = tiles.saturating_add((e as u64 / 128).max(1).pow(3)),
            }
        }
    }
    // The decoded tree as the reader counted it (internal nodes included), or its values
    // alone, whichever is more.
    let tree = (leaves.saturating_mul(512 * elem) + slots.saturating_mul(elem)).max(g.tree_bytes());
    let estimate = tree
        .saturating_add(leaves.saturating_mul(BUILDER_LEAF_BYTES))
        .saturating_add((tiles + consts).saturating_mul(2 * BRICK_OVERHEAD_BYTES))
        .saturating_add(grid_bytes(leaves, consts + tiles, storage));
    budget.check(&format!("grid '{}' ({})", g.name, path.display()), estimate)?;
    for leaf in g.leaves() {
        check_reach(g, path, "leaf", leaf.origin, 8)?;
    }
    let mut b = GridBuilder::new(&g.name, background, transform);
    for t in g.tiles() {
        // Tiles that hold the background change no value: keep the grid's bounds tight (and
        // do not count them again).
        let v = scalar(&t.value, component);
        if v.to_bits() == raw_background.to_bits() {
            continue;
        }
        let v = check.tile(t.origin, v);
        if v.to_bits() != background.to_bits() && !check.failed() {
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
        for (i, o) in buf.iter_mut().enumerate() {
            let d = IVec3::new((i >> 6) as i32, (i >> 3 & 7) as i32, (i & 7) as i32);
            *o = check.voxel(leaf.origin + d, *o);
        }
        // A refused grid is still counted to the end (for the message) but not built.
        if !check.failed() {
            b.set_leaf(leaf.origin, &buf);
        }
    }
    let sanitized = check.finish(path, &g.name, purpose, &transform)?;
    let grid = b.build(storage);
    budget.commit(grid.memory_bytes() as u64);
    Ok(Loaded {
        grid,
        sanitized,
        estimate,
    })
}

/// Load scalar grid `name` of the `.vdb` file `path` as a brume grid.
pub fn load_grid(path: &Path, name: &str, storage: Storage) -> Result<Grid> {
    let mut budget = MemoryBudget::system_default();
    Ok(load_grid_checked(path, name, storage, ValuePolicy::ANY, "data", &mut budget)?.grid)
}

/// [`load_grid`] with a value policy and a memory budget: the reader refuses a tree whose
/// leaves (counted from the topology, before leaf buffers are read) exceed what is left of
/// `budget`, then [`to_grid_checked`] checks the conversion.
pub fn load_grid_checked(
    path: &Path,
    name: &str,
    storage: Storage,
    policy: ValuePolicy,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let mut file = super::VdbFile::open(path)?;
    file.set_memory_budget(budget.remaining());
    let g = file.read_grid(name)?;
    if matches!(g.value_type, ValueType::Vec3s | ValueType::Vec3d) {
        return Err(Error::format(
            path,
            format!(
                "grid `{name}` holds vectors; brume renders scalar grids (density, temperature, …)"
            ),
        ));
    }
    to_grid_checked(
        &g,
        Component::Scalar,
        storage,
        path,
        policy,
        purpose,
        budget,
    )
}
