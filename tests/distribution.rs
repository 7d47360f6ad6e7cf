//! Tests of the tabulated distributions: χ² of sampled cells (and sub-cell positions) against the
//! weights, pdf normalisation, sample → pdf consistency, degenerate and invalid inputs. Fixed
//! seeds; χ² significance level 1e-4.

mod common;

use brume::sampler::distribution::{Distribution1D, Distribution2D};
use brume::sampler::Sampler;
use common::chi2::chi2_counts;
use proptest::prelude::*;

const ALPHA: f64 = 1e-4;

/// Weights with a wide dynamic range and some exact zeros.
fn weights(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Sampler::from_seed(seed);
    (0..n)
        .map(|_| {
            let u = rng.next_f64();
            if u < 0.2 {
                0.0
            } else {
                (8.0 * rng.next_f64()).exp()
            }
        })
        .collect()
}

#[test]
fn one_d_samples_follow_the_weights_chi2() {
    let w = weights(64, 1);
    let d = Distribution1D::new(&w).unwrap();
    let sum: f64 = w.iter().sum();
    // Four sub-bins per cell: tests the cell choice and the uniformity of x within the cell.
    let sub = 4;
    let n = 400_000;
    let mut observed = vec![0.0; w.len() * sub];
    let mut rng = Sampler::from_seed(2);
    for _ in 0..n {
        let s = d.sample(rng.next_f64()).unwrap();
        assert!((0.0..1.0).contains(&s.x));
        assert_eq!(s.index, (s.x * w.len() as f64) as usize);
        assert!(w[s.index] > 0.0, "sampled a zero-weight cell");
        observed[(s.x * (w.len() * sub) as f64) as usize] += 1.0;
    }
    let expected: Vec<f64> = (0..w.len() * sub)
        .map(|k| w[k / sub] / sum / sub as f64 * n as f64)
        .collect();
    chi2_counts(&observed, &expected, 5.0).assert_accepts(ALPHA, "1D");
}

#[test]
fn one_d_pdf_integrates_to_one_and_matches_samples() {
    let w = weights(37, 3);
    let d = Distribution1D::new(&w).unwrap();
    // Midpoint rule on a grid refining the cells: exact for a piecewise-constant pdf.
    let m = 37 * 16;
    let integral: f64 = (0..m)
        .map(|k| d.pdf((k as f64 + 0.5) / m as f64))
        .sum::<f64>()
        / m as f64;
    assert!((integral - 1.0).abs() < 1e-12, "∫pdf = {integral}");
    let pmf_sum: f64 = (0..37).map(|i| d.pmf(i)).sum();
    assert!((pmf_sum - 1.0).abs() < 1e-12);
    let mut rng = Sampler::from_seed(4);
    for _ in 0..10_000 {
        let s = d.sample(rng.next_f64()).unwrap();
        assert_eq!(s.pdf, d.pdf(s.x));
        assert!((s.pdf - d.pmf(s.index) * 37.0).abs() <= 1e-12 * s.pdf);
    }
    assert_eq!(d.pdf(-0.1), 0.0);
    assert_eq!(d.pdf(1.0), 0.0);
    assert!((d.integral() - w.iter().sum::<f64>() / 37.0).abs() < 1e-9 * d.integral());
}

#[test]
fn degenerate_and_invalid_weights() {
    let z = Distribution1D::new(&[0.0; 8]).unwrap();
    assert!(z.sample(0.5).is_none());
    assert_eq!(z.pdf(0.5), 0.0);
    assert_eq!(z.pmf(3), 0.0);
    assert!(Distribution1D::new(&[]).is_err());
    assert!(Distribution1D::new(&[1.0, -1.0]).is_err());
    assert!(Distribution1D::new(&[1.0, f64::NAN]).is_err());
    assert!(Distribution1D::new(&[1.0, f64::INFINITY]).is_err());
    assert!(Distribution1D::new(&[f64::MAX, f64::MAX]).is_err());
    let one = Distribution1D::new(&[0.0, 2.0, 0.0]).unwrap();
    for u in [0.0, 0.5, 1.0, 2.0, -1.0] {
        let s = one.sample(u).unwrap();
        assert_eq!(s.index, 1);
        assert_eq!(s.pdf, 3.0);
    }
    assert!(one.sample(f64::NAN).is_none());

    let z2 = Distribution2D::new(3, 2, &[0.0; 6]).unwrap();
    assert!(z2.sample(0.3, 0.6).is_none());
    assert_eq!(z2.pdf((0.3, 0.6)), 0.0);
    assert!(Distribution2D::new(3, 2, &[1.0; 5]).is_err());
    assert!(Distribution2D::new(0, 0, &[]).is_err());
    assert!(Distribution2D::new(usize::MAX, 2, &[1.0; 2]).is_err());
    assert!(Distribution2D::new(2, 1, &[1.0, -0.5]).is_err());
}

#[test]
fn two_d_samples_follow_the_weights_chi2() {
    let (wd, ht) = (24, 12);
    let mut w = weights(wd * ht, 5);
    // An all-zero row must never be sampled.
    for x in &mut w[3 * wd..4 * wd] {
        *x = 0.0;
    }
    let d = Distribution2D::new(wd, ht, &w).unwrap();
    assert_eq!(d.size(), (wd, ht));
    let sum: f64 = w.iter().sum();
    let n = 400_000;
    let mut observed = vec![0.0; wd * ht];
    let mut rng = Sampler::from_seed(6);
    for _ in 0..n {
        let (u1, u2) = rng.next_2d();
        let s = d.sample(u1, u2).unwrap();
        let (u, v) = s.uv;
        assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
        let cell = (v * ht as f64) as usize * wd + (u * wd as f64) as usize;
        assert!(w[cell] > 0.0, "sampled a zero-weight cell");
        assert!((s.pdf - d.pdf(s.uv)).abs() <= 1e-12 * s.pdf);
        assert!((s.pdf - w[cell] / sum * (wd * ht) as f64).abs() <= 1e-9 * s.pdf);
        observed[cell] += 1.0;
    }
    let expected: Vec<f64> = w.iter().map(|x| x / sum * n as f64).collect();
    chi2_counts(&observed, &expected, 5.0).assert_accepts(ALPHA, "2D");
}

#[test]
fn two_d_pdf_integrates_to_one() {
    let (wd, ht) = (16, 9);
    let d = Distribution2D::new(wd, ht, &weights(wd * ht, 8)).unwrap();
    let (mu, mv) = (wd * 4, ht * 4);
    let mut integral = 0.0;
    for j in 0..mv {
        for i in 0..mu {
            integral += d.pdf(((i as f64 + 0.5) / mu as f64, (j as f64 + 0.5) / mv as f64));
        }
    }
    integral /= (mu * mv) as f64;
    assert!((integral - 1.0).abs() < 1e-12, "∫pdf = {integral}");
    assert_eq!(d.pdf((1.0, 0.5)), 0.0);
}

proptest! {
    #[test]
    fn samples_stay_in_range(
        w in prop::collection::vec(prop_oneof![Just(0.0), 0.0..1e6f64, 1e-300..1e-290f64], 1..40),
        u in 0.0..1.0f64,
    ) {
        let d = Distribution1D::new(&w).unwrap();
        match d.sample(u) {
            None => prop_assert!(w.iter().all(|&x| x == 0.0)),
            Some(s) => {
                prop_assert!((0.0..1.0).contains(&s.x));
                prop_assert!(w[s.index] > 0.0);
                prop_assert!(s.pdf.is_finite() && s.pdf > 0.0);
                prop_assert_eq!(s.pdf, d.pdf(s.x));
            }
        }
    }
}
