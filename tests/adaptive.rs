//! Adaptive sampling: with the same sample budget, spending passes on the pixels with the
//! highest estimated error lowers the true RMSE of a scene with large empty regions; every pixel
//! keeps the floor of 16 samples, and the budget is spent exactly.
//!
//! Equal *samples* and equal modelled *work* (camera samples and medium lookups, the cost the
//! allocation uses) are the comparisons a test can make without a clock; the measured time
//! ratios on the bundled scenes are in the benchmark report.

mod common;
use brume::render::{render, RenderOptions};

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
    let s = common::scenes::lit_sphere(None);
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
    // At equal work, too. Time cannot be asserted, but for an unbiased estimator MSE × work is
    // constant along a ladder, and work is measured without a clock as the render loop models it
    // (4 per camera sample plus one per medium lookup; adaptive pixels behind the medium cost more).
    let work = |o: &brume::render::RenderOutput| 4.0 * o.samples as f64 + o.stats.lookups as f64;
    let (wu, wa) = (work(&uniform), work(&adaptive));
    eprintln!(
        "work: uniform {wu:.3e}, adaptive {wa:.3e}; MSE × work ratio {:.2}",
        ma * wa / (mu * wu)
    );
    assert!(
        wa > wu,
        "adaptive samples should land on the (costlier) medium"
    );
    assert!(
        ma * wa < 0.5 * mu * wu,
        "at equal work adaptive MSE would be {:.3e} vs uniform {mu:.3e}",
        ma * wa / wu
    );
}
