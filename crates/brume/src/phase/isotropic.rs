//! Isotropic phase function: every scattering direction is equally likely,
//! `p(wo, wi) = 1 / (4π)` per steradian.
//!
//! Parameters: none. Mean cosine 0.
//!
//! Scene snippet (TOML):
//!
//! ```toml
//! phase = { type = "isotropic" }
//! ```

use super::PhaseSample;
use crate::math::Vec3;
use crate::sampler::warp::{uniform_sphere, UNIFORM_SPHERE_PDF};

/// The isotropic phase function.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Isotropic;

impl Isotropic {
    /// `1 / (4π)` whatever the directions.
    #[inline]
    pub fn eval(&self, _wo: Vec3, _wi: Vec3) -> f64 {
        UNIFORM_SPHERE_PDF
    }

    /// A uniform direction on the sphere. `None` when `wo` is not finite (for consistency with
    /// the other phase functions; the sampled direction does not depend on `wo`).
    #[inline]
    pub fn sample(&self, wo: Vec3, u: (f64, f64)) -> Option<PhaseSample> {
        if !wo.is_finite() {
            return None;
        }
        let wi = uniform_sphere(u.0, u.1);
        Some(PhaseSample {
            wi,
            value: UNIFORM_SPHERE_PDF,
            pdf: UNIFORM_SPHERE_PDF,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_and_unit() {
        let p = Isotropic;
        let s = p.sample(Vec3::Z, (0.3, 0.7)).unwrap();
        assert!((s.wi.length() - 1.0).abs() < 1e-12);
        assert_eq!(s.pdf, p.eval(Vec3::Z, s.wi));
        assert!(p.sample(Vec3::splat(f64::NAN), (0.3, 0.7)).is_none());
    }
}
