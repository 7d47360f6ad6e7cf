//! Tests of Planck emission and its RGB reductions: Wien's law, Stefan–Boltzmann, colour
//! ordering with temperature, pbrt-v4 normalisation, whiteness near 6500 K, black for T ≤ 0.
//! All deterministic (quadrature), tolerances stated with their origin.

use brume::math::{luminance, Rgb};
use brume::spectrum::blackbody::{wien_peak_nm, STEFAN_BOLTZMANN};
use brume::spectrum::{
    blackbody_normalized, blackbody_rgb, blackbody_rgb_normalized, chromaticity, planck,
    spectrum_to_xyz, xyz_to_linear_srgb,
};

#[test]
fn wien_peak_location() {
    for t in [1000.0, 1800.0, 3000.0, 5778.0, 12000.0] {
        let peak = wien_peak_nm(t);
        // Golden-section search for the maximum of B(λ) in [0.5, 2]·λ_peak.
        let (mut a, mut b) = (0.5 * peak, 2.0 * peak);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let c = b - r * (b - a);
            let d = a + r * (b - a);
            if planck(c, t) > planck(d, t) {
                b = d;
            } else {
                a = c;
            }
        }
        let found = 0.5 * (a + b);
        // A flat maximum: f64 locates it to ~1e-7 relative; 1e-5 leaves margin.
        assert!(
            (found / peak - 1.0).abs() < 1e-5,
            "T {t}: max at {found} nm, Wien {peak} nm"
        );
    }
}

#[test]
fn stefan_boltzmann_law() {
    // π ∫ B dλ = σ T⁴. Simpson's rule in ln λ over 10 nm – 1 m (the Wien tail below 10 nm and the
    // Rayleigh–Jeans tail beyond 1 m are < 1e-12 of the total for these T); 4000 intervals
    // integrate this smooth function in ln λ to better than 1e-9.
    for t in [300.0, 1000.0, 5778.0, 20000.0] {
        let (s0, s1) = ((10.0f64).ln(), (1e9f64).ln());
        let n = 4000;
        let h = (s1 - s0) / n as f64;
        let f = |s: f64| {
            let l = s.exp();
            planck(l, t) * l
        };
        let mut sum = f(s0) + f(s1);
        for k in 1..n {
            sum += f(s0 + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        let exitance = std::f64::consts::PI * sum * h / 3.0;
        let expected = STEFAN_BOLTZMANN * t.powi(4);
        // σ is itself given to 10 significant digits.
        assert!(
            (exitance / expected - 1.0).abs() < 1e-8,
            "T {t}: {exitance} vs {expected}"
        );
    }
}

#[test]
fn colour_goes_red_white_blue() {
    // r/b strictly decreasing from 2000 K (below ≈ 1900 K blue is clamped to 0) to 40 000 K, for
    // both the absolute and the normalised conversions; x chromaticity decreasing throughout.
    let mut prev = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut t = 2000.0;
    while t <= 40000.0 {
        let a = blackbody_rgb(t);
        let n = blackbody_rgb_normalized(t);
        let (x, _) = chromaticity(spectrum_to_xyz(|l| planck(l, t)));
        let cur = (a.x / a.z, n.x / n.z, x);
        assert!(
            cur.0 < prev.0 && cur.1 < prev.1 && cur.2 < prev.2,
            "T {t}: {cur:?} after {prev:?}"
        );
        prev = cur;
        t *= 1.1;
    }
    let low = blackbody_rgb(1200.0);
    assert!(
        low.x > 10.0 * low.y && low.z == 0.0,
        "1200 K is deep red: {low:?}"
    );
    let hot = blackbody_rgb(30000.0);
    assert!(hot.z > hot.x && hot.z > hot.y, "30 000 K is blue: {hot:?}");
}

#[test]
fn normalised_spectrum_peaks_at_one() {
    for t in [1500.0, 4000.0, 6500.0, 9000.0] {
        let peak = wien_peak_nm(t);
        assert!((blackbody_normalized(peak, t) - 1.0).abs() < 1e-12);
        let mut max = 0.0f64;
        let mut l = 0.25 * peak;
        while l < 4.0 * peak {
            max = max.max(blackbody_normalized(l, t));
            l += 0.001 * peak;
        }
        assert!(max <= 1.0 + 1e-12 && max > 1.0 - 1e-6, "T {t}: max {max}");
    }
    // A constant unit spectrum has Y = 1 under this normalisation: at the temperature whose peak
    // sits mid-visible the normalised luminance is a good fraction of 1 but not above it.
    let y = luminance(blackbody_rgb_normalized(5800.0));
    assert!(y > 0.8 && y < 1.0, "Y(5800 K) = {y}");
}

#[test]
fn daylight_temperature_is_white() {
    // The Planckian locus at 6504 K passes (Δx, Δy) ≈ (0.001, 0.005) from D65 = (0.3127, 0.3290)
    // (D65 lies slightly above the locus) and the CMF fit adds < 0.002: tolerance 0.008.
    let xyz = spectrum_to_xyz(|l| planck(l, 6504.0));
    let (x, y) = chromaticity(xyz);
    assert!(
        (x - 0.3127).abs() < 0.008 && (y - 0.3290).abs() < 0.008,
        "xy = ({x}, {y})"
    );
    // ...and the RGB channels agree to within 10% of each other.
    let rgb = blackbody_rgb_normalized(6504.0);
    let (lo, hi) = (rgb.min_element(), rgb.max_element());
    assert!(hi / lo < 1.1, "{rgb:?}");
}

#[test]
fn absolute_rgb_keeps_the_luminance() {
    // Where nothing is clamped, Rec.709 luminance of the RGB = Y = ∫ B ȳ dλ, up to the 4-digit
    // rounding of the luminance weights (0.2126, 0.7152, 0.0722 vs the matrix-derived
    // 0.212673, 0.715152, 0.072175): ≤ 7e-5 per weight × channel/Y ≤ 3 → bound 5e-4.
    for t in [3000.0, 6500.0, 15000.0] {
        let xyz = spectrum_to_xyz(|l| planck(l, t));
        let rgb = blackbody_rgb(t);
        assert_eq!(rgb, xyz_to_linear_srgb(xyz));
        assert!((luminance(rgb) / xyz.y - 1.0).abs() < 5e-4, "T {t}");
    }
}

#[test]
fn non_positive_temperature_is_black() {
    for t in [0.0, -300.0, f64::NAN, f64::NEG_INFINITY, f64::INFINITY] {
        assert_eq!(blackbody_rgb(t), Rgb::ZERO);
        assert_eq!(blackbody_rgb_normalized(t), Rgb::ZERO);
        assert_eq!(planck(550.0, t), 0.0);
        assert_eq!(blackbody_normalized(550.0, t), 0.0);
    }
    // Extremely cold: finite and black, no NaN from overflowing exponentials.
    assert_eq!(blackbody_rgb(1.0), Rgb::ZERO);
    assert_eq!(planck(0.0, 5000.0), 0.0);
    assert!(blackbody_rgb(1e9).is_finite());
}
