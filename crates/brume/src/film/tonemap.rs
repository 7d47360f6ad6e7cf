//! Display transforms for the PNG preview: exposure, a tone curve and the sRGB encoding.
//!
//! - `exposure` (f64, default 0, stops): the image is multiplied by 2^exposure first.
//! - `tonemap` (`"filmic"` default, or `"clamp"`): `filmic` is the ACES-like rational fit of
//!   Narkowicz (2015), which rolls highlights off smoothly; `clamp` clips at 1.
//!
//! Scene snippet: `[film] exposure = 1.0, tonemap = "filmic"`.

use crate::math::Rgb;
use serde::Deserialize;

/// The tone curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Tonemap {
    #[default]
    Filmic,
    Clamp,
}

/// Exposure and tone curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, serde::Serialize)]
pub struct ToneSettings {
    pub exposure: f64,
    pub tonemap: Tonemap,
}

impl ToneSettings {
    /// Map linear radiance to 8-bit sRGB.
    pub fn apply(&self, c: Rgb) -> [u8; 3] {
        let scale = self.exposure.exp2();
        let f = |v: f64| -> u8 {
            let v = if v.is_finite() {
                (v * scale).max(0.0)
            } else {
                0.0
            };
            let t = match self.tonemap {
                Tonemap::Filmic => (v * (2.51 * v + 0.03)) / (v * (2.43 * v + 0.59) + 0.14),
                Tonemap::Clamp => v,
            };
            (srgb_encode(t.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8
        };
        [f(c.x), f(c.y), f(c.z)]
    }
}

/// The sRGB opto-electronic transfer function on `[0, 1]`.
pub fn srgb_encode(v: f64) -> f64 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_curve_is_monotone_and_bounded() {
        let t = ToneSettings::default();
        let mut last = 0u8;
        for i in 0..200 {
            let v = t.apply(Rgb::splat(i as f64 * 0.05))[0];
            assert!(v >= last);
            last = v;
        }
        assert_eq!(t.apply(Rgb::ZERO), [0, 0, 0]);
        assert!(t.apply(Rgb::splat(1e9))[0] >= 254);
        assert_eq!(t.apply(Rgb::splat(f64::NAN)), [0, 0, 0]);
        let c = ToneSettings {
            exposure: 0.0,
            tonemap: Tonemap::Clamp,
        };
        assert_eq!(c.apply(Rgb::ONE), [255, 255, 255]);
        assert_eq!(c.apply(Rgb::splat(0.5))[0], 188);
    }
}
