//! Emission–absorption by ray marching (Levoy's accumulate mode) for grid data: what
//! `integrator = "emission_absorption"` runs when the scene has a `[volume]` or a medium that is
//! not homogeneous (homogeneous-only scenes keep the exact closed form of
//! [`super::EmissionAbsorption`]).
//!
//! Front to back along each camera ray, samples sit on the lattice `t₀ + (k + u)·Δ` with one
//! uniform jitter `u` per ray (no wood-grain), Δ = `step` voxels. Each sample stands for a piece
//! of length Δ with constant properties:
//! - `[volume]` data: the transfer function gives colour c and opacity per unit length σ;
//!   α = 1 − exp(−σΔ), C += T·α·c′, T ·= 1 − α, where c′ is c, or c Blinn–Phong-shaded with the
//!   normal n = −∇f (turned towards the viewer) when `shading` is on, with optional shadow rays
//!   (transmittance to each light by marching the same opacity, 2× coarser).
//! - `[[medium]]` data: σa, σs, source σa·Le summed over media: C += T·σa·Le·(1 − e^(−σtΔ))/σt,
//!   T ·= e^(−σtΔ) per channel (L = ∫ T σa Le; albedo plays no part beyond σt).
//!
//! Empty space is skipped exactly: value-range segments of the grid whose transfer-function
//! opacity over [min, max] is 0 (or whose extinction majorant is 0) take no samples, and the
//! lattice is global so skipping never moves a sample. Marching stops when T < `epsilon`.
//!
//! Parameters (`[integrator] type = "emission_absorption"`):
//! - `step: f64` (default 0.5, > 0, voxels; for media: of the finest grid medium along the ray),
//! - `epsilon: f64` (default 1e-3, in [0, 1)): early ray termination threshold on T,
//! - `shading` (table, default none: unshaded; see [`super::shading`]), `shadows: bool`
//!   (default false; needs `shading`).
//!
//! The error is O(Δ²) for continuous (trilinear) data: see `tests/viz_raymarch.rs` and
//! `examples/ea_step_study.rs`.

use super::shading::Shading;
use super::volume::Volume;
use crate::film::SampleValue;
use crate::math::{self, Ray, Rgb, Vec3};
use crate::medium::{Medium, Segment};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::tracking::Media;

/// Most samples one ray takes. A scene whose bounded data needs more per ray is refused when it
/// is built ([`RayMarch::check_samples`]); a ray that still runs out (unbounded media) returns
/// NaN, which the render counts and reports, rather than a silently truncated value.
pub const MAX_SAMPLES: i64 = 1 << 24;

/// The ray-marching emission–absorption integrator (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RayMarch {
    pub step: f64,
    pub epsilon: f64,
    pub shading: Option<Shading>,
    pub shadows: bool,
    /// The `[volume]` data, when the scene has one (otherwise the scene's media are marched).
    pub volume: Option<Volume>,
}

impl Default for RayMarch {
    fn default() -> Self {
        RayMarch {
            step: 0.5,
            epsilon: 1e-3,
            shading: None,
            shadows: false,
            volume: None,
        }
    }
}

/// The jittered lattice `t0 + (k + u)·dt`, handed out segment by segment without repeats.
struct Lattice {
    t0: f64,
    dt: f64,
    u: f64,
    next: i64,
    budget: i64,
    /// Whether `range` was cut short by the budget.
    truncated: bool,
}

impl Lattice {
    /// Sample indices whose position lies in `[a, b)`.
    fn range(&mut self, a: f64, b: f64) -> std::ops::Range<i64> {
        let lo = (((a - self.t0) / self.dt - self.u).ceil() as i64).max(self.next);
        let hi = (((b - self.t0) / self.dt - self.u).ceil() as i64).max(lo);
        self.truncated |= hi > lo + self.budget.max(0);
        let hi = hi.min(lo + self.budget.max(0));
        self.budget -= hi - lo;
        self.next = self.next.max(hi);
        lo..hi
    }

    #[inline]
    fn at(&self, k: i64) -> f64 {
        self.t0 + (k as f64 + self.u) * self.dt
    }
}

impl RayMarch {
    /// Refuse a `step` that needs more than [`MAX_SAMPLES`] samples along a ray across the
    /// `[volume]` data or a grid medium (the message gives the smallest step accepted).
    pub fn check_samples(&self, media: &[Medium]) -> Result<(), String> {
        let mut grids: Vec<&crate::grid::Grid> = media
            .iter()
            .filter_map(|m| match m {
                Medium::Grid(g) => Some(&*g.density),
                _ => None,
            })
            .collect();
        if let Some(v) = &self.volume {
            grids.push(&v.grid);
        }
        for g in grids {
            let Some((lo, hi)) = g.index_bbox() else {
                continue;
            };
            let diag = (hi.as_dvec3() - lo.as_dvec3() + 1.0).length();
            let samples = diag / self.step;
            if samples > MAX_SAMPLES as f64 {
                return Err(format!(
                    "step {} voxels needs ~{samples:.2e} samples along a ray across grid `{}` \
                     ({diag:.0} voxels), more than the {MAX_SAMPLES} a ray may take; use step ≥ {:.3e}",
                    self.step,
                    g.name(),
                    diag / MAX_SAMPLES as f64
                ));
            }
        }
        Ok(())
    }

    pub fn radiance(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> SampleValue {
        let u = sampler.next_f64();
        match &self.volume {
            Some(v) => self.march_volume(v, scene, ray, u),
            None => self.march_media(&scene.media, scene.background, ray, u),
        }
    }

    /// Transmittance of the volume's opacity from `p` along unit `wi` over `[0, dist]`.
    pub fn volume_transmittance(&self, vol: &Volume, p: Vec3, wi: Vec3, dist: f64, u: f64) -> f64 {
        let Some(tf) = &vol.transfer else { return 1.0 };
        let ray = Ray { o: p, d: wi };
        let Some((iray, ta, tb)) = vol.clip(&ray, dist) else {
            return 1.0;
        };
        let dt = 2.0 * self.step / iray.d.length();
        let mut lat = Lattice {
            t0: ta,
            dt,
            u,
            next: 0,
            budget: MAX_SAMPLES,
            truncated: false,
        };
        let mut tau = 0.0;
        for seg in vol.ranges.segments(iray.o, iray.d, ta, tb) {
            if tf.max_opacity(seg.min as f64, seg.max as f64) <= 0.0 {
                continue;
            }
            for k in lat.range(seg.t0, seg.t1) {
                let v = vol.grid.sample_index_f64(iray.o + iray.d * lat.at(k));
                tau += tf.eval(v).opacity * dt;
            }
            if tau > 50.0 {
                return 0.0;
            }
        }
        if lat.truncated {
            return f64::NAN;
        }
        (-tau).exp()
    }

    fn march_volume(&self, vol: &Volume, scene: &Scene, ray: &Ray, u: f64) -> SampleValue {
        let bg = scene.background;
        let (Some(tf), Some((iray, ta, tb))) = (&vol.transfer, vol.clip(ray, f64::INFINITY)) else {
            return SampleValue {
                rgb: bg,
                alpha: 0.0,
                ..Default::default()
            };
        };
        let dt = self.step / iray.d.length();
        let len = dt * ray.d.length();
        let mut lat = Lattice {
            t0: ta,
            dt,
            u,
            next: 0,
            budget: MAX_SAMPLES,
            truncated: false,
        };
        let mut c = Rgb::ZERO;
        let mut tr = 1.0;
        'segs: for seg in vol.ranges.segments(iray.o, iray.d, ta, tb) {
            if tf.max_opacity(seg.min as f64, seg.max as f64) <= 0.0 {
                continue;
            }
            for k in lat.range(seg.t0, seg.t1) {
                let t = lat.at(k);
                let v = vol.grid.sample_index_f64(iray.o + iray.d * t);
                let s = tf.eval(v);
                if s.opacity <= 0.0 {
                    continue;
                }
                let alpha = math::one_minus_exp_neg(s.opacity * len);
                let mut col = s.color;
                if let Some(sh) = &self.shading {
                    let p = ray.at(t);
                    if let Some(mut n) = vol.grid.normal_world(p) {
                        let wo = -ray.d;
                        if n.dot(wo) < 0.0 {
                            n = -n;
                        }
                        col = sh.shade(col, p, n, wo, &scene.lights, |inc| {
                            if self.shadows {
                                self.volume_transmittance(vol, p, inc.wi, inc.dist, u)
                            } else {
                                1.0
                            }
                        });
                    }
                }
                c += col * (tr * alpha);
                tr *= 1.0 - alpha;
                if tr < self.epsilon {
                    break 'segs;
                }
            }
        }
        if lat.truncated && tr >= self.epsilon {
            return truncated();
        }
        SampleValue {
            rgb: c + bg * tr,
            alpha: 1.0 - tr,
            ..Default::default()
        }
    }

    /// Emission–absorption through the scene's media by marching.
    pub fn march_media(&self, media: &[Medium], bg: Rgb, ray: &Ray, u: f64) -> SampleValue {
        let mut segs: Vec<Segment> = Vec::new();
        media.majorants(ray, 0.0, f64::INFINITY, &mut segs);
        // Step: `step` voxels of the finest grid medium along this ray (world units).
        let mut dt = f64::INFINITY;
        for m in media {
            if let Medium::Grid(g) = m {
                let (ir, _) = g.density.transform().world_ray_to_index(ray);
                dt = dt.min(self.step / ir.d.length());
            }
        }
        let Some(first) = segs.first() else {
            return SampleValue {
                rgb: bg,
                alpha: 0.0,
                ..Default::default()
            };
        };
        if !dt.is_finite() || dt <= 0.0 {
            dt = self.step;
        }
        let len = dt * ray.d.length();
        let mut lat = Lattice {
            t0: first.t0,
            dt,
            u,
            next: 0,
            budget: MAX_SAMPLES,
            truncated: false,
        };
        let mut c = Rgb::ZERO;
        let mut tr = Rgb::ONE;
        'segs: for seg in &segs {
            if math::max_component(seg.sigma_maj) <= 0.0 {
                continue;
            }
            for k in lat.range(seg.t0, seg.t1) {
                let p = ray.at(lat.at(k));
                let q = media.properties(p, 0.0, 0);
                let st = q.sigma_a + q.sigma_s;
                for ch in 0..3 {
                    let x = st[ch] * len;
                    let w = if x.abs() < 1e-8 {
                        len * (1.0 - 0.5 * x)
                    } else {
                        math::one_minus_exp_neg(x) / st[ch]
                    };
                    c[ch] += tr[ch] * q.source[ch] * w;
                    tr[ch] *= (-x).exp();
                }
                if math::max_component(tr) < self.epsilon {
                    break 'segs;
                }
            }
        }
        if lat.truncated && math::max_component(tr) >= self.epsilon {
            return truncated();
        }
        SampleValue {
            rgb: c + bg * tr,
            alpha: 1.0 - math::average(tr),
            ..Default::default()
        }
    }
}

/// A ray that ran out of samples: NaN, so the render counts it as non-finite and warns.
fn truncated() -> SampleValue {
    SampleValue {
        rgb: Rgb::splat(f64::NAN),
        alpha: f64::NAN,
        ..Default::default()
    }
}
