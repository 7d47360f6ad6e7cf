//! Optical extremes stay finite and correct: optical thickness from 1e-6 to 1e5 (transmittance by
//! ratio, residual ratio and delta tracking and in closed form; free flights of an emissive
//! absorbing slab), albedo 0 / 0.5 / 0.999 / 1, Henyey–Greenstein at g = ±0.999, exp(−τ)
//! underflow, 0/0 where σt = σmaj = 0, and zero pdfs (black environment texels).
//!
//! Every case compares with a closed form, with fixed seeds and 5σ tolerances. Where an
//! estimator can return a constant for rare-event reasons (e.g. no collision at τ = 1e-6), its
//! sample standard error is floored by the binomial one of a binary estimator with the same mean.

mod common;
use brume::grid::{Grid, GridBuilder, Storage, Transform};
use brume::light::environment::EnvMap;
use brume::light::{Environment, Light};
use brume::majorant::RangeParams;
use brume::math::{Aabb, Ray, Rgb, Vec3};
use brume::medium::{Coefficients, GridEmission, GridMedium, Homogeneous, Medium};
use brume::phase::{Hg, Phase};
use brume::render::{render, RenderOptions, RenderOutput};
use brume::sampler::Sampler;
use brume::scene::Scene;
use brume::shape::{Cuboid, Shape};
use brume::tracking::{transmittance, Estimator, TransmittanceOptions};
use common::scenes::{assert_close, scene};
use glam::IVec3;
use std::sync::Arc;

const TAUS: [f64; 6] = [1e-6, 1e-3, 1.0, 10.0, 100.0, 1e5];

/// The unit cube [0, 1]³ as a homogeneous medium.
fn cube(sigma_a: Rgb, sigma_s: Rgb, emission: Rgb, phase: Phase) -> Medium {
    Medium::Homogeneous(Homogeneous {
        shape: Shape::Cuboid(Cuboid {
            aabb: Aabb::new(Vec3::ZERO, Vec3::ONE),
        }),
        coeffs: Coefficients {
            sigma_a,
            sigma_s,
            emission,
        },
        phase,
    })
}

/// Density 1 on voxels 0..16 with voxel size 1/16: along an axis ray at integer lateral index
/// coordinates the trilinear line integral is exactly 16 voxels = 1 world unit.
fn block_grid() -> Arc<Grid> {
    let mut b = GridBuilder::new("block", 0.0, Transform::uniform(1.0 / 16.0, Vec3::ZERO));
    for x in 0..16 {
        for y in 0..16 {
            for z in 0..16 {
                b.set_voxel(IVec3::new(x, y, z), 1.0);
            }
        }
    }
    Arc::new(b.build(Storage::F32))
}

fn block(sigma_a: Rgb, sigma_s: Rgb, emission: GridEmission, phase: Phase) -> Medium {
    Medium::Grid(GridMedium::new(
        block_grid(),
        RangeParams::default(),
        sigma_a,
        sigma_s,
        emission,
        phase,
    ))
}

/// max(sample se, binomial se of a binary estimator with expected value `p` (out of `scale`)
/// over `n` samples) per channel.
fn tol(se: [f64; 3], p: [f64; 3], scale: [f64; 3], n: u32) -> [f64; 3] {
    std::array::from_fn(|c| {
        let q = (p[c] / scale[c].max(1e-300)).clamp(0.0, 1.0);
        se[c].max(scale[c] * (q * (1.0 - q) / n as f64).sqrt())
    })
}

fn check(what: &str, mean: [f64; 3], se: [f64; 3], expect: [f64; 3]) {
    assert!(mean.iter().all(|v| v.is_finite()), "{what}: {mean:?}");
    assert_close(what, mean, se, expect, 5.0, 1e-300);
}

/// The ray along x through the slab/block centre line (y = z = 0.5: index 8).
fn axis_ray() -> Ray {
    Ray {
        o: Vec3::new(-0.5, 0.5, 0.5),
        d: Vec3::X,
    }
}

/// Mean, standard error and collisions per estimate of `n` transmittance estimates.
fn estimate(
    media: &[Medium],
    opts: &TransmittanceOptions,
    n: u32,
    seed: u64,
) -> ([f64; 3], [f64; 3]) {
    let mut segs = Vec::new();
    common::scenes::mean_and_se((0..n).map(|i| {
        let mut smp = Sampler::from_seed(seed * 7_919 + i as u64);
        let t = transmittance(media, &axis_ray(), 3.0, opts, &mut smp, &mut segs);
        assert!(brume::math::is_finite(t), "non-finite transmittance {t}");
        t
    }))
}

#[test]
fn transmittance_from_tau_1e_minus_6_to_1e5() {
    let n = 2000;
    for (i, &tau) in TAUS.iter().enumerate() {
        // Chromatic: τ, τ/2, 2τ per channel along the unit path.
        let sig = Rgb::new(tau, 0.5 * tau, 2.0 * tau);
        let expect = [(-tau).exp(), (-0.5 * tau).exp(), (-2.0 * tau).exp()];
        let media = [
            (
                "homogeneous",
                [cube(sig, Rgb::ZERO, Rgb::ZERO, Phase::default())],
            ),
            (
                "grid",
                [block(
                    sig * 0.25,
                    sig * 0.75,
                    GridEmission::None,
                    Phase::default(),
                )],
            ),
        ];
        for (name, m) in &media {
            for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
                let opts = TransmittanceOptions {
                    estimator: est,
                    closed_form: false,
                    ..Default::default()
                };
                let (mean, se) = estimate(m, &opts, n, 100 + i as u64);
                let what = format!("{name} {est:?} τ={tau:e}");
                check(&what, mean, tol(se, expect, [1.0; 3], n), expect);
                if tau >= 1e3 {
                    // exp(−τ) underflows to exactly 0: no NaN, no denormal residue.
                    assert_eq!(mean, [0.0; 3], "{what}");
                }
            }
            if *name == "homogeneous" {
                let opts = TransmittanceOptions::default();
                let mut smp = Sampler::from_seed(1);
                let t = transmittance(&m[..], &axis_ray(), 3.0, &opts, &mut smp, &mut Vec::new());
                for c in 0..3 {
                    let e = expect[c];
                    assert!(
                        (t[c] - e).abs() <= 1e-12 * e,
                        "closed form τ={tau:e}: {t} vs {expect:?}"
                    );
                }
            }
        }
    }
}

fn meter_scene(position: [f64; 3], direction: [f64; 3], env: Option<f64>, max_depth: u32) -> Scene {
    let env = env
        .map(|r| format!("[[light]]\ntype = \"environment\"\nradiance = {r}\n"))
        .unwrap_or_default();
    scene(&format!(
        r#"
        [integrator]
        type = "path"
        max_depth = {max_depth}
        [camera]
        type = "radiance_meter"
        position = {position:?}
        direction = {direction:?}
        {env}
        "#
    ))
}

fn run(s: &Scene, spp: u32, seed: u64) -> (RenderOutput, [f64; 3], [f64; 3]) {
    let out = render(
        s,
        &RenderOptions {
            spp,
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(out.nonfinite, 0, "non-finite samples");
    let (m, _) = out.film.mean(0, 0);
    let se = out.film.std_error(0, 0);
    (out, m.to_array(), se.to_array())
}

#[test]
fn free_flight_emission_from_tau_1e_minus_6_to_1e5() {
    // The meter looking through an emissive absorbing slab sees Le·(1 − e^−τ).
    let le = Rgb::new(1.0, 2.0, 3.0);
    let spp = 4000;
    for (i, &tau) in TAUS.iter().enumerate() {
        let k = -(-tau).exp_m1();
        let expect = [k, 2.0 * k, 3.0 * k];
        let sig = Rgb::splat(tau);
        for (name, m) in [
            ("homogeneous", cube(sig, Rgb::ZERO, le, Phase::default())),
            (
                "grid",
                block(sig, Rgb::ZERO, GridEmission::Constant(le), Phase::default()),
            ),
        ] {
            let mut s = meter_scene([-0.5, 0.5, 0.5], [1.0, 0.0, 0.0], None, 128);
            s.media = vec![m];
            let (out, mean, se) = run(&s, spp, 40 + i as u64);
            let what = format!("{name} emissive slab τ={tau:e}");
            check(&what, mean, tol(se, expect, le.to_array(), spp), expect);
            if tau >= 1e3 && name == "homogeneous" {
                // Every flight is absorbed at its first (real) collision, scoring exactly Le.
                assert_eq!(mean, le.to_array(), "{what}: a thick slab shows exactly Le");
            }
            // No walk that crawls through the thick slab: a handful of tentative collisions
            // per sample (the grid's one-voxel ramps at the faces cost a few hundred at most).
            let per = out.stats.collisions as f64 / spp as f64;
            assert!(
                per < 2000.0,
                "{what}: {per} tentative collisions per sample"
            );
        }
    }
}

#[test]
fn albedo_0_to_1_and_g_999() {
    // An infinite medium emitting Le with any albedo a < 1 has L = Le everywhere
    // (σt·L = σa·Le + σs·L), whatever the phase function.
    let le = Rgb::new(0.5, 1.0, 2.0);
    for (i, (albedo, g, spp)) in [
        (0.0, 0.999, 2000),
        (0.5, -0.999, 4000),
        (0.999, 0.999, 800),
        (0.999, -0.999, 800),
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = meter_scene([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], None, 1_000_000);
        s.media = vec![Medium::Homogeneous(Homogeneous {
            shape: Shape::Everywhere,
            coeffs: Coefficients {
                sigma_a: Rgb::splat(2.0 * (1.0 - albedo)),
                sigma_s: Rgb::splat(2.0 * albedo),
                emission: le,
            },
            phase: Phase::HenyeyGreenstein(Hg::new(g).unwrap()),
        })];
        let (_, mean, se) = run(&s, spp, 60 + i as u64);
        check(
            &format!("infinite medium a={albedo} g={g}"),
            mean,
            se,
            le.to_array(),
        );
    }
    // Albedo 1 without absorption under a unit environment: the furnace, L = 1, camera outside
    // and inside, homogeneous and grid, g = ±0.999.
    for (i, g) in [0.999, -0.999].into_iter().enumerate() {
        let phase = Phase::HenyeyGreenstein(Hg::new(g).unwrap());
        for (j, pos) in [[-0.5, 0.5, 0.5], [0.5, 0.4, 0.6]].into_iter().enumerate() {
            for (name, m) in [
                (
                    "homogeneous",
                    cube(Rgb::ZERO, Rgb::new(1.0, 4.0, 10.0), Rgb::ZERO, phase),
                ),
                (
                    "grid",
                    block(
                        Rgb::ZERO,
                        Rgb::new(1.0, 4.0, 10.0),
                        GridEmission::None,
                        phase,
                    ),
                ),
            ] {
                let mut s = meter_scene(pos, [1.0, 0.2, 0.1], Some(1.0), 100_000);
                s.media = vec![m];
                let (_, mean, se) = run(&s, 1500, 80 + (4 * i + 2 * j) as u64);
                check(
                    &format!("furnace {name} g={g} at {pos:?}"),
                    mean,
                    se,
                    [1.0; 3],
                );
            }
        }
    }
}

/// ∫ f(μ) dμ over [−1, 1] for a lobe peaked at μ = ±1: Simpson in s = ln(1 ∓ μ), which spreads
/// the peak of width (1 − |g|)² over many nodes, on both halves.
fn integrate_mu(f: impl Fn(f64) -> f64) -> f64 {
    let half = |sign: f64| {
        // μ = sign·(1 − e^s), s from ln(1e-16) to ln(1).
        let (a, b) = ((1e-16f64).ln(), 0.0);
        let n = 40_000;
        let h = (b - a) / n as f64;
        let mut sum = 0.0;
        for k in 0..=n {
            let s = a + h * k as f64;
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let e = s.exp();
            sum += w * f(sign * (1.0 - e)) * e;
        }
        sum * h / 3.0
    };
    half(1.0) + half(-1.0)
}

#[test]
fn henyey_greenstein_at_g_999_is_normalised_with_mean_cosine_g() {
    let wo = Vec3::new(0.3, -0.4, 0.866).normalize();
    let frame = brume::math::Frame::from_z(-wo);
    for g in [0.999, -0.999, 0.9999, -0.9999] {
        let hg = Hg::new(g).unwrap();
        let phase = Phase::HenyeyGreenstein(hg);
        // p as a function of μ = cos θ between −wo (the forward direction) and wi.
        let p = |mu: f64| {
            let s = (1.0 - mu * mu).max(0.0).sqrt();
            phase.eval(wo, frame.to_world(Vec3::new(s, 0.0, mu)).normalize())
        };
        let norm = 2.0 * std::f64::consts::PI * integrate_mu(p);
        let mean = 2.0 * std::f64::consts::PI * integrate_mu(|mu| mu * p(mu));
        assert!((norm - 1.0).abs() < 1e-6, "g={g}: ∫p = {norm}");
        assert!((mean - g).abs() < 1e-6, "g={g}: mean cosine {mean}");
        assert!((phase.mean_cosine() - g).abs() < 1e-12);
        // Peak values in closed form; both finite and positive.
        let fwd = phase.eval(wo, -wo);
        let back = phase.eval(wo, wo);
        let inv4pi = 0.25 / std::f64::consts::PI;
        assert!((fwd / (inv4pi * (1.0 + g) / ((1.0 - g) * (1.0 - g))) - 1.0).abs() < 1e-9);
        assert!((back / (inv4pi * (1.0 - g) / ((1.0 + g) * (1.0 + g))) - 1.0).abs() < 1e-9);
        // Sampling: mean cosine of samples within 5σ of g, every sample finite with pdf = eval.
        let n = 100_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        let mut smp = Sampler::from_seed(7);
        for _ in 0..n {
            let s = phase.sample(wo, smp.next_2d()).expect("a sample");
            let mu = -s.wi.dot(wo);
            assert!(mu.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
            s1 += mu;
            s2 += mu * mu;
        }
        let m = s1 / n as f64;
        let se = ((s2 / n as f64 - m * m) / (n as f64 - 1.0)).sqrt();
        assert!(
            (m - g).abs() <= 5.0 * se,
            "g={g}: sampled mean cosine {m} ± {se}"
        );
        // The extreme random numbers: straight back, straight ahead, and around.
        for u0 in [0.0, 1e-300, 0.5, 1.0 - f64::EPSILON, 1.0] {
            for u1 in [0.0, 0.999_999] {
                let s = phase
                    .sample(wo, (u0, u1))
                    .expect("a sample at the extremes");
                assert!(
                    (s.wi.length() - 1.0).abs() < 1e-9,
                    "g={g} u=({u0},{u1}): {:?}",
                    s.wi
                );
                let e = phase.eval(wo, s.wi);
                assert!(s.pdf.is_finite() && s.pdf > 0.0 && (s.pdf - e).abs() <= 1e-6 * e);
            }
        }
    }
}

#[test]
fn zero_coefficients_and_zero_majorants_give_no_nan() {
    // σt = σmaj = 0 everywhere (homogeneous and an all-zero stored grid): T = 1 exactly.
    let zero_grid = {
        let mut b = GridBuilder::new("z", 0.0, Transform::uniform(1.0 / 16.0, Vec3::ZERO));
        b.set_leaf(IVec3::ZERO, &[0.0; 512]);
        b.set_leaf(IVec3::new(8, 0, 0), &[0.0; 512]);
        Arc::new(b.build(Storage::F32))
    };
    let media = [
        [cube(Rgb::ZERO, Rgb::ZERO, Rgb::ONE, Phase::default())],
        [Medium::Grid(GridMedium::new(
            zero_grid,
            RangeParams::default(),
            Rgb::ONE,
            Rgb::ONE,
            GridEmission::Constant(Rgb::ONE),
            Phase::default(),
        ))],
    ];
    for m in &media {
        for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
            let opts = TransmittanceOptions {
                estimator: est,
                closed_form: false,
                ..Default::default()
            };
            let (mean, se) = estimate(m, &opts, 200, 5);
            assert_eq!((mean, se), ([1.0; 3], [0.0; 3]), "{est:?}");
        }
        let mut s = meter_scene([-0.5, 0.5, 0.5], [1.0, 0.0, 0.0], Some(0.7), 128);
        s.media = m.to_vec();
        let (_, mean, se) = run(&s, 500, 9);
        // Exact up to the film's summation rounding.
        for c in 0..3 {
            assert!(
                (mean[c] - 0.7).abs() < 1e-12 && se[c] < 1e-7,
                "{mean:?} ± {se:?}"
            );
        }
    }
    // One channel empty: σa = (s, 0, 1e-6) in an emissive slab, s = 2 and 1e5 (underflow in
    // one channel next to an empty one): Le·(1 − e^−σa) per channel, with the empty channel
    // exactly 0 although it is the hero of a third of the samples.
    for (i, s0) in [2.0, 1e5].into_iter().enumerate() {
        let sa = Rgb::new(s0, 0.0, 1e-6);
        for (name, m) in [
            (
                "homogeneous",
                cube(sa, Rgb::ZERO, Rgb::ONE, Phase::default()),
            ),
            (
                "grid",
                block(
                    sa,
                    Rgb::ZERO,
                    GridEmission::Constant(Rgb::ONE),
                    Phase::default(),
                ),
            ),
        ] {
            let mut s = meter_scene([-0.5, 0.5, 0.5], [1.0, 0.0, 0.0], None, 128);
            s.media = vec![m];
            let spp = 20_000;
            let (_, mean, se) = run(&s, spp, 11 + i as u64);
            let expect = [-(-s0).exp_m1(), 0.0, -(-1e-6f64).exp_m1()];
            let what = format!("{name} chromatic zero, σa = {sa}");
            check(&what, mean, tol(se, expect, [1.0; 3], spp), expect);
            assert_eq!(mean[1], 0.0, "{what}");
        }
    }
}

#[test]
fn black_environment_texels_have_zero_pdf_and_give_no_nan() {
    // Top half of the sky 1, bottom half 0: irradiance on a surface facing up is π, facing down
    // 0, facing sideways π/2 — the sampler never picks a black texel (pdf 0 there), and
    // BSDF-sampled directions into black texels carry zero MIS weight, never 0/0.
    let w = 8;
    let texels: Vec<Rgb> = (0..w * 4)
        .map(|i| if i / w < 2 { Rgb::ONE } else { Rgb::ZERO })
        .collect();
    let env = Light::Environment(Environment {
        radiance: Rgb::ONE,
        map: Some(std::sync::Arc::new(EnvMap::new(w, 4, texels).unwrap())),
    });
    for (n, expect) in [
        ([0.0, 1.0, 0.0], std::f64::consts::PI),
        ([0.0, -1.0, 0.0], 0.0),
        ([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2),
    ] {
        let mut s = scene(&format!(
            "[integrator]\ntype = \"path\"\n[camera]\ntype = \"irradiance_meter\"\nposition = [0, 0, 0]\nnormal = {n:?}\n[[light]]\ntype = \"environment\"\n"
        ));
        s.lights = vec![env.clone()];
        let (_, mean, se) = run(&s, 20_000, 3);
        check(
            &format!("half-black sky, normal {n:?}"),
            mean,
            se,
            [expect; 3],
        );
    }
    // A scattering cube under the same sky: finite everywhere (alpha included), no NaN samples.
    let mut s = meter_scene([-0.5, 0.5, 0.5], [1.0, 0.1, 0.0], Some(1.0), 1000);
    s.lights = vec![env];
    s.media = vec![cube(
        Rgb::splat(0.1),
        Rgb::splat(5.0),
        Rgb::ZERO,
        Phase::HenyeyGreenstein(Hg::new(-0.999).unwrap()),
    )];
    let (out, mean, _) = run(&s, 2000, 4);
    assert!(mean.iter().all(|v| v.is_finite() && *v >= 0.0));
    let (_, alpha) = out.film.mean(0, 0);
    assert!(alpha.is_finite());
}
