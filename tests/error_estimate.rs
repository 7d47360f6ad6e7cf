//! The per-pixel error estimate (interleaved sample batches) against the true error from a
//! converged reference, its 1/√spp fall, and `target_error` stopping.

mod common;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;

/// (true MSE against the reference minus the reference's own noise, estimated MSE).
fn mse_with(
    scene: &Scene,
    reference: &brume::film::Film,
    spp: u32,
    seed: u64,
    adaptive: bool,
) -> (f64, f64) {
    let f = render(
        scene,
        &RenderOptions {
            spp,
            seed,
            adaptive,
            ..Default::default()
        },
    )
    .unwrap()
    .film;
    let (mut truth, mut est) = (0.0, 0.0);
    let n = (f.width * f.height * 3) as f64;
    for y in 0..f.height {
        for x in 0..f.width {
            let d = f.mean(x, y).0 - reference.mean(x, y).0;
            let r = reference.batch_std_error(x, y);
            let se = f.batch_std_error(x, y);
            truth += d.length_squared() - r.length_squared();
            est += se.length_squared();
        }
    }
    (truth / n, est / n)
}

#[test]
fn estimated_error_matches_the_true_error_and_falls_as_one_over_root_spp() {
    let s = common::scenes::lit_sphere(Some("[0.1, 0.15, 0.25]"));
    let reference = render(
        &s,
        &RenderOptions {
            spp: 4096,
            seed: 99,
            ..Default::default()
        },
    )
    .unwrap()
    .film;
    // Each ratio is pooled over four renders (sums of true and of estimated MSE). One render's
    // ratio scatters by about ±0.1 here: over 8 seeds at 64 spp it ranged 0.99–1.30 (measured on
    // two versions of the sampler), because a few silhouette pixels carry much of the error;
    // pooled over the 8 it was 1.11 for both.
    let pooled = |spp: u32, seed0: u64, adaptive: bool| {
        (0..4u64).fold((0.0, 0.0), |(t, e), k| {
            let (tk, ek) = mse_with(&s, &reference, spp, seed0 + k, adaptive);
            (t + tk, e + ek)
        })
    };
    let (t64, e64) = pooled(64, 1, false);
    let (t256, e256) = pooled(256, 11, false);
    // ±25 % on the RMSE (the issue's bound). The stratified numbers make the batch estimate
    // read a little high (a batch is not stratified on its own).
    for (spp, t, e) in [(64, t64, e64), (256, t256, e256)] {
        let ratio = (e / t).sqrt();
        eprintln!("uniform {spp} spp: estimated RMSE / true RMSE = {ratio:.3}");
        assert!(
            (0.75..=1.25).contains(&ratio),
            "{spp} spp: estimated RMSE / true RMSE = {ratio}"
        );
    }
    // 4× the samples halves the RMSE.
    let fall = (e64 / e256).sqrt();
    assert!((1.6..=2.5).contains(&fall), "RMSE(64)/RMSE(256) = {fall}");
    // Adaptive renders carry the same estimate, with per-pixel sample counts; it holds there
    // too (selection makes it read a little low: pixels that look converged are sampled less).
    for (spp, seed0) in [(64, 21), (256, 31)] {
        let (t, e) = pooled(spp, seed0, true);
        let ratio = (e / t).sqrt();
        eprintln!("adaptive {spp} spp: estimated RMSE / true RMSE = {ratio:.3}");
        assert!(
            (0.75..=1.25).contains(&ratio),
            "adaptive {spp} spp: estimated RMSE / true RMSE = {ratio}"
        );
    }
}

#[test]
fn target_error_stops_once_the_estimate_is_met() {
    let s = common::scenes::lit_sphere(Some("[0.1, 0.15, 0.25]"));
    let opts = RenderOptions {
        spp: 100_000,
        seed: 3,
        target_error: Some(0.05),
        ..Default::default()
    };
    let out = render(&s, &opts).unwrap();
    assert!(out.reached_target);
    assert!(out.spp < 100_000 && out.spp >= 16, "{}", out.spp);
    // Judged over the pixels that see the sphere (the background has no error to dilute it).
    let e = out.film.error_summary();
    assert!(e.medium_pixels > 0 && e.rel_rmse_medium <= 0.05, "{e:?}");
    assert_eq!(brume::render::target_estimate(&out.film), e.rel_rmse_medium);
    // Adaptive sampling stops on the same estimate, after fewer samples than uniform passes
    // needed (they go where the error is), without overshooting far past the target.
    let ad = render(
        &s,
        &RenderOptions {
            adaptive: true,
            ..opts
        },
    )
    .unwrap();
    let est = brume::render::target_estimate(&ad.film);
    eprintln!(
        "target 0.05: uniform {} samples (estimate {:.4}), adaptive {} samples (estimate {est:.4})",
        out.samples,
        brume::render::target_estimate(&out.film),
        ad.samples
    );
    assert!(ad.reached_target && est <= 0.05, "{est}");
    assert!(
        ad.samples < out.samples,
        "{} vs {}",
        ad.samples,
        out.samples
    );
    assert!(est > 0.04, "overshot the target: {est}");
}

/// With a target, adaptive passes share the samples still needed by each pixel's variance:
/// the shares were once taken of the cap (spp × pixels), far beyond the target, so every pixel
/// stayed below its share and all grew alike (both spheres here got 3066 samples per pixel).
#[test]
fn adaptive_with_a_target_gives_the_noisier_pixels_more_samples() {
    let s = common::scenes::scene(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "perspective"
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 40
        [film]
        resolution = [32, 16]
        [[light]]
        type = "directional"
        direction = [0, -0.3, -1]
        irradiance = 3.0
        [[medium]]
        type = "homogeneous"
        shape = { type = "sphere", center = [-1.0, 0, 0], radius = 0.8 }
        sigma_s = 0.3
        sigma_a = 0.0
        [[medium]]
        type = "homogeneous"
        shape = { type = "sphere", center = [1.0, 0, 0], radius = 0.8 }
        sigma_s = 8.0
        sigma_a = 0.1
        "#,
    );
    let out = render(
        &s,
        &RenderOptions {
            spp: 100_000,
            seed: 3,
            target_error: Some(0.05),
            adaptive: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.reached_target);
    let f = &out.film;
    // Per half of the image (one sphere each): mean samples per pixel and mean per-sample
    // relative variance, over the pixels that see the sphere.
    let half = |right: bool| {
        let px: Vec<_> = f
            .pixels()
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                (*i as u32 % f.width >= f.width / 2) == right && p.alpha > 0.05 * p.n as f64
            })
            .map(|(_, p)| p)
            .collect();
        let k = px.len() as f64;
        let n = px.iter().map(|p| p.n as f64).sum::<f64>() / k;
        let v = px
            .iter()
            .map(|p| {
                let var = p.sample_variance().unwrap();
                (var.x + var.y + var.z) / ((p.rgb / p.n as f64).length_squared() + 1e-4)
            })
            .sum::<f64>()
            / k;
        (n, v)
    };
    let (thin, dense) = (half(false), half(true));
    eprintln!("thin sphere (n, v) {thin:?}, dense sphere {dense:?}");
    // The thin sphere is the noisier (most camera rays pass it without scattering).
    assert!(thin.1 > 1.5 * dense.1, "{thin:?} {dense:?}");
    assert!(thin.0 > 1.2 * dense.0, "{thin:?} {dense:?}");
}

/// Heavy tails: every pixel's samples are 0 except, with probability 1/64, a bright value of
/// 64 μ (so the true mean is μ and the per-sample relative variance 63). The image's estimated
/// relative RMSE must match the truth, √(mean over pixels of |mean − μ|²/(|μ|² + 10⁻⁴)), within
/// ±25 % at 64 and 256 samples. Dividing each pixel's error by its *own* mean instead (the
/// estimator before) reads 0.68× the truth at 64 spp: the pixels that caught bright samples have a
/// large error and a large mean, and those that caught none show no error at all.
#[test]
fn relative_error_estimate_holds_under_heavy_tails() {
    use brume::film::{Film, SampleValue};
    use brume::math::Rgb;
    use rand::{Rng, SeedableRng};
    let mu = 0.05;
    for (spp, seed) in [(64u32, 3u64), (256, 4)] {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
        let mut f = Film::new(48, 48);
        let mut truth = 0.0;
        let mut own = 0.0;
        for y in 0..48 {
            for x in 0..48 {
                for _ in 0..spp {
                    let v = if rng.random::<f64>() < 1.0 / 64.0 {
                        64.0 * mu
                    } else {
                        0.0
                    };
                    let value = SampleValue {
                        rgb: Rgb::splat(v),
                        ..Default::default()
                    };
                    f.add(x, y, value);
                }
                let m = f.mean(x, y).0;
                let ref2 = 3.0 * mu * mu;
                truth += (m - Rgb::splat(mu)).length_squared() / (ref2 + 1e-4);
                own += f.batch_std_error(x, y).length_squared() / (m.length_squared() + 1e-4);
            }
        }
        let n = 48.0 * 48.0;
        let (truth, own) = ((truth / n).sqrt(), (own / n).sqrt());
        let est = f.error_summary().rel_rmse;
        eprintln!(
            "{spp} spp: true relative RMSE {truth:.4}, estimate {est:.4} ({:.2}×), own-mean \
             denominator {own:.4} ({:.2}×)",
            est / truth,
            own / truth
        );
        assert!(
            (est / truth - 1.0).abs() < 0.25,
            "{spp} spp: estimate {est} vs true {truth}"
        );
    }
}
