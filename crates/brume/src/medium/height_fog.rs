//! Exponential height fog: density ρ(h) = a·e^(−(h−h0)/H) above a ground height h0 (none below),
//! with h the world y coordinate; σa = ρ·sigma_a, σs = ρ·sigma_s.
//!
//! Optical depth is closed form, τ(t0, t1) = a·e^(−(h(t0)−h0)/H)·ℓ·(1 − e^(−x))/x with
//! ℓ = t1 − t0 and x = d_y·ℓ/H. For delta tracking the ray is cut into pieces spanning at most
//! H·ln 2 of height, each bounded by its density at its lowest point (so σt/σmaj ≥ ½). The fog is
//! truncated at h0 + 28·H, where the density has fallen below 10⁻¹² a (a relative bias below
//! 10⁻¹², documented so nothing is hidden).
//!
//! Parameters:
//! - `density` (f64 > 0, default 1): a, the density at the ground.
//! - `falloff` (f64 > 0, world units, default 1): H, the height over which density drops by e.
//! - `ground` (f64, world units, default 0): h0.
//! - `sigma_a`, `sigma_s` (RGB ≥ 0, per unit length at density 1, defaults 0 and 1).
//! - `phase` (table, default isotropic).
//!
//! Scene snippet:
//! ```toml
//! [[medium]]
//! type = "height_fog"
//! density = 0.3
//! falloff = 2.0
//! ground = 0.0
//! sigma_s = [0.9, 0.95, 1.0]
//! sigma_a = 0.02
//! phase = { type = "hg", g = 0.6 }
//! ```

use super::{PointProperties, Segment};
use crate::math::{Ray, Rgb, Vec3};
use crate::param::{non_negative_rgb, one, one_rgb, positive, problem, zero_rgb};
use crate::param::{Problem, RgbDesc};
use crate::phase::Phase;
use crate::phase::PhaseDesc;
use serde::Deserialize;

/// Heights above h0 beyond which the fog is cut (density < 1e-12·a).
pub(super) const TOP_FALLOFFS: f64 = 28.0;
/// Height span of one majorant piece, in units of H (ln 2: density halves at most).
const PIECE: f64 = std::f64::consts::LN_2;
/// At most this many pieces per ray; the last takes the rest of the ray.
const MAX_PIECES: usize = 48;
/// Neighbouring pieces are merged while the merged piece's expected tentative collisions
/// (largest σmaj channel × length) stay below this: high in the fog, where a piece is crossed
/// without a collision, one piece costs less to walk than a tight majorant saves.
const MERGE_BELOW: f64 = 0.1;

/// Exponential height fog.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightFog {
    pub density: f64,
    pub falloff: f64,
    pub ground: f64,
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    pub phase: Phase,
}

/// `(1 − e^(−x))/x`, stable for small |x|.
#[inline]
fn one_minus_exp_over(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        1.0 - 0.5 * x
    } else {
        -(-x).exp_m1() / x
    }
}

impl HeightFog {
    /// ρ at height `h`.
    #[inline]
    pub fn density_at(&self, h: f64) -> f64 {
        let z = (h - self.ground) / self.falloff;
        if (0.0..=TOP_FALLOFFS).contains(&z) {
            self.density * (-z).exp()
        } else {
            0.0
        }
    }

    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        let rho = self.density_at(p.y);
        PointProperties {
            sigma_a: self.sigma_a * rho,
            sigma_s: self.sigma_s * rho,
            source: Rgb::ZERO,
            phase: self.phase,
        }
    }

    /// The part of `[tmin, tmax]` where the ray is inside the fog band `[h0, h0 + 28H]`.
    fn clip(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        let lo = self.ground;
        let hi = self.ground + TOP_FALLOFFS * self.falloff;
        let (oy, dy) = (ray.o.y, ray.d.y);
        let (mut t0, mut t1) = (tmin, tmax);
        if dy == 0.0 {
            if oy < lo || oy > hi {
                return None;
            }
        } else {
            let (ta, tb) = ((lo - oy) / dy, (hi - oy) / dy);
            let (ta, tb) = if ta < tb { (ta, tb) } else { (tb, ta) };
            t0 = t0.max(ta);
            t1 = t1.min(tb);
        }
        (t0 < t1).then_some((t0, t1))
    }

    /// Closed-form σt optical depth over `[t0, t1]`.
    pub fn optical_depth(&self, ray: &Ray, t0: f64, t1: f64) -> Rgb {
        let Some((a, b)) = self.clip(ray, t0, t1) else {
            return Rgb::ZERO;
        };
        let len = b - a;
        let rho0 = self.density_at(ray.o.y + ray.d.y * a);
        let x = ray.d.y * len / self.falloff;
        let tau = if len.is_infinite() {
            // Only a horizontal ray inside the band stays in it forever.
            if rho0 > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        } else {
            rho0 * len * one_minus_exp_over(x)
        };
        (self.sigma_a + self.sigma_s) * tau
    }

    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        let Some((a, b)) = self.clip(ray, tmin, tmax) else {
            return;
        };
        let st = self.sigma_a + self.sigma_s;
        let dh = (ray.d.y * (b - a)).abs();
        let n = if dh.is_finite() {
            ((dh / (PIECE * self.falloff)).ceil() as usize).clamp(1, MAX_PIECES)
        } else {
            1
        };
        let step = (b - a) / n as f64;
        // The density at the piece boundaries t_k = a + k·step is a geometric sequence,
        // e^(−z_k) with z_k = z_0 + k·dz: one exponential for the ratio instead of two per
        // piece. The products drift from the directly computed exponentials by a few ulps per
        // piece, which the factors (1 ± 1e-12) absorb, so the bounds still hold.
        let z0 = (ray.o.y + ray.d.y * a - self.ground) / self.falloff;
        let dz = ray.d.y * step / self.falloff;
        let ratio = (-dz).exp();
        let mut e_lo = (-z0).exp();
        let mut z_lo = z0;
        let st_max = crate::math::max_component(st);
        // The piece being merged: (t0, t1, ρmax, ρmin).
        let mut open: Option<(f64, f64, f64, f64)> = None;
        for i in 0..n {
            let t0 = a + step * i as f64;
            let t1 = if i + 1 == n {
                b
            } else {
                a + step * (i + 1) as f64
            };
            let z_hi = z0 + dz * (i + 1) as f64;
            let e_hi = e_lo * ratio;
            // Density falls with height: the max is at the lower end, the min at the upper
            // (below the ground the max is the ground's; outside the band the min is 0).
            let ((z_low, e_low), (z_high, e_high)) = if dz >= 0.0 {
                ((z_lo, e_lo), (z_hi, e_hi))
            } else {
                ((z_hi, e_hi), (z_lo, e_lo))
            };
            let rmax = if z_low <= 0.0 {
                self.density
            } else {
                self.density * e_low * (1.0 + 1e-12)
            };
            let rmin = if (0.0..=TOP_FALLOFFS).contains(&z_high) {
                self.density * e_high * (1.0 - 1e-12)
            } else {
                0.0
            };
            open = match open {
                Some((s0, _, smax, smin)) if st_max * smax.max(rmax) * (t1 - s0) <= MERGE_BELOW => {
                    Some((s0, t1, smax.max(rmax), smin.min(rmin)))
                }
                Some((s0, s1, smax, smin)) => {
                    out.push(Segment {
                        t0: s0,
                        t1: s1,
                        sigma_maj: st * smax,
                        sigma_min: st * smin,
                    });
                    Some((t0, t1, rmax, rmin))
                }
                None => Some((t0, t1, rmax, rmin)),
            };
            // Rising through the fog, every later piece is thinner than the open one: once the
            // open piece's density over the rest of the ray expects few collisions, the rest
            // merges into it (the same bound the loop would reach, without walking it).
            if let Some((s0, s1, smax, smin)) = open {
                if dz >= 0.0 && s1 < b && st_max * smax * (b - s0) <= MERGE_BELOW {
                    let r_end = self.density_at(ray.o.y + ray.d.y * b) * (1.0 - 1e-12);
                    open = Some((s0, b, smax, smin.min(r_end)));
                    break;
                }
            }
            e_lo = e_hi;
            z_lo = z_hi;
        }
        if let Some((s0, s1, smax, smin)) = open {
            out.push(Segment {
                t0: s0,
                t1: s1,
                sigma_maj: st * smax,
                sigma_min: st * smin,
            });
        }
    }
}

/// `[[medium]] type = "height_fog"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightFogDesc {
    #[serde(default = "one")]
    pub density: f64,
    #[serde(default = "one")]
    pub falloff: f64,
    #[serde(default)]
    pub ground: f64,
    #[serde(default = "zero_rgb")]
    pub sigma_a: RgbDesc,
    #[serde(default = "one_rgb")]
    pub sigma_s: RgbDesc,
    #[serde(default)]
    pub phase: PhaseDesc,
}

impl HeightFogDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        positive(&format!("{key}.density"), self.density)?;
        positive(&format!("{key}.falloff"), self.falloff)?;
        if !self.ground.is_finite() {
            return Err(problem(format!("{key}.ground"), "must be finite"));
        }
        non_negative_rgb(&format!("{key}.sigma_a"), &self.sigma_a)?;
        non_negative_rgb(&format!("{key}.sigma_s"), &self.sigma_s)?;
        self.phase.check(&format!("{key}.phase"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fog() -> HeightFog {
        HeightFog {
            density: 0.7,
            falloff: 1.5,
            ground: -0.5,
            sigma_a: Rgb::splat(0.25),
            sigma_s: Rgb::new(0.75, 1.0, 1.25),
            phase: Phase::default(),
        }
    }

    #[test]
    fn closed_form_matches_quadrature_on_slanted_rays() {
        let f = fog();
        for d in [
            Vec3::new(1.0, 0.3, 0.0),
            Vec3::new(0.2, -0.9, 0.1),
            Vec3::new(1.0, 1e-12, 0.0),
        ] {
            let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), d);
            let (t0, t1) = (0.1, 3.0);
            let n = 200_000;
            let mut q = 0.0;
            for i in 0..n {
                let t = t0 + (t1 - t0) * (i as f64 + 0.5) / n as f64;
                q += f.density_at(ray.at(t).y);
            }
            q *= (t1 - t0) / n as f64;
            let tau = f.optical_depth(&ray, t0, t1).x / 1.0;
            // Midpoint rule: O(h²) where smooth, at most h·ρmax at the ground discontinuity.
            let h = (t1 - t0) / n as f64;
            assert!(
                (tau - q).abs() < h * f.density * 1.0001 + 1e-9,
                "{d:?}: {tau} vs {q}"
            );
        }
    }

    #[test]
    fn majorants_bound_the_density() {
        let f = fog();
        // Up through the band, down from above it, shallow (the 48-piece cap) and horizontal.
        for (o, d, pieces) in [
            (Vec3::new(0.0, -2.0, 0.0), Vec3::new(0.3, 1.0, 0.2), 5),
            (Vec3::new(1.0, 50.0, 0.0), Vec3::new(0.1, -1.0, 0.3), 5),
            (Vec3::new(0.0, 0.2, 0.0), Vec3::new(1.0, 0.01, 0.0), 10),
            (Vec3::new(0.0, 0.7, 0.0), Vec3::new(1.0, 0.0, 0.0), 1),
        ] {
            let ray = Ray::new(o, d);
            let mut segs = Vec::new();
            f.majorants(&ray, 0.0, 5000.0, &mut segs);
            assert!(segs.len() >= pieces, "{d:?}: {} pieces", segs.len());
            for s in &segs {
                for k in 0..=20 {
                    let t = s.t0 + (s.t1 - s.t0) * k as f64 / 20.0;
                    let p = f.properties(ray.at(t));
                    let st = p.sigma_s.y + p.sigma_a.y;
                    assert!(st <= s.sigma_maj.y, "{d:?} t {t}: σt {st} above {s:?}");
                    assert!(st >= s.sigma_min.y, "{d:?} t {t}: σt {st} below {s:?}");
                    // Tight: within the factor 2 of one piece (and the rounding margin), or
                    // merged pieces where a collision is unlikely.
                    let tight = s.sigma_min.y >= s.sigma_maj.y * (0.5 - 1e-9);
                    let merged = s.sigma_maj.z * (s.t1 - s.t0) <= MERGE_BELOW;
                    assert!(tight || merged || s.sigma_min.y == 0.0, "{s:?}");
                }
            }
            for w in segs.windows(2) {
                assert_eq!(w[0].t1, w[1].t0);
            }
        }
    }
}
