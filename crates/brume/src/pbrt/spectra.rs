//! pbrt-v4 spectrum parameters reduced to brume's linear sRGB.
//!
//! A spectrum-valued parameter is one of:
//! - `"rgb name" [r g b]` — in the (only supported) sRGB colour space;
//! - `"blackbody name" T` — pbrt-v4's `BlackbodySpectrum`: Planck's law at `T` kelvin divided by
//!   its peak value;
//! - `"spectrum name" [λ0 v0 λ1 v1 ...]` — piecewise-linear samples, wavelengths in nm,
//!   increasing (a named spectrum such as `"metal-Cu-eta"` or a spectrum file is an error);
//! - `"float name" c` — a constant spectrum `c` (a brume convenience; pbrt-v4 itself only
//!   reads the three forms above).
//!
//! pbrt-v4 interprets an RGB differently by role:
//! - *illuminant* (light `L`/`I`, medium `Le`): `RGBIlluminantSpectrum` = the RGB's smooth
//!   reflectance-like spectrum times the colour space's illuminant (D65 for sRGB). Lights and
//!   homogeneous/uniform-grid `Le` then divide their scale by `SpectrumToPhotometric(s)`
//!   (pbrt-v4 `spectrum.cpp`), which for an `RGBIlluminantSpectrum` is `∫ ȳ(λ) D65(λ) dλ` of
//!   the *illuminant alone* (the RGB multiplier is deliberately excluded), and for any other
//!   spectrum is `∫ ȳ s dλ`. The sensor (`cie1931`, ISO 100, exposure 1: imaging ratio 1)
//!   integrates the emitted spectrum against x̄ ȳ z̄. So in an RGB renderer working in sRGB the
//!   normalisation cancels the illuminant exactly: `"rgb L" [r g b]` with `scale s` emits the
//!   linear sRGB radiance `s · (r, g, b)`. For blackbody, constant and sampled spectra the
//!   division removes the spectrum's own magnitude: the result has luminance `Y = s` and the
//!   spectrum's chromaticity. [`illuminant_rgb`] returns this normalised colour (per unit scale).
//! - *unbounded* (`sigma_a`, `sigma_s`): `RGBUnboundedSpectrum`, whose RGB under the colour
//!   space's illuminant is the RGB itself: [`unbounded_rgb`].
//! - *albedo* (`reflectance`): `RGBAlbedoSpectrum`, components must lie in [0, 1]:
//!   [`albedo_rgb`].

use super::lexer::Loc;
use super::params::{ParamSet, ParamType, Values};
use crate::math::{luminance, Rgb};
use crate::spectrum::{blackbody_rgb_normalized, spectrum_to_xyz, xyz_to_linear_srgb};
use crate::Result;

/// A spectrum as written in the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    Rgb(Rgb),
    /// Temperature in kelvin.
    Blackbody(f64),
    Constant(f64),
    /// `(λ nm, value)` pairs, increasing λ.
    Sampled(Vec<(f64, f64)>),
}

/// Read the spectrum parameter `name` (one spectrum) from `ps`, if present.
pub fn get_spectrum(ps: &ParamSet, name: &str) -> Result<Option<(SpectrumValue, Loc)>> {
    let Some(p) = ps.lookup(name) else {
        return Ok(None);
    };
    let loc = p.loc.clone();
    let v = match (&p.ty, &p.values) {
        (ParamType::Rgb, Values::Nums(v)) if v.len() == 3 => {
            SpectrumValue::Rgb(Rgb::new(v[0], v[1], v[2]))
        }
        (ParamType::Rgb, Values::Nums(v)) => {
            return Err(loc.error(format!(
                "parameter `{name}` of {} takes 3 RGB values, found {}",
                ps.owner,
                v.len()
            )))
        }
        (ParamType::Blackbody, Values::Nums(v)) => {
            if v[0] <= 0.0 {
                return Err(loc.error(format!(
                    "parameter `{name}` of {}: blackbody temperature must be > 0 K, found {}",
                    ps.owner, v[0]
                )));
            }
            SpectrumValue::Blackbody(v[0])
        }
        (ParamType::Float, Values::Nums(v)) if v.len() == 1 => SpectrumValue::Constant(v[0]),
        (ParamType::Spectrum, Values::Nums(v)) => {
            let pairs: Vec<(f64, f64)> = v.chunks_exact(2).map(|c| (c[0], c[1])).collect();
            if pairs.windows(2).any(|w| w[1].0 <= w[0].0) {
                return Err(loc.error(format!(
                    "parameter `{name}` of {}: spectrum wavelengths must increase",
                    ps.owner
                )));
            }
            SpectrumValue::Sampled(pairs)
        }
        (ParamType::Spectrum, Values::Strs(s)) => {
            return Err(loc.error(format!(
                "parameter `{name}` of {}: named or file spectra (\"{}\") are not supported; use rgb, blackbody or wavelength/value pairs",
                ps.owner, s[0]
            )))
        }
        _ => {
            return Err(loc.error(format!(
                "parameter `{name}` of {} must be a spectrum (rgb, blackbody, spectrum or float), found \"{} {name}\"",
                ps.owner,
                p.ty.name()
            )))
        }
    };
    Ok(Some((v, loc)))
}

fn sampled_eval(pairs: &[(f64, f64)], l: f64) -> f64 {
    let (Some(first), Some(last)) = (pairs.first(), pairs.last()) else {
        return 0.0;
    };
    if l < first.0 || l > last.0 {
        return 0.0;
    }
    for w in pairs.windows(2) {
        if l <= w[1].0 {
            let t = (l - w[0].0) / (w[1].0 - w[0].0);
            return w[0].1 + t * (w[1].1 - w[0].1);
        }
    }
    last.1
}

/// Linear sRGB of a spectrum scaled to unit luminance (black when its luminance is not > 0).
fn unit_luminance_rgb(f: impl Fn(f64) -> f64) -> Rgb {
    let xyz = spectrum_to_xyz(f);
    if xyz.y > 0.0 && xyz.is_finite() {
        xyz_to_linear_srgb(xyz / xyz.y)
    } else {
        Rgb::ZERO
    }
}

/// The photometrically normalised colour of an illuminant spectrum (see the module docs):
/// multiply by the light's `scale` (and power/illuminance factor) for pbrt-v4's emitted RGB.
pub fn illuminant_rgb(s: &SpectrumValue) -> Rgb {
    match s {
        SpectrumValue::Rgb(c) => *c,
        SpectrumValue::Blackbody(t) => {
            let c = blackbody_rgb_normalized(*t);
            let y = luminance(c);
            if y > 0.0 {
                c / y
            } else {
                Rgb::ZERO
            }
        }
        SpectrumValue::Constant(c) => {
            if *c == 0.0 {
                Rgb::ZERO
            } else {
                unit_luminance_rgb(|_| 1.0)
            }
        }
        SpectrumValue::Sampled(p) => unit_luminance_rgb(|l| sampled_eval(p, l)),
    }
}

/// Whether pbrt-v4 would consider the spectrum identically zero (`MaxValue() == 0`).
pub fn is_zero(s: &SpectrumValue) -> bool {
    match s {
        SpectrumValue::Rgb(c) => c.max_element() <= 0.0,
        SpectrumValue::Blackbody(_) => false,
        SpectrumValue::Constant(c) => *c <= 0.0,
        SpectrumValue::Sampled(p) => p.iter().all(|(_, v)| *v <= 0.0),
    }
}

/// An unbounded coefficient (`sigma_a`, `sigma_s`): rgb or a constant; must be ≥ 0.
pub fn unbounded_rgb(s: &SpectrumValue, loc: &Loc, what: &str) -> Result<Rgb> {
    let c = match s {
        SpectrumValue::Rgb(c) => *c,
        SpectrumValue::Constant(c) => Rgb::splat(*c),
        _ => {
            return Err(loc.error(format!(
                "{what}: only rgb or constant values are supported for coefficients"
            )))
        }
    };
    if c.min_element() < 0.0 {
        return Err(loc.error(format!("{what}: coefficients must be >= 0, found {c}")));
    }
    Ok(c)
}

/// A reflectance (`RGBAlbedoSpectrum`): rgb or constant with components in [0, 1].
pub fn albedo_rgb(s: &SpectrumValue, loc: &Loc, what: &str) -> Result<Rgb> {
    let c = match s {
        SpectrumValue::Rgb(c) => *c,
        SpectrumValue::Constant(c) => Rgb::splat(*c),
        _ => {
            return Err(loc.error(format!(
                "{what}: only rgb or constant reflectances are supported"
            )))
        }
    };
    if c.min_element() < 0.0 || c.max_element() > 1.0 {
        return Err(loc.error(format!(
            "{what}: reflectance components must lie in [0, 1], found {c}"
        )));
    }
    Ok(c)
}
