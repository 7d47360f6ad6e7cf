//! The hierarchical DDA: walks a ray through the range hierarchy, yielding [`Segment`]s.
//!
//! Works in units of 2 voxels (index coordinates / 2), the edge of the finest level. The current
//! cell `c` is tracked as integers; at each step the coarsest usable level containing `c` is
//! chosen (node, block, brick, sub-block or cell: [`RangeGrid::coarse`], then the refined
//! brick's own lookup, which the walk keeps while it stays in that brick; a walk to
//! [`Depth::Bricks`] takes a refined brick whole, with its brick range), the ray's exit from
//! that box is computed with the slab formula, and `c` steps across every face hit at the exit
//! time (corners and edges step several axes at once); in a box of several cells the other axes
//! are re-derived from the exit point and clamped into the box, so rounding can never move `c`
//! backwards out of it (a single cell keeps them).
//! Zero-length pieces are dropped, a step cap guards against pathological input (the remainder
//! is then one segment with the global range). No allocation per ray.

use super::fine::FineBrick;
use super::{max32, min32, Coarse, DdaMode, Depth, RangeGrid, Segment, NONE};
use glam::{DVec3, IVec3};

const MAX_STEPS: u32 = 1 << 20;

/// The exit time of a still axis (index units of 2 voxels): beyond every `t` a walk reaches,
/// which is bounded by the hierarchy's box (below 2³¹ voxels across, see `Grid`'s coordinate
/// limit) and the ray's length.
const FAR: f64 = 1e300;

/// `max(a, b)` for numbers that are not NaN, in one instruction (`f64::max` also handles NaN).
#[inline(always)]
fn max_f(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `min(a, b)` for numbers that are not NaN, in one instruction.
#[inline(always)]
fn min_f(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// Iterator over the segments of one ray (see [`RangeGrid::segments`]).
#[derive(Clone, Debug)]
pub struct Segments<'a> {
    rg: &'a RangeGrid,
    o: DVec3,
    d: DVec3,
    /// `o` and `1/d` for the exit times: on a still axis (`d` = 0) `−FAR` and 1, so its exit
    /// time is `FAR` (beyond any `t` of the walk) without a select per step.
    o_face: DVec3,
    inv_face: DVec3,
    /// Whether the ray moves towards +∞ on each axis.
    pos: glam::BVec3,
    c: IVec3,
    /// The clamp box of `c` (inclusive, 2-voxel units).
    cmin: IVec3,
    cmax: IVec3,
    /// The refined brick the walk is in (brick coordinates), so steps inside it skip the
    /// coarse levels.
    fine: Option<(IVec3, &'a FineBrick)>,
    /// The block (coordinates of 4³ bricks) of the last coarse lookup and its `l0` index
    /// ([`NONE`] when that block is not stored), so the next brick in it skips the node.
    block: (IVec3, u32),
    t: f64,
    t_end: f64,
    steps: u32,
    /// Not the hierarchy: one global segment, or the uniform grid's cells.
    special: bool,
    /// Refined bricks are walked whole ([`Depth::Bricks`]).
    bricks: bool,
    pending: Option<Segment>,
    /// Lowest maximum and highest minimum inside `pending` (merge criterion).
    low_max: f32,
    high_min: f32,
}

impl<'a> Segments<'a> {
    pub(crate) fn new(
        rg: &'a RangeGrid,
        o: DVec3,
        d: DVec3,
        t0: f64,
        t1: f64,
        depth: Depth,
    ) -> Self {
        // The walk's units: 2 voxels, or the uniform grid's cells (module `uniform`).
        let (to_units, scale, cmin, cmax) = match &rg.uniform {
            Some(u) if rg.params.mode == DdaMode::Uniform => {
                (u.lo, u.scale, IVec3::ZERO, IVec3::splat(u.res - 1))
            }
            _ => (DVec3::ZERO, DVec3::splat(0.5), rg.bmin * 4, rg.bmax * 4 + 3),
        };
        let mut s = Segments {
            rg,
            o: (o - to_units) * scale,
            d: d * scale,
            o_face: DVec3::ZERO,
            inv_face: DVec3::ZERO,
            pos: glam::BVec3::FALSE,
            c: IVec3::ZERO,
            cmin,
            cmax,
            fine: None,
            block: (IVec3::ZERO, NONE),
            t: 0.0,
            t_end: 0.0,
            steps: 0,
            special: rg.params.mode != DdaMode::Hierarchy,
            bricks: depth == Depth::Bricks,
            pending: None,
            low_max: 0.0,
            high_min: 0.0,
        };
        let Some((lo, hi)) = rg.bounds else {
            return s;
        };
        if !(o.is_finite() && d.is_finite() && d != DVec3::ZERO && t0 <= t1) || t0.is_nan() {
            return s;
        }
        // One slab test in the walk's units, its reciprocals kept for the exit times. Halving
        // is exact, so in 2-voxel units the times equal those of the slab test in voxel units
        // bit for bit.
        let moving = s.d.cmpne(DVec3::ZERO);
        let inv = DVec3::select(moving, s.d.recip(), DVec3::ONE);
        let (blo, bhi) = match &rg.uniform {
            Some(u) if s.special => (DVec3::ZERO, DVec3::splat(u.res as f64)),
            _ => (lo / 2.0, hi / 2.0),
        };
        // A still axis misses unless its origin lies in the slab.
        if !((s.o.cmpge(blo) & s.o.cmple(bhi)) | moving).all() {
            return s;
        }
        let (ta, tb) = ((blo - s.o) * inv, (bhi - s.o) * inv);
        let near = DVec3::select(moving, ta.min(tb), DVec3::splat(f64::NEG_INFINITY));
        let far = DVec3::select(moving, ta.max(tb), DVec3::splat(f64::INFINITY));
        let (ta, tb) = (t0.max(near.max_element()), t1.min(far.min_element()));
        if ta > tb {
            return s;
        }
        s.t = ta;
        s.t_end = tb;
        let p = s.o + s.d * ta;
        s.c = crate::math::floor_ivec3(p).clamp(s.cmin, s.cmax);
        s.o_face = DVec3::select(moving, s.o, DVec3::splat(-FAR));
        s.inv_face = inv;
        s.pos = s.d.cmpgt(DVec3::ZERO);
        s
    }

    /// Hierarchy steps taken so far (diagnostics: bounded by the cells the ray crosses).
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The next unmerged, non-empty piece.
    #[inline(always)]
    fn raw_next(&mut self) -> Option<Segment> {
        while self.t < self.t_end {
            if self.special || self.steps >= MAX_STEPS {
                if let (Some(u), true) = (&self.rg.uniform, self.steps < MAX_STEPS) {
                    self.steps += 1;
                    match self.uniform_step(u) {
                        Some(seg) => return Some(seg),
                        None => continue,
                    }
                }
                let seg = Segment {
                    t0: self.t,
                    t1: self.t_end,
                    min: self.rg.global.0,
                    max: self.rg.global.1,
                };
                self.t = self.t_end;
                return Some(seg);
            }
            self.steps += 1;
            let b = self.c >> 2i32;
            let ((min, max), sh) = match self.fine {
                Some((fb_b, fb)) if same(fb_b, b) => fb.lookup(self.c),
                _ => {
                    // Inside the stored block of the last lookup, only that block is read.
                    let m = b >> 2i32;
                    let found = if self.block.1 != NONE && same(self.block.0, m) {
                        self.rg.in_block(self.block.1, b)
                    } else {
                        let (found, block) = self.rg.coarse(b);
                        self.block = (m, block);
                        found
                    };
                    match found {
                        Coarse::Range(r, sh) => (r, sh),
                        // Its brick range, never narrower than the hierarchy's (see `fine`).
                        Coarse::Fine(fb) if self.bricks => (fb.base, 2),
                        Coarse::Fine(fb) => {
                            self.fine = Some((b, fb));
                            fb.lookup(self.c)
                        }
                    }
                }
            };
            let lo = (self.c >> sh) << sh;
            let hi = lo + (1 << sh);
            // Exit time per axis through the face the ray moves towards (a still axis gets
            // `far`, beyond any `t` of the walk, from `o_face` and `inv_face`).
            let face = pick(self.pos, hi, lo).as_dvec3();
            let ta = (face - self.o_face) * self.inv_face;
            let t_exit = max_f(min_f(ta.x, min_f(ta.y, ta.z)), self.t);
            let t1 = min_f(t_exit, self.t_end);
            let t0 = self.t;
            if t_exit < self.t_end {
                // Axes whose face is hit at the exit step across it; inside a box of several
                // cells the other axes are re-derived from the exit point, a single cell keeps
                // them. Per-axis selects, not branches: which axis exits is unpredictable.
                let across = pick(self.pos, hi, lo - 1);
                let kept = match sh {
                    0 => self.c,
                    // A sub-block or brick (2 or 4 cells a side): the cell holding the exit
                    // point by comparisons against its inner faces, which is the floor of the
                    // clamped point below without a float-to-integer conversion.
                    1 | 2 => {
                        let p = self.o + self.d * t_exit;
                        let lf = lo.as_dvec3();
                        let n = (1 << sh) - 1;
                        IVec3::new(
                            lo.x + inner_faces_below(p.x, lf.x, n),
                            lo.y + inner_faces_below(p.y, lf.y, n),
                            lo.z + inner_faces_below(p.z, lf.z, n),
                        )
                    }
                    _ => {
                        // Clamped before the floor (the same for integer bounds): float min/max
                        // have no branches, integer ones become branches in this loop.
                        let p = self.o + self.d * t_exit;
                        let (l, h) = (lo.as_dvec3(), (hi - 1).as_dvec3());
                        let clamp = |x: f64, l: f64, h: f64| min_f(max_f(x, l), h);
                        crate::math::floor_ivec3(DVec3::new(
                            clamp(p.x, l.x, h.x),
                            clamp(p.y, l.y, h.y),
                            clamp(p.z, l.z, h.z),
                        ))
                    }
                };
                let exits = glam::BVec3::new(ta.x <= t_exit, ta.y <= t_exit, ta.z <= t_exit);
                let c = pick(exits, across, kept);
                if outside(c, self.cmin, self.cmax) {
                    return Some(self.finish_at_end(t0, min, max));
                }
                self.c = c;
            }
            self.t = t1;
            if t1 > t0 {
                return Some(Segment { t0, t1, min, max });
            }
        }
        None
    }
}

impl Segments<'_> {
    /// The last piece, from `t0` to `t_end`, when a step has left the walk's box: only rounding
    /// separates its exit from `t_end`.
    #[inline(always)]
    fn finish_at_end(&mut self, t0: f64, min: f32, max: f32) -> Segment {
        self.t = self.t_end;
        Segment {
            t0,
            t1: self.t_end,
            min,
            max,
        }
    }

    /// One step of the uniform grid's walk (see module `uniform`): the current cell's piece,
    /// `None` when it has zero length. The hierarchy's step for a single cell, with the range
    /// from the uniform grid. Out of line, so the hierarchy's loop stays as it was.
    #[inline(never)]
    fn uniform_step(&mut self, u: &super::uniform::UniformCells) -> Option<Segment> {
        let (min, max) = u.cell(self.c);
        let (lo, hi) = (self.c, self.c + 1);
        let face = pick(self.pos, hi, lo).as_dvec3();
        let ta = (face - self.o_face) * self.inv_face;
        let t_exit = max_f(min_f(ta.x, min_f(ta.y, ta.z)), self.t);
        let t0 = self.t;
        let t1 = min_f(t_exit, self.t_end);
        if t_exit < self.t_end {
            let exits = glam::BVec3::new(ta.x <= t_exit, ta.y <= t_exit, ta.z <= t_exit);
            let c = pick(exits, pick(self.pos, hi, lo - 1), self.c);
            if outside(c, self.cmin, self.cmax) {
                return Some(self.finish_at_end(t0, min, max));
            }
            self.c = c;
        }
        self.t = t1;
        (t1 > t0).then_some(Segment { t0, t1, min, max })
    }
}

/// How many of the faces `lo + 1 ..= lo + n` (n = 1 or 3) lie at or below `x`: the cell of `x`
/// in a box of `n + 1` cells from `lo`, clamped into it (a NaN counts as below every face).
#[inline(always)]
fn inner_faces_below(x: f64, lo: f64, n: i32) -> i32 {
    let a = (x >= lo + 1.0) as i32;
    if n == 1 {
        return a;
    }
    a + (x >= lo + 2.0) as i32 + (x >= lo + 3.0) as i32
}

/// `a` where `m` holds, else `b`, by bit masks (glam's `select` compiles to a branch per axis).
#[inline(always)]
fn pick(m: glam::BVec3, a: IVec3, b: IVec3) -> IVec3 {
    let m = IVec3::new(-(m.x as i32), -(m.y as i32), -(m.z as i32));
    (a & m) | (b & !m)
}

/// `a == b` with one branch (the derived `==` branches per axis).
#[inline(always)]
fn same(a: IVec3, b: IVec3) -> bool {
    ((a.x ^ b.x) | (a.y ^ b.y) | (a.z ^ b.z)) == 0
}

/// Whether `c` lies outside the inclusive box `[lo, hi]`, with one branch.
#[inline(always)]
fn outside(c: IVec3, lo: IVec3, hi: IVec3) -> bool {
    let below = (c.x < lo.x) | (c.y < lo.y) | (c.z < lo.z);
    let above = (c.x > hi.x) | (c.y > hi.y) | (c.z > hi.z);
    below | above
}

impl Segments<'_> {
    /// Hands the segments to `visit` in ray order while it returns `true` (the same segments
    /// the iterator yields); returns `false` when `visit` stopped the walk.
    ///
    /// The walk's state stays in this call's registers for the whole ray, where the iterator
    /// loads and stores it on every `next` (most calls take about one step).
    #[inline(always)]
    pub fn walk(mut self, mut visit: impl FnMut(Segment) -> bool) -> bool {
        while let Some(s) = self.merged_next() {
            if !visit(s) {
                return false;
            }
        }
        true
    }

    /// The next merged segment (see [`Iterator::next`]).
    #[inline(always)]
    fn merged_next(&mut self) -> Option<Segment> {
        let merge = self.rg.params.merge;
        loop {
            let Some(s) = self.raw_next() else {
                return self.pending.take();
            };
            let Some(p) = self.pending else {
                self.pending = Some(s);
                self.low_max = s.max;
                self.high_min = s.min;
                continue;
            };
            if merge > 0.0 {
                let max = max32(p.max, s.max);
                let min = min32(p.min, s.min);
                let low_max = min32(self.low_max, s.max);
                let high_min = max32(self.high_min, s.min);
                let scale = max32(max.abs(), min.abs());
                if max - low_max <= merge * scale && high_min - min <= merge * scale {
                    self.pending = Some(Segment {
                        t0: p.t0,
                        t1: s.t1,
                        min,
                        max,
                    });
                    self.low_max = low_max;
                    self.high_min = high_min;
                    continue;
                }
            }
            self.pending = Some(s);
            self.low_max = s.max;
            self.high_min = s.min;
            return Some(p);
        }
    }
}

impl Iterator for Segments<'_> {
    type Item = Segment;

    fn next(&mut self) -> Option<Segment> {
        self.merged_next()
    }
}
