//! A homogeneous medium filling a shape: constant σa, σs and Le.
//!
//! Parameters:
//! - `shape` (table, required): `box` {min, max}, `sphere` {center, radius} or `everywhere`.
//! - `sigma_a` (RGB or number, default 0, ≥ 0, per unit length): absorption coefficient.
//! - `sigma_s` (RGB or number, default 0, ≥ 0, per unit length): scattering coefficient.
//! - `emission` (RGB or number, default 0, ≥ 0, radiance): Le; the source term is σa·Le.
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

use super::{Coefficients, ConstantSpan};
use crate::math::Ray;
use crate::shape::Shape;

/// Constant coefficients inside a shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Homogeneous {
    pub shape: Shape,
    pub coeffs: Coefficients,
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
}
