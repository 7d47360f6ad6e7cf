//! Blackbody (Planck) emission, for fire and explosions (temperature grids).
//!
//! Parameters:
//! - `lambda_nm` (`f64`, range > 0, nanometres): wavelength.
//! - `temperature_k` (`f64`, range > 0, kelvin): temperature. `T ≤ 0`, NaN or infinite gives
//!   black (0), never NaN.
//!
//! Three quantities:
//!
//! - [`planck`]: spectral radiance `B(λ, T) = 2hc² / λ⁵ / (exp(hc / (λ k T)) − 1)` in
//!   **W·sr⁻¹·m⁻²·nm⁻¹** (per nanometre of wavelength). `π ∫ B dλ = σ T⁴`.
//! - [`blackbody_rgb`]: absolute linear sRGB radiance. The spectrum is integrated against the
//!   CIE 1931 CMFs and converted XYZ → Rec.709, so the result's Rec.709 luminance
//!   `0.2126 r + 0.7152 g + 0.0722 b` equals `Y = ∫ B ȳ dλ`: the *photometrically weighted
//!   radiance* in **W·sr⁻¹·m⁻²** (multiply by 683 lm/W for luminance in cd/m²). Chromaticity is
//!   that of the blackbody. These numbers are large (≈ 1.6·10⁶ at 6500 K): scale emission
//!   explicitly in the scene.
//! - [`blackbody_rgb_normalized`]: pbrt-v4's normalised blackbody: the spectrum divided by its
//!   own peak value at Wien's `λ_max = b / T` (so the spectral maximum is exactly 1), converted the
//!   way pbrt-v4's film sensor converts spectra (XYZ divided by `∫ȳ dλ`, so a constant unit
//!   spectrum has `Y = 1`), then to linear sRGB. pbrt-v4 explosion parameters (temperature offset
//!   and scale, cutoff, `Lescale`) therefore carry over unchanged.
//!
//! Below about 1900 K the Planckian locus leaves the sRGB gamut: the exact conversion has a
//! negative blue channel (and, below about 900 K, a negative green one). RGB results are clamped
//! to non-negative components, since emission cannot be negative: such temperatures render as
//! the nearest fully saturated orange / red. (The CMF fit is also least accurate there: at 1000 K
//! its chromaticity is off the tabulated-CMF value by about 0.01 in x and y.)
//!
//! Scene usage (TOML, illustrative; the scene format owns the key names): `emission = { type = "blackbody", temperature = 1800.0 }`.

use super::{cie_y_integral, spectrum_to_xyz, xyz_to_linear_srgb};
use crate::math::Rgb;

/// Planck constant (J·s), exact SI value.
const H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum (m/s), exact.
const C: f64 = 299_792_458.0;
/// Boltzmann constant (J/K), exact.
const K_B: f64 = 1.380_649e-23;
/// Wien's displacement constant `b` (m·K): `λ_max = b / T`.
pub const WIEN_B: f64 = 2.897_771_955e-3;
/// Stefan–Boltzmann constant σ (W·m⁻²·K⁻⁴).
pub const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;

/// Planck spectral radiance in W·sr⁻¹·m⁻²·nm⁻¹ at `lambda_nm` nanometres and `temperature_k`
/// kelvin; 0 for non-positive or non-finite inputs.
#[inline]
pub fn planck(lambda_nm: f64, temperature_k: f64) -> f64 {
    if !(temperature_k > 0.0
        && temperature_k.is_finite()
        && lambda_nm > 0.0
        && lambda_nm.is_finite())
    {
        return 0.0;
    }
    let l = lambda_nm * 1e-9;
    let x = H * C / (l * K_B * temperature_k);
    // exp_m1 keeps the Rayleigh–Jeans limit (x → 0) exact; x large overflows to +inf → 0.
    let per_metre = 2.0 * H * C * C / (l * l * l * l * l) / x.exp_m1();
    per_metre * 1e-9
}

/// Wavelength of the spectral peak `b / T` in nanometres (0 for `T ≤ 0`).
pub fn wien_peak_nm(temperature_k: f64) -> f64 {
    if temperature_k > 0.0 && temperature_k.is_finite() {
        WIEN_B / temperature_k * 1e9
    } else {
        0.0
    }
}

/// The blackbody spectrum divided by its peak value (dimensionless, maximum 1 at
/// [`wien_peak_nm`]); 0 for `T ≤ 0`.
#[inline]
pub fn blackbody_normalized(lambda_nm: f64, temperature_k: f64) -> f64 {
    let peak = planck(wien_peak_nm(temperature_k), temperature_k);
    if peak > 0.0 && peak.is_finite() {
        planck(lambda_nm, temperature_k) / peak
    } else {
        0.0
    }
}

fn clamp_rgb(rgb: Rgb) -> Rgb {
    if rgb.is_finite() {
        rgb.max(Rgb::ZERO)
    } else {
        Rgb::ZERO
    }
}

/// Absolute blackbody radiance as linear sRGB; luminance in W·sr⁻¹·m⁻² weighted by ȳ (see the
/// module docs). Black for `T ≤ 0`.
pub fn blackbody_rgb(temperature_k: f64) -> Rgb {
    if !(temperature_k > 0.0 && temperature_k.is_finite()) {
        return Rgb::ZERO;
    }
    clamp_rgb(xyz_to_linear_srgb(spectrum_to_xyz(|l| {
        planck(l, temperature_k)
    })))
}

/// pbrt-v4-style normalised blackbody as linear sRGB (peak-normalised spectrum, `Y` relative to
/// a constant unit spectrum). Black for `T ≤ 0`.
pub fn blackbody_rgb_normalized(temperature_k: f64) -> Rgb {
    if !(temperature_k > 0.0 && temperature_k.is_finite()) {
        return Rgb::ZERO;
    }
    let peak = planck(wien_peak_nm(temperature_k), temperature_k);
    if !(peak > 0.0 && peak.is_finite()) {
        return Rgb::ZERO;
    }
    let xyz = spectrum_to_xyz(|l| planck(l, temperature_k) / peak) / cie_y_integral();
    clamp_rgb(xyz_to_linear_srgb(xyz))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn black_for_bad_temperatures() {
        for t in [0.0, -10.0, f64::NAN, f64::INFINITY] {
            assert_eq!(planck(500.0, t), 0.0);
            assert_eq!(blackbody_rgb(t), Rgb::ZERO);
            assert_eq!(blackbody_rgb_normalized(t), Rgb::ZERO);
        }
        assert_eq!(planck(500.0, 1e-3), 0.0);
    }
}
