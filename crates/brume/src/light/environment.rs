//! An environment light: radiance arriving from infinitely far away in every direction, either
//! constant or from an HDR EXR map ([`EnvMap`]: equirectangular or equal-area octahedral),
//! importance-sampled texel by texel.
//!
//! Equirect convention (the default): +y is up; θ is measured from +y (v = θ/π, top row = up)
//! and the azimuth φ = atan2(x, −z) (u = ½ + φ/2π, so the image centre looks along −z and u
//! grows towards +x). Equal-area maps: see [`super::equal_area`] and [`EnvMap`].
//!
//! Parameters:
//! - `radiance` (RGB ≥ 0, default 1): the constant radiance, or the map's multiplier.
//! - `map` (path to an `.exr`, optional): channels R, G, B (a Y-only map is used as grey).
//! - `mapping` (`"equirect"` (default) or `"equal_area"`): the map's parameterisation; an
//!   equal-area map must be square.
//!
//! Scene snippets: `[[light]] type = "environment", radiance = 1` and
//! `[[light]] type = "environment", map = "sky.exr", radiance = 0.5`.

pub use super::env_map::{read_rgb_exr, EnvMap, EnvSample, Mapping};
use super::LightSample;
use crate::math::{Rgb, Vec3};
use crate::param::{lerp_rgb, non_negative_rgb, one_rgb, Problem, RgbDesc};
use crate::sampler::warp::{uniform_sphere, UNIFORM_SPHERE_PDF};
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

/// The environment light.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    pub radiance: Rgb,
    /// Shared, so copies of a scene (a sample's values within the shutter) do not copy it.
    pub map: Option<std::sync::Arc<EnvMap>>,
}

/// Direction → (u, v).
#[inline]
pub fn dir_to_uv(d: Vec3) -> (f64, f64) {
    // atan2 rather than acos(y): accurate near the poles too.
    let theta = (d.x * d.x + d.z * d.z).sqrt().atan2(d.y);
    let phi = d.x.atan2(-d.z);
    let u = (0.5 + phi / (2.0 * PI)).rem_euclid(1.0);
    (u, theta / PI)
}

/// (u, v) → direction.
#[inline]
pub fn uv_to_dir(u: f64, v: f64) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    let theta = v * PI;
    let (st, ct) = theta.sin_cos();
    Vec3::new(st * phi.sin(), ct, -st * phi.cos())
}

impl Environment {
    #[inline]
    pub fn le(&self, dir: Vec3) -> Rgb {
        match &self.map {
            None => self.radiance,
            Some(m) => m.lookup(dir) * self.radiance,
        }
    }

    #[inline]
    pub fn pdf(&self, dir: Vec3) -> f64 {
        match &self.map {
            None => UNIFORM_SPHERE_PDF,
            Some(m) => m.pdf(dir),
        }
    }

    #[inline]
    pub fn sample(&self, u: (f64, f64)) -> Option<LightSample> {
        let (wi, li, pdf) = match &self.map {
            None => (uniform_sphere(u.0, u.1), self.radiance, UNIFORM_SPHERE_PDF),
            Some(m) => {
                let s = m.sample(u)?;
                (s.dir, s.radiance * self.radiance, s.pdf)
            }
        };
        Some(LightSample {
            wi,
            li,
            pdf,
            dist: f64::INFINITY,
            delta: false,
        })
    }
}

/// `[[light]] type = "environment"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    #[serde(default = "one_rgb")]
    pub radiance: RgbDesc,
    /// Relative to the scene file's folder.
    pub map: Option<PathBuf>,
    /// The map's parameterisation: `"equirect"` (default) or `"equal_area"` (square).
    #[serde(default)]
    pub mapping: Mapping,
}

impl EnvironmentDesc {
    /// Ranges, with `key` the light's key path (`light[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        non_negative_rgb(&format!("{key}.radiance"), &self.radiance)
    }

    /// The runtime light over its map, which the scene loads (resolved against the scene
    /// file's folder and counted against the memory budget).
    pub fn build(&self, map: Option<Arc<EnvMap>>) -> Environment {
        Environment {
            radiance: Rgb::from(self.radiance),
            map,
        }
    }

    /// Keyframe interpolation towards `b` (`[[animate]]`): the radiance; the map stays.
    pub fn lerp(&self, b: &Self, f: f64) -> Self {
        Self {
            radiance: lerp_rgb(&self.radiance, &b.radiance, f),
            map: self.map.clone(),
            mapping: self.mapping,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_and_directions_round_trip() {
        for (u, v) in [(0.1, 0.2), (0.5, 0.5), (0.9, 0.75), (0.3, 0.99)] {
            let (a, b) = dir_to_uv(uv_to_dir(u, v));
            assert!((a - u).abs() < 1e-12 && (b - v).abs() < 1e-12);
        }
        assert!((uv_to_dir(0.5, 0.5) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
        assert!((uv_to_dir(0.5, 0.0) - Vec3::Y).length() < 1e-12);
    }

    #[test]
    fn map_sampling_pdf_matches_pdf_and_estimates_the_integral() {
        // A map with a bright patch: ∫ Le dω estimated by importance sampling equals the
        // quadrature over texels.
        let (w, h) = (16, 8);
        let texels: Vec<Rgb> = (0..w * h)
            .map(|i| {
                if i % w == 3 && i / w == 2 {
                    Rgb::splat(50.0)
                } else {
                    Rgb::splat(0.5 + (i % 5) as f64 * 0.1)
                }
            })
            .collect();
        let env = Environment {
            radiance: Rgb::ONE,
            map: Some(std::sync::Arc::new(
                EnvMap::new(w, h, texels.clone()).unwrap(),
            )),
        };
        let mut exact = 0.0;
        for (i, t) in texels.iter().enumerate() {
            let (y0, y1) = (
                PI * (i / w) as f64 / h as f64,
                PI * (i / w + 1) as f64 / h as f64,
            );
            exact += t.x * 2.0 * PI / w as f64 * (y0.cos() - y1.cos());
        }
        let mut s = crate::sampler::Sampler::from_seed(5);
        let n = 200_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let ls = env.sample(s.next_2d()).unwrap();
            assert!((env.pdf(ls.wi) - ls.pdf).abs() <= 1e-6 * ls.pdf);
            let f = ls.li.x / ls.pdf;
            sum += f;
            sum2 += f * f;
        }
        let mean = sum / n as f64;
        let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - exact).abs() < 5.0 * se + 1e-9,
            "{mean} ± {se} vs {exact}"
        );
    }
}
