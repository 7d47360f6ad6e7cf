//! A uniform majorant grid: the hierarchy's support box split into `resolution` equal cells on
//! every axis, each holding the range of the trilinear interpolant over it — the structure
//! pbrt-v4's grid media walk (16³ cells, a 3D DDA). brume's own walk is the hierarchy; this mode
//! exists to compare against it (and to replay pbrt's tentative collisions on its own scenes).
//!
//! Parameters (`RangeParams`): `mode = "uniform"` and `resolution` (`u32`, default 16, 1–256).
//! `tight`, `slack` and `fine_slack` do not apply (no sub-brick levels are built); `merge` still merges
//! neighbouring cells along the ray (0 walks every cell, as pbrt does).
//!
//! ```toml
//! [[medium]]
//! type = "grid"
//! density = { file = "smoke.vdb", grid = "density" }
//! sigma_s = 4.0
//! majorant = { mode = "uniform", resolution = 16, merge = 0 }
//! ```
//!
//! A cell's range is the union of the values of every voxel whose trilinear support (the open
//! box of half-width 1 around it) reaches the cell's closed box, so it bounds the interpolant
//! everywhere in the cell. Values come from stored leaves voxel by voxel where a leaf straddles
//! cell faces (else from the leaf's whole range), from constant bricks and tiles by value, and
//! from the node ranges of the hierarchy where no brick is stored nearby, and from the tile or
//! background value of the nodes just beyond the hierarchy's high faces. `RangeGrid::verify`
//! rebuilds the cells from the verified node ranges and widens any stored cell that misses part
//! of its rebuilt range.

use super::{union, Node};
use crate::grid::{BrickKind, Grid};
use glam::{DVec3, IVec3};

/// The most cells a side (256³ cells hold 128 MiB of ranges).
pub const MAX_RESOLUTION: u32 = 256;

/// The default resolution, pbrt-v4's.
pub const DEFAULT_RESOLUTION: u32 = 16;

/// The cells and their placement in index space.
#[derive(Clone, Debug)]
pub(crate) struct UniformCells {
    pub res: i32,
    /// The box's low corner (index space) and cells per index unit on each axis.
    pub lo: DVec3,
    pub scale: DVec3,
    /// `(min, max)` per cell, z fastest.
    pub cells: Vec<(f32, f32)>,
}

impl UniformCells {
    /// The range of cell `c` (inside `[0, res)³`).
    #[inline(always)]
    pub fn cell(&self, c: IVec3) -> (f32, f32) {
        let r = self.res;
        self.cells[((c.x * r + c.y) * r + c.z) as usize]
    }

    /// Heap bytes.
    pub fn memory_bytes(&self) -> usize {
        self.cells.capacity() * std::mem::size_of::<(f32, f32)>()
    }

    /// The inclusive cell range on each axis of the closed index box `[a, b]`, clamped into the
    /// grid (`None` when it misses).
    fn cells_of(&self, a: DVec3, b: DVec3) -> Option<(IVec3, IVec3)> {
        let lo = ((a - self.lo) * self.scale).floor();
        let hi = ((b - self.lo) * self.scale).floor();
        let top = DVec3::splat((self.res - 1) as f64);
        if hi.cmplt(DVec3::ZERO).any() || lo.cmpgt(top).any() {
            return None;
        }
        Some((
            lo.clamp(DVec3::ZERO, top).as_ivec3(),
            hi.clamp(DVec3::ZERO, top).as_ivec3(),
        ))
    }

    /// Adds `r` to every cell reached by the closed index box `[a, b]`.
    fn add(&mut self, a: DVec3, b: DVec3, r: (f32, f32)) {
        let Some((lo, hi)) = self.cells_of(a, b) else {
            return;
        };
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    let i = ((x * self.res + y) * self.res + z) as usize;
                    self.cells[i] = union(self.cells[i], r);
                }
            }
        }
    }

    /// Builds the cells over the support box `[lo, hi]` (index space) of `grid`. `nodes` are the
    /// hierarchy's level-2 nodes (dense from node `nmin`, `ndims` of them) and `detailed` marks
    /// those whose box reaches a stored brick; the others hold the range of every value in
    /// their box.
    pub fn build(
        grid: &Grid,
        (lo, hi): (DVec3, DVec3),
        res: u32,
        (nmin, ndims): (IVec3, IVec3),
        nodes: &[Node],
        detailed: &[bool],
    ) -> UniformCells {
        let res = res.clamp(1, MAX_RESOLUTION) as i32;
        let n = res as usize;
        let mut u = UniformCells {
            res,
            lo,
            scale: DVec3::splat(res as f64) / (hi - lo),
            cells: vec![(f32::INFINITY, f32::NEG_INFINITY); n * n * n],
        };
        let one = DVec3::ONE;
        let mut i = 0;
        for nx in 0..ndims.x {
            for ny in 0..ndims.y {
                for nz in 0..ndims.z {
                    let node = nmin + IVec3::new(nx, ny, nz);
                    let base = (node * 128).as_dvec3();
                    // Nodes beyond the array on its high faces (their values reach the
                    // support box's last voxel) hold their tile value or the background.
                    for o in 1..8 {
                        let m = node + super::corner(o);
                        if (m - nmin).cmpge(ndims).any() {
                            let v = grid.node_value(m);
                            let mb = (m * 128).as_dvec3();
                            u.add(mb - one, mb + 128.0, (v, v));
                        }
                    }
                    if !detailed[i] {
                        // Every voxel of the node has a value in its range; their supports
                        // reach one voxel beyond its box.
                        let r = (nodes[i].min, nodes[i].max);
                        u.add(base - one, base + 128.0, r);
                    } else {
                        for j in 0..4096 {
                            let o = IVec3::new(j >> 8, (j >> 4) & 15, j & 15);
                            u.add_brick(grid, node * 16 + o);
                        }
                    }
                    i += 1;
                }
            }
        }
        debug_assert_eq!(nodes.len(), i);
        // Cells no value reached (none should remain): the widest range, not a hole.
        let all = u
            .cells
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |a, &c| union(a, c));
        for c in &mut u.cells {
            if c.0 > c.1 {
                *c = all;
            }
        }
        u
    }

    /// The voxels of brick `b` (brick coordinates).
    fn add_brick(&mut self, grid: &Grid, b: IVec3) {
        let v0 = (b * 8).as_dvec3();
        let (a, z) = (v0 - 1.0, v0 + 8.0);
        match grid.brick_kind(b) {
            BrickKind::Const(v) => self.add(a, z, (v, v)),
            BrickKind::Leaf(leaf) => {
                let Some((clo, chi)) = self.cells_of(a, z) else {
                    return;
                };
                let value = |off: usize| grid.values.get(leaf * 512 + off);
                if clo == chi {
                    // The whole brick's supports lie in one cell.
                    let r = (0..512).fold((f32::INFINITY, f32::NEG_INFINITY), |r, off| {
                        let v = value(off);
                        union(r, (v, v))
                    });
                    self.add(a, z, r);
                    return;
                }
                for off in 0..512usize {
                    let l =
                        IVec3::new((off >> 6) as i32, ((off >> 3) & 7) as i32, (off & 7) as i32);
                    let p = v0 + l.as_dvec3();
                    let v = value(off);
                    self.add(p - 1.0, p + 1.0, (v, v));
                }
            }
        }
    }
}
