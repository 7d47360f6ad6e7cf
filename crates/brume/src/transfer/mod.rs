//! Transfer functions and colour maps: how data values become colour and opacity, plus the
//! helpers that show a field before a transfer function is chosen (slices and their contour
//! lines).
//!
//! A [`TransferFunction`] is a piecewise-linear map from a data value to a linear RGB colour and
//! an *opacity per unit length* σ (an extinction coefficient, 1/world unit), so images do not
//! change with the ray-marching step: a step of length Δ has α = 1 − exp(−σΔ). It is written as
//! control points `[value, r, g, b, opacity]` with strictly increasing values, inline in the
//! scene, in a small TOML or CSV file ([`file`]), or as a built-in [`Colormap`] stretched over a
//! value range `[lo, hi]` with a separate piecewise-linear opacity curve `[[value, opacity], ...]`.
//! Outside the first and last points the end values hold.
//!
//! Parameters ([`TransferFunction::new`]): `points` (≥ 1, at most [`MAX_POINTS`]; values finite
//! and strictly increasing; colours finite ≥ 0; opacities finite ≥ 0).

mod colormap;
pub mod contour;
pub mod file;
pub mod slice;

pub use colormap::{srgb_decode, Colormap};

use crate::math::Rgb;

/// Most control points a transfer function may have.
pub const MAX_POINTS: usize = 65536;

/// One control point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    pub value: f64,
    /// Linear RGB (the emitted colour; a thick region shows this colour).
    pub color: Rgb,
    /// Opacity per unit length (extinction, 1/world unit).
    pub opacity: f64,
}

/// Colour and opacity per unit length at one data value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classified {
    pub color: Rgb,
    pub opacity: f64,
}

/// A piecewise-linear transfer function (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    points: Vec<ControlPoint>,
}

/// Why a list of control points was refused: the index of the bad point and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct PointError {
    pub index: usize,
    pub message: String,
}

impl TransferFunction {
    /// Checks the points (see the module docs).
    pub fn new(points: Vec<ControlPoint>) -> Result<Self, PointError> {
        let bad = |index: usize, message: String| Err(PointError { index, message });
        if points.is_empty() {
            return bad(0, "needs at least one control point".into());
        }
        if points.len() > MAX_POINTS {
            return bad(MAX_POINTS, format!("more than {MAX_POINTS} control points"));
        }
        for (i, p) in points.iter().enumerate() {
            if !p.value.is_finite() {
                return bad(i, format!("value must be finite, got {}", p.value));
            }
            if i > 0 && p.value <= points[i - 1].value {
                return bad(
                    i,
                    format!(
                        "values must be strictly increasing: {} follows {}",
                        p.value,
                        points[i - 1].value
                    ),
                );
            }
            if !p.color.is_finite() || p.color.min_element() < 0.0 {
                return bad(i, format!("colour must be finite and ≥ 0, got {}", p.color));
            }
            if !(p.opacity.is_finite() && p.opacity >= 0.0) {
                return bad(
                    i,
                    format!("opacity must be finite and ≥ 0, got {}", p.opacity),
                );
            }
        }
        Ok(TransferFunction { points })
    }

    /// From rows `[value, r, g, b, opacity]`.
    pub fn from_rows(rows: &[[f64; 5]]) -> Result<Self, PointError> {
        Self::new(
            rows.iter()
                .map(|r| ControlPoint {
                    value: r[0],
                    color: Rgb::new(r[1], r[2], r[3]),
                    opacity: r[4],
                })
                .collect(),
        )
    }

    /// A colour map stretched over `[lo, hi]` (lo < hi) with an opacity curve of
    /// `[value, opacity]` points (strictly increasing values, ≥ 1 point), all opacities
    /// multiplied by `scale`. Knots: the map's table (sub-divided 4×, so the piecewise-linear
    /// colour follows the sRGB-decoded map closely) and the curve's points.
    pub fn from_colormap(
        map: Colormap,
        lo: f64,
        hi: f64,
        opacity: &[[f64; 2]],
    ) -> Result<Self, PointError> {
        let curve = TransferFunction::new(
            opacity
                .iter()
                .map(|p| ControlPoint {
                    value: p[0],
                    color: Rgb::ZERO,
                    opacity: p[1],
                })
                .collect(),
        )?;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PointError {
                index: 0,
                message: format!("range must be finite with lo < hi, got [{lo}, {hi}]"),
            });
        }
        let n = (map.table().len() - 1) * 4;
        let mut knots: Vec<f64> = (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .chain(opacity.iter().map(|p| p[0]))
            .collect();
        knots.sort_by(f64::total_cmp);
        knots.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (hi - lo));
        Self::new(
            knots
                .into_iter()
                .map(|v| ControlPoint {
                    value: v,
                    color: map.eval((v - lo) / (hi - lo)),
                    opacity: curve.eval(v).opacity,
                })
                .collect(),
        )
    }

    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }

    /// Colour and opacity at `v` (NaN reads as the first point).
    #[inline]
    pub fn eval(&self, v: f64) -> Classified {
        let p = &self.points;
        let first = &p[0];
        let last = &p[p.len() - 1];
        if v.is_nan() || v <= first.value {
            return Classified {
                color: first.color,
                opacity: first.opacity,
            };
        }
        if v >= last.value {
            return Classified {
                color: last.color,
                opacity: last.opacity,
            };
        }
        // First point with value > v (exists and is ≥ 1 here).
        let i = p.partition_point(|q| q.value <= v);
        let (a, b) = (&p[i - 1], &p[i]);
        let f = (v - a.value) / (b.value - a.value);
        Classified {
            color: a.color + (b.color - a.color) * f,
            opacity: a.opacity + (b.opacity - a.opacity) * f,
        }
    }

    /// The largest opacity over values in `[lo, hi]` (exact: a piecewise-linear function peaks
    /// at an end of the interval or at a control point inside it).
    pub fn max_opacity(&self, lo: f64, hi: f64) -> f64 {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        let mut m = self.eval(lo).opacity.max(self.eval(hi).opacity);
        let start = self.points.partition_point(|q| q.value < lo);
        for q in &self.points[start..] {
            if q.value > hi {
                break;
            }
            m = m.max(q.opacity);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf() -> TransferFunction {
        TransferFunction::from_rows(&[
            [0.0, 0.0, 0.0, 0.0, 0.0],
            [1.0, 1.0, 0.5, 0.0, 4.0],
            [2.0, 1.0, 1.0, 1.0, 0.0],
            [3.0, 0.0, 0.0, 0.0, 0.0],
        ])
        .unwrap()
    }

    #[test]
    fn evaluates_piecewise_linearly_and_bounds_opacity() {
        let t = tf();
        let c = t.eval(0.25);
        assert!((c.opacity - 1.0).abs() < 1e-15 && (c.color.y - 0.125).abs() < 1e-15);
        assert_eq!(t.eval(-5.0).opacity, 0.0);
        assert_eq!(t.eval(9.0).color, Rgb::ZERO);
        assert_eq!(t.max_opacity(0.5, 1.5), 4.0);
        assert!((t.max_opacity(1.5, 1.75) - 2.0).abs() < 1e-15);
        assert_eq!(t.max_opacity(2.0, 3.0), 0.0);
        assert_eq!(t.max_opacity(-3.0, 0.0), 0.0);
        // max_opacity agrees with dense evaluation.
        for (lo, hi) in [(0.1, 0.3), (0.9, 2.2), (-1.0, 0.5)] {
            let dense = (0..=1000)
                .map(|i| t.eval(lo + (hi - lo) * i as f64 / 1000.0).opacity)
                .fold(0.0, f64::max);
            assert!((t.max_opacity(lo, hi) - dense).abs() < 1e-2 * 4.0 / 1000.0 * 10.0);
        }
    }

    #[test]
    fn refuses_bad_points() {
        let e =
            TransferFunction::from_rows(&[[1.0, 0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0, 0.0]])
                .unwrap_err();
        assert_eq!(e.index, 1);
        assert!(e.message.contains("strictly increasing"));
        let e = TransferFunction::from_rows(&[[1.0, 0.0, 0.0, 0.0, -1.0]]).unwrap_err();
        assert!(e.message.contains("opacity"));
        let m =
            TransferFunction::from_colormap(Colormap::Viridis, 0.0, 1.0, &[[0.0, 0.0], [1.0, 2.0]])
                .unwrap();
        assert!((m.eval(0.5).opacity - 1.0).abs() < 1e-12);
        assert!((m.eval(1.0).color - Colormap::Viridis.eval(1.0)).length() < 1e-12);
    }
}
