//! Acceleration derived once from a grid: a value-range hierarchy and a DDA over it.
//!
//! Level 0 is the 8³-voxel brick, level 1 a block of 4³ bricks (32 voxels), level 2 a node of
//! 16³ bricks (128 voxels). The range of a brick is the min and max of the trilinear interpolant
//! over the brick's index-space box `[8b, 8b+8]³`, i.e. over voxels `8b ..= 8b+8` on each axis —
//! the brick plus the one-voxel apron on its high faces that trilinear cells at the high face
//! reach (absent neighbours contribute their tile value or the background). For trilinear data
//! the extrema over a cell are at its corners, so the ranges are exact, not padded. Coarser
//! levels are unions of their children; a child block is stored only where the children differ.
//! Nodes with no stored brick nearby (tile or background only) are kept at node level with the
//! range of the values their box reaches.
//!
//! Parameters ([`RangeParams`]):
//! - `tight: f32` (default 0.2, ≥ 0): a coarse node is used as is when
//!   `max − min ≤ tight·max(|max|, |min|)`; otherwise the walk descends.
//! - `merge: f32` (default 0.1, ≥ 0; 0 = no merging): neighbouring segments are merged while the
//!   spread of their maxima and the spread of their minima both stay within
//!   `merge·max(|max|, |min|)`.
//! - `mode` (default `Hierarchy`): `Global` yields one segment with the whole grid's range;
//!   `Uniform` walks a grid of `resolution`³ equal cells instead (module `uniform`, pbrt-v4's
//!   16³ majorant grid).
//! - `resolution: Option<u32>` (`Uniform` only; default 16, 1–256): cells a side.
//! - `slack: f32` (default 1, > 0): for media (which set the hidden `opacity`, σt per unit
//!   density times the voxel length), a node or block is also used as is when its slack costs
//!   at most this many expected null collisions per crossing, `(max − min)·opacity·edge ≤
//!   slack`.
//! - `fine_slack: f32` (default 0.15, > 0): the same rule for the levels below: a brick thicker
//!   than that is refined into 4³-voxel sub-blocks, and a sub-block thicker than that into
//!   2³-voxel cells (module `fine`). Smaller is tighter (fewer null collisions, more walk steps).
//!   The two differ because a box's walk steps cost little where flights end inside it (thick
//!   bricks) and are all waste where they cross it (thin nodes, and every shadow ray, which
//!   walks to bricks only). `fine_slack` 0.15 against 1 (both `slack` 1), at 64 spp (MSE over
//!   16 seeds against 4096-spp references, interleaved CPU time): `smoke` MSE 0.94× in
//!   0.99× the time (free-flight σt/σmaj 0.44 → 0.62), `mitsuba_grid` 0.93×, `explosion`
//!   0.77×, OpenVDB's 1-M-voxel smoke sample 0.95× in 1.05×; `slack` 0.15 too cost that
//!   sample 1.10× the time. Each refined brick takes 168 bytes (`smoke`: 173 of 206 instead
//!   of 84).
//!
//! Grids whose node bounding box exceeds 2²² nodes (very scattered bricks) fall back to `Global`.
//!
//! [`RangeGrid::verify`] (module `verify`) checks a built hierarchy (and the uniform mode's
//! cells) against its grid and widens any range that misses a value; the grid medium runs it
//! once at build time.

mod dda;
mod fine;
pub mod loose;
pub mod uniform;
mod verify;

pub use dda::Segments;

use crate::grid::{BrickKind, Grid};
use glam::IVec3;

/// How [`RangeGrid::segments`] bounds the ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DdaMode {
    /// Walk the hierarchy.
    #[default]
    Hierarchy,
    /// One segment with the global range (for comparisons).
    Global,
    /// A uniform grid of `resolution`³ cells over the support box (for comparisons).
    Uniform,
}

/// How deep a walk of [`RangeGrid::segments_to`] descends.
///
/// The sub-brick levels (module `fine`) exist for free flights: there a null collision costs a
/// lookup and buys nothing, so tighter bounds pay for their extra walk steps. Ratio tracking
/// is the other way round: every tentative collision multiplies in one more sample of
/// `1 − σt/μ`, so a looser μ lowers the estimator's variance, and its extra lookups cost about
/// what the sub-brick steps they replace did (`smoke`, 16 spp: 0.99× the instructions, 0.94×
/// the MSE at 64 spp).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Depth {
    /// Down to the finest level the hierarchy stores (the 2³-voxel cells of refined bricks).
    #[default]
    Cells,
    /// Refined bricks are walked whole, with their brick range (shadow rays).
    Bricks,
}

/// Build and walk parameters (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangeParams {
    pub tight: f32,
    pub merge: f32,
    pub mode: DdaMode,
    pub slack: f32,
    pub fine_slack: f32,
    /// Cells a side of the `Uniform` mode's grid (`None`: 16).
    pub resolution: Option<u32>,
    /// σt per unit density times the world length of one voxel (set by the medium that owns the
    /// hierarchy; 0 = no optical-depth rule and no sub-brick levels).
    #[serde(skip)]
    pub opacity: f32,
}

impl Default for RangeParams {
    fn default() -> Self {
        RangeParams {
            tight: 0.2,
            merge: 0.1,
            mode: DdaMode::Hierarchy,
            slack: 1.0,
            fine_slack: 0.15,
            resolution: None,
            opacity: 0.0,
        }
    }
}

/// A ray interval with bounds on the field's values over it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub min: f32,
    pub max: f32,
}

const NONE: u32 = u32::MAX;
const MAX_NODES: i64 = 1 << 22;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Node {
    pub min: f32,
    pub max: f32,
    pub child: u32,
}

/// The value-range hierarchy of one grid.
#[derive(Clone, Debug)]
pub struct RangeGrid {
    pub(crate) params: RangeParams,
    /// Support box of the grid in index space, `None` when the grid is empty.
    pub(crate) bounds: Option<(glam::DVec3, glam::DVec3)>,
    /// Brick-coordinate clamp box (inclusive).
    pub(crate) bmin: IVec3,
    pub(crate) bmax: IVec3,
    /// Level-2 nodes, dense over `[nmin, nmin + ndims)`, z fastest.
    pub(crate) nmin: IVec3,
    pub(crate) ndims: IVec3,
    pub(crate) l2: Vec<Node>,
    pub(crate) l1: Vec<[Node; 64]>,
    pub(crate) l0: Vec<[(f32, f32); 64]>,
    /// Per `l0` block, the index into `fine` of each brick's sub-brick ranges (`NONE`: walked whole).
    pub(crate) l0_fine: Vec<[u32; 64]>,
    pub(crate) fine: Vec<fine::FineBrick>,
    pub(crate) global: (f32, f32),
    /// The cells of `DdaMode::Uniform`.
    pub(crate) uniform: Option<uniform::UniformCells>,
}

/// `min(a, b)` for numbers that are not NaN, in one instruction (`f32::min` also handles NaN).
#[inline(always)]
fn min32(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// `max(a, b)` for numbers that are not NaN, in one instruction.
#[inline(always)]
fn max32(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

#[inline]
fn union(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    (a.0.min(b.0), a.1.max(b.1))
}

#[inline]
fn local(c: IVec3) -> usize {
    let l = c & 3;
    ((l.x << 4) | (l.y << 2) | l.z) as usize
}

/// Is the range tight enough to use without descending?
#[inline(always)]
pub(crate) fn is_tight(min: f32, max: f32, tight: f32) -> bool {
    max - min <= tight * max.abs().max(min.abs())
}

/// May the walk use a box of edge `h` voxels with this range as is (relatively tight, or thin
/// enough by the slack rule)?
#[inline(always)]
fn usable(min: f32, max: f32, h: f32, p: &RangeParams) -> bool {
    is_tight(min, max, p.tight)
        || (p.opacity > 0.0 && fine::is_thin((min, max), h, p.opacity, p.slack))
}

/// What [`RangeGrid::coarse`] finds for a brick.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Coarse<'a> {
    /// A range and the log₂ of its box's edge in 2-voxel units (see [`RangeGrid::coarse`]).
    Range((f32, f32), i32),
    /// The brick is refined.
    Fine(&'a fine::FineBrick),
}

/// What [`RangeGrid::loose_bricks`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LooseBricks {
    /// Bricks with a loose cell.
    pub count: usize,
    /// Index coordinates of the origin of the loosest one.
    pub worst_brick: IVec3,
    /// Its worst cell's expected extra null collisions per crossing.
    pub worst: f32,
}

impl RangeGrid {
    /// Derives the hierarchy from `grid`.
    pub fn build(grid: &Grid, params: RangeParams) -> RangeGrid {
        let mut rg = RangeGrid {
            params,
            bounds: None,
            bmin: IVec3::ZERO,
            bmax: IVec3::ZERO,
            nmin: IVec3::ZERO,
            ndims: IVec3::ZERO,
            l2: Vec::new(),
            l1: Vec::new(),
            l0: Vec::new(),
            l0_fine: Vec::new(),
            fine: Vec::new(),
            global: grid.value_range(),
            uniform: None,
        };
        let Some((lo, hi)) = grid.index_bbox() else {
            return rg;
        };
        rg.bounds = Some((lo.as_dvec3() - 1.0, hi.as_dvec3() + 1.0));
        rg.bmin = (lo >> 3i32) - 1;
        rg.bmax = hi >> 3i32;
        rg.nmin = rg.bmin >> 4i32;
        let nmax = rg.bmax >> 4i32;
        let ext = nmax.as_i64vec3() - rg.nmin.as_i64vec3() + 1;
        if ext.x * ext.y * ext.z > MAX_NODES {
            rg.params.mode = DdaMode::Global;
            return rg;
        }
        rg.ndims = ext.as_ivec3();
        let subs = leaf_subranges(grid);
        // Nodes whose box reaches a stored brick.
        let nd = rg.ndims;
        let nmin = rg.nmin;
        let node_index = |n: IVec3| {
            let r = n - nmin;
            ((r.x * nd.y + r.y) * nd.z + r.z) as usize
        };
        let detailed = rg.detailed_nodes(grid);
        let brick_range = |b: IVec3| -> (f32, f32) {
            let mut r = (f32::INFINITY, f32::NEG_INFINITY);
            for o in 0..8 {
                r = union(r, brick_sub(grid, &subs, b + corner(o), o));
            }
            r
        };
        let mut l2 = Vec::with_capacity(detailed.len());
        let mut global = (f32::INFINITY, f32::NEG_INFINITY);
        for nx in 0..nd.x {
            for ny in 0..nd.y {
                for nz in 0..nd.z {
                    let n = nmin + IVec3::new(nx, ny, nz);
                    let node = if detailed[node_index(n)] {
                        rg.build_node(grid, n, &brick_range)
                    } else {
                        let mut r = (f32::INFINITY, f32::NEG_INFINITY);
                        for o in 0..8 {
                            let v = grid.node_value(n + corner(o));
                            r = union(r, (v, v));
                        }
                        Node {
                            min: r.0,
                            max: r.1,
                            child: NONE,
                        }
                    };
                    global = union(global, (node.min, node.max));
                    l2.push(node);
                }
            }
        }
        if params.mode == DdaMode::Uniform {
            rg.uniform = Some(uniform::UniformCells::build(
                grid,
                rg.bounds.unwrap_or_default(),
                params.resolution.unwrap_or(uniform::DEFAULT_RESOLUTION),
                (nmin, nd),
                &l2,
                &detailed,
            ));
        }
        rg.l2 = l2;
        rg.global = global;
        // The levels grew by pushes; what they hold is all they keep.
        rg.l1.shrink_to_fit();
        rg.l0.shrink_to_fit();
        rg.l0_fine.shrink_to_fit();
        rg.fine.shrink_to_fit();
        rg
    }

    /// One level-2 node. Children the walk would never visit (the node or block is usable as
    /// is, see [`usable`]) are not stored, so the walk's lookups only test for a child.
    fn build_node(
        &mut self,
        grid: &Grid,
        n: IVec3,
        brick_range: &impl Fn(IVec3) -> (f32, f32),
    ) -> Node {
        let p = self.params;
        let mut blocks = [[(0.0f32, 0.0f32); 64]; 64];
        let mut mids = [Node {
            min: 0.0,
            max: 0.0,
            child: NONE,
        }; 64];
        let mut nr = (f32::INFINITY, f32::NEG_INFINITY);
        for (i, (mid, block)) in mids.iter_mut().zip(blocks.iter_mut()).enumerate() {
            let m = n * 4 + corner4(i);
            let mut r = (f32::INFINITY, f32::NEG_INFINITY);
            for (j, slot) in block.iter_mut().enumerate() {
                *slot = brick_range(m * 4 + corner4(j));
                r = union(r, *slot);
            }
            (mid.min, mid.max) = r;
            nr = union(nr, r);
        }
        let node = |child| Node {
            min: nr.0,
            max: nr.1,
            child,
        };
        if usable(nr.0, nr.1, 128.0, &p) {
            return node(NONE);
        }
        for (i, (mid, block)) in mids.iter_mut().zip(blocks.iter()).enumerate() {
            if usable(mid.min, mid.max, 32.0, &p) {
                continue;
            }
            let m = n * 4 + corner4(i);
            let mut fines = [NONE; 64];
            for (j, f) in fines.iter_mut().enumerate() {
                let b = m * 4 + corner4(j);
                let in_bounds = b.cmpge(self.bmin).all() && b.cmple(self.bmax).all();
                if in_bounds && p.mode == DdaMode::Hierarchy {
                    if let Some(fb) =
                        fine::FineBrick::build(grid, b, block[j], p.opacity, p.fine_slack)
                    {
                        self.fine.push(fb);
                        *f = (self.fine.len() - 1) as u32;
                    }
                }
            }
            let uniform = block.iter().all(|x| *x == block[0]) && fines.iter().all(|&f| f == NONE);
            if !uniform {
                self.l0.push(*block);
                self.l0_fine.push(fines);
                mid.child = (self.l0.len() - 1) as u32;
            }
        }
        let uniform = mids
            .iter()
            .all(|x| x.child == NONE && (x.min, x.max) == (mids[0].min, mids[0].max));
        if uniform {
            return node(NONE);
        }
        self.l1.push(mids);
        node((self.l1.len() - 1) as u32)
    }

    /// The parameters in use (the mode may have fallen back to `Global`).
    pub fn params(&self) -> RangeParams {
        self.params
    }

    /// The range over the whole grid, background included.
    pub fn global_range(&self) -> (f32, f32) {
        self.global
    }

    /// Heap bytes of the hierarchy.
    pub fn memory_bytes(&self) -> usize {
        self.l2.capacity() * std::mem::size_of::<Node>()
            + self.l1.capacity() * std::mem::size_of::<[Node; 64]>()
            + self.l0.capacity() * std::mem::size_of::<[(f32, f32); 64]>()
            + self.l0_fine.capacity() * std::mem::size_of::<[u32; 64]>()
            + self.fine.capacity() * std::mem::size_of::<fine::FineBrick>()
            + self.uniform.as_ref().map_or(0, |u| u.memory_bytes())
    }

    /// Bricks refined into sub-brick levels (diagnostics).
    pub fn refined_bricks(&self) -> usize {
        self.fine.len()
    }

    /// Bricks whose majorant stays loose even at the finest level: some 2³-voxel cell where one
    /// crossing can cost more than `collisions` null collisions against an exact bound,
    /// `(max − min)·opacity·2 > collisions`. Delta and ratio tracking crawl there (and may reach
    /// [`crate::tracking::MAX_TENTATIVE`]). `None` when there are none or no opacity is known.
    pub fn loose_bricks(&self, collisions: f32) -> Option<LooseBricks> {
        let opacity = self.params.opacity;
        if opacity <= 0.0 {
            return None;
        }
        let mut out: Option<LooseBricks> = None;
        for fb in &self.fine {
            let worst = (0..64)
                .map(|i| {
                    let (lo, hi) = fb.cell(i);
                    (hi - lo) * opacity * 2.0
                })
                .fold(0.0f32, f32::max);
            if worst > collisions {
                let o = out.get_or_insert(LooseBricks {
                    count: 0,
                    worst_brick: fb.brick * 8,
                    worst,
                });
                o.count += 1;
                if worst > o.worst {
                    o.worst = worst;
                    o.worst_brick = fb.brick * 8;
                }
            }
        }
        out
    }

    /// What the walk uses for brick `b` (brick coordinates): a node, block or brick range with
    /// the log₂ of its box's edge in 2-voxel units (6 node of 128 voxels, 4 block, 2 brick), or
    /// the brick's sub-brick ranges ([`fine::FineBrick::lookup`]: 1 sub-block, 0 cell), which the
    /// walk keeps while it stays in that brick. With the answer comes the `l0` index of the
    /// brick's block when the block is stored, so the walk can look its next brick up in that
    /// block alone ([`RangeGrid::in_block`]) while it stays there.
    #[inline(always)]
    pub(crate) fn coarse(&self, b: IVec3) -> (Coarse<'_>, u32) {
        let r = (b >> 4i32) - self.nmin;
        let d = self.ndims;
        let node = self.l2[((r.x * d.y + r.y) * d.z + r.z) as usize];
        if node.child == NONE {
            return (Coarse::Range((node.min, node.max), 6), NONE);
        }
        let mid = self.l1[node.child as usize][local(b >> 2i32)];
        if mid.child == NONE {
            return (Coarse::Range((mid.min, mid.max), 4), NONE);
        }
        (self.in_block(mid.child, b), mid.child)
    }

    /// [`RangeGrid::coarse`] for brick `b` inside the stored block `l0[block]`.
    #[inline(always)]
    pub(crate) fn in_block(&self, block: u32, b: IVec3) -> Coarse<'_> {
        let k = local(b);
        let f = self.l0_fine[block as usize][k];
        if f == NONE {
            return Coarse::Range(self.l0[block as usize][k], 2);
        }
        Coarse::Fine(&self.fine[f as usize])
    }

    /// Segments of the index-space ray `o + t·d`, `t ∈ [t0, t1]`, clipped to the grid's support
    /// box, in ray order and contiguous. `d` need not be unit (see
    /// [`crate::grid::Transform::world_ray_to_index`]). Empty when the ray misses the grid.
    pub fn segments(&self, o: glam::DVec3, d: glam::DVec3, t0: f64, t1: f64) -> Segments<'_> {
        Segments::new(self, o, d, t0, t1, Depth::Cells)
    }

    /// [`RangeGrid::segments`] walked down to `depth` only.
    pub fn segments_to(
        &self,
        o: glam::DVec3,
        d: glam::DVec3,
        t0: f64,
        t1: f64,
        depth: Depth,
    ) -> Segments<'_> {
        Segments::new(self, o, d, t0, t1, depth)
    }
}

#[inline(always)]
fn corner(o: usize) -> IVec3 {
    IVec3::new((o >> 2 & 1) as i32, (o >> 1 & 1) as i32, (o & 1) as i32)
}

#[inline(always)]
fn corner4(i: usize) -> IVec3 {
    IVec3::new((i >> 4 & 3) as i32, (i >> 2 & 3) as i32, (i & 3) as i32)
}

/// For every leaf slot, the ranges of its voxels restricted to local coordinate 0 on the axes
/// set in the mask `(x<<2)|(y<<1)|z` (mask 0 = the whole leaf, 7 = voxel (0,0,0)).
fn leaf_subranges(grid: &Grid) -> Vec<[(f32, f32); 8]> {
    let n = grid.brick_count();
    let mut out = vec![[(f32::INFINITY, f32::NEG_INFINITY); 8]; n];
    for (leaf, sub) in out.iter_mut().enumerate() {
        for off in 0..512usize {
            let v = grid.values.get(leaf * 512 + off);
            let zero = ((off >> 6 == 0) as usize) << 2
                | ((off >> 3 & 7 == 0) as usize) << 1
                | (off & 7 == 0) as usize;
            for (m, s) in sub.iter_mut().enumerate() {
                if m & !zero == 0 {
                    *s = union(*s, (v, v));
                }
            }
        }
    }
    out
}

/// The sub-range with mask `m` of brick `b`.
#[inline]
fn brick_sub(grid: &Grid, subs: &[[(f32, f32); 8]], b: IVec3, m: usize) -> (f32, f32) {
    match grid.brick_kind(b) {
        BrickKind::Leaf(i) => subs[i][m],
        BrickKind::Const(v) => (v, v),
    }
}

impl RangeGrid {
    /// Per level-2 node (dense from `nmin`), whether its box reaches a stored brick (a node
    /// whose eight neighbours on its high side hold none has every value of its box in its own
    /// range).
    pub(crate) fn detailed_nodes(&self, grid: &Grid) -> Vec<bool> {
        let (nmin, nd) = (self.nmin, self.ndims);
        let nmax = nmin + nd - 1;
        let mut detailed = vec![false; (nd.x * nd.y * nd.z).max(0) as usize];
        grid.map.for_each(|b, _| {
            let m = b >> 4i32;
            for o in 0..8 {
                let n = m - corner(o);
                if n.cmpge(nmin).all() && n.cmple(nmax).all() {
                    let r = n - nmin;
                    detailed[((r.x * nd.y + r.y) * nd.z + r.z) as usize] = true;
                }
            }
        });
        detailed
    }
}

impl RangeParams {
    /// Majorant build parameters: `tight` and `merge` finite and ≥ 0, `slack` and `fine_slack` > 0, `resolution`
    /// (uniform mode only) in 1..=256.
    pub fn check(&self, key: &str) -> Result<(), crate::param::Problem> {
        use crate::param::problem;
        for (name, v) in [("tight", self.tight), ("merge", self.merge)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(problem(format!("{key}.{name}"), "must be finite and ≥ 0"));
            }
        }
        for (name, v) in [("slack", self.slack), ("fine_slack", self.fine_slack)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(problem(format!("{key}.{name}"), "must be finite and > 0"));
            }
        }
        if let Some(r) = self.resolution {
            use uniform::MAX_RESOLUTION;
            if self.mode != DdaMode::Uniform {
                return Err(problem(
                    format!("{key}.resolution"),
                    "applies to mode = \"uniform\" only",
                ));
            }
            if !(1..=MAX_RESOLUTION).contains(&r) {
                return Err(problem(
                    format!("{key}.resolution"),
                    format!("must be in 1..={MAX_RESOLUTION}, got {r}"),
                ));
            }
        }
        Ok(())
    }
}
