//! Adaptive sampling: with the same sample budget, spending passes on the pixels with the
//! highest estimated error lowers the true RMSE of a scene with large empty regions; every pixel
//! keeps the floor of 16 samples, and the budget is spent exactly.
//!
//! Equal *samples* is the comparison a test can make without timing; the time ratio on the
//! bundled scenes is reported in the notes and the benchmark report.

mod common;
use brume::render::{render, RenderOptions};

fn scene() -> brume::scene::Scene {
    common::scenes::scene(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "perspective"
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 40
        [film]
        resolution = [32, 32]
        [[light]]
        type = "directional"
        direction = [-1, -0.4, -0.5]
        irradiance = 3.0
        [[medium]]
        type = "homogeneous"
        shape = { type = "sphere", center = [0.3, 0.1, 0], radius = 0.7 }
        sigma_s = [2.0, 3.0, 4.0]
        sigma_a = 0.2
        phase = { type = "hg", g = 0.6 }
        "#,
    )
}

fn true_mse(f: &brume::film::Film, reference: &brume::film::Film) -> f64 {
    let mut s = 0.0;
    for y in 0..f.height {
        for x in 0..f.width {
            let d = f.mean(x, y).0 - reference.mean(x, y).0;
            s += d.length_squared() - reference.batch_std_error(x, y).length_squared();
        }
    }
    s / (f.width * f.height) as f64
}

#[test]
fn adaptive_beats_uniform_at_equal_samples_and_keeps_the_floor_and_budget() {
    let s = scene();
    let reference = render(
        &s,
        &RenderOptions {
            spp: 8192,
            seed: 77,
            ..Default::default()
        },
    )
    .unwrap()
    .film;
    let uniform = render(
        &s,
        &RenderOptions {
            spp: 48,
            seed: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let adaptive = render(
        &s,
        &RenderOptions {
            spp: 48,
            seed: 1,
            adaptive: true,
            ..Default::default()
        },
    )
    .unwrap();
    let count = |f: &brume::film::Film| {
        let mut total = 0u64;
        let mut min = u32::MAX;
        for y in 0..f.height {
            for x in 0..f.width {
                let n = f.sum(x, y).n;
                total += n as u64;
                min = min.min(n);
            }
        }
        (total, min)
    };
    let (tu, _) = count(&uniform.film);
    let (ta, min_a) = count(&adaptive.film);
    assert_eq!(tu, ta, "same sample budget");
    assert!(min_a >= 16, "floor {min_a}");
    let (mu, ma) = (
        true_mse(&uniform.film, &reference),
        true_mse(&adaptive.film, &reference),
    );
    eprintln!(
        "true MSE at 48 spp: uniform {mu:.3e}, adaptive {ma:.3e} (ratio {:.2})",
        ma / mu
    );
    assert!(ma < mu, "adaptive MSE {ma} vs uniform {mu}");
}
