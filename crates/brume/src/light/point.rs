//! An isotropic point light.
//!
//! Parameters: `position` ([f64; 3], required), `intensity` (RGB ≥ 0, default 1, W·sr⁻¹):
//! irradiance at distance r facing the light is I/r².
//!
//! Scene snippet: `[[light]] type = "point", position = [0, 3, 0], intensity = 20`.

use super::LightSample;
use crate::math::{Rgb, Vec3};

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
