//! `[[animate]]`: keyframed scene values.
//!
//! ```toml
//! [[animate]]
//! key = "camera.position"                        # any numeric value's key path
//! keys = [[1, [0, 1, 6]], [24, [3, 1, 5]]]       # [frame, value]; frames increasing
//! interpolation = "smooth"                       # "linear" (default) | "smooth"
//! ```
//!
//! - `linear`: straight lines between neighbouring keys.
//! - `smooth`: a Catmull–Rom spline through the keys (cubic Hermite; the tangent at a key is the
//!   slope between its neighbours, one-sided at the first and last key), so it passes through
//!   every key with a continuous first derivative.
//! - Before the first key and after the last the value is constant (the end key's value).
//!
//! A value is a number or an array of numbers, each component interpolated alike, as a float
//! (`translate = [0, 0, 0]` written with integers still moves smoothly). Only keys whose values
//! are whole numbers by type ([`INTEGER_KEYS`]: `render.spp`, `film.resolution`, …) are rounded
//! to the nearest integer.

use super::desc::{AnimValue, AnimateDesc, Interpolation};

/// A validated `[[animate]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Its index in the file (`animate[i]`).
    pub index: usize,
    pub key: String,
    frames: Vec<f64>,
    /// Per key, the components.
    values: Vec<Vec<f64>>,
    /// Whether the value is written as an array (else one number).
    array: bool,
    interpolation: Interpolation,
}

/// The last names of the key paths whose values are integers by type (`render.spp`,
/// `render.seed`, `render.max_memory`, `film.resolution`, `integrator.max_depth`,
/// `integrator.rr_depth`, a raw grid's `dims` and `header_bytes`, a procedural bake's
/// `resolution` and `octaves`): animated, they are rounded to the nearest integer.
pub const INTEGER_KEYS: [&str; 9] = [
    "spp",
    "seed",
    "max_memory",
    "resolution",
    "max_depth",
    "rr_depth",
    "dims",
    "header_bytes",
    "octaves",
];

/// Whether the value at key path `key` is an integer by type (see [`INTEGER_KEYS`]).
pub fn integer_key(key: &str) -> bool {
    let last = key.rsplit('.').next().unwrap_or(key);
    let last = last.split('[').next().unwrap_or(last).trim();
    INTEGER_KEYS.contains(&last)
}

fn components(v: &AnimValue) -> (Vec<f64>, bool) {
    match v {
        AnimValue::Number(x) => (vec![*x], false),
        AnimValue::Array(a) => (a.clone(), true),
    }
}

impl Animation {
    /// Check an entry: at least one key, frames finite and strictly increasing, every value
    /// finite and of one shape. Errors are `(key path under animate[i], message)`.
    pub fn new(index: usize, d: &AnimateDesc) -> Result<Animation, (String, String)> {
        let at = |k: &str| format!("animate[{index}].{k}");
        if d.keys.is_empty() {
            return Err((at("keys"), "needs at least one [frame, value] key".into()));
        }
        let mut frames = Vec::with_capacity(d.keys.len());
        let mut values = Vec::with_capacity(d.keys.len());
        let (first, array) = components(&d.keys[0].1);
        for (k, (f, v)) in d.keys.iter().enumerate() {
            let here = format!("animate[{index}].keys[{k}]");
            if !f.is_finite() {
                return Err((here, format!("frame must be finite, got {f}")));
            }
            if let Some(&prev) = frames.last() {
                if *f <= prev {
                    return Err((
                        here,
                        format!("frames must increase: {f} comes after {prev}"),
                    ));
                }
            }
            let (c, is_array) = components(v);
            if is_array != array || c.len() != first.len() {
                return Err((
                    here,
                    format!(
                        "every key needs the same kind of value: key 0 is {}, this is {}",
                        shape(&first, array),
                        shape(&c, is_array)
                    ),
                ));
            }
            if c.is_empty() || c.iter().any(|x| !x.is_finite()) {
                return Err((here, format!("value must be finite numbers, got {v:?}")));
            }
            frames.push(*f);
            values.push(c);
        }
        Ok(Animation {
            index,
            key: d.key.trim().to_string(),
            frames,
            values,
            array,
            interpolation: d.interpolation,
        })
    }

    /// Number of components (1 for a number).
    pub fn len(&self) -> usize {
        self.values[0].len()
    }

    /// Whether the value is an array.
    pub fn is_array(&self) -> bool {
        self.array
    }

    /// What kind of value this is, for messages.
    pub fn shape(&self) -> String {
        shape(&self.values[0], self.array)
    }

    /// The components at `frame` (constant outside the keys).
    pub fn at(&self, frame: f64) -> Vec<f64> {
        let (f, v) = (&self.frames, &self.values);
        let n = f.len();
        if n == 1 || frame <= f[0] {
            return v[0].clone();
        }
        if frame >= f[n - 1] {
            return v[n - 1].clone();
        }
        // The segment [f[i], f[i+1]] that holds `frame`.
        let i = f.partition_point(|&x| x <= frame) - 1;
        let h = f[i + 1] - f[i];
        let s = (frame - f[i]) / h;
        match self.interpolation {
            Interpolation::Linear => (0..self.len())
                .map(|c| v[i][c] + (v[i + 1][c] - v[i][c]) * s)
                .collect(),
            Interpolation::Smooth => {
                // Tangents (per frame) by finite differences over the neighbours.
                let tangent = |k: usize, c: usize| {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                    (v[b][c] - v[a][c]) / (f[b] - f[a])
                };
                let (s2, s3) = (s * s, s * s * s);
                let (h00, h10) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s);
                let (h01, h11) = (-2.0 * s3 + 3.0 * s2, s3 - s2);
                (0..self.len())
                    .map(|c| {
                        h00 * v[i][c]
                            + h10 * h * tangent(i, c)
                            + h01 * v[i + 1][c]
                            + h11 * h * tangent(i + 1, c)
                    })
                    .collect()
            }
        }
    }

    /// The TOML value at `frame`; integers when `integer`.
    pub fn value_at(&self, frame: f64, integer: bool) -> toml_edit::Value {
        let one = |x: f64| -> toml_edit::Value {
            if integer {
                toml_edit::Value::from(x.round() as i64)
            } else {
                toml_edit::Value::from(x)
            }
        };
        let c = self.at(frame);
        if self.array {
            toml_edit::Value::Array(c.into_iter().map(one).collect())
        } else {
            one(c[0])
        }
    }
}

fn shape(c: &[f64], array: bool) -> String {
    if array {
        format!("an array of {} numbers", c.len())
    } else {
        "a number".into()
    }
}

/// The shape of an existing TOML value, if it is numeric: (components, array, all integers).
pub fn numeric_shape(v: &toml_edit::Value) -> Option<(usize, bool, bool)> {
    use toml_edit::Value as V;
    match v {
        V::Integer(_) => Some((1, false, true)),
        V::Float(_) => Some((1, false, false)),
        V::Array(a) => {
            let mut integer = true;
            for x in a.iter() {
                match x {
                    V::Integer(_) => {}
                    V::Float(_) => integer = false,
                    _ => return None,
                }
            }
            Some((a.len(), true, integer))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn anim(keys: &[(f64, f64)], interpolation: Interpolation) -> Animation {
        let d = AnimateDesc {
            key: "medium[0].scale".into(),
            keys: keys
                .iter()
                .map(|&(f, v)| (f, AnimValue::Number(v)))
                .collect(),
            interpolation,
        };
        Animation::new(0, &d).unwrap()
    }

    #[test]
    fn linear_and_constant_outside() {
        let a = anim(
            &[(1.0, 2.0), (5.0, 10.0), (7.0, 0.0)],
            Interpolation::Linear,
        );
        assert_eq!(a.at(0.0), vec![2.0]);
        assert_eq!(a.at(3.0), vec![6.0]);
        assert_eq!(a.at(5.0), vec![10.0]);
        assert_eq!(a.at(6.0), vec![5.0]);
        assert_eq!(a.at(100.0), vec![0.0]);
    }

    #[test]
    fn smooth_passes_through_keys_and_is_c1() {
        let a = anim(
            &[(0.0, 0.0), (2.0, 4.0), (3.0, 1.0), (6.0, 2.0)],
            Interpolation::Smooth,
        );
        for (f, v) in [(0.0, 0.0), (2.0, 4.0), (3.0, 1.0), (6.0, 2.0)] {
            assert!((a.at(f)[0] - v).abs() < 1e-12);
        }
        // Equal slopes on both sides of an inner key.
        let e = 1e-6;
        let left = (a.at(2.0)[0] - a.at(2.0 - e)[0]) / e;
        let right = (a.at(2.0 + e)[0] - a.at(2.0)[0]) / e;
        assert!((left - right).abs() < 1e-4, "{left} {right}");
        // On a straight line, smooth equals linear.
        let s = anim(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)], Interpolation::Smooth);
        assert!((s.at(0.25)[0] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn bad_keys_are_rejected() {
        let mk = |keys: Vec<(f64, AnimValue)>| {
            Animation::new(
                2,
                &AnimateDesc {
                    key: "camera.fov".into(),
                    keys,
                    interpolation: Interpolation::Linear,
                },
            )
            .unwrap_err()
        };
        assert_eq!(mk(vec![]).0, "animate[2].keys");
        let e = mk(vec![
            (2.0, AnimValue::Number(1.0)),
            (1.0, AnimValue::Number(1.0)),
        ]);
        assert!(e.1.contains("increase"), "{e:?}");
        let e = mk(vec![
            (1.0, AnimValue::Number(1.0)),
            (2.0, AnimValue::Array(vec![1.0, 2.0])),
        ]);
        assert_eq!(e.0, "animate[2].keys[1]");
        assert!(e.1.contains("same kind"), "{e:?}");
    }
}
