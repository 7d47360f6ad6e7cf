//! Statistical tests of the phase functions: direction convention, normalisation, χ² agreement
//! of sampled directions with the pdf, mean cosine, extreme asymmetries, reciprocity and rotation
//! invariance. Fixed seeds; tolerances are 5 standard errors of the estimator; χ² significance
//! level fixed at 1e-4.

mod common;

use brume::math::Vec3;
use brume::phase::{Hg, Isotropic, Phase, TwoLobe};
use brume::sampler::warp::uniform_sphere;
use brume::sampler::Sampler;
use common::chi2::SphereChi2;
use glam::DQuat;
use std::f64::consts::PI;

const ALPHA: f64 = 1e-4;
const GS: [f64; 6] = [-0.9, -0.3, 0.0, 0.5, 0.9, 0.99];

fn wo() -> Vec3 {
    Vec3::new(0.3, -0.8, 0.52).normalize()
}

fn hg(g: f64) -> Phase {
    Phase::HenyeyGreenstein(Hg::new(g).unwrap())
}

fn two_lobe() -> Phase {
    Phase::TwoLobeHg(TwoLobe::new(0.8, -0.3, 0.7).unwrap())
}

fn all_phases() -> Vec<(String, Phase)> {
    let mut v: Vec<(String, Phase)> = GS.iter().map(|&g| (format!("hg g={g}"), hg(g))).collect();
    v.push(("two-lobe".into(), two_lobe()));
    v.push(("isotropic".into(), Phase::Isotropic(Isotropic)));
    v
}

/// Mean and standard error of `f` over `n` samples of the phase function.
fn mc_mean(p: &Phase, wo: Vec3, n: usize, seed: u64, f: impl Fn(Vec3) -> f64) -> (f64, f64) {
    let mut rng = Sampler::from_seed(seed);
    let (mut s, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let smp = p.sample(wo, rng.next_2d()).expect("sample");
        let x = f(smp.wi);
        s += x;
        s2 += x * x;
    }
    let mean = s / n as f64;
    let var = (s2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

#[test]
fn forward_scattering_continues_the_path_along_its_direction() {
    // A camera ray travelling along d scatters; wo = -d. With g = 0.9 the path's continuation
    // direction is wi, and it must mostly keep going along d: E[dot(wi, d)] = g.
    let d = Vec3::new(-0.2, 0.9, 0.4).normalize();
    for g in [0.9, -0.9] {
        let p = hg(g);
        let (mean, se) = mc_mean(&p, -d, 20_000, 11, |wi| wi.dot(d));
        assert!(
            (mean - g).abs() < 5.0 * se,
            "g {g}: E[wi·d] = {mean} ± {se}"
        );
    }
    let p = hg(0.9);
    assert!(p.eval(-d, d) > 100.0 * p.eval(-d, -d));
    let s = p.sample(-d, (0.999, 0.25)).unwrap();
    assert!(
        s.wi.dot(d) > 0.99,
        "u → 1 samples straight ahead: {}",
        s.wi.dot(d)
    );
}

#[test]
fn normalisation_monte_carlo() {
    // ∫ p dω estimated with uniform sphere samples: mean of 4π·p, 5 standard errors.
    for (name, p) in all_phases() {
        let mut rng = Sampler::from_seed(7);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let (u1, u2) = rng.next_2d();
            let x = 4.0 * PI * p.eval(wo(), uniform_sphere(u1, u2));
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - 1.0).abs() < 5.0 * se.max(1e-12),
            "{name}: ∫p = {mean} ± {se}"
        );
    }
}

fn chi2_config(p: &Phase, seed: u64) -> SphereChi2 {
    let g = p.mean_cosine();
    // Put the peak on the binning axis: wi ≈ -wo for forward lobes, wi ≈ wo for backward ones.
    let axis = if g >= 0.0 { -wo() } else { wo() };
    let mut c = SphereChi2::new(axis, seed);
    if matches!(p, Phase::HenyeyGreenstein(_)) && g.abs() >= 0.85 {
        c.theta_power = if g.abs() > 0.95 { 3.0 } else { 2.0 };
        c.n_theta = 48;
    }
    c
}

#[test]
fn sampled_directions_follow_the_pdf_chi2() {
    for (k, (name, p)) in all_phases().into_iter().enumerate() {
        let cfg = chi2_config(&p, 1000 + k as u64);
        let r = cfg.run(|u| p.sample(wo(), u).map(|s| s.wi), |wi| p.pdf(wo(), wi));
        assert_eq!(r.failed, 0, "{name}");
        // Deterministic Gauss–Legendre quadrature of the pdf over the bins (~2·10⁵ points).
        assert!(
            (r.pdf_integral - 1.0).abs() < 1e-9,
            "{name}: quadrature ∫p = {}",
            r.pdf_integral
        );
        r.chi2.assert_accepts(ALPHA, &name);
    }
}

#[test]
fn chi2_detects_a_wrong_pdf() {
    // Power check of the harness: samples of g = 0.5 judged against the pdf of g = 0.45.
    let sampler = hg(0.5);
    let wrong = hg(0.45);
    let r = SphereChi2::new(-wo(), 5).run(
        |u| sampler.sample(wo(), u).map(|s| s.wi),
        |wi| wrong.pdf(wo(), wi),
    );
    assert!(r.chi2.p_value < ALPHA, "p = {}", r.chi2.p_value);
}

#[test]
fn mean_cosine_matches_g() {
    for (k, (name, p)) in all_phases().into_iter().enumerate() {
        let (mean, se) = mc_mean(&p, wo(), 100_000, 200 + k as u64, |wi| -wo().dot(wi));
        let g = p.mean_cosine();
        assert!(
            (mean - g).abs() < 5.0 * se,
            "{name}: E[cos θ] = {mean} ± {se}, want {g}"
        );
    }
}

#[test]
fn extreme_asymmetry_is_stable() {
    for g in [0.999, -0.999, 0.9999, -0.9999] {
        let p = hg(g);
        let mut rng = Sampler::from_seed(99);
        let (mut s, mut s2) = (0.0, 0.0);
        let n = 50_000;
        for i in 0..n {
            // Include the end points of the unit interval.
            let u = match i {
                0 => (0.0, 0.0),
                1 => (1.0 - f64::EPSILON / 2.0, 0.5),
                _ => rng.next_2d(),
            };
            let smp = p.sample(wo(), u).expect("sample");
            assert!(
                smp.wi.is_finite() && (smp.wi.length() - 1.0).abs() < 1e-12,
                "g {g}"
            );
            assert!(
                smp.pdf.is_finite() && smp.pdf > 0.0,
                "g {g}: pdf {}",
                smp.pdf
            );
            assert_eq!(smp.value, smp.pdf);
            let c = -wo().dot(smp.wi);
            s += c;
            s2 += c * c;
        }
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - g).abs() < 5.0 * se,
            "g {g}: E[cos θ] = {mean} ± {se}"
        );
    }
}

#[test]
fn sample_pdf_equals_eval() {
    for (name, p) in all_phases() {
        let mut rng = Sampler::from_seed(3);
        for _ in 0..2000 {
            let s = p.sample(wo(), rng.next_2d()).unwrap();
            let e = p.eval(wo(), s.wi);
            assert!((s.pdf - e).abs() <= 1e-9 * e, "{name}: {} vs {e}", s.pdf);
            assert!((p.pdf(wo(), s.wi) - e).abs() <= 1e-12 * e);
        }
    }
}

#[test]
fn reciprocity_and_rotation_invariance() {
    let mut rng = Sampler::from_seed(17);
    for (name, p) in all_phases() {
        for _ in 0..500 {
            let (a, b) = rng.next_2d();
            let (c, d) = rng.next_2d();
            let (e, f) = rng.next_2d();
            let wo = uniform_sphere(a, b);
            let wi = uniform_sphere(c, d);
            let v = p.eval(wo, wi);
            assert!(
                (v - p.eval(wi, wo)).abs() <= 1e-12 * v,
                "{name}: reciprocity"
            );
            let axis = uniform_sphere(e, f);
            let q = DQuat::from_axis_angle(axis, 2.0 * PI * rng.next_f64());
            let r = p.eval(q * wo, q * wi);
            assert!((v - r).abs() <= 1e-9 * v, "{name}: rotation {v} vs {r}");
        }
    }
}

#[test]
fn invalid_parameters_are_errors() {
    assert!(Hg::new(1.0).is_err());
    assert!(Hg::new(-1.0).is_err());
    assert!(Hg::new(f64::NAN).is_err());
    assert!(TwoLobe::new(0.5, 0.2, -0.1).is_err());
    assert!(hg(0.5).sample(Vec3::splat(f64::NAN), (0.5, 0.5)).is_none());
    assert!(hg(0.5).sample(Vec3::ZERO, (0.5, 0.5)).is_none());
}
