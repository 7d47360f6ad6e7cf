//! Lights: directional (sun or side light, optional angular radius), point, spot and
//! environment (constant or an HDR map, equirectangular or equal-area octahedral,
//! importance-sampled).
//!
//! `sample` returns a direction `wi` from the shading point towards the light, the radiance
//! (or, for delta lights, the irradiance-like quantity) `li` arriving along it before any
//! attenuation, its solid-angle pdf (`1` and `delta = true` for delta lights) and the distance
//! to the light (`∞` for distant lights). Lights that a ray can hit by escaping (environment, a
//! directional light with an angular radius) answer `le(dir)` and `pdf(dir)` for MIS.

mod directional;
mod env_map;
pub mod environment;
pub mod equal_area;
mod point;
mod spot;

pub use directional::{Directional, DirectionalDesc};
pub use env_map::estimated_bytes as env_map_bytes;
pub use environment::{Environment, EnvironmentDesc};
pub use point::{Point, PointDesc};
pub use spot::{Spot, SpotDesc};

use crate::math::{Rgb, Vec3};
use crate::param::Problem;
use serde::Deserialize;

/// A sampled light direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Radiance arriving along `wi` (for delta lights: the incident quantity itself).
    pub li: Rgb,
    /// Solid-angle pdf of `wi` (1 for delta lights).
    pub pdf: f64,
    /// Distance to the light along `wi` (`f64::INFINITY` for distant lights).
    pub dist: f64,
    /// Whether `wi` was the only possible direction.
    pub delta: bool,
}

/// The closed set of lights.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    Directional(Directional),
    Point(Point),
    Spot(Spot),
    Environment(Environment),
}

impl Light {
    /// Sample a direction towards the light from `p`.
    #[inline]
    pub fn sample(&self, p: Vec3, u: (f64, f64)) -> Option<LightSample> {
        match self {
            Light::Directional(l) => l.sample(u),
            Light::Point(l) => l.sample(p),
            Light::Spot(l) => l.sample(p),
            Light::Environment(l) => l.sample(u),
        }
    }

    /// Radiance seen by a ray escaping along `dir` (zero for lights a ray cannot hit).
    #[inline]
    pub fn le(&self, dir: Vec3) -> Rgb {
        match self {
            Light::Directional(l) => l.le(dir),
            Light::Environment(l) => l.le(dir),
            Light::Point(_) | Light::Spot(_) => Rgb::ZERO,
        }
    }

    /// Solid-angle pdf with which `sample` would return `dir` (0 for delta lights).
    #[inline]
    pub fn pdf(&self, dir: Vec3) -> f64 {
        match self {
            Light::Directional(l) => l.pdf(dir),
            Light::Environment(l) => l.pdf(dir),
            Light::Point(_) | Light::Spot(_) => 0.0,
        }
    }

    /// Whether the light is reached along one direction only (its sample takes no numbers).
    pub fn is_delta(&self) -> bool {
        match self {
            Light::Directional(l) => l.is_delta(),
            Light::Point(_) | Light::Spot(_) => true,
            Light::Environment(_) => false,
        }
    }

    /// Whether this is an environment of one radiance in every direction (no map).
    pub fn is_constant_environment(&self) -> bool {
        matches!(self, Light::Environment(e) if e.map.is_none())
    }

    /// Whether escaping rays can see this light.
    pub fn at_infinity(&self) -> bool {
        match self {
            Light::Directional(l) => !l.is_delta(),
            Light::Environment(_) => true,
            Light::Point(_) | Light::Spot(_) => false,
        }
    }
}

/// `[[light]]`: the scene file's description of a light, one variant per light type; each
/// variant's file holds its parameters, checks, build and keyframe interpolation.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum LightDesc {
    Directional(DirectionalDesc),
    Point(PointDesc),
    Spot(SpotDesc),
    Environment(EnvironmentDesc),
}

impl LightDesc {
    /// Ranges, with `key` the light's key path (`light[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        match self {
            LightDesc::Directional(l) => l.check(key),
            LightDesc::Point(l) => l.check(key),
            LightDesc::Spot(l) => l.check(key),
            LightDesc::Environment(l) => l.check(key),
        }
    }

    /// A directional, point or spot light (`None` for an environment light, whose map the
    /// scene loads: [`EnvironmentDesc::build`]).
    pub fn build_analytic(&self) -> Option<Light> {
        Some(match self {
            LightDesc::Directional(l) => Light::Directional(l.build()),
            LightDesc::Point(l) => Light::Point(l.build()),
            LightDesc::Spot(l) => Light::Spot(l.build()),
            LightDesc::Environment(_) => return None,
        })
    }

    /// This light's description interpolated towards `b` (same kind: a light's `type` is never
    /// keyframed; of different kinds, `self`).
    pub fn lerp(&self, b: &LightDesc, f: f64) -> LightDesc {
        match (self, b) {
            (LightDesc::Directional(x), LightDesc::Directional(y)) => {
                LightDesc::Directional(x.lerp(y, f))
            }
            (LightDesc::Point(x), LightDesc::Point(y)) => LightDesc::Point(x.lerp(y, f)),
            (LightDesc::Spot(x), LightDesc::Spot(y)) => LightDesc::Spot(x.lerp(y, f)),
            (LightDesc::Environment(x), LightDesc::Environment(y)) => {
                LightDesc::Environment(x.lerp(y, f))
            }
            _ => self.clone(),
        }
    }
}
