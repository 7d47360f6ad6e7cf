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
use crate::param::exact_array;
use crate::param::{finite3, lerp, lerp3, lerp_rgb, non_negative_rgb, one_rgb};
use crate::param::{problem, Problem, RgbDesc};
use serde::Deserialize;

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

fn default_cone() -> f64 {
    30.0
}

fn default_cone_delta() -> f64 {
    5.0
}

/// `[[light]] type = "spot"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpotDesc {
    #[serde(deserialize_with = "exact_array::position::deserialize")]
    pub position: [f64; 3],
    #[serde(deserialize_with = "exact_array::look_at::deserialize")]
    pub look_at: [f64; 3],
    #[serde(default = "one_rgb")]
    pub intensity: RgbDesc,
    #[serde(default = "default_cone")]
    pub cone_angle: f64,
    #[serde(default = "default_cone_delta")]
    pub cone_delta: f64,
}

impl SpotDesc {
    /// Ranges, with `key` the light's key path (`light[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        let k = key;
        finite3(&format!("{k}.position"), &self.position)?;
        finite3(&format!("{k}.look_at"), &self.look_at)?;
        if self.position == self.look_at {
            return Err(problem(format!("{k}.look_at"), "must differ from position"));
        }
        non_negative_rgb(&format!("{k}.intensity"), &self.intensity)?;
        let (cone_angle, cone_delta) = (self.cone_angle, self.cone_delta);
        if !(cone_angle.is_finite() && cone_angle > 0.0 && cone_angle <= 90.0) {
            return Err(problem(
                format!("{k}.cone_angle"),
                format!("must be in (0, 90] degrees, got {cone_angle}"),
            ));
        }
        if !(cone_delta.is_finite() && cone_delta >= 0.0 && cone_delta <= cone_angle) {
            return Err(problem(
                format!("{k}.cone_delta"),
                format!("must be in [0, cone_angle], got {cone_delta}"),
            ));
        }
        Ok(())
    }

    /// The runtime light.
    pub fn build(&self) -> Spot {
        Spot::new(
            Vec3::from_array(self.position),
            Vec3::from_array(self.look_at),
            Rgb::from(self.intensity),
            self.cone_angle.to_radians(),
            self.cone_delta.to_radians(),
        )
    }

    /// Keyframe interpolation towards `b` (`[[animate]]`).
    pub fn lerp(&self, b: &Self, f: f64) -> Self {
        Self {
            position: lerp3(self.position, b.position, f),
            look_at: lerp3(self.look_at, b.look_at, f),
            intensity: lerp_rgb(&self.intensity, &b.intensity, f),
            cone_angle: lerp(self.cone_angle, b.cone_angle, f),
            cone_delta: lerp(self.cone_delta, b.cone_delta, f),
        }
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
