//! The shared vocabulary of scene descriptions, below every concept: what each concept's
//! `Desc` (the serde image of its table in the scene file) is made of and how it reports a
//! problem. A medium, light, phase function, camera or surface owns its description, its checks
//! and its build in its own file; they all speak through this module, so no concept imports
//! `scene` (the file format's top level, which assembles them).
//!
//! - [`RgbDesc`]: an RGB triple written as one number or `[r, g, b]`;
//! - [`exact_array`]: fixed-size arrays that refuse extra and missing elements;
//! - [`Problem`]: a key path (`light[0].irradiance`) and what is wrong with it, and the checks
//!   every concept uses ([`finite3`], [`positive`], [`non_negative_rgb`], …);
//! - [`lerp`], [`lerp3`]: keyframe interpolation of numbers (`[[animate]]`).

pub mod exact_array;
pub mod keyed;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

/// An RGB triple written either as one number (grey) or as `[r, g, b]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgbDesc(pub [f64; 3]);

impl<'de> Deserialize<'de> for RgbDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RgbDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of three numbers [r, g, b]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v as f64; 3]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RgbDesc, E> {
                Ok(RgbDesc([v as f64; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RgbDesc, A::Error> {
                let mut out = [0.0; 3];
                for (i, o) in out.iter_mut().enumerate() {
                    *o = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(RgbDesc(out))
            }
        }
        d.deserialize_any(V)
    }
}

impl From<RgbDesc> for crate::math::Rgb {
    fn from(c: RgbDesc) -> Self {
        crate::math::Rgb::from_array(c.0)
    }
}

/// `1` as an [`RgbDesc`] (a serde default).
pub fn one_rgb() -> RgbDesc {
    RgbDesc([1.0; 3])
}

/// `0.5` as an [`RgbDesc`] (a serde default).
pub fn half_rgb() -> RgbDesc {
    RgbDesc([0.5; 3])
}

/// `0` as an [`RgbDesc`] (a serde default).
pub fn zero_rgb() -> RgbDesc {
    RgbDesc([0.0; 3])
}

/// `1` (a serde default).
pub fn one() -> f64 {
    1.0
}

/// `[1, 1, 1]` (a serde default).
pub fn ones3() -> [f64; 3] {
    [1.0; 3]
}

/// `true` (a serde default).
pub fn default_true() -> bool {
    true
}

/// 24 frames per second (a serde default).
pub fn default_fps() -> f64 {
    24.0
}

/// One problem: the key path (`medium[0].sigma_a`) and what is wrong. The scene module turns it
/// into an error with the file and the key's line.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub key: String,
    pub message: String,
}

/// A [`Problem`] at `key`.
pub fn problem(key: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        key: key.into(),
        message: message.into(),
    }
}

/// `v` is finite.
pub fn finite(key: &str, v: f64) -> Result<(), Problem> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(problem(key, format!("must be finite, got {v}")))
    }
}

/// Every component of `v` is finite.
pub fn finite3(key: &str, v: &[f64; 3]) -> Result<(), Problem> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(problem(key, format!("must be finite, got {v:?}")))
    }
}

/// Every channel of `c` is finite and ≥ 0.
pub fn non_negative_rgb(key: &str, c: &RgbDesc) -> Result<(), Problem> {
    if c.0.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(problem(
            key,
            format!("must be finite and ≥ 0, got {:?}", c.0),
        ))
    }
}

/// `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), Problem> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(problem(key, format!("must be finite and > 0, got {v}")))
    }
}

/// Every channel of `c` is in [0, 1] (an albedo).
pub fn unit_rgb(key: &str, c: &RgbDesc) -> Result<(), Problem> {
    if c.0.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)) {
        Ok(())
    } else {
        Err(problem(key, format!("must be in [0, 1], got {:?}", c.0)))
    }
}

/// `v` is finite and not the zero vector (a direction or a normal).
pub fn nonzero_direction(key: &str, v: &[f64; 3]) -> Result<(), Problem> {
    finite3(key, v)?;
    if v.iter().all(|x| *x == 0.0) {
        return Err(problem(key, "must not be the zero vector"));
    }
    Ok(())
}

/// A check that a grid of a name exists, for descriptions that name grids:
/// `grid(key, name)` is `Err` naming `key` when the scene has no `[grids.NAME]` table.
pub type GridNames<'a> = &'a dyn Fn(&str, &str) -> Result<(), Problem>;

/// `a + (b − a)·f`.
pub fn lerp(a: f64, b: f64, f: f64) -> f64 {
    a + (b - a) * f
}

/// [`lerp`] per component.
pub fn lerp3(a: [f64; 3], b: [f64; 3], f: f64) -> [f64; 3] {
    [
        lerp(a[0], b[0], f),
        lerp(a[1], b[1], f),
        lerp(a[2], b[2], f),
    ]
}

/// [`lerp`] per channel.
pub fn lerp_rgb(a: &RgbDesc, b: &RgbDesc, f: f64) -> RgbDesc {
    RgbDesc(lerp3(a.0, b.0, f))
}
