//! A decoded grid: its metadata, transform, background and typed tree, with OpenVDB-style
//! queries (`value`, active voxel count, leaves, tiles, active bounding box).

use super::metadata::Metadata;
use super::topology::Tree;
use super::transform::MapKind;
use super::values::{Elem, LeafValues, Value, ValueType};
use glam::{DAffine3, IVec3};

/// The typed tree behind a grid (one variant per in-memory element type).
pub enum AnyTree {
    F32(Tree<f32>),
    F64(Tree<f64>),
    I32(Tree<i32>),
    I64(Tree<i64>),
    Bool(Tree<bool>),
    Vec3f(Tree<[f32; 3]>),
    Vec3d(Tree<[f64; 3]>),
}

macro_rules! with_tree {
    ($self:expr, $t:ident => $body:expr) => {
        match $self {
            AnyTree::F32($t) => $body,
            AnyTree::F64($t) => $body,
            AnyTree::I32($t) => $body,
            AnyTree::I64($t) => $body,
            AnyTree::Bool($t) => $body,
            AnyTree::Vec3f($t) => $body,
            AnyTree::Vec3d($t) => $body,
        }
    };
}

/// One leaf node: 8³ voxels.
#[derive(Clone, Copy, Debug)]
pub struct Leaf<'a> {
    /// Index of voxel 0 (a multiple of 8 on each axis).
    pub origin: IVec3,
    /// 512 values in OpenVDB order: index `(x<<6)|(y<<3)|z` of the offset from `origin`.
    pub values: LeafValues<'a>,
    /// Active bits, LSB-first, same order as `values`.
    pub active: &'a [u64; 8],
}

impl Leaf<'_> {
    /// Whether voxel `i` (0..512) is active.
    pub fn is_active(&self, i: usize) -> bool {
        self.active[i >> 6] >> (i & 63) & 1 != 0
    }
    /// Value of voxel `i` (0..512).
    pub fn value(&self, i: usize) -> Value {
        self.values.get(i)
    }
}

/// A constant region at some tree level (root 4096³, internal 128³ or 8³ voxels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tile {
    pub origin: IVec3,
    /// Edge length in voxels: 8, 128 or 4096.
    pub edge: u32,
    pub value: Value,
    pub active: bool,
}

/// A grid read from a `.vdb` file.
pub struct VdbGrid {
    /// User-visible name (without `\x1e` index).
    pub name: String,
    pub value_type: ValueType,
    /// Whether floating-point values were stored as 16-bit halves.
    pub saved_as_half: bool,
    /// Grid class: `fog volume`, `level set`, `staggered`, `unknown`, …
    pub class: String,
    pub metadata: Metadata,
    pub background: Value,
    pub index_to_world: DAffine3,
    pub map: MapKind,
    /// The grid's compression flags (ZIP 1, ACTIVE_MASK 2, BLOSC 4).
    pub compression: u32,
    /// Unique name of the grid whose tree this one shares, if an instance.
    pub instance_of: Option<String>,
    pub(crate) tree: AnyTree,
}

impl VdbGrid {
    /// The value at index `ijk` and whether it is active, as OpenVDB reports it (tiles at every
    /// level, background outside the tree).
    pub fn value(&self, ijk: IVec3) -> (Value, bool) {
        let p = ijk.to_array();
        with_tree!(&self.tree, t => {
            let (v, a) = t.probe(p);
            (v.to_value(), a)
        })
    }

    /// Number of active voxels, counting active tiles by their volume.
    pub fn active_voxel_count(&self) -> u64 {
        with_tree!(&self.tree, t => t.active_voxel_count())
    }

    /// Bytes the decoded tree holds (internal nodes and leaves), as the reader budgets them.
    pub fn tree_bytes(&self) -> u64 {
        with_tree!(&self.tree, t => t.decoded_bytes(0))
    }

    /// Number of leaf nodes.
    pub fn leaf_count(&self) -> usize {
        with_tree!(&self.tree, t => t.leaves.len())
    }

    /// All leaves in file order.
    pub fn leaves(&self) -> impl Iterator<Item = Leaf<'_>> + '_ {
        let n = self.leaf_count();
        (0..n).map(move |i| with_tree!(&self.tree, t => leaf_of(t, i)))
    }

    /// All tiles at every level (root, 128³, 8³), active or not, including background-valued ones.
    pub fn tiles(&self) -> Box<dyn Iterator<Item = Tile> + '_> {
        with_tree!(&self.tree, t => Box::new(t.tiles().map(|(o, edge, v, active)| Tile {
            origin: IVec3::from_array(o),
            edge,
            value: v.to_value(),
            active,
        })))
    }

    /// Inclusive index bounds of the active voxels and active tiles; `None` if nothing is active.
    pub fn index_bbox(&self) -> Option<(IVec3, IVec3)> {
        with_tree!(&self.tree, t => t.active_bbox())
            .map(|(a, b)| (IVec3::from_array(a), IVec3::from_array(b)))
    }
}

fn leaf_of<T: Elem>(t: &Tree<T>, i: usize) -> Leaf<'_> {
    let l = &t.leaves[i];
    Leaf {
        origin: IVec3::from_array(l.origin),
        values: T::leaf_values(&t.leaf_values[i * 512..(i + 1) * 512]),
        active: &l.mask,
    }
}

pub(crate) use with_tree;
