//! An environment map: RGB radiance texels over the sphere of directions in one of two
//! parameterisations, looked up nearest-texel, importance-sampled texel by texel in proportion
//! to the radiance they contribute, with the exact solid-angle pdf of that sampling.
//!
//! Parameterisations ([`Mapping`], TOML key `mapping`, default `"equirect"`):
//! - `equirect` (latitude–longitude, any `width × height`): in map space +y is up, θ from +y
//!   (`v = θ/π`, top row = up), azimuth `φ = atan2(x, −z)` (`u = ½ + φ/2π`: the image centre
//!   looks along −z, `u` grows towards +x). A texel of row `j` subtends
//!   `2π/W · (cos θ_j − cos θ_{j+1})`; texels are sampled ∝ luminance × sin θ and the
//!   direction pdf is `p(u, v) / (2π² sin θ)`.
//! - `equal_area` (square `N × N`, pbrt-v4's octahedral map, [`super::equal_area`]): in map
//!   space the image centre is +z, the corners −z, column `s` grows towards +x and row `t`
//!   (downwards in the image) towards +y. Every texel subtends `4π/N²`; texels are sampled ∝
//!   luminance and the direction pdf is `p(s, t) · N²/4π` with `p` the texel's probability,
//!   i.e. `p(s, t)/4π` with `p(s, t)` the density on the square.
//!
//! Orientation: an optional invertible linear `map_to_world` (pbrt's light-to-world; default the
//! identity, which is what brume's TOML uses). A world direction `ω` is looked up at
//! `normalize(M⁻¹ ω)`; for a non-rotation `M` the pdf carries the direction-warp Jacobian
//! `dω_map/dω = |det M⁻¹| / |M⁻¹ ω|³`, so sampling stays exact.

use super::equal_area;
use crate::math::{luminance, Rgb, Vec3};
use crate::sampler::distribution::Distribution2D;
use crate::{Error, Result};
use glam::DMat3;
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;

/// How an environment map's texels cover the sphere.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Mapping {
    /// Latitude–longitude, any aspect.
    #[default]
    Equirect,
    /// Equal-area octahedral square (pbrt-v4's image infinite lights).
    EqualArea,
}

/// The map's orientation in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Orientation {
    to_world: DMat3,
    to_map: DMat3,
    det_to_map: f64,
}

/// An environment map and its sampling distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    pub width: usize,
    pub height: usize,
    /// Row-major, top row first.
    pub texels: Vec<Rgb>,
    pub mapping: Mapping,
    orientation: Option<Orientation>,
    distribution: Option<Distribution2D>,
}

/// A sampled map direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// World direction (unit).
    pub dir: Vec3,
    /// The texel's radiance.
    pub radiance: Rgb,
    /// Solid-angle pdf.
    pub pdf: f64,
}

impl EnvMap {
    /// An equirectangular map (see [`EnvMap::with_mapping`]).
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>) -> Result<Self> {
        Self::with_mapping(width, height, texels, Mapping::Equirect)
    }

    /// A map from `width × height` texels (row-major, top row first) in `mapping`. Errors on
    /// negative or non-finite texels, and on a non-square equal-area map.
    pub fn with_mapping(
        width: usize,
        height: usize,
        texels: Vec<Rgb>,
        mapping: Mapping,
    ) -> Result<Self> {
        if width == 0 || height == 0 || width.checked_mul(height) != Some(texels.len()) {
            return Err(Error::Invalid(format!(
                "environment map: {width}×{height} does not match {} texels",
                texels.len()
            )));
        }
        if mapping == Mapping::EqualArea && width != height {
            return Err(Error::Invalid(format!(
                "an equal-area environment map must be square, found {width}×{height}"
            )));
        }
        if let Some(i) = texels
            .iter()
            .position(|t| !(crate::math::is_finite(*t) && t.min_element() >= 0.0))
        {
            return Err(Error::Invalid(format!(
                "environment map texel ({}, {}) is negative or not finite: {:?}",
                i % width,
                i / width,
                texels[i]
            )));
        }
        let weights: Vec<f64> = texels
            .iter()
            .enumerate()
            .map(|(i, t)| match mapping {
                Mapping::Equirect => {
                    let theta = PI * ((i / width) as f64 + 0.5) / height as f64;
                    luminance(*t) * theta.sin()
                }
                Mapping::EqualArea => luminance(*t),
            })
            .collect();
        let distribution = Distribution2D::new(width, height, &weights).ok();
        Ok(EnvMap {
            width,
            height,
            texels,
            mapping,
            orientation: None,
            distribution,
        })
    }

    /// The same map oriented by the linear `map_to_world` (errors unless finite and
    /// invertible).
    pub fn oriented(mut self, map_to_world: DMat3) -> Result<Self> {
        let det = map_to_world.determinant();
        if !(det.is_finite() && det.abs() > 1e-12) {
            return Err(Error::Invalid(format!(
                "environment map orientation {map_to_world:?} is not invertible"
            )));
        }
        let to_map = map_to_world.inverse();
        self.orientation = Some(Orientation {
            to_world: map_to_world,
            to_map,
            det_to_map: (1.0 / det).abs(),
        });
        Ok(self)
    }

    /// Read a map from an EXR file (channels R, G, B, or Y used as grey). A map whose header
    /// claims more than the machine's memory is refused before decoding (a scene checks its own
    /// budget first, with [`estimated_bytes`]).
    pub fn load(path: &Path, mapping: Mapping) -> Result<Self> {
        // Without a budget of the caller's, at least what the machine can hold.
        crate::grid::budget::MemoryBudget::system_default().check(
            &format!("the environment map {}", path.display()),
            estimated_bytes(path)?,
        )?;
        let (width, height, texels) = read_rgb_exr(path)?;
        Self::with_mapping(width, height, texels, mapping)
            .map_err(|e| Error::format(path, e.to_string()))
    }

    /// World direction → (map direction (unit), solid-angle Jacobian `dω_map / dω`).
    #[inline]
    fn to_map(&self, dir: Vec3) -> (Vec3, f64) {
        match &self.orientation {
            None => (dir.normalize_or_zero(), 1.0),
            Some(o) => {
                let m = o.to_map * dir.normalize_or_zero();
                let len = m.length();
                if len > 0.0 {
                    (m / len, o.det_to_map / (len * len * len))
                } else {
                    (Vec3::ZERO, 0.0)
                }
            }
        }
    }

    /// Map direction (unit) → (world direction (unit), `dω_map / dω`).
    #[inline]
    fn to_world(&self, m: Vec3) -> (Vec3, f64) {
        match &self.orientation {
            None => (m, 1.0),
            Some(o) => {
                let w = o.to_world * m;
                let len = w.length();
                // |M⁻¹ ω| = 1/|M m| for ω = M m/|M m|.
                (w / len, o.det_to_map * len * len * len)
            }
        }
    }

    /// The texel `(x, y)` a map direction falls in, and the texel's solid angle measure
    /// factor: the pdf of a texel-uniform density `p(u, v)` is `p · factor` per steradian.
    #[inline]
    fn texel_of(&self, m: Vec3) -> Option<((usize, usize), f64)> {
        match self.mapping {
            Mapping::Equirect => {
                let (u, v) = super::environment::dir_to_uv(m);
                let x = ((u * self.width as f64) as usize).min(self.width - 1);
                let y = ((v * self.height as f64) as usize).min(self.height - 1);
                let st = (v * PI).sin();
                (st > 0.0).then(|| ((x, y), 1.0 / (2.0 * PI * PI * st)))
            }
            Mapping::EqualArea => {
                let (s, t) = equal_area::sphere_to_square(m);
                Some((
                    equal_area::texel(s, t, self.width),
                    1.0 / equal_area::JACOBIAN,
                ))
            }
        }
    }

    /// Radiance arriving from world direction `dir` (nearest texel).
    #[inline]
    pub fn lookup(&self, dir: Vec3) -> Rgb {
        let (m, _) = self.to_map(dir);
        let (x, y) = match self.mapping {
            Mapping::Equirect => {
                let (u, v) = super::environment::dir_to_uv(m);
                (
                    ((u * self.width as f64) as usize).min(self.width - 1),
                    ((v * self.height as f64) as usize).min(self.height - 1),
                )
            }
            Mapping::EqualArea => {
                let (s, t) = equal_area::sphere_to_square(m);
                equal_area::texel(s, t, self.width)
            }
        };
        self.texels[y * self.width + x]
    }

    /// Solid-angle pdf with which [`EnvMap::sample`] returns world direction `dir`.
    #[inline]
    pub fn pdf(&self, dir: Vec3) -> f64 {
        let Some(d) = &self.distribution else {
            return 0.0;
        };
        let (m, jac) = self.to_map(dir);
        let Some(((x, y), factor)) = self.texel_of(m) else {
            return 0.0;
        };
        // The texel-uniform density on the unit square, read at the texel's centre.
        let centre = (
            (x as f64 + 0.5) / self.width as f64,
            (y as f64 + 0.5) / self.height as f64,
        );
        d.pdf(centre) * factor * jac
    }

    /// Sample a direction ∝ the texels' weights; `None` when the map is black.
    #[inline]
    pub fn sample(&self, u: (f64, f64)) -> Option<EnvSample> {
        let s = self.distribution.as_ref()?.sample(u.0, u.1)?;
        let (su, sv) = s.uv;
        let (m, factor) = match self.mapping {
            Mapping::Equirect => {
                let st = (sv * PI).sin();
                if st <= 0.0 {
                    return None;
                }
                (
                    super::environment::uv_to_dir(su, sv),
                    1.0 / (2.0 * PI * PI * st),
                )
            }
            Mapping::EqualArea => (
                equal_area::square_to_sphere(su, sv),
                1.0 / equal_area::JACOBIAN,
            ),
        };
        let (dir, jac) = self.to_world(m);
        let pdf = s.pdf * factor * jac;
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        let x = ((su * self.width as f64) as usize).min(self.width - 1);
        let y = ((sv * self.height as f64) as usize).min(self.height - 1);
        Some(EnvSample {
            dir,
            radiance: self.texels[y * self.width + x],
            pdf,
        })
    }
}

/// `(width, height, texels)` of an EXR file's R, G, B channels (or Y as grey), top row first.
/// Bytes held while loading and after loading the map in `path` (texels in f64, the sampling
/// distribution, the decoded EXR channels and the decoder's buffers), from the EXR header alone.
pub fn estimated_bytes(path: &Path) -> Result<u64> {
    crate::input::regular_len(path)?;
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let bytes: u64 = meta
        .headers
        .iter()
        .map(|h| {
            // Channels beyond R, G, B, A are decoded too: 8 bytes per sample (see read_exr).
            let extra = (h.channels.list.len() as u64).saturating_sub(4) * 8;
            (h.layer_size.area() as u64).saturating_mul(ENV_BYTES_PER_PIXEL + extra)
        })
        .fold(0, u64::saturating_add);
    Ok(bytes)
}

/// See [`estimated_bytes`].
pub const ENV_BYTES_PER_PIXEL: u64 = 96;

pub fn read_rgb_exr(path: &Path) -> Result<(usize, usize, Vec<Rgb>)> {
    crate::input::note(path);
    let img = crate::film::read_exr(path)?;
    let n = img.width * img.height;
    let get = |name: &str| img.channel(name).filter(|c| c.len() == n);
    let texels: Vec<Rgb> = match (get("R"), get("G"), get("B"), get("Y")) {
        (Some(r), Some(g), Some(b), _) => (0..n)
            .map(|i| Rgb::new(r[i] as f64, g[i] as f64, b[i] as f64))
            .collect(),
        (_, _, _, Some(y)) => y.iter().map(|v| Rgb::splat(*v as f64)).collect(),
        _ => {
            return Err(Error::format(
                path,
                "an environment map needs R, G and B channels (or Y)",
            ));
        }
    };
    Ok((img.width, img.height, texels))
}
