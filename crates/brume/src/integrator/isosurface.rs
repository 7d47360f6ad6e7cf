//! Isosurfaces: the first point along each ray where the trilinear interpolant of the `[volume]`
//! grid equals one of several isovalues, shaded with Lambert + Blinn–Phong by the scene's lights.
//!
//! Exact crossing: the ray is walked through the value-range segments of the grid, and segments
//! whose [min, max] contains no isovalue are skipped; inside the others, a DDA visits each cell,
//! cells whose corner range excludes an isovalue are skipped, and otherwise the cell polynomial
//! restricted to the ray (a cubic in t, [`super::volume::RayCubic`]) is split at its extrema into
//! monotone pieces and the first bracketing piece is solved by safeguarded Newton–bisection.
//! The earliest crossing over all isovalues wins. Normal: n = −∇f by central differences of the
//! interpolant (smooth across cells), turned towards the viewer. Shadow rays (optional) start
//! just off the surface and are occluded by any crossing of any isovalue before the light.
//! Hits have alpha 1 and the isovalue's colour shaded; misses show the background (alpha 0).
//!
//! Parameters (`[integrator] type = "isosurface"`):
//! - `isovalues = [{ value = f64, color = RGB }, ...]` (≥ 1, finite values, colours ≥ 0),
//! - `shading` (table, Blinn–Phong coefficients, see [`super::shading`]), `shadows: bool`
//!   (default false). The data: `[volume] grid = "NAME"`.

use super::shading::Shading;
use super::volume::{cell_cubic, walk_cells, Volume};
use crate::film::SampleValue;
use crate::math::{Ray, Rgb, Vec3};
use crate::sampler::Sampler;
use crate::scene::Scene;
use std::ops::ControlFlow;

/// One isovalue and its surface colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isovalue {
    pub value: f64,
    pub color: Rgb,
}

/// A ray–isosurface intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoHit {
    /// Ray parameter of the crossing (world).
    pub t: f64,
    /// Which isovalue.
    pub index: usize,
}

/// The isosurface integrator (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Isosurface {
    pub isovalues: Vec<Isovalue>,
    pub shading: Shading,
    pub shadows: bool,
    pub volume: Volume,
}

impl Isosurface {
    /// The first crossing of any isovalue along `ray` within `[0, tmax]`.
    pub fn first_hit(&self, ray: &Ray, tmax: f64) -> Option<IsoHit> {
        let vol = &self.volume;
        let (iray, ta, tb) = vol.clip(ray, tmax)?;
        let (o, d) = (iray.o, iray.d);
        let mut best: Option<IsoHit> = None;
        for seg in vol.ranges.segments(o, d, ta, tb) {
            let (lo, hi) = (seg.min as f64, seg.max as f64);
            if !self
                .isovalues
                .iter()
                .any(|h| lo <= h.value && h.value <= hi)
            {
                continue;
            }
            walk_cells(o, d, seg.t0, seg.t1, |cell, a, b| {
                let corners = vol.grid.corners(cell);
                let (cmin, cmax) = corners
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(m, n), &v| {
                        (m.min(v as f64), n.max(v as f64))
                    });
                let mut cubic = None;
                for (i, h) in self.isovalues.iter().enumerate() {
                    if h.value < cmin || h.value > cmax {
                        continue;
                    }
                    let rc = *cubic.get_or_insert_with(|| cell_cubic(&vol.grid, cell, o, d, a));
                    if let Some(s) = rc.first_root(h.value, b - a) {
                        let t = a + s;
                        if best.map_or(true, |bh| t < bh.t) {
                            best = Some(IsoHit { t, index: i });
                        }
                    }
                }
                if best.is_some() {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            if best.is_some() {
                break;
            }
        }
        best
    }

    /// The unit normal −∇f at world point `p`, turned to face `wo` (`None` where ∇f vanishes).
    pub fn normal(&self, p: Vec3, wo: Vec3) -> Option<Vec3> {
        let n = self.volume.grid.normal_world(p)?;
        Some(if n.dot(wo) < 0.0 { -n } else { n })
    }

    pub fn radiance(&self, scene: &Scene, ray: &Ray, _sampler: &mut Sampler) -> SampleValue {
        let Some(hit) = self.first_hit(ray, f64::INFINITY) else {
            return SampleValue {
                rgb: scene.background,
                alpha: 0.0,
                ..Default::default()
            };
        };
        let p = ray.at(hit.t);
        let wo = -ray.d;
        let color = self.isovalues[hit.index].color;
        let Some(n) = self.normal(p, wo) else {
            return SampleValue {
                rgb: color * self.shading.ambient,
                alpha: 1.0,
                ..Default::default()
            };
        };
        let offset = 1e-3 * self.volume.grid.transform().voxel_size().min_element();
        let rgb = self.shading.shade(color, p, n, wo, &scene.lights, |inc| {
            if !self.shadows {
                return 1.0;
            }
            let o = p + n * offset;
            let shadow = Ray { o, d: inc.wi };
            match self.first_hit(&shadow, inc.dist) {
                Some(_) => 0.0,
                None => 1.0,
            }
        });
        SampleValue {
            rgb,
            alpha: 1.0,
            ..Default::default()
        }
    }
}
