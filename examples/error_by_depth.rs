//! Where a path-traced scene's noise comes from: render it with `max_depth` 1, 2, 4 and as
//! written, and print each render's estimated relative error measured against the full render's
//! brightness, so the rows are comparable: row `d` is the noise of the light that arrives after
//! at most `d` events, and the step from one row to the next is what the further events add
//! (variances add, up to the covariance of the shared first events).
//!
//! `cargo run --release --example error_by_depth -- scenes/fog.toml [SPP] [SEED]`
//!
//! The error is the film's own estimate (batch standard errors, as `brume render` prints),
//! over the pixels whose alpha is above 10⁻³ in the full render (they see a medium or a
//! surface), each pixel's squared standard error divided
//! by its 3×3 neighbourhood's mean brightness² (+10⁻⁴) in the full render.

use brume::film::Film;
use brume::integrator::Integrator;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: error_by_depth SCENE.toml [SPP] [SEED]");
        std::process::exit(2);
    };
    let scene = Scene::load(Path::new(file)).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let Integrator::Path(tracer) = &scene.integrator else {
        eprintln!("{file}: not a path-traced scene");
        std::process::exit(2)
    };
    let spp = args
        .get(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(scene.spp);
    let seed = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(scene.seed);
    let film_at = |depth: u32| -> Film {
        let mut s = scene.clone();
        if let Integrator::Path(t) = &mut s.integrator {
            t.max_depth = depth;
        }
        let opts = RenderOptions {
            spp,
            seed,
            ..Default::default()
        };
        render(&s, &opts).expect("render").film
    };
    let full = film_at(tracer.max_depth);
    let brightness = full.neighbourhood_brightness();
    let alpha: Vec<f64> = (0..full.height)
        .flat_map(|y| (0..full.width).map(move |x| (x, y)))
        .map(|(x, y)| full.mean(x, y).1)
        .collect();
    let error = |f: &Film| -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for y in 0..f.height {
            for x in 0..f.width {
                let i = (y * f.width + x) as usize;
                if alpha[i] > 1e-3 {
                    sum += f.std_error(x, y).length_squared() / (brightness[i] + 1e-4);
                    n += 1;
                }
            }
        }
        (sum / n.max(1) as f64).sqrt()
    };
    println!("{file}: {spp} spp, seed {seed}; error against the full render's brightness");
    for d in [1, 2, 4] {
        if d < tracer.max_depth {
            println!("  max_depth {d:>4}: {:.4}", error(&film_at(d)));
        }
    }
    println!("  max_depth {:>4}: {:.4}", tracer.max_depth, error(&full));
}
