//! Sub-brick majorants: the levels below the 8³ brick that the walk descends into where a brick
//! is optically thick.
//!
//! A brick's range bounds the trilinear field over its whole box, so inside a dense, varying
//! brick most tentative collisions are null (smoke: σt/σmaj ≈ 0.3 at brick level). Where a brick's
//! slack costs more than the walk's budget of null collisions per crossing, it gets a
//! [`FineBrick`]: the ranges of its 2³ sub-blocks of 4³ voxels and of its 4³ cells of 2³ voxels,
//! each over its closed index box (so the one-voxel trilinear apron on the high faces is
//! included, as for bricks). The walk uses a sub-block as is when its own slack is within the
//! budget and descends to its cells otherwise (the `descend` mask, decided at build time).
//!
//! Ranges are stored as `u8` pairs relative to the brick's range on a quartic scale (see
//! [`level`]), rounded outwards against the decoding itself (the minimum down, the maximum up),
//! so they stay conservative:
//! 168 bytes per refined brick (8 % of a 2 KiB f32 leaf), and only optically thick bricks
//! are refined.
//!
//! The slack rule (see [`super::RangeParams`], whose `fine_slack` is the `slack` here): a box of
//! edge `h` voxels with range `[m, M]` is used as is when `(M − m) · opacity · h ≤ slack`, `opacity` being σt (per unit density) times
//! the world length of one voxel: `(M − m) · opacity · h` bounds the expected number of extra
//! null collisions one crossing of the box costs against an exact majorant.

use super::{max32, min32};
use crate::grid::{BrickKind, Grid};
use glam::IVec3;

/// The sub-brick ranges of one brick (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FineBrick {
    /// The brick (brick coordinates).
    pub(crate) brick: IVec3,
    /// The brick's range: the base the quantised ranges are relative to.
    pub(crate) base: (f32, f32),
    /// 4³-voxel sub-blocks, index `(x<<2)|(y<<1)|z` of the sub-block inside the brick.
    sub: [[u8; 2]; 8],
    /// 2³-voxel cells, index `(x<<4)|(y<<2)|z` of the cell inside the brick.
    cell: [[u8; 2]; 64],
    /// Bit `i`: sub-block `i` is walked cell by cell.
    pub(crate) descend: u8,
}

/// Whether a box of edge `h` voxels with range `r` is optically thin enough to use as is.
#[inline(always)]
pub(crate) fn is_thin(r: (f32, f32), h: f32, opacity: f32, slack: f32) -> bool {
    (r.1 - r.0) * opacity * h <= slack
}

impl FineBrick {
    /// The sub-brick ranges of brick `b` (brick coordinates) of `grid` when its range `base`
    /// (as the hierarchy has it) is too thick to walk whole; `None` otherwise.
    pub(crate) fn build(
        grid: &Grid,
        b: IVec3,
        base: (f32, f32),
        opacity: f32,
        slack: f32,
    ) -> Option<FineBrick> {
        if opacity <= 0.0 || is_thin(base, 8.0, opacity, slack) || base.1 <= base.0 {
            return None;
        }
        // The 9³ voxel values the brick's box reaches: its own from its leaf (or its constant),
        // the one-voxel apron on its high faces by lookups.
        let org = b * 8;
        let at = |x: i32, y: i32, z: i32| ((x * 9 + y) * 9 + z) as usize;
        let mut v = [0.0f32; 729];
        match grid.brick_kind(b) {
            BrickKind::Leaf(leaf) => {
                for off in 0..512usize {
                    let (x, y, z) = ((off >> 6) as i32, (off >> 3 & 7) as i32, (off & 7) as i32);
                    v[at(x, y, z)] = grid.values.get(leaf * 512 + off);
                }
            }
            BrickKind::Const(c) => {
                for x in 0..8 {
                    for y in 0..8 {
                        v[at(x, y, 0)..at(x, y, 8)].fill(c);
                    }
                }
            }
        }
        for x in 0..9 {
            for y in 0..9 {
                let z0 = if x == 8 || y == 8 { 0 } else { 8 };
                for z in z0..9 {
                    v[at(x, y, z)] = grid.value(org + IVec3::new(x, y, z));
                }
            }
        }
        // The range of each 2³-voxel cell over its closed box (3³ values); a 4³-voxel sub-block's
        // is the union of its 8 cells', the brick's the union of all.
        let mut cells = [(f32::INFINITY, f32::NEG_INFINITY); 64];
        for (i, r) in cells.iter_mut().enumerate() {
            let lo = corner4(i) * 2;
            for x in lo.x..=lo.x + 2 {
                for y in lo.y..=lo.y + 2 {
                    for z in lo.z..=lo.z + 2 {
                        *r = widen(*r, v[at(x, y, z)]);
                    }
                }
            }
        }
        let union = |a: (f32, f32), b: (f32, f32)| (min32(a.0, b.0), max32(a.1, b.1));
        let exact = cells
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |a, &c| union(a, c));
        let sub_range = |i: usize| {
            let s = corner2(i) * 2;
            (0..8).fold((f32::INFINITY, f32::NEG_INFINITY), |a, d| {
                let c = s + corner2(d);
                union(a, cells[((c.x << 4) | (c.y << 2) | c.z) as usize])
            })
        };
        // Never narrower than what the hierarchy already claims for the brick.
        let base = (base.0.min(exact.0), base.1.max(exact.1));
        let span = (base.1 - base.0) as f64;
        let code = |v: f32| (((v - base.0) as f64 / span).clamp(0.0, 1.0)).powf(0.25) * 255.0;
        // Rounded outwards against the very decoding the walk uses, so always conservative.
        let quantise = |r: (f32, f32)| -> [u8; 2] {
            let mut lo = code(r.0).floor() as u8;
            while lo > 0 && level(base, lo) > r.0 {
                lo -= 1;
            }
            let mut hi = code(r.1).ceil() as u8;
            while hi < 255 && level(base, hi) < r.1 {
                hi += 1;
            }
            [lo, hi]
        };
        let mut fb = FineBrick {
            brick: b,
            base,
            sub: [[0; 2]; 8],
            cell: [[0; 2]; 64],
            descend: 0,
        };
        for (i, s) in fb.sub.iter_mut().enumerate() {
            let r = sub_range(i);
            *s = quantise(r);
            if !is_thin(r, 4.0, opacity, slack) {
                fb.descend |= 1 << i;
            }
        }
        for (c, r) in fb.cell.iter_mut().zip(&cells) {
            *c = quantise(*r);
        }
        Some(fb)
    }

    #[inline(always)]
    fn decode(&self, q: [u8; 2]) -> (f32, f32) {
        (level(self.base, q[0]), level(self.base, q[1]))
    }

    /// The range of sub-block `i` (index `(x<<2)|(y<<1)|z`).
    #[inline(always)]
    pub(crate) fn sub(&self, i: usize) -> (f32, f32) {
        self.decode(self.sub[i])
    }

    /// The range of cell `i` (index `(x<<4)|(y<<2)|z`).
    #[inline(always)]
    pub(crate) fn cell(&self, i: usize) -> (f32, f32) {
        self.decode(self.cell[i])
    }

    /// The range used for the 2³-voxel cell `c` of this brick (coordinates in units of 2
    /// voxels, global) and the log₂ of its box's edge in those units: 1 for a sub-block walked
    /// whole, 0 for a cell.
    #[inline(always)]
    pub(crate) fn lookup(&self, c: IVec3) -> ((f32, f32), i32) {
        let s = c >> 1i32 & 1;
        let si = ((s.x << 2) | (s.y << 1) | s.z) as usize;
        if self.descend & (1 << si) == 0 {
            return (self.sub(si), 1);
        }
        let l = c & 3;
        (self.cell(((l.x << 4) | (l.y << 2) | l.z) as usize), 0)
    }

    /// Scale the base range (tests that need a wrong majorant).
    pub(crate) fn scale(&mut self, f: f32) {
        self.base = (self.base.0 * f, self.base.1 * f);
    }
}

/// The value of code `q` in a brick with range `base`: `base.0 + (base.1 − base.0)·(q/255)⁴`, exact
/// at both ends. The quartic spends the codes where a brick's values mostly are, far below a
/// spike: one voxel of 10⁷ in a brick of 0.01 still leaves the other cells within a few percent
/// of 0.01 (code 1 is 2.4·10⁻¹⁰ of the span), while near the top a step is 1.6 % of the span.
#[inline(always)]
fn level(base: (f32, f32), q: u8) -> f32 {
    let x = q as f32 * (1.0 / 255.0);
    let x2 = x * x;
    let mid = base.0 + (base.1 - base.0) * (x2 * x2);
    // Selects rather than a match: which code a cell has is unpredictable.
    let v = if q == 255 { base.1 } else { mid };
    if q == 0 {
        base.0
    } else {
        v
    }
}

/// `r` widened to hold `q` (values are never NaN: grids refuse them).
#[inline(always)]
fn widen(r: (f32, f32), q: f32) -> (f32, f32) {
    (min32(r.0, q), max32(r.1, q))
}

#[inline(always)]
fn corner2(i: usize) -> IVec3 {
    IVec3::new((i >> 2 & 1) as i32, (i >> 1 & 1) as i32, (i & 1) as i32)
}

#[inline(always)]
fn corner4(i: usize) -> IVec3 {
    IVec3::new((i >> 4 & 3) as i32, (i >> 2 & 3) as i32, (i & 3) as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{GridBuilder, Storage, Transform};

    #[test]
    fn fine_ranges_bound_every_value_and_are_tighter_than_the_brick() {
        let mut b = GridBuilder::new("ramp", 0.0, Transform::default());
        for x in 0..16 {
            for y in 0..16 {
                for z in 0..16 {
                    let v = ((x * 7 + y * 3 + z * 5) % 11) as f32 * 0.1 + (x as f32) * 0.05;
                    b.set_voxel(IVec3::new(x, y, z), v);
                }
            }
        }
        let g = b.build(Storage::F32);
        let mut base = (f32::INFINITY, f32::NEG_INFINITY);
        for x in 0..9 {
            for y in 0..9 {
                for z in 0..9 {
                    let v = g.value(IVec3::new(x, y, z));
                    base = (base.0.min(v), base.1.max(v));
                }
            }
        }
        let fb = FineBrick::build(&g, IVec3::ZERO, base, 10.0, 1.0).expect("thick brick");
        let mut narrower = 0;
        for i in 0..64 {
            let (lo, hi) = fb.cell(i);
            let o = corner4(i) * 2;
            for x in 0..=2 {
                for y in 0..=2 {
                    for z in 0..=2 {
                        let v = g.value(o + IVec3::new(x, y, z));
                        assert!(lo <= v && v <= hi, "cell {i}: {v} outside [{lo}, {hi}]");
                    }
                }
            }
            narrower += usize::from(hi - lo < base.1 - base.0);
        }
        assert!(
            narrower > 32,
            "only {narrower} of 64 cells are tighter than the brick"
        );
        for i in 0..8 {
            let (lo, hi) = fb.sub(i);
            assert!(lo >= base.0 && hi <= base.1);
        }
        assert!(FineBrick::build(&g, IVec3::ZERO, base, 1e-3, 1.0).is_none());
    }

    #[test]
    fn a_spike_leaves_the_other_cells_tight() {
        // One voxel of 1e7 in a brick of 0.01: linear codes would give every cell a maximum
        // of ~4e4; the quartic ones keep the cells away from the spike within 1 % of 0.01.
        let mut b = GridBuilder::new("spike", 0.0, Transform::default());
        for x in 0..16 {
            for y in 0..16 {
                for z in 0..16 {
                    b.set_voxel(IVec3::new(x, y, z), 0.01);
                }
            }
        }
        b.set_voxel(IVec3::new(1, 1, 1), 1e7);
        let g = b.build(Storage::F32);
        let fb = FineBrick::build(&g, IVec3::ZERO, (0.01, 1e7), 1.0, 1.0).expect("thick brick");
        for i in 0..64 {
            let (lo, hi) = fb.cell(i);
            let o = corner4(i) * 2;
            let touches = (0..3).all(|a| o[a] <= 1 && 1 <= o[a] + 2);
            assert!(lo <= 0.01 && hi >= if touches { 1e7 } else { 0.01 });
            if !touches {
                assert!(hi <= 0.0101, "cell {i} away from the spike: max {hi}");
            }
        }
    }
}
