//! Pearson χ² goodness-of-fit tests for samplers.
//!
//! - [`chi2_counts`]: observed vs expected counts over any binning, merging bins whose expected
//!   count is below a threshold into one pooled bin, with the upper-tail p-value.
//! - [`SphereChi2`]: a generic test for any direction sampler. The sphere is binned in θ × φ
//!   around a chosen axis (θ bins optionally concentrated near the axis, for peaked lobes); the
//!   expected count of each bin is the pdf integrated over the bin by Gauss–Legendre quadrature.
//!
//! Significance levels are chosen by the caller in advance (e.g. 1e-4), never tuned.

use brume::math::{Frame, Vec3};
use brume::sampler::Sampler;
use std::f64::consts::PI;

/// Outcome of a χ² test.
#[derive(Clone, Debug)]
pub struct Chi2Result {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// Samples that fell in bins whose expected count is (numerically) zero.
    pub impossible_hits: f64,
}

impl Chi2Result {
    /// Panics with a readable message when the test rejects at level `alpha`.
    pub fn assert_accepts(&self, alpha: f64, what: &str) {
        assert!(
            self.impossible_hits == 0.0,
            "{what}: {} samples in bins of zero expected count",
            self.impossible_hits
        );
        assert!(
            self.p_value >= alpha,
            "{what}: χ² = {:.1} with {} dof, p = {:.3e} < α = {alpha:e}",
            self.statistic,
            self.dof,
            self.p_value
        );
    }
}

/// Pearson χ² of `observed` against `expected` (same length, same total up to the pdf's
/// normalisation). Bins with expected count below `min_expected` are pooled into one bin; if the
/// pool itself stays below `min_expected` it is merged into the smallest regular bin.
pub fn chi2_counts(observed: &[f64], expected: &[f64], min_expected: f64) -> Chi2Result {
    assert_eq!(observed.len(), expected.len());
    let total: f64 = expected.iter().sum();
    let mut cells: Vec<(f64, f64)> = Vec::new();
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    let mut impossible_hits = 0.0;
    for (&o, &e) in observed.iter().zip(expected) {
        if e <= 1e-12 * total {
            impossible_hits += o;
        }
        if e < min_expected {
            pool_o += o;
            pool_e += e;
        } else {
            cells.push((o, e));
        }
    }
    if pool_e > 0.0 || pool_o > 0.0 {
        if pool_e >= min_expected || cells.is_empty() {
            cells.push((pool_o, pool_e));
        } else {
            let smallest = cells
                .iter_mut()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("non-empty");
            smallest.0 += pool_o;
            smallest.1 += pool_e;
        }
    }
    let statistic: f64 = cells
        .iter()
        .map(|&(o, e)| {
            if e > 0.0 {
                (o - e) * (o - e) / e
            } else {
                f64::INFINITY
            }
        })
        .sum();
    let dof = cells.len().saturating_sub(1).max(1);
    Chi2Result {
        statistic,
        dof,
        p_value: chi2_sf(statistic, dof),
        impossible_hits,
    }
}

/// Upper tail `P(X ≥ x)` of the χ² distribution with `dof` degrees of freedom.
pub fn chi2_sf(x: f64, dof: usize) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    gamma_q(0.5 * dof as f64, 0.5 * x)
}

/// ln Γ(a) for `a` a positive multiple of 1/2 (all χ² needs), by exact recursion.
fn ln_gamma_half_integer(a: f64) -> f64 {
    let mut a = a;
    let mut acc = 0.0;
    while a > 1.25 {
        a -= 1.0;
        acc += a.ln();
    }
    if (a - 0.5).abs() < 0.25 {
        acc + 0.5 * PI.ln()
    } else {
        acc
    }
}

/// Regularised upper incomplete gamma `Q(a, x)`: power series for `x < a + 1`, continued
/// fraction (modified Lentz) otherwise.
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma_half_integer(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..100_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * log_prefactor.exp()).max(0.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (log_prefactor.exp() * h).clamp(0.0, 1.0)
    }
}

const GL_NODES: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const GL_WEIGHTS: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];

/// A θ × φ binning of the sphere around `axis` and a sample budget.
#[derive(Clone, Copy, Debug)]
pub struct SphereChi2 {
    /// Bins are in spherical coordinates around this unit axis (put peaks here).
    pub axis: Vec3,
    pub n_theta: usize,
    pub n_phi: usize,
    /// θ bin edges are `π (i / n_theta)^theta_power`: 1 = uniform in θ, 2 = denser near the axis.
    pub theta_power: f64,
    pub samples: usize,
    pub seed: u64,
    /// Quadrature sub-cells per bin side (each with 5×5 Gauss–Legendre points).
    pub subdivisions: usize,
    pub min_expected: f64,
}

/// What [`SphereChi2::run`] measured.
#[derive(Clone, Debug)]
pub struct SphereChi2Result {
    pub chi2: Chi2Result,
    /// ∫ pdf dω over the sphere by the bin quadrature (should be 1 for a normalised pdf).
    pub pdf_integral: f64,
    /// Samples the sampler refused (`None`) or returned non-unit / non-finite.
    pub failed: usize,
}

impl SphereChi2 {
    /// A default binning: 36 × 24 bins, uniform in θ, 300 000 samples.
    pub fn new(axis: Vec3, seed: u64) -> Self {
        SphereChi2 {
            axis: axis.normalize(),
            n_theta: 36,
            n_phi: 24,
            theta_power: 1.0,
            samples: 300_000,
            seed,
            subdivisions: 3,
            min_expected: 5.0,
        }
    }

    fn theta_edge(&self, i: usize) -> f64 {
        PI * (i as f64 / self.n_theta as f64).powf(self.theta_power)
    }

    fn bin_of(&self, frame: &Frame, v: Vec3) -> usize {
        let l = frame.to_local(v);
        let theta = l.z.clamp(-1.0, 1.0).acos();
        let t = (theta / PI).powf(1.0 / self.theta_power);
        let i = ((t * self.n_theta as f64) as usize).min(self.n_theta - 1);
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let j = ((phi / (2.0 * PI) * self.n_phi as f64) as usize).min(self.n_phi - 1);
        i * self.n_phi + j
    }

    /// Draws `samples` directions with `sample(u)` and compares their histogram with the
    /// integral of `pdf` (per steradian) over each bin.
    pub fn run(
        &self,
        mut sample: impl FnMut((f64, f64)) -> Option<Vec3>,
        pdf: impl Fn(Vec3) -> f64,
    ) -> SphereChi2Result {
        let frame = Frame::from_z(self.axis);
        let nbins = self.n_theta * self.n_phi;
        let mut observed = vec![0.0; nbins];
        let mut rng = Sampler::from_seed(self.seed);
        let mut failed = 0;
        for _ in 0..self.samples {
            match sample(rng.next_2d()) {
                Some(v) if v.is_finite() && (v.length() - 1.0).abs() < 1e-6 => {
                    observed[self.bin_of(&frame, v)] += 1.0;
                }
                _ => failed += 1,
            }
        }
        let mut expected = vec![0.0; nbins];
        let mut integral = 0.0;
        let k = self.subdivisions;
        for i in 0..self.n_theta {
            let (t0, t1) = (self.theta_edge(i), self.theta_edge(i + 1));
            for j in 0..self.n_phi {
                let p0 = 2.0 * PI * j as f64 / self.n_phi as f64;
                let p1 = 2.0 * PI * (j + 1) as f64 / self.n_phi as f64;
                let mut acc = 0.0;
                for si in 0..k {
                    let a = t0 + (t1 - t0) * si as f64 / k as f64;
                    let b = t0 + (t1 - t0) * (si + 1) as f64 / k as f64;
                    for sj in 0..k {
                        let c = p0 + (p1 - p0) * sj as f64 / k as f64;
                        let d = p0 + (p1 - p0) * (sj + 1) as f64 / k as f64;
                        for (xa, wa) in GL_NODES.iter().zip(GL_WEIGHTS) {
                            let theta = 0.5 * (a + b) + 0.5 * (b - a) * xa;
                            let (st, ct) = theta.sin_cos();
                            for (xb, wb) in GL_NODES.iter().zip(GL_WEIGHTS) {
                                let phi = 0.5 * (c + d) + 0.5 * (d - c) * xb;
                                let (sp, cp) = phi.sin_cos();
                                let v = frame.to_world(Vec3::new(st * cp, st * sp, ct));
                                acc += wa * wb * pdf(v) * st * 0.25 * (b - a) * (d - c);
                            }
                        }
                    }
                }
                integral += acc;
                expected[i * self.n_phi + j] = acc * self.samples as f64;
            }
        }
        SphereChi2Result {
            chi2: chi2_counts(&observed, &expected, self.min_expected),
            pdf_integral: integral,
            failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_tail_matches_known_values() {
        // Reference quantiles of the χ² distribution.
        assert!((chi2_sf(3.841_458_820_694_124, 1) - 0.05).abs() < 1e-9);
        assert!((chi2_sf(124.342_113_404_880_8, 100) - 0.05).abs() < 1e-9);
        assert!((chi2_sf(2.0, 2) - (-1.0f64).exp()).abs() < 1e-12);
    }
}
