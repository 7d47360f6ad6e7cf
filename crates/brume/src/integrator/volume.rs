//! The visualised data of the scientific-visualisation integrators: a grid, its value-range
//! hierarchy (for empty-space skipping) and, for emission–absorption, a transfer function; plus
//! the two exact tools the integrators share: a cell-by-cell DDA in index space, and the
//! trilinear interpolant restricted to a ray inside one cell (a cubic in the ray parameter).
//!
//! Parameters ([`Volume`]): `grid` (`Arc<Grid>`), `ranges` (built from it with
//! `RangeParams::default()`), `transfer` (`Option<TransferFunction>`).

use crate::grid::{Cubic, Grid};
use crate::majorant::{RangeGrid, RangeParams};
use crate::math::Ray;
use crate::transfer::TransferFunction;
use glam::{DVec3, IVec3};
use std::ops::ControlFlow;
use std::sync::Arc;

/// Most cells one walk visits (a guard against pathological rays).
const MAX_CELLS: u32 = 1 << 24;

/// A grid prepared for visualisation.
#[derive(Clone, Debug)]
pub struct Volume {
    pub grid: Arc<Grid>,
    pub ranges: Arc<RangeGrid>,
    pub transfer: Option<TransferFunction>,
}

impl PartialEq for Volume {
    fn eq(&self, o: &Volume) -> bool {
        Arc::ptr_eq(&self.grid, &o.grid) && self.transfer == o.transfer
    }
}

impl Volume {
    pub fn new(grid: Arc<Grid>, transfer: Option<TransferFunction>) -> Volume {
        let ranges = Arc::new(RangeGrid::build(&grid, RangeParams::default()));
        Volume {
            grid,
            ranges,
            transfer,
        }
    }

    /// The world ray in index space (same `t`) and the interval where it meets the grid's
    /// support, `None` when it misses.
    pub fn clip(&self, ray: &Ray, tmax: f64) -> Option<(Ray, f64, f64)> {
        let (t0, t1) = self.grid.world_bbox().intersect(ray, 0.0, tmax)?;
        let (iray, _) = self.grid.transform().world_ray_to_index(ray);
        Some((iray, t0, t1))
    }
}

/// A cubic `c[0] + c[1]·s + c[2]·s² + c[3]·s³`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayCubic(pub [f64; 4]);

#[inline]
fn mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let mut r = [0.0; 4];
    for i in 0..4 {
        for j in 0..4 - i {
            r[i + j] += a[i] * b[j];
        }
    }
    r
}

impl RayCubic {
    /// The cell polynomial `k` along `p0 + d·s` (local cell coordinates).
    pub fn new(k: &Cubic, p0: DVec3, d: DVec3) -> RayCubic {
        let x = [p0.x, d.x, 0.0, 0.0];
        let y = [p0.y, d.y, 0.0, 0.0];
        let z = [p0.z, d.z, 0.0, 0.0];
        let yz = mul(y, z);
        let xz = mul(x, z);
        let xy = mul(x, y);
        let xyz = mul(x, yz);
        let mut c = [0.0; 4];
        for i in 0..4 {
            c[i] = k.a * xyz[i]
                + k.b * yz[i]
                + k.c * xz[i]
                + k.d * xy[i]
                + k.e * x[i]
                + k.f * y[i]
                + k.g * z[i];
        }
        c[0] += k.h;
        RayCubic(c)
    }

    #[inline]
    pub fn eval(&self, s: f64) -> f64 {
        let c = &self.0;
        ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    }

    #[inline]
    pub fn derivative(&self, s: f64) -> f64 {
        let c = &self.0;
        (3.0 * c[3] * s + 2.0 * c[2]) * s + c[1]
    }

    /// `∫₀ᴸ` of the cubic.
    #[inline]
    pub fn integral(&self, l: f64) -> f64 {
        let c = &self.0;
        l * (c[0] + l * (c[1] / 2.0 + l * (c[2] / 3.0 + l * c[3] / 4.0)))
    }

    /// Roots of the derivative strictly inside `(0, l)`, sorted (at most two).
    pub fn extrema(&self, l: f64) -> ([f64; 2], usize) {
        let (a, b, c) = (3.0 * self.0[3], 2.0 * self.0[2], self.0[1]);
        let mut r = [0.0; 2];
        let mut n = 0;
        let mut push = |s: f64| {
            if s > 0.0 && s < l && s.is_finite() {
                r[n] = s;
                n += 1;
            }
        };
        let scale = a.abs().max(b.abs()).max(c.abs());
        if scale == 0.0 {
            return (r, 0);
        }
        if a.abs() <= 1e-14 * scale {
            if b != 0.0 {
                push(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                // Numerically stable pair.
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                if q != 0.0 {
                    push(q / a);
                    push(c / q);
                } else {
                    push(0.0);
                }
            }
        }
        if n == 2 && r[0] > r[1] {
            r.swap(0, 1);
        }
        (r, n)
    }

    /// The first `s ∈ [0, l]` where the cubic equals `h`, found by splitting `[0, l]` at the
    /// extrema (each piece is monotone) and solving each bracketing piece by safeguarded Newton.
    pub fn first_root(&self, h: f64, l: f64) -> Option<f64> {
        let (ex, n) = self.extrema(l);
        let mut knots = [0.0; 4];
        knots[1..1 + n].copy_from_slice(&ex[..n]);
        knots[1 + n] = l;
        let g = |s: f64| self.eval(s) - h;
        for w in knots[..n + 2].windows(2) {
            let (mut a, mut b) = (w[0], w[1]);
            let (mut ga, gb) = (g(a), g(b));
            if ga == 0.0 {
                return Some(a);
            }
            if ga * gb > 0.0 {
                continue;
            }
            if gb == 0.0 {
                return Some(b);
            }
            let mut s = 0.5 * (a + b);
            for _ in 0..100 {
                let gs = g(s);
                if gs == 0.0 {
                    return Some(s);
                }
                if (gs < 0.0) == (ga < 0.0) {
                    a = s;
                    ga = gs;
                } else {
                    b = s;
                }
                if b - a <= 1e-14 * l.max(1e-300) {
                    break;
                }
                let dg = self.derivative(s);
                let newton = s - gs / dg;
                s = if dg != 0.0 && newton > a && newton < b {
                    newton
                } else {
                    0.5 * (a + b)
                };
            }
            return Some(0.5 * (a + b));
        }
        None
    }

    /// The maximum over `[0, l]` (at an end or an interior extremum).
    pub fn max_on(&self, l: f64) -> f64 {
        let (ex, n) = self.extrema(l);
        let mut m = self.eval(0.0).max(self.eval(l));
        for &s in &ex[..n] {
            m = m.max(self.eval(s));
        }
        m
    }
}

/// The cells of the index-space ray `o + t·d` over `[t0, t1]`, in ray order: `visit(cell, ta,
/// tb)` for each non-empty piece; it may stop the walk by returning `Break`.
pub fn walk_cells(
    o: DVec3,
    d: DVec3,
    t0: f64,
    t1: f64,
    mut visit: impl FnMut(IVec3, f64, f64) -> ControlFlow<()>,
) {
    if t1 <= t0 || t1.is_nan() || t0.is_nan() || !t0.is_finite() || !t1.is_finite() {
        return;
    }
    let p = o + d * t0;
    if !p.is_finite() || p.abs().max_element() >= 1.0e9 {
        return;
    }
    let mut cell = p.floor().as_ivec3();
    let mut tnext = [f64::INFINITY; 3];
    let mut tdelta = [f64::INFINITY; 3];
    let mut step = [0i32; 3];
    for a in 0..3 {
        if d[a] > 0.0 {
            step[a] = 1;
            tnext[a] = (cell[a] as f64 + 1.0 - o[a]) / d[a];
            tdelta[a] = 1.0 / d[a];
        } else if d[a] < 0.0 {
            step[a] = -1;
            tnext[a] = (cell[a] as f64 - o[a]) / d[a];
            tdelta[a] = -1.0 / d[a];
        }
    }
    let mut t = t0;
    for _ in 0..MAX_CELLS {
        let a = if tnext[0] <= tnext[1] && tnext[0] <= tnext[2] {
            0
        } else if tnext[1] <= tnext[2] {
            1
        } else {
            2
        };
        let te = tnext[a].min(t1);
        if te > t {
            if visit(cell, t, te).is_break() {
                return;
            }
            t = te;
        }
        if tnext[a] >= t1 {
            return;
        }
        cell[a] += step[a];
        tnext[a] += tdelta[a];
    }
}

/// The cell cubic along the index ray over the cell piece `[ta, tb]`: local origin at `ta`.
#[inline]
pub fn cell_cubic(grid: &Grid, cell: IVec3, o: DVec3, d: DVec3, ta: f64) -> RayCubic {
    let k = Cubic::from_corners(&grid.corners(cell));
    RayCubic::new(&k, o + d * ta - cell.as_dvec3(), d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_cubic_matches_trilinear_and_roots_are_roots() {
        let v = [0.3f32, -1.0, 2.0, 0.5, 1.5, -0.7, 0.1, 0.9];
        let k = Cubic::from_corners(&v);
        let p0 = DVec3::new(0.1, 0.9, 0.2);
        let d = DVec3::new(0.7, -0.8, 0.6);
        let rc = RayCubic::new(&k, p0, d);
        for i in 0..=10 {
            let s = i as f64 * 0.1;
            assert!((rc.eval(s) - k.eval(p0 + d * s)).abs() < 1e-12);
        }
        if let Some(s) = rc.first_root(0.4, 1.0) {
            assert!((rc.eval(s) - 0.4).abs() < 1e-12);
            // No earlier crossing on a fine grid.
            let g0 = rc.eval(0.0) - 0.4;
            for i in 0..1000 {
                let u = s * i as f64 / 1000.0;
                assert!((rc.eval(u) - 0.4) * g0 > -1e-12);
            }
        }
        // Integral against Simpson on a fine grid.
        let n = 2000;
        let h = 1.0 / n as f64;
        let simpson: f64 = (0..n)
            .map(|i| {
                let a = i as f64 * h;
                h / 6.0 * (rc.eval(a) + 4.0 * rc.eval(a + h / 2.0) + rc.eval(a + h))
            })
            .sum();
        assert!((simpson - rc.integral(1.0)).abs() < 1e-12);
    }

    #[test]
    fn walk_visits_contiguous_cells() {
        let o = DVec3::new(0.5, 0.25, 0.75);
        let d = DVec3::new(1.0, 0.3, -0.6);
        let mut last = 0.0;
        let mut n = 0;
        walk_cells(o, d, 0.0, 10.0, |c, a, b| {
            assert!((a - last).abs() < 1e-12 && b > a);
            let m = o + d * (0.5 * (a + b));
            assert_eq!(m.floor().as_ivec3(), c);
            last = b;
            n += 1;
            ControlFlow::Continue(())
        });
        assert!((last - 10.0).abs() < 1e-12 && n > 10);
    }
}
