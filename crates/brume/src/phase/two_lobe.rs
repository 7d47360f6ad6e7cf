//! Two-lobe Henyey–Greenstein phase function: a mixture of a (usually forward) and a (usually
//! backward) lobe, the common cheap stand-in for the Mie phase function of cloud droplets:
//!
//! ```text
//! p(wo, wi) = w · HG(g1)(wo, wi) + (1 − w) · HG(g2)(wo, wi)
//! ```
//!
//! Sampling picks lobe 1 with probability `w` (reusing the first random number, rescaled), then
//! samples it exactly; the pdf is the mixture density, equal to the value. Mean cosine
//! `w·g1 + (1 − w)·g2`.
//!
//! Parameters:
//! - `g1` (`f64`, default `0.8`, range strictly inside `(−1, 1)`, dimensionless): first lobe.
//! - `g2` (`f64`, default `-0.3`, range strictly inside `(−1, 1)`, dimensionless): second lobe.
//! - `w` (`f64`, default `0.7`, range `[0, 1]`, dimensionless): weight of the first lobe.
//!
//! Scene snippet (TOML):
//!
//! ```toml
//! phase = { type = "two_lobe_hg", g1 = 0.8, g2 = -0.3, w = 0.7 }
//! ```

use super::{Hg, PhaseSample};
use crate::math::Vec3;
use crate::{Error, Result};

/// A mixture of two Henyey–Greenstein lobes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLobe {
    lobe1: Hg,
    lobe2: Hg,
    w: f64,
}

impl Default for TwoLobe {
    fn default() -> Self {
        TwoLobe {
            lobe1: Hg::new(0.8).unwrap_or_default(),
            lobe2: Hg::new(-0.3).unwrap_or_default(),
            w: 0.7,
        }
    }
}

impl TwoLobe {
    /// `w·HG(g1) + (1 − w)·HG(g2)`; each `g` strictly inside `(−1, 1)`, `w` in `[0, 1]`.
    pub fn new(g1: f64, g2: f64, w: f64) -> Result<Self> {
        if !w.is_finite() || !(0.0..=1.0).contains(&w) {
            return Err(Error::Invalid(format!(
                "two-lobe Henyey-Greenstein weight w = {w} must be in [0, 1]"
            )));
        }
        Ok(TwoLobe {
            lobe1: Hg::new(g1)?,
            lobe2: Hg::new(g2)?,
            w,
        })
    }

    /// `(g1, g2, w)`.
    pub fn params(&self) -> (f64, f64, f64) {
        (self.lobe1.g(), self.lobe2.g(), self.w)
    }

    /// `w·g1 + (1 − w)·g2`.
    pub fn mean_cosine(&self) -> f64 {
        self.w * self.lobe1.g() + (1.0 - self.w) * self.lobe2.g()
    }

    /// The mixture density per steradian.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> f64 {
        let mut p = 0.0;
        if self.w > 0.0 {
            p += self.w * self.lobe1.eval(wo, wi);
        }
        if self.w < 1.0 {
            p += (1.0 - self.w) * self.lobe2.eval(wo, wi);
        }
        p
    }

    /// Picks a lobe with `u.0`, rescales `u.0` to `[0, 1)` and samples that lobe.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: (f64, f64)) -> Option<PhaseSample> {
        if u.0.is_nan() {
            return None;
        }
        let (lobe, u0) = if u.0 < self.w {
            (&self.lobe1, u.0 / self.w)
        } else {
            (&self.lobe2, (u.0 - self.w) / (1.0 - self.w))
        };
        let s = lobe.sample(wo, (u0.clamp(0.0, 1.0), u.1))?;
        let pdf = self.eval(wo, s.wi);
        (pdf.is_finite() && pdf > 0.0).then_some(PhaseSample {
            wi: s.wi,
            value: pdf,
            pdf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validates() {
        assert!(TwoLobe::new(0.8, -0.3, 1.2).is_err());
        assert!(TwoLobe::new(0.8, -1.0, 0.5).is_err());
        assert!(TwoLobe::new(0.8, -0.3, f64::NAN).is_err());
        let t = TwoLobe::new(0.8, -0.3, 0.7).unwrap();
        assert!((t.mean_cosine() - (0.56 - 0.09)).abs() < 1e-12);
        assert_eq!(TwoLobe::default(), t);
    }

    #[test]
    fn extreme_weights_sample() {
        for w in [0.0, 1.0] {
            let t = TwoLobe::new(0.8, -0.3, w).unwrap();
            for u0 in [0.0, 0.5, 0.999_999] {
                let s = t.sample(Vec3::Z, (u0, 0.3)).unwrap();
                assert!(s.pdf.is_finite() && s.pdf > 0.0);
            }
        }
    }
}
