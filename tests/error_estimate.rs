//! The per-pixel error estimate (interleaved sample batches) against the true error from a
//! converged reference, its 1/√spp fall, and `target_error` stopping.

mod common;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;

/// (true MSE against the reference minus the reference's own noise, estimated MSE).
fn mse(scene: &Scene, reference: &brume::film::Film, spp: u32, seed: u64) -> (f64, f64) {
    let f = render(
        scene,
        &RenderOptions {
            spp,
            seed,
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
    let (t64, e64) = mse(&s, &reference, 64, 1);
    let (t256, e256) = mse(&s, &reference, 256, 2);
    // ±25 % on the RMSE (the bound; with 1024 pixels × 3 channels the sampling error of
    // either side is a few per cent).
    for (spp, t, e) in [(64, t64, e64), (256, t256, e256)] {
        let ratio = (e / t).sqrt();
        assert!(
            (0.75..=1.25).contains(&ratio),
            "{spp} spp: estimated RMSE / true RMSE = {ratio}"
        );
    }
    // 4× the samples halves the RMSE.
    let fall = (e64 / e256).sqrt();
    assert!((1.6..=2.5).contains(&fall), "RMSE(64)/RMSE(256) = {fall}");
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
    assert!(out.film.error_summary().rel_rmse <= 0.05);
}
