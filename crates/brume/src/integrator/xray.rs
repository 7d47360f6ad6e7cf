//! X-ray (a digitally reconstructed radiograph): the line integral of the `[volume]` grid's
//! trilinear interpolant along each ray, computed exactly per cell (the interpolant restricted
//! to the ray is a cubic in t, integrated in closed form); value-range segments where the field
//! is constant (min = max, e.g. empty space) contribute value × length without visiting cells.
//! Only the grid's support box is integrated (outside it the field is the background).
//!
//! Display: `I = ∫f dt` (world length units), or with `beer_lambert = k` the transmitted
//! intensity `I = exp(−k·∫f dt)`; then `t = (I − lo)/(hi − lo)` through the colour map. Every
//! pixel is mapped (alpha 1).
//!
//! Parameters (`[integrator] type = "xray"`):
//! - `window = [lo, hi]` (f64, lo < hi; default `[0, 1]`, which suits `beer_lambert`),
//! - `colormap` (`grey` (default), `viridis`, `inferno`, `fire`),
//! - `beer_lambert: f64` (optional, ≥ 0, per unit of ∫f).

use super::volume::{cell_cubic, walk_cells, Volume};
use crate::film::SampleValue;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::transfer::Colormap;
use std::ops::ControlFlow;

/// The X-ray integrator (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Xray {
    pub window: [f64; 2],
    pub colormap: Colormap,
    pub beer_lambert: Option<f64>,
    pub volume: Volume,
}

impl Xray {
    /// `∫ f dt` along `ray` over `[0, tmax]` (world units; `ray.d` is unit).
    pub fn line_integral(&self, ray: &Ray, tmax: f64) -> f64 {
        let vol = &self.volume;
        let Some((iray, ta, tb)) = vol.clip(ray, tmax) else {
            return 0.0;
        };
        let (o, d) = (iray.o, iray.d);
        let mut sum = 0.0;
        for seg in vol.ranges.segments(o, d, ta, tb) {
            if seg.min == seg.max {
                sum += seg.min as f64 * (seg.t1 - seg.t0);
                continue;
            }
            walk_cells(o, d, seg.t0, seg.t1, |cell, a, b| {
                sum += cell_cubic(&vol.grid, cell, o, d, a).integral(b - a);
                ControlFlow::Continue(())
            });
        }
        sum
    }

    /// The displayed intensity (before windowing).
    pub fn intensity(&self, ray: &Ray) -> f64 {
        let i = self.line_integral(ray, f64::INFINITY);
        match self.beer_lambert {
            Some(k) => (-k * i).exp(),
            None => i,
        }
    }

    pub fn radiance(&self, _scene: &Scene, ray: &Ray, _sampler: &mut Sampler) -> SampleValue {
        let [lo, hi] = self.window;
        let t = (self.intensity(ray) - lo) / (hi - lo);
        SampleValue {
            rgb: self.colormap.eval(t),
            alpha: 1.0,
            ..Default::default()
        }
    }
}
