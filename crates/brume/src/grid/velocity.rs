//! Eulerian motion blur for grid media: a velocity field, the shutter time of the current camera
//! sample, and a conservative source for the majorants of the moving density.
//!
//! A lookup at world point `p` and shutter time `t` (frames, relative to the frame the grids
//! belong to) reads the frame's data at the source point
//! `q = M(t)·p − k·v(M(t)·p)·t`, where `M(t)` undoes keyframed grid placement over the shutter
//! (identity without it), `v` is the velocity field and `k` converts its values to world units
//! per frame (`velocity_scale / fps` for units per second, `velocity_scale` for units per frame).
//!
//! Bias: this is one backward Euler step (first-order semi-Lagrangian advection), as production
//! renderers do for VDB volumes. It is exact for a uniform velocity; for a varying one the source
//! point is off by `½·t²·k²·|(v·∇)v|` + O(t³) (a curved path is replaced by its tangent) — for a
//! rotation at ω radians per frame, a relative error of `½(ωt)²` of the radius
//! (`grid::velocity::tests::rotation_bias_is_second_order` measures it).
//!
//! Velocity data: three scalar component grids, each with its own transform, so a plain Vec3
//! grid (split on load), Houdini's `vel.x`, `vel.y`, `vel.z` grids and Blender's staggered (MAC)
//! grid (component `c` stored on the low face of the voxel: index offset `−½` along axis `c`,
//! applied to that component's transform) are all one case. `linear` turns the stored vectors
//! into world vectors (the grid placement's linear part: `up_axis`, `rotate`, `scale`).
//!
//! Majorants: with `R` a bound on the displacement `|q − p|` per world axis over the shutter
//! ([`Motion::displacement_bound`]), [`dilate`] builds a grid holding, at each voxel, the largest
//! value of the density within `ceil(R) + 2` voxels (in the density's index space; constant
//! bricks and whole-brick neighbourhoods for grids with large tiles or too big for a dense
//! pass), so the range hierarchy built from it bounds the moving density; its
//! minima are not bounds and are not used (`sigma_min = 0` for moving media).
//!
//! The shutter time lives in a per-thread cell ([`set_time`]), written once per camera sample by
//! the render loop, so the medium interface keeps its signature.

use super::{BrickKind, Grid, GridBuilder, Storage, Transform};
use crate::math::Aabb;
use glam::{DAffine3, DMat3, DVec3, IVec3};
use std::cell::Cell;
use std::collections::HashMap;
use std::sync::Arc;

thread_local! {
    static TIME: Cell<f64> = const { Cell::new(0.0) };
}

/// Set the shutter time (frames, relative to the frame) of this thread's current camera sample.
#[inline]
pub fn set_time(t: f64) {
    TIME.with(|c| c.set(t));
}

/// The shutter time of this thread's current camera sample (0 when none was set).
#[inline]
pub fn time() -> f64 {
    TIME.with(|c| c.get())
}

/// A velocity field: three scalar component grids and the map of stored vectors to world vectors.
#[derive(Clone, Debug)]
pub struct Velocity {
    pub components: [Arc<Grid>; 3],
    pub linear: DMat3,
}

impl Velocity {
    /// The velocity at world point `p` (stored units, world directions).
    #[inline]
    pub fn sample(&self, p: DVec3) -> DVec3 {
        let [x, y, z] = &self.components;
        self.linear
            * DVec3::new(
                x.sample_world(p) as f64,
                y.sample_world(p) as f64,
                z.sample_world(p) as f64,
            )
    }

    /// A bound on `|v|` per world axis (from the component value ranges).
    pub fn max_abs(&self) -> DVec3 {
        let m = DVec3::from_array(self.components.each_ref().map(|g| {
            let (lo, hi) = g.value_range();
            (lo.abs().max(hi.abs())) as f64
        }));
        let a = self.linear;
        let abs = DMat3::from_cols(a.x_axis.abs(), a.y_axis.abs(), a.z_axis.abs());
        abs * m
    }

    /// The index offset of a staggered (MAC) grid's component `c`: `−½` along axis `c`.
    pub fn staggered_offset(c: usize) -> DVec3 {
        let mut o = DVec3::ZERO;
        o[c] = -0.5;
        o
    }

    /// Shift a component grid's samples by `offset` index units (a staggered grid's faces).
    pub fn offset_component(g: &mut Grid, offset: DVec3) -> crate::Result<()> {
        let m = *g.transform.index_to_world() * DAffine3::from_translation(offset);
        g.transform = Transform::from_affine(m)?;
        Ok(())
    }
}

/// How a grid medium moves within the shutter.
#[derive(Clone, Debug)]
pub struct Motion {
    pub velocity: Option<Velocity>,
    /// World units per frame per unit of stored velocity.
    pub per_frame: f64,
    /// Keyframed placement over the shutter: `(time, M(time))`, times increasing; empty when the
    /// placement does not change.
    pub transforms: Vec<(f64, DAffine3)>,
}

impl Motion {
    /// `M(t)`: piecewise linear between the table's times, constant outside.
    fn transform_at(&self, t: f64) -> DAffine3 {
        let tr = &self.transforms;
        let i = tr.partition_point(|(ti, _)| *ti <= t);
        if i == 0 {
            return tr[0].1;
        }
        if i == tr.len() {
            return tr[i - 1].1;
        }
        let ((t0, a), (t1, b)) = (tr[i - 1], tr[i]);
        let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        DAffine3 {
            matrix3: a.matrix3 * (1.0 - f) + b.matrix3 * f,
            translation: a.translation.lerp(b.translation, f),
        }
    }

    /// Where the frame's data are read for world point `p` at shutter time `t`.
    #[inline]
    pub fn source_point_at(&self, p: DVec3, t: f64) -> DVec3 {
        let q = if self.transforms.is_empty() {
            p
        } else {
            self.transform_at(t).transform_point3(p)
        };
        match &self.velocity {
            None => q,
            Some(v) => q - v.sample(q) * (self.per_frame * t),
        }
    }

    /// The gradient of the moving data at a lookup point, from `g`, the data's world gradient at
    /// the source point, at shutter time `t`: turned back by the keyframed placement's linear
    /// part (`M(t)ᵀ·g`, the chain rule through `M(t)`). The velocity's own gradient term
    /// (`−k·t·(∇v)ᵀ·g`) is dropped: it needs the velocity's derivatives, and it is a relative
    /// change of `k·t·|∇v|` — the strain of the flow over the shutter, the same order as the
    /// advection's own first-order error — which only tilts a shading normal slightly.
    #[inline]
    pub fn gradient_at(&self, g: DVec3, t: f64) -> DVec3 {
        if self.transforms.is_empty() {
            g
        } else {
            self.transform_at(t).matrix3.transpose() * g
        }
    }

    /// [`Motion::source_point_at`] at this thread's shutter time.
    #[inline]
    pub fn source_point(&self, p: DVec3) -> DVec3 {
        self.source_point_at(p, time())
    }

    /// A bound on `|source_point(p) − p|` per world axis for `t` in `shutter`, over the points
    /// whose source point lands in `data` (the density's world box).
    pub fn displacement_bound(&self, shutter: [f64; 2], data: &Aabb) -> DVec3 {
        let tmax = shutter[0].abs().max(shutter[1].abs());
        let r = match &self.velocity {
            Some(v) => v.max_abs() * (self.per_frame.abs() * tmax),
            None => DVec3::ZERO,
        };
        if self.transforms.is_empty() || data.is_empty() {
            return r;
        }
        // p = M⁻¹·m with m = M·p within r of the data; p − m is affine in m, so it is largest at
        // the corners of the grown box.
        let (lo, hi) = (data.min - r, data.max + r);
        let mut m = DVec3::ZERO;
        for (_, a) in &self.transforms {
            let inv = a.inverse();
            for i in 0..8 {
                let c = DVec3::new(
                    if i & 4 != 0 { hi.x } else { lo.x },
                    if i & 2 != 0 { hi.y } else { lo.y },
                    if i & 1 != 0 { hi.z } else { lo.z },
                );
                m = m.max((inv.transform_point3(c) - c).abs());
            }
        }
        r + m
    }

    /// Whether nothing moves (a zero bound): the medium is then left static.
    pub fn is_still(bound: DVec3) -> bool {
        bound == DVec3::ZERO
    }
}

/// A grid bounding `density` displaced by up to `bound` (world units per axis). With `R` the bound
/// in index units: where the grid is small enough (no large tiles, at most 2²⁶ voxels in its
/// padded box), voxel `v` holds the largest value within `ceil(R) + 2` voxels of it (a separable
/// max filter); otherwise brick `b` is a constant brick holding the largest value within
/// `ceil((R + 1)/8) + 1` bricks of it, together with the tile or background value beneath it.
///
/// `None` when the brick-level filter would take more than [`MAX_DILATION_WORK`] steps (a
/// displacement of thousands of voxels over a large grid, or an absurd velocity scale): its
/// time and the bricks it creates grow with the cube of the displacement.
pub fn dilate(density: &Grid, bound: DVec3) -> Option<Grid> {
    let r_index = index_displacement(density, bound);
    if let Some(g) = dilate_voxels(density, r_index) {
        return Some(g);
    }
    let k = ((r_index + 1.0) / 8.0).ceil() + 1.0;
    let mut bricks = 0u64;
    density.map.for_each(|_, _| bricks += 1);
    bricks += density.tiles.len() as u64 * 4096;
    let work = bricks as f64 * (2.0 * k + 1.0).powi(3);
    if work.is_nan() || work > MAX_DILATION_WORK as f64 {
        return None;
    }
    Some(dilate_bricks(density, r_index))
}

/// The brick-level fallback of [`dilate`] for a displacement of up to `r_index` index units:
/// brick `b` becomes a constant brick holding the largest value within
/// `ceil((r_index + 1)/8) + 1` bricks of it (and the tile or background value beneath it).
fn dilate_bricks(density: &Grid, r_index: f64) -> Grid {
    let k = ((r_index + 1.0) / 8.0).ceil() as i32 + 1;
    let mut maxima: Vec<(IVec3, f32)> = Vec::new();
    density.map.for_each(|b, _| {
        let m = match density.brick_kind(b) {
            BrickKind::Const(c) => c,
            BrickKind::Leaf(i) => (0..512)
                .map(|o| density.values.get(i * 512 + o))
                .fold(f32::NEG_INFINITY, f32::max),
        };
        maxima.push((b, m));
    });
    // Large tiles: their value reaches k bricks beyond their 16³ bricks.
    for (n, v) in density.tiles.iter() {
        for x in 0..16 {
            for y in 0..16 {
                for z in 0..16 {
                    maxima.push((*n * 16 + IVec3::new(x, y, z), *v));
                }
            }
        }
    }
    let mut out: HashMap<IVec3, f32> = HashMap::new();
    for (b, m) in &maxima {
        for x in -k..=k {
            for y in -k..=k {
                for z in -k..=k {
                    let c = *b + IVec3::new(x, y, z);
                    let e = out.entry(c).or_insert_with(|| density.node_value(c >> 4));
                    *e = e.max(*m);
                }
            }
        }
    }
    let mut builder = GridBuilder::new(
        &format!("{} (dilated)", density.name),
        density.background,
        density.transform,
    );
    for (n, v) in density.tiles.iter() {
        builder.fill_tile(*n * super::NODE, super::NODE, *v);
    }
    for (b, v) in out {
        builder.fill_tile(b * super::BRICK, super::BRICK, v);
    }
    builder.build(Storage::F32)
}

/// Most steps (a brick visited at one offset) the brick-level filter of [`dilate`] takes.
pub const MAX_DILATION_WORK: u64 = 1 << 25;

/// `bound` (world units per axis) as a displacement in `density`'s voxels (the largest over
/// the axes): |W⁻¹ d| ≤ |W⁻¹|·bound per axis.
pub fn index_displacement(density: &Grid, bound: DVec3) -> f64 {
    let w = density.transform.world_to_index_matrix();
    let abs = DMat3::from_cols(w.x_axis.abs(), w.y_axis.abs(), w.z_axis.abs());
    (abs * bound).max_element()
}

/// The voxel-level max filter of [`dilate`]; `None` when the grid has large tiles or is too big.
fn dilate_voxels(density: &Grid, r_index: f64) -> Option<Grid> {
    let (lo, hi) = density.bbox?;
    if !density.tiles.is_empty() || r_index.is_nan() || r_index >= 1.0e6 {
        return None;
    }
    let r = r_index.ceil() as i32 + 2;
    let (lo, hi) = (lo - IVec3::splat(r + 1), hi + IVec3::splat(r + 1));
    let n = (hi - lo + IVec3::ONE).as_i64vec3();
    if n.x * n.y * n.z > 1 << 26 {
        return None;
    }
    let (nx, ny, nz) = (n.x as usize, n.y as usize, n.z as usize);
    let at = |x: usize, y: usize, z: usize| (x * ny + y) * nz + z;
    let mut a = vec![0f32; nx * ny * nz];
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                a[at(x, y, z)] = density.value(lo + IVec3::new(x as i32, y as i32, z as i32));
            }
        }
    }
    // Separable max filter of radius r along each axis (clamped at the padded box, which holds
    // the background beyond the data).
    let r = r as usize;
    for axis in 0..3 {
        let len = [nx, ny, nz][axis];
        let mut line = vec![0f32; len];
        let mut queue = std::collections::VecDeque::with_capacity(len);
        let (o1, o2) = match axis {
            0 => (ny, nz),
            1 => (nx, nz),
            _ => (nx, ny),
        };
        for i in 0..o1 {
            for j in 0..o2 {
                let idx = |t: usize| match axis {
                    0 => at(t, i, j),
                    1 => at(i, t, j),
                    _ => at(i, j, t),
                };
                for (t, l) in line.iter_mut().enumerate() {
                    // NaN is ignored by the max, as `f32::max` does.
                    let v = a[idx(t)];
                    *l = if v.is_nan() { f32::NEG_INFINITY } else { v };
                }
                window_max(&line, r, &mut queue, |t, m| a[idx(t)] = m);
            }
        }
    }
    let mut builder = GridBuilder::new(
        &format!("{} (dilated)", density.name),
        density.background,
        density.transform,
    );
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                let v = a[at(x, y, z)];
                if v.to_bits() != density.background.to_bits() {
                    builder.set_voxel(lo + IVec3::new(x as i32, y as i32, z as i32), v);
                }
            }
        }
    }
    Some(builder.build(Storage::F32))
}

/// `out(t, max of line[t − r ..= t + r])` (clamped to the line) for every `t`, in O(len)
/// whatever `r` (a monotonic queue of candidate indices; the naive window scan took
/// O(len · r), minutes for a padded box of 2²⁶ voxels and a radius of hundreds).
fn window_max(
    line: &[f32],
    r: usize,
    queue: &mut std::collections::VecDeque<usize>,
    mut out: impl FnMut(usize, f32),
) {
    queue.clear();
    let mut next = 0;
    for t in 0..line.len() {
        let end = t.saturating_add(r).min(line.len() - 1);
        while next <= end {
            while queue.back().is_some_and(|&b| line[b] <= line[next]) {
                queue.pop_back();
            }
            queue.push_back(next);
            next += 1;
        }
        let start = t.saturating_sub(r);
        while queue.front().is_some_and(|&f| f < start) {
            queue.pop_front();
        }
        out(t, queue.front().map_or(f32::NEG_INFINITY, |&f| line[f]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_max_matches_the_naive_scan() {
        let line: Vec<f32> = (0..57u32)
            .map(|i| ((i * 7919 % 31) as f32 - 9.0) * if i % 11 == 0 { 1e30 } else { 1.0 })
            .collect();
        let mut q = std::collections::VecDeque::new();
        for r in [0, 1, 2, 5, 28, 56, 57, 1000] {
            let mut got = vec![0f32; line.len()];
            window_max(&line, r, &mut q, |t, m| got[t] = m);
            for (t, g) in got.iter().enumerate() {
                let (s, e) = (t.saturating_sub(r), (t + r).min(line.len() - 1));
                let want = line[s..=e]
                    .iter()
                    .copied()
                    .fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(*g, want, "r {r}, t {t}");
            }
        }
    }

    fn uniform(name: &str, n: i32, f: impl Fn(DVec3) -> f32) -> Grid {
        let t = Transform::uniform(0.1, DVec3::ZERO);
        let mut b = GridBuilder::new(name, 0.0, t);
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    let p = t.index_to_world_point(DVec3::new(x as f64, y as f64, z as f64));
                    b.set_voxel(IVec3::new(x, y, z), f(p));
                }
            }
        }
        b.build(Storage::F32)
    }

    #[test]
    fn rotation_bias_is_second_order() {
        // v = ω × (p − c) about z, ω = 0.05 rad/frame; compare the first-order source point with
        // the exact backward rotation.
        let c = DVec3::new(1.6, 1.6, 1.0);
        let w = 0.05;
        let comp = |i: usize| {
            Arc::new(uniform("v", 33, move |p| {
                let d = p - c;
                [-w * d.y, w * d.x, 0.0][i] as f32
            }))
        };
        let m = Motion {
            velocity: Some(Velocity {
                components: [comp(0), comp(1), comp(2)],
                linear: DMat3::IDENTITY,
            }),
            per_frame: 1.0,
            transforms: Vec::new(),
        };
        let p = DVec3::new(2.6, 1.6, 1.0);
        for t in [0.5, 1.0, 2.0] {
            let q = m.source_point_at(p, t);
            let exact = c + DMat3::from_rotation_z(-w * t) * (p - c);
            let err = (q - exact).length() / (p - c).length();
            let predicted = 0.5 * (w * t) * (w * t);
            // Second order: within 10% of ½(ωt)² (trilinear is exact for a linear field).
            assert!(
                (err - predicted).abs() < 0.1 * predicted,
                "{t}: {err} vs {predicted}"
            );
        }
    }

    /// Every value the advected lookup returns at `p` for a time in `shutter` lies below the
    /// corners of the cell of `p` in `big` (so below the ranges built from it).
    fn assert_bounds(density: &Grid, big: &Grid, m: &Motion, shutter: [f64; 2], seed: u64) {
        // The points around the voxels (not the large tiles, whose value is constant).
        let (a, b) = density.bbox.expect("voxels");
        let to_world = |i: IVec3| density.transform().index_to_world_point(i.as_dvec3());
        let (lo, hi) = (to_world(a) - 0.5, to_world(b) + 0.5);
        let mut checked = 0;
        for i in 0..6000 {
            let h = |k: u64| {
                (crate::sampler::mix64(seed ^ (i * 7 + k)) >> 11) as f64 / (1u64 << 53) as f64
            };
            let p = lo + DVec3::new(h(1), h(2), h(3)) * (hi - lo);
            let t = shutter[0] + (shutter[1] - shutter[0]) * h(4);
            let moved = density.sample_world(m.source_point_at(p, t));
            checked += (moved > 0.0) as usize;
            let idx = big.transform().world_to_index_point(p).floor().as_ivec3();
            let bound = big
                .corners(idx)
                .iter()
                .copied()
                .fold(f32::INFINITY, f32::min);
            assert!(bound >= moved, "{p} t = {t}: {moved} > {bound}");
        }
        assert!(checked > 300, "too few points see the density: {checked}");
    }

    #[test]
    fn brick_dilation_bounds_every_advected_lookup() {
        // A swirling, sheared velocity and a keyframed turn + shift, taken through the
        // brick-level fallback directly (and through `dilate` with a large tile, which forces
        // it); the density has sharp features so a loose stencil would show.
        let d = uniform("d", 40, |p| {
            let a = (-(p - DVec3::new(1.3, 2.0, 2.0)).length_squared() * 30.0).exp();
            let b = if (p - DVec3::splat(2.6)).abs().max_element() < 0.25 {
                2.0
            } else {
                0.0
            };
            (a + b) as f32
        });
        let c = DVec3::splat(2.0);
        let comp = |i: usize| {
            Arc::new(uniform("v", 40, move |p| {
                let q = p - c;
                [-0.6 * q.y + 0.3, 0.6 * q.x, 0.4 * q.x * q.y][i] as f32
            }))
        };
        let turn = |deg: f64, x: f64| {
            DAffine3::from_translation(DVec3::new(x, 0.0, 0.0))
                * DAffine3::from_rotation_z(deg.to_radians())
        };
        let m = Motion {
            velocity: Some(Velocity {
                components: [comp(0), comp(1), comp(2)],
                linear: DMat3::IDENTITY,
            }),
            per_frame: 0.5,
            transforms: vec![
                (-0.5, turn(-4.0, -0.1)),
                (0.0, turn(0.0, 0.0)),
                (0.5, turn(6.0, 0.15)),
            ],
        };
        let shutter = [-0.5, 0.5];
        let bound = m.displacement_bound(shutter, &d.world_bbox());
        assert!(bound.min_element() > 0.05, "{bound}");
        let big = dilate_bricks(&d, index_displacement(&d, bound));
        // Constant bricks only: the fallback did run.
        assert!(big.tiles.is_empty());
        let mut leaves = 0;
        big.map
            .for_each(|b, _| leaves += matches!(big.brick_kind(b), BrickKind::Leaf(_)) as usize);
        assert_eq!(leaves, 0);
        assert_bounds(&d, &big, &m, shutter, 1);
        // A large tile (a 128³ node of 0.5) makes `dilate` take the brick path too.
        let mut b = GridBuilder::new("tiled", 0.0, d.transform);
        for (x, y, z) in
            (0..40).flat_map(|x| (0..40).flat_map(move |y| (0..40).map(move |z| (x, y, z))))
        {
            b.set_voxel(IVec3::new(x, y, z), d.value(IVec3::new(x, y, z)));
        }
        b.fill_tile(IVec3::new(-128, 0, 0), super::super::NODE, 0.5);
        let tiled = b.build(Storage::F32);
        assert!(!tiled.tiles.is_empty());
        let big = dilate(&tiled, bound).unwrap();
        assert_bounds(&tiled, &big, &m, shutter, 2);
    }

    #[test]
    fn the_gradient_is_pulled_back_through_the_placement() {
        // d(M(t)·p) has the gradient M(t)ᵀ·∇d(M(t)·p): compare with central differences.
        // A linear field: trilinear lookups and their central differences are exact.
        let d = uniform("d", 32, |p| {
            (1.0 + 0.3 * p.x - 0.2 * p.y + 0.1 * p.z) as f32
        });
        let m = Motion {
            velocity: None,
            per_frame: 1.0,
            transforms: vec![
                (0.0, DAffine3::IDENTITY),
                (1.0, DAffine3::from_rotation_z(0.5)),
            ],
        };
        let t = 0.8;
        let p = DVec3::new(1.9, 1.2, 1.55);
        let f = |p: DVec3| d.sample_world(m.source_point_at(p, t)) as f64;
        let e = 0.05;
        let fd = DVec3::new(
            f(p + DVec3::X * e) - f(p - DVec3::X * e),
            f(p + DVec3::Y * e) - f(p - DVec3::Y * e),
            f(p + DVec3::Z * e) - f(p - DVec3::Z * e),
        ) / (2.0 * e);
        let g = m.gradient_at(d.gradient_world(m.source_point_at(p, t)), t);
        assert!((g - fd).length() < 1e-4 * fd.length(), "{g} vs {fd}");
        // Without the pull-back the direction would be off by the turn.
        let raw = d.gradient_world(m.source_point_at(p, t));
        assert!((raw - fd).length() > 0.1 * fd.length());
    }

    #[test]
    fn dilated_bricks_bound_the_displaced_density() {
        let d = uniform("d", 24, |p| {
            (-(p - DVec3::splat(1.2)).length_squared() * 8.0).exp() as f32
        });
        let bound = DVec3::new(0.35, 0.0, 0.1);
        let big = dilate(&d, bound).unwrap();
        for i in 0..4000 {
            let h = |k: u64| (crate::sampler::mix64(i * 7 + k) >> 11) as f64 / (1u64 << 53) as f64;
            let p = DVec3::new(h(1), h(2), h(3)) * 3.2 - 0.4;
            let disp = DVec3::new(h(4) - 0.5, h(5) - 0.5, h(6) - 0.5) * 2.0 * bound;
            let moved = d.sample_world(p + disp);
            // The corners of the cell holding p carry the bound (so do the ranges over it).
            let idx = big.transform().world_to_index_point(p).floor().as_ivec3();
            let lo = big
                .corners(idx)
                .iter()
                .copied()
                .fold(f32::INFINITY, f32::min);
            assert!(lo >= moved, "{p} {disp}");
        }
    }
}
