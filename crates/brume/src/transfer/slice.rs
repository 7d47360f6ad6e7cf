//! Axis-aligned cross-sections of a grid, for looking at data before choosing a transfer function
//! or an isovalue (`brume slice`).
//!
//! Parameters ([`extract`]): `axis` (x, y or z: the slice's normal, in index space), `index`
//! (the voxel plane, i32), and the in-plane window: the grid's stored index box. The slice's
//! in-plane axes are (y, z) for an x slice, (x, z) for y and (x, y) for z; sample `(u, v)` is the
//! voxel at `origin + (u, v)` in those axes. At most [`MAX_SAMPLES`] samples.

use crate::grid::Grid;
use crate::{Error, Result};
use glam::IVec3;

/// Most samples a slice may hold.
pub const MAX_SAMPLES: usize = 1 << 26;

/// The slice's normal axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// Index of the normal axis and of the in-plane (u, v) axes.
    pub fn axes(self) -> (usize, usize, usize) {
        match self {
            Axis::X => (0, 1, 2),
            Axis::Y => (1, 0, 2),
            Axis::Z => (2, 0, 1),
        }
    }

    pub fn from_name(s: &str) -> Option<Axis> {
        match s {
            "x" | "X" => Some(Axis::X),
            "y" | "Y" => Some(Axis::Y),
            "z" | "Z" => Some(Axis::Z),
            _ => None,
        }
    }
}

/// A cross-section: `values[v·width + u]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Slice {
    pub axis: Axis,
    pub index: i32,
    /// Index coordinates (u, v) of sample (0, 0).
    pub origin: (i32, i32),
    pub width: usize,
    pub height: usize,
    pub values: Vec<f64>,
}

impl Slice {
    /// Min and max of the finite samples (`None` when there are none).
    pub fn range(&self) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for &v in self.values.iter().filter(|v| v.is_finite()) {
            r = Some(match r {
                None => (v, v),
                Some((a, b)) => (a.min(v), b.max(v)),
            });
        }
        r
    }

    /// The bilinear interpolant at sample coordinates `(u, v)` (clamped to the slice).
    pub fn bilinear(&self, u: f64, v: f64) -> f64 {
        let cu = u.clamp(0.0, (self.width - 1) as f64);
        let cv = v.clamp(0.0, (self.height - 1) as f64);
        let (x0, y0) = (
            (cu.floor() as usize).min(self.width.saturating_sub(2)),
            (cv.floor() as usize).min(self.height.saturating_sub(2)),
        );
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (cu - x0 as f64, cv - y0 as f64);
        let g = |x: usize, y: usize| self.values[y * self.width + x];
        let a = g(x0, y0) + (g(x1, y0) - g(x0, y0)) * fx;
        let b = g(x0, y1) + (g(x1, y1) - g(x0, y1)) * fx;
        a + (b - a) * fy
    }
}

/// The cross-section of `grid` at voxel plane `index` normal to `axis` (see the module docs).
pub fn extract(grid: &Grid, axis: Axis, index: i32) -> Result<Slice> {
    let Some((lo, hi)) = grid.index_bbox() else {
        return Err(Error::Invalid(format!("grid `{}` is empty", grid.name())));
    };
    let (n, a, b) = axis.axes();
    if index < lo[n] || index > hi[n] {
        return Err(Error::Invalid(format!(
            "index {index} is outside the grid's {} range {}..={}",
            ["x", "y", "z"][n],
            lo[n],
            hi[n]
        )));
    }
    let width = (hi[a] as i64 - lo[a] as i64 + 1) as usize;
    let height = (hi[b] as i64 - lo[b] as i64 + 1) as usize;
    if width < 2 || height < 2 || width.saturating_mul(height) > MAX_SAMPLES {
        return Err(Error::Invalid(format!(
            "a {width}×{height} slice is too small or too large (2×2 .. {MAX_SAMPLES} samples)"
        )));
    }
    let mut values = Vec::with_capacity(width * height);
    for v in 0..height {
        for u in 0..width {
            let mut ijk = IVec3::ZERO;
            ijk[n] = index;
            ijk[a] = lo[a] + u as i32;
            ijk[b] = lo[b] + v as i32;
            values.push(grid.value(ijk) as f64);
        }
    }
    Ok(Slice {
        axis,
        index,
        origin: (lo[a], lo[b]),
        width,
        height,
        values,
    })
}
