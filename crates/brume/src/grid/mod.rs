//! Sparse volume data: a brick-sparse scalar grid, its transform, and sources (raw scans, NRRD,
//! procedural fields). Data only — no optics.
//!
//! Voxel convention (as OpenVDB): voxel `(i, j, k)`'s value sits at index-space point `(i, j, k)`;
//! trilinear interpolation is between integer points. Values are grouped in 8³ bricks with origin
//! `ijk & !7`, linear offset `(x<<6)|(y<<3)|z` inside a brick (x slowest, z fastest). A brick is
//! either a leaf (512 stored values, f32 or f16), a constant brick (one value), or absent; absent
//! bricks read the value of a large constant tile (128³ voxels, aligned) or the background.
//! Coordinates with a magnitude of 10⁹ or more read the background.

pub mod array;
pub mod budget;
mod builder;
pub mod nrrd;
pub mod policy;
pub mod procedural;
pub mod raw;
mod topology;
mod transform;
mod trilinear;
pub mod velocity;

pub use builder::GridBuilder;
pub use topology::BrickMap;
pub use transform::Transform;
pub use trilinear::{trilinear, trilinear_lerp, Cubic};

use crate::math::Aabb;
use glam::{DVec3, IVec3};
use topology::{CoordMap, Values, CONST_BIT, EMPTY};

/// Brick edge in voxels.
pub const BRICK: i32 = 8;
/// Edge of a large tile in voxels (OpenVDB's internal-node-1 size).
pub const NODE: i32 = 128;
/// Index coordinates at or beyond this magnitude read the background.
const COORD_LIMIT: f64 = 1.0e9;

/// Precision of stored leaf values; lookups always return `f32`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Storage {
    #[default]
    F32,
    F16,
}

/// Heap use of a grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryReport {
    /// Total heap bytes.
    pub bytes: usize,
    /// Bytes of leaf values alone.
    pub payload_bytes: usize,
    /// See [`Grid::active_voxel_count`].
    pub active_voxels: u64,
    /// `bytes / active_voxels` (0 for an empty grid).
    pub bytes_per_active_voxel: f64,
}

/// A sparse scalar grid (see the module docs for the layout).
#[derive(Clone, Debug)]
pub struct Grid {
    pub(crate) name: String,
    pub(crate) background: f32,
    pub(crate) transform: Transform,
    pub(crate) storage: Storage,
    pub(crate) map: BrickMap,
    pub(crate) values: Values,
    pub(crate) constants: Vec<f32>,
    /// Large constant tiles keyed by node coordinate `ijk >> 7`.
    pub(crate) tiles: CoordMap<f32>,
    pub(crate) leaf_count: usize,
    pub(crate) range: (f32, f32),
    pub(crate) bbox: Option<(IVec3, IVec3)>,
}

/// The content of one brick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BrickKind {
    Leaf(usize),
    Const(f32),
}

/// Brick coordinate of a voxel.
#[inline(always)]
pub fn brick_of(ijk: IVec3) -> IVec3 {
    ijk >> 3
}

/// Linear offset of a voxel inside its brick.
#[inline(always)]
pub fn brick_offset(ijk: IVec3) -> usize {
    let l = ijk & 7;
    ((l.x << 6) | (l.y << 3) | l.z) as usize
}

impl Grid {
    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn background(&self) -> f32 {
        self.background
    }

    pub fn transform(&self) -> &Transform {
        &self.transform
    }

    pub fn storage(&self) -> Storage {
        self.storage
    }

    /// The value of an absent brick at voxel `ijk`: a large tile's value or the background.
    #[inline(always)]
    pub(crate) fn base_value(&self, ijk: IVec3) -> f32 {
        if self.tiles.is_empty() {
            self.background
        } else {
            self.tiles
                .get(&(ijk >> 7))
                .copied()
                .unwrap_or(self.background)
        }
    }

    /// What brick `b` holds: a leaf (its index) or one value for all its voxels.
    #[inline]
    pub(crate) fn brick_kind(&self, b: IVec3) -> BrickKind {
        let slot = self.map.get(b);
        if slot == EMPTY {
            BrickKind::Const(self.node_value(b >> 4))
        } else if slot & CONST_BIT != 0 {
            BrickKind::Const(self.constants[(slot & !CONST_BIT) as usize])
        } else {
            BrickKind::Leaf(slot as usize)
        }
    }

    /// The value beneath absent bricks in node `n` (coordinates `ijk >> 7`).
    #[inline]
    pub(crate) fn node_value(&self, n: IVec3) -> f32 {
        self.tiles.get(&n).copied().unwrap_or(self.background)
    }

    /// The value of voxel `ijk` (background outside stored data).
    #[inline]
    pub fn value(&self, ijk: IVec3) -> f32 {
        self.slot_value(self.map.get(brick_of(ijk)), ijk)
    }

    /// The eight corner values of the cell with low corner `cell`, ordered
    /// `[(dx<<2)|(dy<<1)|dz]` (see [`Cubic`]). One top-level lookup when the cell lies in one brick.
    #[inline]
    pub fn corners(&self, cell: IVec3) -> [f32; 8] {
        let l = cell & 7;
        if l.x < 7 && l.y < 7 && l.z < 7 {
            let slot = self.map.get(brick_of(cell));
            if slot == EMPTY {
                [self.base_value(cell); 8]
            } else if slot & CONST_BIT != 0 {
                [self.constants[(slot & !CONST_BIT) as usize]; 8]
            } else {
                self.values
                    .corners(slot as usize * 512 + brick_offset(cell))
            }
        } else {
            // The cell straddles bricks on the axes where it starts at a brick's last voxel:
            // corner `i` lies in brick `b0 + corner(i & m)` (the same bit layout), and each of
            // those bricks (2, 4 or 8) is looked up once.
            let b0 = brick_of(cell);
            let m = ((l.x == 7) as usize) << 2 | ((l.y == 7) as usize) << 1 | (l.z == 7) as usize;
            let corner =
                |i: usize| IVec3::new((i >> 2 & 1) as i32, (i >> 1 & 1) as i32, (i & 1) as i32);
            let mut slots = [EMPTY; 8];
            for (k, slot) in slots.iter_mut().enumerate() {
                if k & !m == 0 {
                    *slot = self.map.get(b0 + corner(k));
                }
            }
            std::array::from_fn(|i| self.slot_value(slots[i & m], cell + corner(i)))
        }
    }

    /// The value of voxel `ijk` in a brick whose map slot is `slot`.
    #[inline(always)]
    fn slot_value(&self, slot: u32, ijk: IVec3) -> f32 {
        if slot == EMPTY {
            self.base_value(ijk)
        } else if slot & CONST_BIT != 0 {
            self.constants[(slot & !CONST_BIT) as usize]
        } else {
            self.values.get(slot as usize * 512 + brick_offset(ijk))
        }
    }

    /// Cell and local coordinates of an index point; `None` when outside the addressable range.
    #[inline(always)]
    fn locate(p: DVec3) -> Option<(IVec3, DVec3)> {
        let m = p.abs().max_element();
        if !p.is_finite() || m >= COORD_LIMIT {
            return None;
        }
        let c = crate::math::floor_ivec3(p);
        Some((c, p - c.as_dvec3()))
    }

    /// Trilinear sample at index-space point `p`, in double precision.
    #[inline]
    pub fn sample_index_f64(&self, p: DVec3) -> f64 {
        match Self::locate(p) {
            Some((c, f)) => trilinear(&self.corners(c), f),
            None => self.background as f64,
        }
    }

    /// Trilinear sample at index-space point `p`.
    #[inline]
    pub fn sample_index(&self, p: DVec3) -> f32 {
        self.sample_index_f64(p) as f32
    }

    /// Trilinear sample at world-space point `p`.
    #[inline]
    pub fn sample_world(&self, p: DVec3) -> f32 {
        self.sample_index(self.transform.world_to_index_point(p))
    }

    /// Central differences of the trilinear interpolant with a one-voxel step, index units.
    pub fn gradient_index(&self, p: DVec3) -> DVec3 {
        let g = |e: DVec3| (self.sample_index_f64(p + e) - self.sample_index_f64(p - e)) * 0.5;
        DVec3::new(g(DVec3::X), g(DVec3::Y), g(DVec3::Z))
    }

    /// The gradient with respect to world coordinates at world point `p` (chain rule:
    /// `∇_w f = Mᵀ ∇_i f` with `M` the linear part of world→index).
    pub fn gradient_world(&self, p: DVec3) -> DVec3 {
        let gi = self.gradient_index(self.transform.world_to_index_point(p));
        self.transform.world_to_index_matrix().transpose() * gi
    }

    /// `−∇f/|∇f|` in world space (points towards decreasing values: outward for a density blob);
    /// `None` where the gradient vanishes or is not finite.
    pub fn normal_world(&self, p: DVec3) -> Option<DVec3> {
        let g = self.gradient_world(p);
        let l = g.length();
        (l > 0.0 && l.is_finite()).then(|| -g / l)
    }

    /// Inclusive index box of stored bricks and tiles, `None` when nothing is stored.
    pub fn index_bbox(&self) -> Option<(IVec3, IVec3)> {
        self.bbox
    }

    /// World box of the region where values can differ from the background: the index box
    /// widened by one voxel each side (the trilinear support), mapped to world space.
    pub fn world_bbox(&self) -> Aabb {
        let Some((lo, hi)) = self.bbox else {
            return Aabb::EMPTY;
        };
        let lo = lo.as_dvec3() - 1.0;
        let hi = hi.as_dvec3() + 1.0;
        let mut b = Aabb::EMPTY;
        for i in 0..8 {
            let c = DVec3::new(
                if i & 4 != 0 { hi.x } else { lo.x },
                if i & 2 != 0 { hi.y } else { lo.y },
                if i & 1 != 0 { hi.z } else { lo.z },
            );
            let w = self.transform.index_to_world_point(c);
            b = b.union(&Aabb::new(w, w));
        }
        b
    }

    /// Min and max over every value the field takes: stored values, tiles and the background.
    pub fn value_range(&self) -> (f32, f32) {
        self.range
    }

    /// Voxels covered by stored leaf bricks, constant bricks and tiles.
    pub fn active_voxel_count(&self) -> u64 {
        (self.leaf_count as u64 + self.constants.len() as u64) * 512
            + self.tiles.len() as u64 * (NODE as u64).pow(3)
    }

    /// Number of leaf bricks (with a 512-value payload).
    pub fn brick_count(&self) -> usize {
        self.leaf_count
    }

    /// Number of constant regions: constant 8³ bricks plus 128³ tiles.
    pub fn tile_count(&self) -> usize {
        self.constants.len() + self.tiles.len()
    }

    /// Real heap bytes held by the grid.
    pub fn memory_bytes(&self) -> usize {
        self.map.memory_bytes()
            + self.values.memory_bytes()
            + self.constants.capacity() * 4
            + topology::hash_bytes(self.tiles.capacity(), std::mem::size_of::<(IVec3, f32)>())
            + self.name.capacity()
    }

    /// Bytes per active voxel and friends.
    pub fn memory_report(&self) -> MemoryReport {
        let bytes = self.memory_bytes();
        let active = self.active_voxel_count();
        MemoryReport {
            bytes,
            payload_bytes: self.values.memory_bytes(),
            active_voxels: active,
            bytes_per_active_voxel: if active == 0 {
                0.0
            } else {
                bytes as f64 / active as f64
            },
        }
    }

    /// The top-level brick map (diagnostics, benchmarks).
    pub fn brick_map(&self) -> &BrickMap {
        &self.map
    }

    /// A grid from a dense array with **x fastest**: value of voxel `(x, y, z)` is
    /// `data[x + dims[0]·(y + dims[1]·z)]`, placed at index `(x, y, z)`. Bricks whose values all
    /// equal the background are not stored. Errors when `data.len()` ≠ the product of `dims` or
    /// a dimension exceeds 2³⁰.
    pub fn from_dense(
        name: &str,
        dims: [usize; 3],
        data: &[f32],
        transform: Transform,
        background: f32,
    ) -> crate::Result<Grid> {
        Self::from_dense_storage(name, dims, data, transform, background, Storage::F32)
    }

    /// [`Grid::from_dense`] with a chosen storage precision.
    pub fn from_dense_storage(
        name: &str,
        dims: [usize; 3],
        data: &[f32],
        transform: Transform,
        background: f32,
        storage: Storage,
    ) -> crate::Result<Grid> {
        let n = dims[0]
            .checked_mul(dims[1])
            .and_then(|v| v.checked_mul(dims[2]));
        if n != Some(data.len()) || dims.iter().any(|&d| d > 1 << 30) {
            return Err(crate::Error::Invalid(format!(
                "grid `{name}`: dense dims {dims:?} do not match {} values",
                data.len()
            )));
        }
        let mut b = GridBuilder::new(name, background, transform);
        let nb = dims.map(|d| d.div_ceil(8));
        let mut leaf = [0.0f32; 512];
        for bx in 0..nb[0] {
            for by in 0..nb[1] {
                for bz in 0..nb[2] {
                    let mut any = false;
                    for (o, slot) in leaf.iter_mut().enumerate() {
                        let (x, y, z) =
                            (bx * 8 + (o >> 6), by * 8 + (o >> 3 & 7), bz * 8 + (o & 7));
                        *slot = if x < dims[0] && y < dims[1] && z < dims[2] {
                            data[x + dims[0] * (y + dims[1] * z)]
                        } else {
                            background
                        };
                        any |= slot.to_bits() != background.to_bits();
                    }
                    if any {
                        let org = IVec3::new(bx as i32, by as i32, bz as i32) * 8;
                        b.set_leaf(org, &leaf);
                    }
                }
            }
        }
        Ok(b.build(storage))
    }
}
