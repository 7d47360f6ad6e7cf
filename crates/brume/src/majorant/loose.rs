//! Tighter bounds along a ray where the hierarchy's finest ranges stay loose: a spike next to
//! low values (one voxel of 10⁷ in a brick of 0.01) gives every 2³-voxel cell touching it a
//! majorant of 10⁷, so a ray through the cell takes ~10⁷ null collisions even where the field it
//! meets is 0.01, and the walk is cut at [`crate::tracking::MAX_TENTATIVE`] (a darker image).
//!
//! [`refine`] replaces such a segment by pieces with bounds from the field itself: the segment
//! is split where the ray crosses voxel cells (the unit cells of the trilinear interpolant), and
//! on each piece the field lies between the min and max of the cell's trilinear polynomial at the
//! eight corners of the piece's axis-aligned bounding box (the polynomial is multilinear, so its
//! extrema over a box inside one cell are at the box's vertices). A piece whose bound still
//! costs more than [`SLACK`] expected null collisions is halved until it does not (or
//! [`MAX_DEPTH`] halvings). Pieces are computed one at a time as the walk asks for them, so a
//! flight that collides in the dense core never pays for the rest.
//!
//! Only grid media whose hierarchy has loose bricks ([`super::RangeGrid::loose_bricks`]) call
//! it, and only for segments costing more than [`REFINE_NULLS`] null collisions
//! ([`needs_refinement`]), so ordinary scenes never reach this code.
//!
//! The bounds are padded against rounding (the tracking estimators evaluate the same polynomial
//! at points computed through the world transform) and intersected with the segment's own range;
//! a bound that is still too low costs variance, never bias (see [`crate::tracking`]).

use super::Segment;
use crate::grid::{Cubic, Grid};
use glam::{DVec3, IVec3};

/// Segments whose slack costs more expected null collisions than this are refined.
pub const REFINE_NULLS: f64 = 16.0;
/// A refined piece is halved until its slack costs at most this many expected null collisions.
pub const SLACK: f64 = 1.0;
/// Halvings of one voxel-cell piece at most (a piece is then ≥ 2⁻²⁰ of it).
pub const MAX_DEPTH: u32 = 20;

/// Whether segment `s` of a ray costs more than [`REFINE_NULLS`] expected null collisions
/// against an exact bound; `k` is σt per unit density per unit of the ray parameter `t`.
#[inline(always)]
pub fn needs_refinement(s: &Segment, k: f64) -> bool {
    (s.max - s.min) as f64 * k * (s.t1 - s.t0) > REFINE_NULLS
}

/// Hand tighter pieces of segment `s` of the index-space ray `o + t·d` of `grid` to `emit`, in
/// ray order, while it returns `true` (see the module docs); `k` as for [`needs_refinement`].
/// Returns `false` when `emit` stopped. Never inlined: it runs only in loose cells, and kept out
/// of the walk's loop it leaves that loop's registers alone.
#[inline(never)]
pub fn refine(
    grid: &Grid,
    o: DVec3,
    d: DVec3,
    s: Segment,
    k: f64,
    emit: &mut impl FnMut(Segment) -> bool,
) -> bool {
    let at = |t: f64| o + d * t;
    let mut t = s.t0;
    while t < s.t1 {
        let tn = next_crossing(o, d, t).min(s.t1);
        if tn <= t || tn.is_nan() {
            // No progress (rounding): the rest with the segment's own range.
            return emit(Segment { t0: t, ..s });
        }
        let cell = crate::math::floor_ivec3(at(0.5 * (t + tn)));
        if !cell_piece(grid, cell, &at, s, k, t, tn, emit) {
            return false;
        }
        t = tn;
    }
    true
}

/// The first `t' > t` where the ray crosses an integer plane (∞ when it never does).
#[inline]
fn next_crossing(o: DVec3, d: DVec3, t: f64) -> f64 {
    let p = o + d * t;
    let mut best = f64::INFINITY;
    for a in 0..3 {
        if d[a] == 0.0 {
            continue;
        }
        let mut plane = if d[a] > 0.0 {
            p[a].floor() + 1.0
        } else {
            p[a].ceil() - 1.0
        };
        let mut ta = (plane - o[a]) / d[a];
        if ta <= t {
            // Rounding put the crossing behind us: the plane after.
            plane += d[a].signum();
            ta = (plane - o[a]) / d[a];
        }
        if ta > t {
            best = best.min(ta);
        }
    }
    best
}

/// The pieces of `[t0, t1]` inside voxel cell `cell`, halved as needed; `false` when `emit`
/// stopped.
#[allow(clippy::too_many_arguments)]
fn cell_piece(
    grid: &Grid,
    cell: IVec3,
    at: &impl Fn(f64) -> DVec3,
    s: Segment,
    k: f64,
    t0: f64,
    t1: f64,
    emit: &mut impl FnMut(Segment) -> bool,
) -> bool {
    let v = grid.corners(cell);
    let poly = Cubic::from_corners(&v);
    let (vlo, vhi) = v
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    // Rounding pad: relative to the value, and to the cell's spread (a point computed through
    // the world transform may sit ~1e-15 voxel away, on a slope of at most the spread).
    let pad_abs = 1e-9 * (vhi as f64 - vlo as f64);
    let c = cell.as_dvec3();
    let bound = |a: f64, b: f64| -> (f32, f32) {
        let (pa, pb) = (at(a) - c, at(b) - c);
        let lo = pa.min(pb).clamp(DVec3::ZERO, DVec3::ONE);
        let hi = pa.max(pb).clamp(DVec3::ZERO, DVec3::ONE);
        let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..8 {
            let q = DVec3::new(
                if i & 4 != 0 { hi.x } else { lo.x },
                if i & 2 != 0 { hi.y } else { lo.y },
                if i & 1 != 0 { hi.z } else { lo.z },
            );
            let f = poly.eval(q);
            mn = mn.min(f);
            mx = mx.max(f);
        }
        let mx = mx + 1e-4 * mx.abs() + pad_abs;
        let mn = mn - 1e-4 * mn.abs() - pad_abs;
        // In f32 (the relative pad is far above f32's rounding, 2⁻²⁴), never looser than the
        // segment's own range.
        ((mn as f32).max(s.min), (mx as f32).min(s.max))
    };
    // Depth-first halving; the stack holds the pieces still to do, the next one on top.
    let mut stack = [(0.0f64, 0.0f64, 0u32); MAX_DEPTH as usize + 2];
    stack[0] = (t0, t1, 0);
    let mut n = 1;
    while n > 0 {
        n -= 1;
        let (a, b, depth) = stack[n];
        let (mn, mx) = bound(a, b);
        let nulls = (mx - mn) as f64 * k * (b - a);
        let m = 0.5 * (a + b);
        if nulls <= SLACK || depth >= MAX_DEPTH || !(a < m && m < b) {
            if !emit(Segment {
                t0: a,
                t1: b,
                min: mn,
                max: mx,
            }) {
                return false;
            }
        } else {
            stack[n] = (m, b, depth + 1);
            stack[n + 1] = (a, m, depth + 1);
            n += 2;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{GridBuilder, Storage, Transform};

    fn spike() -> Grid {
        let mut b = GridBuilder::new("spike", 0.0, Transform::default());
        for x in 0..16 {
            for y in 0..16 {
                for z in 0..16 {
                    b.set_voxel(IVec3::new(x, y, z), 0.01);
                }
            }
        }
        b.set_voxel(IVec3::new(5, 6, 7), 1e7);
        b.build(Storage::F32)
    }

    #[test]
    fn refined_pieces_bound_the_field_tile_the_segment_and_are_tight() {
        let g = spike();
        let s = Segment {
            t0: 0.0,
            t1: 4.0,
            min: 0.01,
            max: 1e7,
        };
        let mut rng = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            // Rays through the 2³-voxel cells around the spike, in random directions.
            let o = DVec3::new(4.0 + 2.0 * next(), 4.0 + 4.0 * next(), 6.0 + 2.0 * next());
            let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let o = o - d * 2.0;
            let mut pieces = Vec::new();
            assert!(refine(&g, o, d, s, 1.0, &mut |p| {
                pieces.push(p);
                true
            }));
            assert_eq!(pieces.first().map(|p| p.t0), Some(0.0));
            assert_eq!(pieces.last().map(|p| p.t1), Some(4.0));
            for w in pieces.windows(2) {
                assert_eq!(w[0].t1, w[1].t0);
            }
            for p in &pieces {
                assert!(p.min <= p.max && p.max <= s.max && p.min >= s.min, "{p:?}");
                for j in 0..=8 {
                    let t = p.t0 + (p.t1 - p.t0) * j as f64 / 8.0;
                    let v = g.sample_index(o + d * t);
                    assert!(p.min <= v && v <= p.max, "{v} outside {p:?}");
                }
                // Tight, up to the depth cap.
                let nulls = (p.max - p.min) as f64 * (p.t1 - p.t0);
                assert!(nulls <= SLACK || (p.t1 - p.t0) < 1e-5, "{p:?}");
            }
        }
    }
}
