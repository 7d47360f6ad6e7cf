//! An isotropic point light.
//!
//! Parameters: `position` ([f64; 3], required), `intensity` (RGB ≥ 0, default 1, W·sr⁻¹):
//! irradiance at distance r facing the light is I/r².
//!
//! Scene snippet: `[[light]] type = "point", position = [0, 3, 0], intensity = 20`.

use super::LightSample;
use crate::math::{Rgb, Vec3};
use crate::param::exact_array;
use crate::param::{finite3, lerp3, lerp_rgb, non_negative_rgb, one_rgb, Problem, RgbDesc};
use serde::Deserialize;

/// A point light.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub position: Vec3,
    pub intensity: Rgb,
}

impl Point {
    #[inline]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let d = self.position - p;
        let r2 = d.length_squared();
        if r2 <= 0.0 {
            return None;
        }
        let dist = r2.sqrt();
        Some(LightSample {
            wi: d / dist,
            li: self.intensity / r2,
            pdf: 1.0,
            dist,
            delta: true,
        })
    }
}

/// `[[light]] type = "point"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointDesc {
    #[serde(deserialize_with = "exact_array::position::deserialize")]
    pub position: [f64; 3],
    #[serde(default = "one_rgb")]
    pub intensity: RgbDesc,
}

impl PointDesc {
    /// Ranges, with `key` the light's key path (`light[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        finite3(&format!("{key}.position"), &self.position)?;
        non_negative_rgb(&format!("{key}.intensity"), &self.intensity)
    }

    /// The runtime light.
    pub fn build(&self) -> Point {
        Point {
            position: Vec3::from_array(self.position),
            intensity: Rgb::from(self.intensity),
        }
    }

    /// Keyframe interpolation towards `b` (`[[animate]]`).
    pub fn lerp(&self, b: &Self, f: f64) -> Self {
        Self {
            position: lerp3(self.position, b.position, f),
            intensity: lerp_rgb(&self.intensity, &b.intensity, f),
        }
    }
}
