//! Media: the optics of participating media — where they are, and their absorption σa,
//! scattering σs and emission Le (RGB, per unit length; the emission source term is σa·Le, so a
//! thick purely absorbing medium looks like Le).
//!
//! Overlapping media add their coefficients.

mod homogeneous;

pub use homogeneous::Homogeneous;

use crate::math::{Ray, Rgb};

/// Coefficients at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coefficients {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Emitted radiance Le (the source term is `sigma_a · emission`).
    pub emission: Rgb,
}

impl Coefficients {
    /// Extinction σt = σa + σs.
    #[inline]
    pub fn sigma_t(&self) -> Rgb {
        self.sigma_a + self.sigma_s
    }
}

/// A constant-coefficient piece of a ray: `[t0, t1]` with fixed coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantSpan {
    pub t0: f64,
    pub t1: f64,
    pub coeffs: Coefficients,
}

/// The closed set of media.
#[derive(Clone, Debug, PartialEq)]
pub enum Medium {
    Homogeneous(Homogeneous),
}

impl Medium {
    /// For media whose coefficients are constant along the ray inside their region: that span.
    #[inline]
    pub fn constant_span(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<ConstantSpan> {
        match self {
            Medium::Homogeneous(m) => m.span(ray, tmin, tmax),
        }
    }
}
