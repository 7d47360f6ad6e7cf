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

/// What a dense source (x fastest: sample `x + nx·(y + ny·z)`) becomes: checked, budgeted and
/// laid out straight into the grid's storage, without an intermediate array or builder.
pub(crate) struct Dense<'a> {
    pub name: &'a str,
    pub dims: [usize; 3],
    pub transform: Transform,
    pub background: f32,
    pub storage: Storage,
    /// Bytes the caller holds while this runs (its file contents or samples).
    pub held: u64,
}

impl Dense<'_> {
    /// Fills `leaf` with brick `(bx, by, bz)`'s values; returns whether any differs from the
    /// background. With `check`, every value is counted and replaced as the policy says;
    /// without, only replaced (the second pass).
    fn brick(
        &self,
        bc: [usize; 3],
        leaf: &mut [f32; 512],
        sample: &impl Fn(usize) -> f32,
        check: &mut super::policy::ValueCheck,
        count: bool,
    ) -> bool {
        let [nx, ny, nz] = self.dims;
        leaf.fill(self.background);
        let lo = bc.map(|b| b * 8);
        let hi = [
            (lo[0] + 8).min(nx),
            (lo[1] + 8).min(ny),
            (lo[2] + 8).min(nz),
        ];
        let mut any = false;
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                let row = nx * (y + ny * z);
                for x in lo[0]..hi[0] {
                    let v = sample(row + x);
                    let v = if count {
                        check.voxel(IVec3::new(x as i32, y as i32, z as i32), v)
                    } else {
                        check.replace(v)
                    };
                    leaf[((x & 7) << 6) | ((y & 7) << 3) | (z & 7)] = v;
                    any |= v.to_bits() != self.background.to_bits();
                }
            }
        }
        any
    }

    /// Builds the grid. Pass 1 checks every value and counts the leaf and constant bricks; when
    /// the check fails or `held` + the grid's estimated bytes exceed `budget`, it stops before
    /// allocating anything. Pass 2 fills the storage. Returns the grid and the estimate.
    pub fn build(
        &self,
        sample: impl Fn(usize) -> f32,
        check: &mut super::policy::ValueCheck,
        budget: &super::budget::MemoryBudget,
    ) -> crate::Result<Option<(Grid, u64)>> {
        if self.dims.iter().any(|&d| d == 0 || d > 1 << 30) {
            return Err(crate::Error::Invalid(format!(
                "grid `{}`: dims {:?} out of range",
                self.name, self.dims
            )));
        }
        let background = check.background(self.background);
        let this = Dense {
            background,
            ..*self
        };
        let nb = self.dims.map(|d| d.div_ceil(8));
        let mut leaf = [0.0f32; 512];
        let (mut leaves, mut consts) = (0u64, 0u64);
        for bx in 0..nb[0] {
            for by in 0..nb[1] {
                for bz in 0..nb[2] {
                    if this.brick([bx, by, bz], &mut leaf, &sample, check, true) {
                        if leaf.iter().all(|v| v.to_bits() == leaf[0].to_bits()) {
                            consts += 1;
                        } else {
                            leaves += 1;
                        }
                    }
                }
            }
        }
        if check.failed() {
            return Ok(None);
        }
        let estimate =
            self.held
                .saturating_add(super::budget::grid_bytes(leaves, consts, self.storage));
        budget.check(&format!("grid `{}`", self.name), estimate)?;
        let (leaves, consts) = (leaves as usize, consts as usize);
        let mut f32s: Vec<f32> = Vec::new();
        let mut f16s: Vec<f16> = Vec::new();
        match self.storage {
            Storage::F32 => f32s.reserve_exact(leaves * 512),
            Storage::F16 => f16s.reserve_exact(leaves * 512),
        }
        let mut constants: Vec<f32> = Vec::with_capacity(consts);
        let mut entries: Vec<(IVec3, u32)> = Vec::with_capacity(leaves + consts);
        let mut range = (background, background);
        let mut widen = |v: f32| {
            range.0 = range.0.min(v);
            range.1 = range.1.max(v);
        };
        let (mut lo, mut hi) = (IVec3::MAX, IVec3::MIN);
        let mut leaf_index = 0u32;
        for bx in 0..nb[0] {
            for by in 0..nb[1] {
                for bz in 0..nb[2] {
                    if !this.brick([bx, by, bz], &mut leaf, &sample, check, false) {
                        continue;
                    }
                    let c = IVec3::new(bx as i32, by as i32, bz as i32);
                    lo = lo.min(c * 8);
                    hi = hi.max(c * 8 + 7);
                    if leaf.iter().all(|v| v.to_bits() == leaf[0].to_bits()) {
                        entries.push((c, CONST_BIT | constants.len() as u32));
                        constants.push(leaf[0]);
                        widen(leaf[0]);
                        continue;
                    }
                    entries.push((c, leaf_index));
                    leaf_index += 1;
                    match self.storage {
                        Storage::F32 => {
                            f32s.extend_from_slice(&leaf);
                            leaf.iter().for_each(|&v| widen(v));
                        }
                        Storage::F16 => {
                            for &v in leaf.iter() {
                                let h = f16::from_f32(v);
                                f16s.push(h);
                                widen(h.to_f32());
                            }
                        }
                    }
                }
            }
        }
        let grid = Grid {
            name: self.name.to_string(),
            background,
            transform: self.transform,
            storage: self.storage,
            map: BrickMap::build(&entries),
            values: match self.storage {
                Storage::F32 => Values::F32(f32s),
                Storage::F16 => Values::F16(f16s),
            },
            constants,
            tiles: CoordMap::default(),
            leaf_count: leaf_index as usize,
            range,
            bbox: lo.cmple(hi).all().then_some((lo, hi)),
        };
        Ok(Some((grid, estimate)))
    }
}
