//! Maximum intensity projection: the maximum of the `[volume]` grid's trilinear interpolant
//! along each ray, exact per cell (the interpolant on the ray is a cubic in t whose maximum over
//! the cell piece is at an end or at a root of its derivative). Value-range segments whose max
//! does not exceed the running maximum are skipped without visiting cells; constant segments
//! give their value directly. Only the grid's support box is searched; a ray that misses it
//! reads the grid's background.
//!
//! Display: `t = (max − lo)/(hi − lo)` through the colour map; every pixel is mapped (alpha 1).
//!
//! Parameters (`[integrator] type = "mip"`):
//! - `window = [lo, hi]` (f64, lo < hi; default: the grid's value range),
//! - `colormap` (`grey` (default), `viridis`, `inferno`, `fire`).

use super::volume::{cell_cubic, walk_cells, Volume};
use crate::film::SampleValue;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::transfer::Colormap;
use std::ops::ControlFlow;

/// The MIP integrator (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Mip {
    pub window: [f64; 2],
    pub colormap: Colormap,
    pub volume: Volume,
}

impl Mip {
    /// The maximum of the interpolant along `ray` over `[0, tmax]`.
    pub fn max_along(&self, ray: &Ray, tmax: f64) -> f64 {
        let vol = &self.volume;
        let Some((iray, ta, tb)) = vol.clip(ray, tmax) else {
            return vol.grid.background() as f64;
        };
        let (o, d) = (iray.o, iray.d);
        let mut best = f64::NEG_INFINITY;
        for seg in vol.ranges.segments(o, d, ta, tb) {
            if (seg.max as f64) <= best {
                continue;
            }
            if seg.min == seg.max {
                best = seg.max as f64;
                continue;
            }
            walk_cells(o, d, seg.t0, seg.t1, |cell, a, b| {
                best = best.max(cell_cubic(&vol.grid, cell, o, d, a).max_on(b - a));
                ControlFlow::Continue(())
            });
        }
        if best == f64::NEG_INFINITY {
            vol.grid.background() as f64
        } else {
            best
        }
    }

    pub fn radiance(&self, _scene: &Scene, ray: &Ray, _sampler: &mut Sampler) -> SampleValue {
        let [lo, hi] = self.window;
        let t = (self.max_along(ray, f64::INFINITY) - lo) / (hi - lo);
        SampleValue {
            rgb: self.colormap.eval(t),
            alpha: 1.0,
            ..Default::default()
        }
    }
}
