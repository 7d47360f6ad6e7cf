//! Incremental construction of a [`Grid`] from voxels, leaves (as the OpenVDB reader produces)
//! and constant tiles.
//!
//! Parameters: `name`, `background: f32` (value of everything not stored), `transform`.
//! Precedence: within 8³ bricks, later calls override earlier ones. Large tiles (aligned 128³
//! multiples) sit *below* bricks: a brick stored anywhere inside a tile wins over the tile, in
//! whatever order they were given (a voxel written into a tile starts its brick from the tile
//! value). Nothing here panics on any coordinates or sizes.

use super::topology::{BrickMap, CoordMap, Values, CONST_BIT};
use super::{Grid, Storage, Transform, NODE};
use glam::IVec3;
use half::f16;

#[derive(Clone, Debug)]
enum Brick {
    Const(f32),
    Leaf(Box<[f32; 512]>),
}

/// Builds a [`Grid`]; see the module docs.
#[derive(Clone, Debug)]
pub struct GridBuilder {
    name: String,
    background: f32,
    transform: Transform,
    bricks: CoordMap<Brick>,
    tiles: CoordMap<f32>,
}

impl GridBuilder {
    pub fn new(name: &str, background: f32, transform: Transform) -> Self {
        GridBuilder {
            name: name.to_string(),
            background,
            transform,
            bricks: CoordMap::default(),
            tiles: CoordMap::default(),
        }
    }

    fn base_value(&self, ijk: IVec3) -> f32 {
        self.tiles
            .get(&(ijk >> 7))
            .copied()
            .unwrap_or(self.background)
    }

    /// Sets one voxel.
    pub fn set_voxel(&mut self, ijk: IVec3, v: f32) {
        let base = self.base_value(ijk);
        let b = self.bricks.entry(ijk >> 3).or_insert(Brick::Const(base));
        if let Brick::Const(c) = *b {
            if c.to_bits() == v.to_bits() {
                return;
            }
            *b = Brick::Leaf(Box::new([c; 512]));
        }
        if let Brick::Leaf(l) = b {
            l[super::brick_offset(ijk)] = v;
        }
    }

    /// Sets a whole 8³ leaf: `origin` is its low corner (rounded down to a multiple of 8),
    /// `values` are in leaf order, offset `(x<<6)|(y<<3)|z` (x slowest, as OpenVDB).
    pub fn set_leaf(&mut self, origin: IVec3, values: &[f32; 512]) {
        self.bricks
            .insert(origin >> 3, Brick::Leaf(Box::new(*values)));
    }

    /// Fills the cube `[origin, origin + size)³` with `v`. An aligned cube of a multiple of 128
    /// voxels is kept as 128³ tiles (cost `(size/128)³`, not per brick); otherwise covered 8³
    /// bricks become constant bricks and partly covered bricks are written voxel by voxel.
    /// `size ≤ 0` does nothing.
    pub fn fill_tile(&mut self, origin: IVec3, size: i32, v: f32) {
        if size <= 0 {
            return;
        }
        let o = origin.as_i64vec3();
        let s = size as i64;
        let lim = i32::MAX as i64 + 1;
        let hi = (o + s).min(glam::I64Vec3::splat(lim));
        let n = NODE as i64;
        if s % n == 0 && (o % n) == glam::I64Vec3::ZERO {
            let (n0, n1) = (o / n, (hi - 1).div_euclid(glam::I64Vec3::splat(n)));
            for x in n0.x..=n1.x {
                for y in n0.y..=n1.y {
                    for z in n0.z..=n1.z {
                        self.tiles
                            .insert(IVec3::new(x as i32, y as i32, z as i32), v);
                    }
                }
            }
            return;
        }
        let b0 = o.div_euclid(glam::I64Vec3::splat(8));
        let b1 = (hi - 1).div_euclid(glam::I64Vec3::splat(8));
        for bx in b0.x..=b1.x {
            for by in b0.y..=b1.y {
                for bz in b0.z..=b1.z {
                    let lo = glam::I64Vec3::new(bx, by, bz) * 8;
                    let bc = IVec3::new(bx as i32, by as i32, bz as i32);
                    if lo.cmpge(o).all() && (lo + 8).cmple(hi).all() {
                        self.bricks.insert(bc, Brick::Const(v));
                    } else {
                        let a = lo.max(o);
                        let b = (lo + 8).min(hi);
                        for x in a.x..b.x {
                            for y in a.y..b.y {
                                for z in a.z..b.z {
                                    self.set_voxel(IVec3::new(x as i32, y as i32, z as i32), v);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Finishes the grid. Leaves whose 512 values are equal become constant bricks; constant
    /// bricks equal to what lies beneath them (tile or background) are dropped. Leaf payloads are
    /// laid out in brick-coordinate order.
    pub fn build(self, storage: Storage) -> Grid {
        let GridBuilder {
            name,
            background,
            transform,
            bricks,
            tiles,
        } = self;
        let base = |b: IVec3| tiles.get(&(b >> 4)).copied().unwrap_or(background);
        let mut list: Vec<(IVec3, Brick)> = bricks
            .into_iter()
            .filter_map(|(c, b)| {
                let b = match b {
                    Brick::Leaf(l) if l.iter().all(|x| x.to_bits() == l[0].to_bits()) => {
                        Brick::Const(l[0])
                    }
                    other => other,
                };
                match b {
                    Brick::Const(v) if v.to_bits() == base(c).to_bits() => None,
                    b => Some((c, b)),
                }
            })
            .collect();
        list.sort_unstable_by_key(|(c, _)| (c.x, c.y, c.z));
        let leaves = list
            .iter()
            .filter(|(_, b)| matches!(b, Brick::Leaf(_)))
            .count();
        let mut f32s: Vec<f32> = Vec::new();
        let mut f16s: Vec<f16> = Vec::new();
        match storage {
            Storage::F32 => f32s.reserve_exact(leaves * 512),
            Storage::F16 => f16s.reserve_exact(leaves * 512),
        }
        let mut constants: Vec<f32> = Vec::new();
        let mut entries = Vec::with_capacity(list.len());
        let mut lo = IVec3::MAX;
        let mut hi = IVec3::MIN;
        let mut range = (background, background);
        let mut widen = |v: f32| {
            range.0 = range.0.min(v);
            range.1 = range.1.max(v);
        };
        let mut leaf_index = 0u32;
        for (c, b) in &list {
            lo = lo.min(*c * 8);
            hi = hi.max(*c * 8 + 7);
            match b {
                Brick::Const(v) => {
                    entries.push((*c, CONST_BIT | constants.len() as u32));
                    constants.push(*v);
                    widen(*v);
                }
                Brick::Leaf(l) => {
                    entries.push((*c, leaf_index));
                    leaf_index += 1;
                    match storage {
                        Storage::F32 => {
                            f32s.extend_from_slice(&l[..]);
                            l.iter().for_each(|&v| widen(v));
                        }
                        Storage::F16 => {
                            for &v in l.iter() {
                                let h = f16::from_f32(v);
                                f16s.push(h);
                                widen(h.to_f32());
                            }
                        }
                    }
                }
            }
        }
        for (n, v) in &tiles {
            lo = lo.min(*n * NODE);
            hi = hi.max(*n * NODE + (NODE - 1));
            widen(*v);
        }
        let bbox = (lo.cmple(hi).all()).then_some((lo, hi));
        constants.shrink_to_fit();
        let mut tiles = tiles;
        tiles.shrink_to_fit();
        Grid {
            name,
            background,
            transform,
            storage,
            map: BrickMap::build(&entries),
            values: match storage {
                Storage::F32 => Values::F32(f32s),
                Storage::F16 => Values::F16(f16s),
            },
            constants,
            tiles,
            leaf_count: leaves,
            range,
            bbox,
        }
    }
}
