//! A spot light: a point light restricted to a cone with a smooth falloff.
//!
//! Parameters:
//! - `position`, `look_at` ([f64; 3], required, distinct): apex and the point it aims at.
//! - `intensity` (RGB ≥ 0, default 1, W·sr⁻¹): on the axis.
//! - `cone_angle` (degrees in (0, 90], default 30): half-angle of the cone; nothing outside.
//! - `cone_delta` (degrees in [0, cone_angle], default 5): width of the falloff band inside the
//!   edge; the intensity is scaled by smoothstep(cos(cone_angle), cos(cone_angle − cone_delta), cos θ).
//!
//! Scene snippet:
//! ```toml
//! [[light]]
//! type = "spot"
//! position = [2, 3, 0]
//! look_at = [0, 0, 0]
//! intensity = 50
//! cone_angle = 25
//! cone_delta = 5
//! ```

use super::LightSample;
use crate::math::{Rgb, Vec3};

/// A spot light.
#[derive(Clone, Debug, PartialEq)]
pub struct Spot {
    pub position: Vec3,
    axis: Vec3,
    intensity: Rgb,
    cos_total: f64,
    cos_start: f64,
}

impl Spot {
    /// Angles in radians.
    pub fn new(
        position: Vec3,
        look_at: Vec3,
        intensity: Rgb,
        cone_angle: f64,
        cone_delta: f64,
    ) -> Self {
        Spot {
            position,
            axis: (look_at - position).normalize(),
            intensity,
            cos_total: cone_angle.cos(),
            cos_start: (cone_angle - cone_delta).cos(),
        }
    }

    /// The angular falloff for a direction `w` leaving the light.
    #[inline]
    pub fn falloff(&self, w: Vec3) -> f64 {
        let c = w.dot(self.axis);
        if c <= self.cos_total {
            return 0.0;
        }
        if c >= self.cos_start || self.cos_start <= self.cos_total {
            return 1.0;
        }
        let x = (c - self.cos_total) / (self.cos_start - self.cos_total);
        x * x * (3.0 - 2.0 * x)
    }

    #[inline]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let d = self.position - p;
        let r2 = d.length_squared();
        if r2 <= 0.0 {
            return None;
        }
        let dist = r2.sqrt();
        let wi = d / dist;
        let f = self.falloff(-wi);
        if f <= 0.0 {
            return None;
        }
        Some(LightSample {
            wi,
            li: self.intensity * (f / r2),
            pdf: 1.0,
            dist,
            delta: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_is_one_inside_zero_outside_and_smooth_between() {
        let s = Spot::new(
            Vec3::ZERO,
            Vec3::Z,
            Rgb::ONE,
            30f64.to_radians(),
            10f64.to_radians(),
        );
        assert_eq!(s.falloff(Vec3::Z), 1.0);
        let at = |deg: f64| {
            s.falloff(Vec3::new(
                deg.to_radians().sin(),
                0.0,
                deg.to_radians().cos(),
            ))
        };
        assert_eq!(at(31.0), 0.0);
        assert_eq!(at(19.0), 1.0);
        let mid = at(25.0);
        assert!(mid > 0.0 && mid < 1.0);
        assert!(at(22.0) > at(28.0));
    }
}
