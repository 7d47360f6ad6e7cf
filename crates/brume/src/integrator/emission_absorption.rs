//! Emission–absorption: the volume rendering integral without in-scattering,
//! L = ∫ T(t) σa(t) Le(t) dt + T(d) L_bg with T(t) = exp(−∫σt), σt = σa + σs.
//!
//! For homogeneous media it is exact: the ray is cut at every boundary of every medium, the
//! coefficients of overlapping media add, and each constant piece of length ℓ contributes
//! T · σa·Le/σt · (1 − e^(−σt ℓ)) (→ T · σa·Le · ℓ as σt → 0) before T is multiplied by e^(−σt ℓ).
//!
//! Parameters: none yet. Scene snippet: `[integrator] type = "emission_absorption"`.

use crate::film::SampleValue;
use crate::math::{self, Ray, Rgb};
use crate::medium::{Coefficients, ConstantSpan};
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The emission–absorption integrator.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EmissionAbsorption {}

/// `(1 − e^(−x))/x`, stable near 0.
#[inline]
fn one_minus_exp_over(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0 - 0.5 * x
    } else {
        math::one_minus_exp_neg(x) / x
    }
}

/// Radiance and transmittance through constant pieces (sorted or not, possibly overlapping).
pub fn integrate_spans(spans: &[ConstantSpan], background: Rgb) -> (Rgb, Rgb) {
    // Cut points: every span boundary.
    let mut cuts: Vec<f64> = spans.iter().flat_map(|s| [s.t0, s.t1]).collect();
    cuts.sort_by(|a, b| a.total_cmp(b));
    cuts.dedup();
    let mut radiance = Rgb::ZERO;
    let mut tr = Rgb::ONE;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = b - a;
        if len <= 0.0 || !len.is_finite() {
            continue;
        }
        let mid = 0.5 * (a + b);
        let mut c = Coefficients::default();
        let mut source = Rgb::ZERO;
        for s in spans.iter().filter(|s| s.t0 <= mid && mid <= s.t1) {
            c.sigma_a += s.coeffs.sigma_a;
            c.sigma_s += s.coeffs.sigma_s;
            source += s.coeffs.sigma_a * s.coeffs.emission;
        }
        let st = c.sigma_t();
        for ch in 0..3 {
            let x = st[ch] * len;
            radiance[ch] += tr[ch] * source[ch] * len * one_minus_exp_over(x);
            tr[ch] *= (-x).exp();
        }
    }
    (radiance + tr * background, tr)
}

impl EmissionAbsorption {
    pub fn radiance(&self, scene: &Scene, ray: &Ray, _sampler: &mut Sampler) -> SampleValue {
        let mut spans: Vec<ConstantSpan> = Vec::with_capacity(scene.media.len());
        for m in &scene.media {
            if let Some(s) = m.constant_span(ray, 0.0, f64::INFINITY) {
                spans.push(s);
            }
        }
        let (rgb, tr) = integrate_spans(&spans, scene.background);
        SampleValue {
            rgb,
            alpha: 1.0 - math::average(tr),
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span(t0: f64, t1: f64, sa: f64, le: f64) -> ConstantSpan {
        ConstantSpan {
            t0,
            t1,
            coeffs: Coefficients {
                sigma_a: Rgb::splat(sa),
                sigma_s: Rgb::ZERO,
                emission: Rgb::splat(le),
            },
        }
    }

    #[test]
    fn overlapping_spans_add_and_split_consistently() {
        // Two spans of the same medium back to back equal one span.
        let one = integrate_spans(&[span(1.0, 3.0, 0.7, 2.0)], Rgb::splat(0.25));
        let two = integrate_spans(
            &[span(1.0, 2.0, 0.7, 2.0), span(2.0, 3.0, 0.7, 2.0)],
            Rgb::splat(0.25),
        );
        assert!((one.0 - two.0).abs().max_element() < 1e-12);
        // Overlap doubles σa where they overlap: T = e^{-0.7·1 − 1.4·1 − 0.7·1}.
        let o = integrate_spans(
            &[span(0.0, 2.0, 0.7, 0.0), span(1.0, 3.0, 0.7, 0.0)],
            Rgb::ZERO,
        );
        assert!((o.1.x - (-2.8f64).exp()).abs() < 1e-12);
        // σ → 0: emission grows linearly with length.
        let thin = integrate_spans(&[span(0.0, 2.0, 1e-12, 3.0)], Rgb::ZERO);
        assert!((thin.0.x - 6e-12).abs() < 1e-20);
    }
}
