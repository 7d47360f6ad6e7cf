//! A directional light: the sun, or any side light, optionally with an angular radius.
//!
//! Parameters:
//! - `direction` ([f64; 3], required, non-zero): the direction the light *travels* (from the
//!   light into the scene), e.g. `[0, -1, 0]` for light from straight above.
//! - `irradiance` (RGB ≥ 0, default 1): irradiance on a surface facing the light (W·m⁻² in
//!   radiometric units).
//! - `angular_radius` (f64 degrees in [0, 90), default 0): 0 gives a delta light (hard shadows);
//!   the Sun is about 0.27°. With a radius α the light is a uniform disc of radiance
//!   L = E / Ω, Ω = 2π(1 − cos α), sampled uniformly over its cone.
//!
//! Scene snippet:
//! ```toml
//! [[light]]
//! type = "directional"
//! direction = [-1, -0.3, -0.2]
//! irradiance = [3.0, 2.8, 2.5]
//! angular_radius = 0.27
//! ```

use super::LightSample;
use crate::math::{Frame, Rgb, Vec3};
use crate::param::exact_array;
use crate::param::{lerp, lerp3, lerp_rgb, non_negative_rgb, nonzero_direction, one_rgb};
use crate::param::{problem, Problem, RgbDesc};
use crate::sampler::warp::uniform_cone;
use serde::Deserialize;

/// A distant light.
#[derive(Clone, Debug, PartialEq)]
pub struct Directional {
    /// Unit direction from the scene towards the light.
    to_light: Vec3,
    frame: Frame,
    irradiance: Rgb,
    cos_max: f64,
    solid_angle: f64,
}

impl Directional {
    /// `direction` is the light's direction of travel; `angular_radius` in radians.
    pub fn new(direction: Vec3, irradiance: Rgb, angular_radius: f64) -> Self {
        let to_light = -direction.normalize();
        let cos_max = angular_radius.cos();
        // 1 − cos α without cancellation for tiny radii.
        let one_minus = 2.0 * (0.5 * angular_radius).sin().powi(2);
        Directional {
            to_light,
            frame: Frame::from_z(to_light),
            irradiance,
            cos_max,
            solid_angle: 2.0 * std::f64::consts::PI * one_minus,
        }
    }

    pub fn is_delta(&self) -> bool {
        self.solid_angle <= 0.0
    }

    #[inline]
    pub fn sample(&self, u: (f64, f64)) -> Option<LightSample> {
        if self.is_delta() {
            return Some(LightSample {
                wi: self.to_light,
                li: self.irradiance,
                pdf: 1.0,
                dist: f64::INFINITY,
                delta: true,
            });
        }
        let local = uniform_cone(u.0, u.1, self.cos_max);
        Some(LightSample {
            wi: self.frame.to_world(local).normalize(),
            li: self.irradiance / self.solid_angle,
            pdf: 1.0 / self.solid_angle,
            dist: f64::INFINITY,
            delta: false,
        })
    }

    #[inline]
    pub fn le(&self, dir: Vec3) -> Rgb {
        if !self.is_delta() && dir.dot(self.to_light) >= self.cos_max {
            self.irradiance / self.solid_angle
        } else {
            Rgb::ZERO
        }
    }

    #[inline]
    pub fn pdf(&self, dir: Vec3) -> f64 {
        if !self.is_delta() && dir.dot(self.to_light) >= self.cos_max {
            1.0 / self.solid_angle
        } else {
            0.0
        }
    }
}

/// `[[light]] type = "directional"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DirectionalDesc {
    #[serde(deserialize_with = "exact_array::direction::deserialize")]
    pub direction: [f64; 3],
    #[serde(default = "one_rgb")]
    pub irradiance: RgbDesc,
    /// Degrees.
    #[serde(default)]
    pub angular_radius: f64,
}

impl DirectionalDesc {
    /// Ranges, with `key` the light's key path (`light[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        nonzero_direction(&format!("{key}.direction"), &self.direction)?;
        non_negative_rgb(&format!("{key}.irradiance"), &self.irradiance)?;
        let r = self.angular_radius;
        if !(r.is_finite() && (0.0..90.0).contains(&r)) {
            return Err(problem(
                format!("{key}.angular_radius"),
                format!("must be in [0, 90) degrees, got {r}"),
            ));
        }
        Ok(())
    }

    /// The runtime light.
    pub fn build(&self) -> Directional {
        Directional::new(
            Vec3::from_array(self.direction),
            Rgb::from(self.irradiance),
            self.angular_radius.to_radians(),
        )
    }

    /// Keyframe interpolation towards `b` (`[[animate]]`).
    pub fn lerp(&self, b: &Self, f: f64) -> Self {
        Self {
            direction: lerp3(self.direction, b.direction, f),
            irradiance: lerp_rgb(&self.irradiance, &b.irradiance, f),
            angular_radius: lerp(self.angular_radius, b.angular_radius, f),
        }
    }
}
