//! A homogeneous medium filling a shape: constant σa, σs, Le and one phase function.
//!
//! Parameters:
//! - `shape` (table, required): `box` {min, max}, `sphere` {center, radius} or `everywhere`.
//! - `sigma_a` (RGB or number, default 0, ≥ 0, per unit length): absorption coefficient.
//! - `sigma_s` (RGB or number, default 0, ≥ 0, per unit length): scattering coefficient.
//! - `emission` (RGB or number, default 0, ≥ 0, radiance): Le; the source term is σa·Le.
//! - `phase` (table, default isotropic): `{ type = "hg", g = 0.8 }` etc.
//!
//! Its majorant is exact (σmaj = σt), so delta tracking samples free flights in closed form and
//! never meets a null collision; transmittance is closed form.
//!
//! Scene snippet:
//! ```toml
//! [[medium]]
//! type = "homogeneous"
//! shape = { type = "box", min = [-1, -1, -1], max = [1, 1, 1] }
//! sigma_a = [0.5, 0.6, 0.7]
//! sigma_s = 0
//! emission = [4, 2, 1]
//! ```

use super::{Coefficients, ConstantSpan, PointProperties, Segment};
use crate::math::{Ray, Rgb, Vec3};
use crate::param::{non_negative_rgb, zero_rgb, Problem, RgbDesc};
use crate::phase::Phase;
use crate::phase::PhaseDesc;
use crate::shape::Shape;
use crate::shape::ShapeDesc;
use serde::Deserialize;

/// Constant coefficients inside a shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Homogeneous {
    pub shape: Shape,
    pub coeffs: Coefficients,
    pub phase: Phase,
}

impl Homogeneous {
    /// The ray's span inside the shape.
    #[inline]
    pub fn span(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<ConstantSpan> {
        let (t0, t1) = self.shape.interval(ray, tmin, tmax)?;
        Some(ConstantSpan {
            t0,
            t1,
            coeffs: self.coeffs,
        })
    }

    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        if self.shape.contains(p) {
            PointProperties {
                sigma_a: self.coeffs.sigma_a,
                sigma_s: self.coeffs.sigma_s,
                source: self.coeffs.sigma_a * self.coeffs.emission,
                phase: self.phase,
            }
        } else {
            PointProperties {
                sigma_a: Rgb::ZERO,
                sigma_s: Rgb::ZERO,
                source: Rgb::ZERO,
                phase: self.phase,
            }
        }
    }

    #[inline]
    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        if let Some((t0, t1)) = self.shape.interval(ray, tmin, tmax) {
            let st = self.coeffs.sigma_t();
            out.push(Segment {
                t0,
                t1,
                sigma_maj: st,
                sigma_min: st,
            });
        }
    }

    #[inline]
    pub fn optical_depth(&self, ray: &Ray, t0: f64, t1: f64) -> Rgb {
        match self.shape.interval(ray, t0, t1) {
            Some((a, b)) => crate::tracking::tau(self.coeffs.sigma_t(), b - a),
            None => Rgb::ZERO,
        }
    }
}

/// `[[medium]] type = "homogeneous"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomogeneousDesc {
    pub shape: ShapeDesc,
    /// Absorption coefficient, per unit length.
    #[serde(default = "zero_rgb")]
    pub sigma_a: RgbDesc,
    /// Scattering coefficient, per unit length.
    #[serde(default = "zero_rgb")]
    pub sigma_s: RgbDesc,
    /// Emitted radiance Le; the source term is σa·Le.
    #[serde(default = "zero_rgb")]
    pub emission: RgbDesc,
    #[serde(default)]
    pub phase: PhaseDesc,
}

impl HomogeneousDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        self.shape.check(&format!("{key}.shape"))?;
        non_negative_rgb(&format!("{key}.sigma_a"), &self.sigma_a)?;
        non_negative_rgb(&format!("{key}.sigma_s"), &self.sigma_s)?;
        non_negative_rgb(&format!("{key}.emission"), &self.emission)?;
        self.phase.check(&format!("{key}.phase"))
    }
}
