//! Tabulated sampling distributions: piecewise-constant densities on `[0, 1)` and `[0, 1)²`
//! built from non-negative weights (e.g. environment map luminance × sin θ).
//!
//! - [`Distribution1D`]: `n` equal-width cells on `[0, 1)`, cell `i` having density
//!   `w_i / mean(w)`; sampled by inverting the cumulative distribution (continuous `x`).
//! - [`Distribution2D`]: a marginal distribution over rows (`v`) and one conditional distribution
//!   per row (`u`); the joint density of `(u, v)` is `w_ij / mean(w)`.
//!
//! Weights must be finite and non-negative (else construction fails with an error). All-zero
//! weights are valid: sampling returns `None` and every pdf is 0.

use crate::{Error, Result};

/// The largest `f64` below 1, so continuous samples stay in `[0, 1)`.
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

/// A sample of a [`Distribution1D`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample1D {
    /// Continuous position in `[0, 1)`.
    pub x: f64,
    /// The cell containing `x`.
    pub index: usize,
    /// Density of `x` with respect to length on `[0, 1)`.
    pub pdf: f64,
}

/// A piecewise-constant distribution over `[0, 1)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution1D {
    weights: Vec<f64>,
    /// `cdf[k] = Σ_{i<k} w_i / Σ w`, `cdf[0] = 0`, `cdf[n] = 1` (when the sum is positive).
    cdf: Vec<f64>,
    sum: f64,
}

fn check_weights(weights: &[f64], what: &str) -> Result<f64> {
    if let Some((i, w)) = weights
        .iter()
        .enumerate()
        .find(|(_, w)| !w.is_finite() || **w < 0.0)
    {
        return Err(Error::Invalid(format!(
            "{what}: weight {i} is {w}; weights must be finite and non-negative"
        )));
    }
    let sum: f64 = weights.iter().sum();
    if !sum.is_finite() {
        return Err(Error::Invalid(format!(
            "{what}: the sum of the weights overflows"
        )));
    }
    Ok(sum)
}

impl Distribution1D {
    /// A distribution proportional to `weights`. Errors on an empty slice, negative, NaN or
    /// infinite weights, or a sum that overflows.
    pub fn new(weights: &[f64]) -> Result<Self> {
        if weights.is_empty() {
            return Err(Error::Invalid("1D distribution: no weights".into()));
        }
        let sum = check_weights(weights, "1D distribution")?;
        let mut cdf = Vec::with_capacity(weights.len() + 1);
        cdf.push(0.0);
        let mut acc = 0.0;
        for w in weights {
            acc += w;
            cdf.push(if sum > 0.0 { acc / sum } else { 0.0 });
        }
        if sum > 0.0 {
            // Exact end point despite rounding; trailing zero-weight cells stay at 1 too.
            let last_positive = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
            for c in &mut cdf[last_positive + 1..] {
                *c = 1.0;
            }
        }
        Ok(Distribution1D {
            weights: weights.to_vec(),
            cdf,
            sum,
        })
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// Always false (construction rejects empty weights); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Sum of the weights.
    pub fn sum(&self) -> f64 {
        self.sum
    }

    /// Integral of the piecewise-constant function over `[0, 1)`: the mean weight.
    pub fn integral(&self) -> f64 {
        self.sum / self.weights.len() as f64
    }

    /// Probability of cell `index` (0 outside).
    pub fn pmf(&self, index: usize) -> f64 {
        match self.weights.get(index) {
            Some(&w) if self.sum > 0.0 => w / self.sum,
            _ => 0.0,
        }
    }

    /// Samples `x` from `u ∈ [0, 1)` (clamped into it). `None` when all weights are zero or `u`
    /// is NaN. Cells of zero weight are never returned.
    pub fn sample(&self, u: f64) -> Option<Sample1D> {
        if self.sum <= 0.0 || u.is_nan() {
            return None;
        }
        let u = u.clamp(0.0, ONE_MINUS_EPSILON);
        let n = self.weights.len();
        // First cell i with cdf[i + 1] > u; since cdf[n] = 1 > u it exists.
        let index = self.cdf[1..].partition_point(|&c| c <= u).min(n - 1);
        let (c0, c1) = (self.cdf[index], self.cdf[index + 1]);
        let du = if c1 > c0 {
            ((u - c0) / (c1 - c0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let mut x = ((index as f64 + du) / n as f64).min(ONE_MINUS_EPSILON);
        // Rounding could push `x` across a cell edge; step it back so `pdf(x)` agrees.
        for _ in 0..4 {
            let cell = (x * n as f64) as usize;
            if cell > index && x > 0.0 {
                x = f64::from_bits(x.to_bits() - 1);
            } else if cell < index {
                x = f64::from_bits(x.to_bits() + 1);
            } else {
                break;
            }
        }
        Some(Sample1D {
            x,
            index,
            pdf: self.weights[index] * n as f64 / self.sum,
        })
    }

    /// Density at `x` (0 outside `[0, 1)` or when all weights are zero).
    pub fn pdf(&self, x: f64) -> f64 {
        if !(0.0..1.0).contains(&x) || self.sum <= 0.0 {
            return 0.0;
        }
        let n = self.weights.len();
        let i = ((x * n as f64) as usize).min(n - 1);
        self.weights[i] * n as f64 / self.sum
    }
}

/// A sample of a [`Distribution2D`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample2D {
    /// `(u, v)` in `[0, 1)²`; `u` runs along a row (column index), `v` across rows.
    pub uv: (f64, f64),
    /// Density with respect to area on `[0, 1)²`.
    pub pdf: f64,
}

/// A piecewise-constant distribution over `[0, 1)²` (marginal over rows, conditional per row).
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// From `width × height` weights in row-major order (row `j` is `weights[j·width..][..width]`,
    /// `v` increasing with `j`). Errors when the dimensions are zero or do not match the slice, or
    /// on invalid weights.
    pub fn new(width: usize, height: usize, weights: &[f64]) -> Result<Self> {
        if width == 0 || height == 0 || width.checked_mul(height) != Some(weights.len()) {
            return Err(Error::Invalid(format!(
                "2D distribution: {width}×{height} does not match {} weights",
                weights.len()
            )));
        }
        check_weights(weights, "2D distribution")?;
        let conditional = weights
            .chunks_exact(width)
            .map(Distribution1D::new)
            .collect::<Result<Vec<_>>>()?;
        let row_sums: Vec<f64> = conditional.iter().map(|d| d.sum()).collect();
        let marginal = Distribution1D::new(&row_sums)?;
        Ok(Distribution2D {
            conditional,
            marginal,
        })
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.conditional[0].len(), self.conditional.len())
    }

    /// Samples `(u, v)`: `u2` picks the row from the marginal, `u1` the position in the row.
    /// `None` when all weights are zero.
    pub fn sample(&self, u1: f64, u2: f64) -> Option<Sample2D> {
        let row = self.marginal.sample(u2)?;
        let col = self.conditional[row.index].sample(u1)?;
        Some(Sample2D {
            uv: (col.x, row.x),
            pdf: row.pdf * col.pdf,
        })
    }

    /// Density at `uv` (0 outside `[0, 1)²`).
    pub fn pdf(&self, uv: (f64, f64)) -> f64 {
        let (u, v) = uv;
        if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
            return 0.0;
        }
        let h = self.conditional.len();
        let j = ((v * h as f64) as usize).min(h - 1);
        self.marginal.pdf(v) * self.conditional[j].pdf(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_weight_cells_are_skipped() {
        let d = Distribution1D::new(&[0.0, 1.0, 0.0, 3.0, 0.0]).unwrap();
        for u in [0.0, 0.1, 0.25, 0.2500001, 0.5, 0.9999999, 1.0] {
            let s = d.sample(u).unwrap();
            assert!(s.index == 1 || s.index == 3, "u {u}: index {}", s.index);
            assert!(s.x >= s.index as f64 / 5.0 && s.x < (s.index + 1) as f64 / 5.0);
        }
    }
}
