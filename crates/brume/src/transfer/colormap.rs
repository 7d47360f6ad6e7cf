//! Built-in colour maps: `grey`, `viridis`, `inferno`, `fire`, as tables of control points over
//! `t ∈ [0, 1]`, interpolated piecewise linearly in display (sRGB-encoded) space and decoded to
//! linear Rec.709 on output, so the rendered image shows the published map after sRGB encoding.
//!
//! Parameters: `t: f64` (clamped to `[0, 1]`; NaN reads as 0). Output: linear RGB in `[0, 1]`.
//!
//! Sources of the numbers (all public domain / CC0):
//! - `viridis`, `inferno`: the 256-entry tables published with matplotlib (Smith & van der Walt,
//!   CC0), sampled by us at entries 0, 17, 34, …, 255 (16 points, `t = i/255`).
//! - `grey`: black to white.
//! - `fire`: our own black → dark red → orange → yellow → white ramp (not a copy of any map).

use crate::math::Rgb;
use serde::Deserialize;

/// A built-in colour map (scene files write it in lower case).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Colormap {
    #[default]
    Grey,
    Viridis,
    Inferno,
    Fire,
}

/// Matplotlib viridis at entries 0, 17, …, 255 (sRGB-encoded).
const VIRIDIS: [[f64; 3]; 16] = [
    [0.267004, 0.004874, 0.329415],
    [0.282656, 0.100196, 0.422160],
    [0.277134, 0.185228, 0.489898],
    [0.253935, 0.265254, 0.529983],
    [0.221989, 0.339161, 0.548752],
    [0.190631, 0.407061, 0.556089],
    [0.163625, 0.471133, 0.558148],
    [0.139147, 0.533812, 0.555298],
    [0.120565, 0.596422, 0.543611],
    [0.134692, 0.658636, 0.517649],
    [0.208030, 0.718701, 0.472873],
    [0.327796, 0.773980, 0.406640],
    [0.477504, 0.821444, 0.318195],
    [0.647257, 0.858400, 0.209861],
    [0.824940, 0.884720, 0.106217],
    [0.993248, 0.906157, 0.143936],
];

/// Matplotlib inferno at entries 0, 17, …, 255 (sRGB-encoded).
const INFERNO: [[f64; 3]; 16] = [
    [0.001462, 0.000466, 0.013866],
    [0.046915, 0.030324, 0.150164],
    [0.142378, 0.046242, 0.308553],
    [0.258234, 0.038571, 0.406485],
    [0.366529, 0.071579, 0.431994],
    [0.472328, 0.110547, 0.428334],
    [0.578304, 0.148039, 0.404411],
    [0.682656, 0.189501, 0.360757],
    [0.780517, 0.243327, 0.299523],
    [0.865006, 0.316822, 0.226055],
    [0.929644, 0.411479, 0.145367],
    [0.970919, 0.522853, 0.058367],
    [0.987622, 0.645320, 0.039886],
    [0.978806, 0.774545, 0.176037],
    [0.950018, 0.903409, 0.380271],
    [0.988362, 0.998364, 0.644924],
];

/// brume's fire ramp at t = 0, 0.2, 0.4, 0.6, 0.8, 1 (sRGB-encoded).
const FIRE: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [0.45, 0.02, 0.0],
    [0.80, 0.18, 0.0],
    [0.98, 0.50, 0.05],
    [1.0, 0.82, 0.25],
    [1.0, 1.0, 0.92],
];

const GREY: [[f64; 3]; 2] = [[0.0; 3], [1.0; 3]];

/// sRGB decoding (display value → linear).
#[inline]
pub fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

impl Colormap {
    /// The map's control points, evenly spaced over `[0, 1]`, sRGB-encoded.
    pub fn table(self) -> &'static [[f64; 3]] {
        match self {
            Colormap::Grey => &GREY,
            Colormap::Viridis => &VIRIDIS,
            Colormap::Inferno => &INFERNO,
            Colormap::Fire => &FIRE,
        }
    }

    /// The display (sRGB-encoded) colour at `t`.
    pub fn display(self, t: f64) -> Rgb {
        let tab = self.table();
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let x = t * (tab.len() - 1) as f64;
        let i = (x.floor() as usize).min(tab.len() - 2);
        let f = x - i as f64;
        let a = Rgb::from_array(tab[i]);
        let b = Rgb::from_array(tab[i + 1]);
        a + (b - a) * f
    }

    /// The linear colour at `t`.
    pub fn eval(self, t: f64) -> Rgb {
        let c = self.display(t);
        Rgb::new(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z))
    }

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Colormap::Grey => "grey",
            Colormap::Viridis => "viridis",
            Colormap::Inferno => "inferno",
            Colormap::Fire => "fire",
        }
    }

    /// Parse a name (`gray` accepted for `grey`).
    pub fn from_name(s: &str) -> Option<Colormap> {
        Some(match s {
            "grey" | "gray" => Colormap::Grey,
            "viridis" => Colormap::Viridis,
            "inferno" => Colormap::Inferno,
            "fire" => Colormap::Fire,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_monotone_lightness() {
        for m in [
            Colormap::Grey,
            Colormap::Viridis,
            Colormap::Inferno,
            Colormap::Fire,
        ] {
            assert_eq!(m.display(0.0), Rgb::from_array(m.table()[0]));
            assert_eq!(m.display(1.0), Rgb::from_array(*m.table().last().unwrap()));
            // Perceptual maps brighten monotonically (luminance of the linear colour).
            let mut last = -1.0;
            for i in 0..=100 {
                let l = crate::math::luminance(m.eval(i as f64 / 100.0));
                assert!(l >= last - 1e-12, "{m:?} at {i}");
                last = l;
            }
        }
        // Viridis at t = 0.5 lies between entries 119 and 136 of the published table.
        let v = Colormap::Viridis.display(0.5);
        assert!((v.y - 0.565).abs() < 0.01, "{v}");
    }
}
