//! Is adaptive sampling's bias visible? Renders a scene (at the benchmark's 1/4 resolution)
//! `R` times at 128 spp with different seeds, uniform and adaptive, averages each set and
//! compares the average with the benchmark's 1024-spp reference (cached in `REFS`, made if
//! missing). For an unbiased renderer the average's mean squared difference is the noise
//! expected from R runs plus the reference's own variance; the excess estimates bias².
//!
//! `cargo run --release --example adaptive_bias -- scenes/smoke.toml 16 bench-out/refs`

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume_bench::reference::{compare, reference};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(file), Some(reps), Some(refs)) = (args.get(1), args.get(2), args.get(3)) else {
        return Err("usage: adaptive_bias SCENE.toml RUNS REFS_DIR".into());
    };
    let (path, reps): (&std::path::Path, u64) = (file.as_ref(), reps.parse()?);
    let text = std::fs::read_to_string(path)?;
    let mut scene = Scene::from_str(&text, path)?;
    let size = (
        (scene.width / 4).max(scene.width.min(16)),
        (scene.height / 4).max(scene.height.min(16)),
    );
    (scene.width, scene.height) = size;
    let r = reference(refs.as_ref(), &text, path, size, 1024, None)?;
    let pixels = (size.0 * size.1) as usize;
    let ref_var = r.variance.iter().sum::<f64>() / pixels as f64;
    for adaptive in [false, true] {
        let mut avg = vec![[0.0f64; 3]; pixels];
        let mut mse_single = 0.0;
        for k in 0..reps {
            let opts = RenderOptions {
                spp: 128,
                seed: 1000 + k,
                adaptive,
                ..Default::default()
            };
            let out = render(&scene, &opts)?;
            mse_single += compare(&out.film, &r)?.mse_raw / reps as f64;
            for (i, a) in avg.iter_mut().enumerate() {
                let m = out.film.mean(i as u32 % size.0, i as u32 / size.0).0;
                for (c, v) in [m.x, m.y, m.z].into_iter().enumerate() {
                    a[c] += v / reps as f64;
                }
            }
        }
        let (mut d2, mut diff, mut total) = (0.0, 0.0, 0.0);
        for (a, q) in avg.iter().zip(&r.mean) {
            for c in 0..3 {
                d2 += (a[c] - q[c]).powi(2) / (3 * pixels) as f64;
                diff += a[c] - q[c];
                total += q[c];
            }
        }
        let expected = mse_single / reps as f64 + ref_var;
        println!(
            "{} {}: {reps} runs; mean of the image {:+.3} % off the reference; mean squared \
             difference of the average {d2:.3e}, noise alone {expected:.3e}; bias² ≈ {:.2e} \
             ({:+.1} % of one run's MSE {mse_single:.3e})",
            path.display(),
            if adaptive { "adaptive" } else { "uniform" },
            100.0 * diff / total,
            d2 - expected,
            100.0 * (d2 - expected) / mse_single,
        );
    }
    Ok(())
}
