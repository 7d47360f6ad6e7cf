//! Transmittance estimators along a shadow ray from 0 to `tmax`.
//!
//! All three use one scalar majorant per segment, μ = max over channels of σmaj, so each
//! channel's weight stays in [0, 1] and no chromatic noise appears:
//! - **ratio tracking** (Novák et al. 2014): T = Π (1 − σt(x_i)/μ) over tentative collisions;
//! - **residual ratio tracking**: with the segment's lower bound σc as control,
//!   T = e^(−σc·ℓ) · Π (1 − (σt(x_i) − σc)/(μ − μc)), tentative collisions at rate μ − μc;
//! - **delta tracking**: a binary estimator per channel (for tests and comparisons).
//!
//! Ratio tracking walks a grid's hierarchy to bricks only ([`Depth::Bricks`]): a looser μ means
//! more factors, each closer to 1, so less variance (for a constant σt over a length ℓ the
//! relative variance is `exp(σt²ℓ/μ) − 1`), and the lookups it adds cost about what the
//! sub-brick walk steps it saves did. Residual ratio tracking (whose control is the segment's
//! lower bound) and delta tracking (binary, so loose bounds only cost) walk to the cells.
//!
//! A walk cut at [`super::MAX_TENTATIVE`] tentative collisions returns 0 (counted).
//!
//! Russian roulette: once every channel's |weight| is below `rr_threshold`, the walk stops with
//! probability 1 − `rr_survive` and survivors are divided by `rr_survive` (unbiased).
//!
//! **Majorant violations.** A tentative collision where σt exceeds the segment's majorant (by
//! more than [`crate::stats::VIOLATION_EPS`] relative) is counted in [`crate::stats`] and
//! handled without bias: ratio tracking's factor 1 − σt/μ simply goes negative (the estimator
//! only needs tentative collisions at rate μ > 0, not μ ≥ σt); delta tracking takes a *weighted*
//! null-collision step there (Kutz et al. 2017, weighted delta tracking): it picks "real" with
//! probability σt/(σt + |σn|) and "null" with probability |σn|/(σt + |σn|), σn = μ − σt, and a
//! null step multiplies the weight by σn/(μ·P_null) = −(2σt − μ)/μ. Where σmaj = 0 no collision
//! is ever sampled, so a density there cannot be seen at run time; the build-time check
//! ([`crate::majorant::RangeGrid::verify`]) guards against that.

use super::free_flight::grey_exp_neg;
use super::{sample_optical_depth, tau, Depth, Media, MAX_TENTATIVE};
use crate::math::{exp_neg, max_component, Ray, Rgb};
use crate::medium::Segment;
use crate::sampler::Sampler;

/// Which transmittance estimator to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    #[default]
    Ratio,
    ResidualRatio,
    Delta,
}

/// Estimator choice and roulette settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransmittanceOptions {
    pub estimator: Estimator,
    /// Use the closed form when every medium on the ray has one.
    pub closed_form: bool,
    pub rr_threshold: f64,
    pub rr_survive: f64,
}

impl Default for TransmittanceOptions {
    fn default() -> Self {
        TransmittanceOptions {
            estimator: Estimator::Ratio,
            closed_form: true,
            rr_threshold: 0.05,
            rr_survive: 0.25,
        }
    }
}

#[inline]
fn roulette(w: &mut Rgb, opts: &TransmittanceOptions, sampler: &mut Sampler) -> bool {
    if max_component(w.abs()) < opts.rr_threshold && opts.rr_survive < 1.0 {
        if sampler.next_f64_unstratified() >= opts.rr_survive {
            *w = Rgb::ZERO;
            return false;
        }
        *w /= opts.rr_survive;
    }
    true
}

/// An unbiased estimate of the transmittance `exp(−∫₀^tmax σt)` per channel.
pub fn transmittance<M: Media + ?Sized>(
    media: &M,
    ray: &Ray,
    tmax: f64,
    opts: &TransmittanceOptions,
    sampler: &mut Sampler,
    segments: &mut Vec<Segment>,
) -> Rgb {
    if opts.closed_form {
        if let Some(tau) = media.optical_depth(ray, 0.0, tmax) {
            return exp_neg(tau);
        }
    }
    match opts.estimator {
        Estimator::Ratio => ratio(media, ray, tmax, segments, false, opts, sampler),
        Estimator::ResidualRatio => ratio(media, ray, tmax, segments, true, opts, sampler),
        Estimator::Delta => {
            let mut out = Rgb::ZERO;
            for c in 0..3 {
                out[c] = delta(media, ray, tmax, segments, c, sampler);
            }
            out
        }
    }
}

/// Ratio tracking (residual when `residual`), walking the majorants lazily: the walk ends as soon
/// as the weight is zero or Russian roulette ends it. One unit exponential optical depth is drawn
/// per tentative collision and spent across segments.
fn ratio<M: Media + ?Sized>(
    media: &M,
    ray: &Ray,
    tmax: f64,
    segments: &mut Vec<Segment>,
    residual: bool,
    opts: &TransmittanceOptions,
    sampler: &mut Sampler,
) -> Rgb {
    let mut w = Rgb::ONE;
    // Control optical depth, applied once at the end (one exponential per ray).
    let mut tau_c = Rgb::ZERO;
    let mut target = sample_optical_depth(sampler.next_f64_unstratified());
    let mut budget = MAX_TENTATIVE;
    // Ratio tracking gains from loose bounds (see [`Depth`]); the residual form's control
    // wants tight ones.
    let depth = if residual {
        Depth::Cells
    } else {
        Depth::Bricks
    };
    let alive = media.walk_majorants(ray, 0.0, tmax, depth, segments, |seg| {
        let control = if residual { seg.sigma_min } else { Rgb::ZERO };
        if residual {
            tau_c += tau(control, seg.t1 - seg.t0);
        }
        // Majorant of the residual σt − σc, one number for all channels.
        let mu = max_component(seg.sigma_maj - control);
        if mu <= 0.0 {
            return true;
        }
        let mut t = seg.t0;
        loop {
            let left = mu * (seg.t1 - t);
            if target >= left {
                target -= left;
                return true;
            }
            if !spend(&mut budget) {
                return false;
            }
            t = (t + target / mu).min(seg.t1);
            target = sample_optical_depth(sampler.next_f64_unstratified());
            let st = media.sigma_t(ray.at(t));
            crate::stats::count_shadow_collision();
            if (0..3).any(|c| crate::stats::is_violation(st[c], seg.sigma_maj[c])) {
                crate::stats::count_violation(max_ratio(st, seg.sigma_maj));
            }
            // No clamp at 0: above the majorant the factor turns negative, which keeps the
            // estimate unbiased.
            w *= Rgb::ONE - (st - control) / mu;
            if w == Rgb::ZERO || !roulette(&mut w, opts, sampler) {
                return false;
            }
        }
    });
    if !alive {
        return Rgb::ZERO;
    }
    if tau_c != Rgb::ZERO {
        w *= grey_exp_neg(tau_c);
    }
    w
}

/// Delta tracking in channel `c` (a binary estimator; signed weights past a violated bound).
fn delta<M: Media + ?Sized>(
    media: &M,
    ray: &Ray,
    tmax: f64,
    segments: &mut Vec<Segment>,
    c: usize,
    sampler: &mut Sampler,
) -> f64 {
    let mut w = 1.0;
    let mut target = sample_optical_depth(sampler.next_f64_unstratified());
    let mut budget = MAX_TENTATIVE;
    let alive = media.walk_majorants(ray, 0.0, tmax, Depth::Cells, segments, |seg| {
        let mu = seg.sigma_maj[c];
        if mu <= 0.0 {
            return true;
        }
        let mut t = seg.t0;
        loop {
            let left = mu * (seg.t1 - t);
            if target >= left {
                target -= left;
                return true;
            }
            if !spend(&mut budget) {
                return false;
            }
            t = (t + target / mu).min(seg.t1);
            target = sample_optical_depth(sampler.next_f64_unstratified());
            let st = media.sigma_t(ray.at(t))[c];
            if crate::stats::is_violation(st, mu) {
                crate::stats::count_violation(st / mu);
                // Weighted null-collision step (see the module docs).
                let sn = mu - st;
                if sampler.next_f64_unstratified() * (st - sn) < st {
                    return false;
                }
                w *= (sn - st) / mu;
            } else if sampler.next_f64_unstratified() * mu < st {
                return false;
            }
        }
    });
    if alive {
        w
    } else {
        0.0
    }
}

/// Take one tentative collision from the walk's budget; `false` (and counted) when it is spent:
/// the walk is cut and the estimate is 0 (see the module docs of `tracking`).
#[inline(always)]
fn spend(budget: &mut u32) -> bool {
    if *budget == 0 {
        crate::stats::count_cut();
        return false;
    }
    *budget -= 1;
    true
}

/// The largest σt/σmaj over channels (+∞ where σmaj = 0 < σt).
fn max_ratio(st: Rgb, maj: Rgb) -> f64 {
    (0..3)
        .map(|c| {
            if st[c] <= 0.0 {
                0.0
            } else if maj[c] > 0.0 {
                st[c] / maj[c]
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max)
}
