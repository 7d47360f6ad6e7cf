//! Henyey–Greenstein phase function (Henyey & Greenstein 1941):
//!
//! ```text
//! p(θ) = (1 − g²) / (4π (1 + g² − 2 g cos θ)^{3/2}),   cos θ = −dot(wo, wi)
//! ```
//!
//! θ is the angle between the light's direction of travel before (`−wi`) and after (`wo`) the
//! event (see [`crate::phase`] for the convention). Its mean cosine is `g`.
//!
//! Parameters:
//! - `g` (`f64`, default `0.0`, range: finite and strictly inside `(−1, 1)`, dimensionless):
//!   asymmetry. `g > 0` scatters forward (fog and cloud droplets: 0.7–0.9), `g < 0` backward,
//!   `g = 0` is isotropic.
//!
//! Scene snippet (TOML):
//!
//! ```toml
//! phase = { type = "hg", g = 0.8 }
//! ```
//!
//! Numerics: the textbook inversion `cos θ = (1 + g² − ((1 − g²)/(1 − g + 2gu))²) / (2g)` loses
//! all precision as `|g| → 1` or `g → 0`. Here `1 − cos θ` and `1 + cos θ` are factored exactly:
//!
//! ```text
//! a         = 1 − g + 2 g u
//! 1 − cos θ = 2 (1 − g)² (1 − u)(1 + g u) / a²
//! 1 + cos θ = 2 u (1 + g)² (1 − g + g u) / a²
//! ```
//!
//! every factor being computed as a sum of non-negative terms, so there is no cancellation and no
//! division by `g`; `sin θ = sqrt((1 − cos θ)(1 + cos θ))`. Evaluation uses
//! `1 + g² − 2g cos θ = (1 − g)² + g |wo + wi|²` (for `g ≥ 0`) or `(1 + g)² − g |wo − wi|²`
//! (for `g < 0`), again sums of non-negative terms.

use super::{direction_from_scattering_angle, PhaseSample};
use crate::math::Vec3;
use crate::{Error, Result};
use std::f64::consts::PI;

const INV_4PI: f64 = 1.0 / (4.0 * PI);

/// The Henyey–Greenstein phase function with asymmetry `g`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Hg {
    g: f64,
}

impl Hg {
    /// A Henyey–Greenstein lobe; `g` must be finite and strictly inside `(−1, 1)`.
    pub fn new(g: f64) -> Result<Self> {
        if !g.is_finite() || g <= -1.0 || g >= 1.0 {
            return Err(Error::Invalid(format!(
                "Henyey-Greenstein asymmetry g = {g} must be finite and strictly inside (-1, 1)"
            )));
        }
        Ok(Hg { g })
    }

    /// The asymmetry parameter (= mean cosine).
    #[inline]
    pub fn g(&self) -> f64 {
        self.g
    }

    /// Density from `1 − cos θ` and `1 + cos θ` (either may be used; the one that is stable for
    /// the sign of `g` is).
    #[inline]
    fn density(&self, one_minus_cos: f64, one_plus_cos: f64) -> f64 {
        let g = self.g;
        let denom = if g >= 0.0 {
            (1.0 - g) * (1.0 - g) + 2.0 * g * one_minus_cos
        } else {
            (1.0 + g) * (1.0 + g) - 2.0 * g * one_plus_cos
        };
        INV_4PI * (1.0 - g) * (1.0 + g) / (denom * denom.sqrt())
    }

    /// `p(wo, wi)` per steradian for unit `wo`, `wi`.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> f64 {
        // 1 − cos θ = 1 + dot(wo, wi) = |wo + wi|² / 2 and 1 + cos θ = |wo − wi|² / 2.
        let one_minus_cos = 0.5 * (wo + wi).length_squared();
        let one_plus_cos = 0.5 * (wo - wi).length_squared();
        self.density(one_minus_cos, one_plus_cos)
    }

    /// Samples `wi` exactly from `p(wo, ·)` (inversion of the cumulative distribution in
    /// `cos θ`, uniform azimuth). `None` when `wo` is not a finite non-zero vector or `u` is NaN.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: (f64, f64)) -> Option<PhaseSample> {
        if u.0.is_nan() || u.1.is_nan() {
            return None;
        }
        let g = self.g;
        let u0 = u.0.clamp(0.0, 1.0);
        let v0 = 1.0 - u0;
        let (one_plus_gu, one_minus_g_v, a) = if g >= 0.0 {
            (1.0 + g * u0, (1.0 - g) + g * u0, (1.0 - g) + 2.0 * g * u0)
        } else {
            ((1.0 + g) - g * v0, 1.0 - g * v0, (1.0 + g) - 2.0 * g * v0)
        };
        let inv_a2 = 1.0 / (a * a);
        let one_minus_cos =
            (2.0 * (1.0 - g) * (1.0 - g) * v0 * one_plus_gu * inv_a2).clamp(0.0, 2.0);
        let one_plus_cos =
            (2.0 * u0 * (1.0 + g) * (1.0 + g) * one_minus_g_v * inv_a2).clamp(0.0, 2.0);
        let cos_theta = if one_minus_cos < one_plus_cos {
            1.0 - one_minus_cos
        } else {
            one_plus_cos - 1.0
        };
        let sin_theta = (one_minus_cos * one_plus_cos).sqrt().min(1.0);
        let wi = direction_from_scattering_angle(wo, cos_theta, sin_theta, 2.0 * PI * u.1)?;
        let pdf = self.density(one_minus_cos, one_plus_cos);
        (pdf.is_finite() && pdf > 0.0).then_some(PhaseSample {
            wi,
            value: pdf,
            pdf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range() {
        for g in [1.0, -1.0, 1.5, f64::NAN, f64::INFINITY] {
            assert!(Hg::new(g).is_err(), "g = {g}");
        }
        assert!(Hg::new(0.99999).is_ok());
    }

    #[test]
    fn sampled_pdf_matches_eval() {
        for g in [-0.95, -0.2, 0.0, 0.3, 0.95] {
            let hg = Hg::new(g).unwrap();
            let wo = Vec3::new(0.2, -0.5, 0.7).normalize();
            for i in 0..50 {
                let u = ((i as f64 + 0.5) / 50.0, (i as f64 * 0.618).fract());
                let s = hg.sample(wo, u).unwrap();
                let e = hg.eval(wo, s.wi);
                assert!((s.pdf - e).abs() <= 1e-9 * e, "g {g}: {} vs {e}", s.pdf);
            }
        }
    }
}
