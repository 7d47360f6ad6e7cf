//! Warps from the unit square to common domains, each with its pdf. Pure functions of their
//! random numbers.

use crate::math::Vec3;
use std::f64::consts::PI;

/// Uniform direction on the unit sphere; pdf `1/(4π)` per steradian.
#[inline]
pub fn uniform_sphere(u1: f64, u2: f64) -> Vec3 {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`uniform_sphere`] per steradian.
pub const UNIFORM_SPHERE_PDF: f64 = 1.0 / (4.0 * PI);

/// Cosine-weighted direction on the hemisphere around +z; pdf `cosθ/π`.
#[inline]
pub fn cosine_hemisphere(u1: f64, u2: f64) -> Vec3 {
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt())
}

/// Uniform direction in the cone around +z with cosine of the half-angle `cos_max`;
/// pdf `1 / (2π(1 − cos_max))`.
#[inline]
pub fn uniform_cone(u1: f64, u2: f64, cos_max: f64) -> Vec3 {
    let z = 1.0 - u1 * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warps_give_unit_vectors() {
        for i in 0..100 {
            let u1 = (i as f64 + 0.5) / 100.0;
            let u2 = ((i * 37) % 100) as f64 / 100.0;
            assert!((uniform_sphere(u1, u2).length() - 1.0).abs() < 1e-12);
            let c = cosine_hemisphere(u1, u2);
            assert!((c.length() - 1.0).abs() < 1e-12 && c.z >= 0.0);
            let k = uniform_cone(u1, u2, 0.9);
            assert!((k.length() - 1.0).abs() < 1e-12 && k.z >= 0.9 - 1e-12);
        }
    }
}
