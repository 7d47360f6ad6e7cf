//! Spectral quantities reduced to brume's RGB: the CIE 1931 2° colour matching functions (as an
//! analytic fit), spectral integration to CIE XYZ, and XYZ → linear sRGB (Rec.709 primaries,
//! D65 white). Spectral emitters built on it live in submodules ([`blackbody`]).
//!
//! Colour matching functions: the multi-lobe piecewise-Gaussian fit of Wyman, Sloan & Shirley,
//! "Simple Analytic Approximations to the CIE XYZ Color Matching Functions", JCGT 2(2), 2013
//! (their multi-lobe fit, which tracks the tabulated CMFs closely). Each lobe is
//! `a · exp(−½ ((λ − μ) s)²)` with inverse width `s` taking one value below `μ` and another
//! above it.
//!
//! Integration runs over 360–830 nm (the CIE tabulation range) with the trapezoid rule at 1 nm;
//! outside that range the CMFs are below 1e-4 of their peaks.

pub mod blackbody;

pub use blackbody::{blackbody_normalized, blackbody_rgb, blackbody_rgb_normalized, planck};

use crate::math::{Rgb, Vec3};
use std::sync::OnceLock;

/// Shortest wavelength integrated (nm).
pub const LAMBDA_MIN: f64 = 360.0;
/// Longest wavelength integrated (nm).
pub const LAMBDA_MAX: f64 = 830.0;
/// Integration step (nm).
const STEP: f64 = 1.0;

/// One lobe `a · exp(−½ ((λ − μ) s)²)` with `s = s_below` for `λ < μ`, `s_above` otherwise.
#[inline]
fn lobe(lambda: f64, a: f64, mu: f64, s_below: f64, s_above: f64) -> f64 {
    let t = (lambda - mu) * if lambda < mu { s_below } else { s_above };
    a * (-0.5 * t * t).exp()
}

/// CIE 1931 2° colour matching functions `(x̄, ȳ, z̄)` at `lambda_nm` (analytic fit,
/// dimensionless, peak of ȳ ≈ 1 at 555 nm).
#[inline]
pub fn cie_xyz_fit(lambda_nm: f64) -> Vec3 {
    let l = lambda_nm;
    let x = lobe(l, 1.056, 599.8, 0.0264, 0.0323) + lobe(l, 0.362, 442.0, 0.0624, 0.0374)
        - lobe(l, 0.065, 501.1, 0.0490, 0.0382);
    let y = lobe(l, 0.821, 568.8, 0.0213, 0.0247) + lobe(l, 0.286, 530.9, 0.0613, 0.0322);
    let z = lobe(l, 1.217, 437.0, 0.0845, 0.0278) + lobe(l, 0.681, 459.0, 0.0385, 0.0725);
    Vec3::new(x, y, z)
}

/// `∫ f(λ) (x̄, ȳ, z̄)(λ) dλ` over [`LAMBDA_MIN`, `LAMBDA_MAX`] with λ in nm. If `f` is a
/// spectral radiance per nm, the result is in the same radiance unit (not per nm).
pub fn spectrum_to_xyz(f: impl Fn(f64) -> f64) -> Vec3 {
    let n = ((LAMBDA_MAX - LAMBDA_MIN) / STEP).round() as usize;
    let mut acc = Vec3::ZERO;
    for k in 0..=n {
        let lambda = LAMBDA_MIN + k as f64 * STEP;
        let w = if k == 0 || k == n { 0.5 } else { 1.0 };
        acc += cie_xyz_fit(lambda) * (w * STEP * f(lambda));
    }
    acc
}

/// `∫ ȳ(λ) dλ` (nm) of the fitted CMF over the integration range (≈ 106.9 nm; the tabulated CIE
/// value is 106.857). Dividing by it makes a constant unit spectrum have luminance `Y = 1`.
pub fn cie_y_integral() -> f64 {
    static Y: OnceLock<f64> = OnceLock::new();
    *Y.get_or_init(|| spectrum_to_xyz(|_| 1.0).y)
}

/// CIE XYZ → linear sRGB (Rec.709 primaries, D65 white point; IEC 61966-2-1 matrix as derived
/// from the primaries' chromaticities). Luminance is preserved: `luminance(rgb) = Y`.
#[inline]
pub fn xyz_to_linear_srgb(xyz: Vec3) -> Rgb {
    Rgb::new(
        3.240_454_2 * xyz.x - 1.537_138_5 * xyz.y - 0.498_531_4 * xyz.z,
        -0.969_266_0 * xyz.x + 1.876_010_8 * xyz.y + 0.041_556_0 * xyz.z,
        0.055_643_4 * xyz.x - 0.204_025_9 * xyz.y + 1.057_225_2 * xyz.z,
    )
}

/// CIE xy chromaticity of an XYZ triple (`(0, 0)` for black).
pub fn chromaticity(xyz: Vec3) -> (f64, f64) {
    let s = xyz.x + xyz.y + xyz.z;
    if s > 0.0 && s.is_finite() {
        (xyz.x / s, xyz.y / s)
    } else {
        (0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_is_close_to_tabulated_cie_values() {
        // A few entries of the CIE 1931 2° table: (λ, x̄, ȳ, z̄).
        for (l, x, y, z) in [
            (450.0, 0.3362, 0.0380, 1.7721),
            (555.0, 0.5121, 1.0000, 0.0057),
            (600.0, 1.0622, 0.6310, 0.0008),
        ] {
            let c = cie_xyz_fit(l);
            assert!(
                (c.x - x).abs() < 0.03 && (c.y - y).abs() < 0.03 && (c.z - z).abs() < 0.05,
                "λ {l}: {c:?}"
            );
        }
        assert!(
            (cie_y_integral() - 106.857).abs() < 1.5,
            "{}",
            cie_y_integral()
        );
    }

    #[test]
    fn d65_white_maps_to_equal_rgb() {
        // D65 white point (x, y) = (0.3127, 0.3290), Y = 1.
        let (x, y) = (0.3127, 0.3290);
        let xyz = Vec3::new(x / y, 1.0, (1.0 - x - y) / y);
        let rgb = xyz_to_linear_srgb(xyz);
        assert!((rgb - Rgb::ONE).abs().max_element() < 1e-3, "{rgb:?}");
    }
}
