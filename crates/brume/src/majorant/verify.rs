//! Build-time verification of a [`RangeGrid`]: proves that every value the trilinear field can
//! take inside a brick's box lies within the range every level of the hierarchy reports for
//! that brick, and widens any range that does not ("fix the bound", never silently bias).
//!
//! What is checked, for every brick `c` of the hierarchy (index box `[8c, 8c+8]³`, the brick plus
//! its high-face apron):
//! - every stored leaf voxel in the box — each leaf is read once, split into the eight parts
//!   that the eight bricks reaching it see (the whole leaf, its low faces, edges and corner);
//! - the value of every constant brick, large tile and the background under absent bricks in
//!   the box (per node: nodes with no stored brick within reach see the eight node values at
//!   their corners; other nodes walk their 17³ reach of brick slots);
//! - the global range (used by `DdaMode::Global` and the DDA's step-cap fallback) against all of
//!   the above;
//! - in `DdaMode::Uniform`, every cell of the uniform grid against the cell rebuilt from the grid
//!   and the verified node ranges.
//!
//! The ranges of level 2 (node), level 1 (block, where stored) and level 0 (brick, where
//! stored) are each checked, since the walk may stop at any of them. The cost is one pass over
//! the leaf payload plus about 5 000 slot lookups per node that holds data — a fraction of the
//! build itself.
//!
//! A correct build widens nothing; the count is a diagnostic for bugs (or float rounding) and is
//! reported by [`crate::medium::GridMedium`].

use super::{corner, local, Node, RangeGrid, NONE};
use crate::grid::{BrickKind, Grid};
use glam::IVec3;

#[inline]
fn widen(min: &mut f32, max: &mut f32, r: (f32, f32)) -> bool {
    let mut changed = false;
    if r.0 < *min {
        *min = r.0;
        changed = true;
    }
    if r.1 > *max {
        *max = r.1;
        changed = true;
    }
    changed
}

#[inline]
fn widen_node(n: &mut Node, r: (f32, f32)) -> bool {
    widen(&mut n.min, &mut n.max, r)
}

impl RangeGrid {
    /// Check the hierarchy against `grid` (the grid it was built from) and widen every range
    /// that misses a value its box reaches. Returns the number of widenings (0 for a correct
    /// build). See the module docs of `majorant::verify`.
    pub fn verify(&mut self, grid: &Grid) -> usize {
        let mut widened = 0usize;
        let (gmin, gmax) = grid.value_range();
        let mut global = (self.global.0, self.global.1);
        if widen(&mut global.0, &mut global.1, (gmin, gmax)) {
            widened += 1;
        }
        let hierarchy = !self.l2.is_empty();
        // Stored leaves: each reaches the boxes of eight bricks.
        grid.map.for_each(|b, _| {
            let BrickKind::Leaf(leaf) = grid.brick_kind(b) else {
                return;
            };
            for o in 0..8 {
                let part = leaf_part(grid, leaf, o);
                if widen(&mut global.0, &mut global.1, part) {
                    widened += 1;
                }
                if hierarchy {
                    widened += self.widen_brick(b - corner(o), part);
                }
            }
        });
        if hierarchy {
            widened += self.verify_constants(grid, &mut global);
        }
        self.global = global;
        widened + self.verify_fine(grid) + self.verify_uniform(grid)
    }

    /// The uniform mode's cells (`DdaMode::Uniform`) are derived from the grid and the (just
    /// verified) node ranges: rebuild them and widen (and count) every stored cell that misses
    /// part of its rebuilt range.
    fn verify_uniform(&mut self, grid: &Grid) -> usize {
        let Some(u) = &self.uniform else {
            return 0;
        };
        let fresh = super::uniform::UniformCells::build(
            grid,
            self.bounds.unwrap_or_default(),
            u.res as u32,
            (self.nmin, self.ndims),
            &self.l2,
            &self.detailed_nodes(grid),
        );
        let Some(u) = &mut self.uniform else {
            return 0;
        };
        let mut widened = 0;
        for (c, f) in u.cells.iter_mut().zip(&fresh.cells) {
            let (mut lo, mut hi) = *c;
            if widen(&mut lo, &mut hi, *f) {
                *c = (lo, hi);
                widened += 1;
            }
        }
        widened
    }

    /// Sub-brick ranges are exact by construction: rebuild each from the grid and replace (and
    /// count) any stored one that differs.
    fn verify_fine(&mut self, grid: &Grid) -> usize {
        let p = self.params;
        let mut widened = 0;
        for fb in &mut self.fine {
            // Rebuilt against the brick's range as stored (slack 0: always refined).
            let Some(fresh) =
                super::fine::FineBrick::build(grid, fb.brick, fb.base, p.opacity, 0.0)
            else {
                continue;
            };
            let mut fresh = fresh;
            fresh.descend = fb.descend;
            if fresh != *fb {
                *fb = fresh;
                widened += 1;
            }
        }
        widened
    }

    /// Constant bricks, tiles and the background under absent bricks.
    fn verify_constants(&mut self, grid: &Grid, global: &mut (f32, f32)) -> usize {
        let mut widened = 0;
        let (nmin, nd) = (self.nmin, self.ndims);
        let detailed = self.detailed_nodes(grid);
        let index = |n: IVec3| {
            let r = n - nmin;
            ((r.x * nd.y + r.y) * nd.z + r.z) as usize
        };
        for nx in 0..nd.x {
            for ny in 0..nd.y {
                for nz in 0..nd.z {
                    let n = nmin + IVec3::new(nx, ny, nz);
                    if !detailed[index(n)] {
                        let mut r = (f32::INFINITY, f32::NEG_INFINITY);
                        for o in 0..8 {
                            let v = grid.node_value(n + corner(o));
                            r = (r.0.min(v), r.1.max(v));
                        }
                        widen(&mut global.0, &mut global.1, r).then(|| widened += 1);
                        widened += self.widen_whole_node(index(n), r);
                        continue;
                    }
                    let base = n * 16;
                    for ax in 0..=16 {
                        for ay in 0..=16 {
                            for az in 0..=16 {
                                let a = base + IVec3::new(ax, ay, az);
                                let BrickKind::Const(v) = grid.brick_kind(a) else {
                                    continue;
                                };
                                widen(&mut global.0, &mut global.1, (v, v)).then(|| widened += 1);
                                for o in 0..8 {
                                    let c = a - corner(o);
                                    if (c >> 4i32) == n
                                        && c.cmpge(self.bmin).all()
                                        && c.cmple(self.bmax).all()
                                    {
                                        widened += self.widen_brick(c, (v, v));
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        widened
    }

    /// Widen every level's range that brick `c` can be given (clamped into the hierarchy).
    fn widen_brick(&mut self, c: IVec3, r: (f32, f32)) -> usize {
        if c.cmplt(self.bmin).any() || c.cmpgt(self.bmax).any() {
            return 0;
        }
        let n = (c >> 4i32) - self.nmin;
        let d = self.ndims;
        let i = ((n.x * d.y + n.y) * d.z + n.z) as usize;
        let mut widened = 0;
        let Some(node) = self.l2.get_mut(i) else {
            return 0;
        };
        widened += usize::from(widen_node(node, r));
        let child = node.child;
        if child == NONE {
            return widened;
        }
        let Some(mid) = self
            .l1
            .get_mut(child as usize)
            .map(|b| &mut b[local(c >> 2i32)])
        else {
            return widened;
        };
        widened += usize::from(widen_node(mid, r));
        let child = mid.child;
        if child == NONE {
            return widened;
        }
        if let Some(slot) = self.l0.get_mut(child as usize).map(|b| &mut b[local(c)]) {
            widened += usize::from(widen(&mut slot.0, &mut slot.1, r));
        }
        widened
    }

    /// Widen node `i` and everything below it.
    fn widen_whole_node(&mut self, i: usize, r: (f32, f32)) -> usize {
        let Some(node) = self.l2.get_mut(i) else {
            return 0;
        };
        let mut widened = usize::from(widen_node(node, r));
        if node.child == NONE {
            return widened;
        }
        let child = node.child as usize;
        let kids: Vec<u32> = match self.l1.get_mut(child) {
            Some(mids) => mids
                .iter_mut()
                .map(|m| {
                    widened += usize::from(widen_node(m, r));
                    m.child
                })
                .collect(),
            None => return widened,
        };
        for k in kids.into_iter().filter(|&k| k != NONE) {
            if let Some(block) = self.l0.get_mut(k as usize) {
                for s in block.iter_mut() {
                    widened += usize::from(widen(&mut s.0, &mut s.1, r));
                }
            }
        }
        widened
    }

    /// Scale every stored range (all levels and the global range) by `f`: for tests that need
    /// a deliberately wrong majorant (`f < 1` under-estimates a positive density).
    #[doc(hidden)]
    pub fn scale_ranges_for_testing(&mut self, f: f32) {
        let s = |r: &mut (f32, f32)| {
            r.0 *= f;
            r.1 *= f;
        };
        s(&mut self.global);
        for n in &mut self.l2 {
            n.min *= f;
            n.max *= f;
        }
        for b in &mut self.l1 {
            for n in b.iter_mut() {
                n.min *= f;
                n.max *= f;
            }
        }
        for b in &mut self.l0 {
            b.iter_mut().for_each(s);
        }
        for fb in &mut self.fine {
            fb.scale(f);
        }
        if let Some(u) = &mut self.uniform {
            u.cells.iter_mut().for_each(s);
        }
    }
}

/// The range of the part of leaf `leaf` that brick `b − corner(o)` reaches: local coordinate 0
/// on the axes set in `o`, everything on the others.
fn leaf_part(grid: &Grid, leaf: usize, o: usize) -> (f32, f32) {
    let c = corner(o);
    let ext = |a: i32| if a == 1 { 1 } else { 8 };
    let mut r = (f32::INFINITY, f32::NEG_INFINITY);
    for x in 0..ext(c.x) {
        for y in 0..ext(c.y) {
            for z in 0..ext(c.z) {
                let v = grid
                    .values
                    .get(leaf * 512 + ((x << 6) | (y << 3) | z) as usize);
                r = (r.0.min(v), r.1.max(v));
            }
        }
    }
    r
}
