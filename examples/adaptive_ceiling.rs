//! How much any per-pixel sample allocation could gain on a scene: the Neyman bound.
//!
//! Renders every pixel of the scene (at the benchmark's 1/4 resolution) `N` times on one thread,
//! timing each pixel and counting its medium lookups, and estimates each pixel's per-sample
//! variance. With nᵢ ∝ √(vᵢ/cᵢ) (the best allocation for the error Σ vᵢ/nᵢ at the cost Σ cᵢnᵢ),
//! MSE × time falls by the factor (Σ √(vᵢcᵢ))² / (Σ vᵢ · Σ cᵢ) against uniform sampling; the
//! RMSE at equal time falls by its square root. Printed for the absolute and the relative
//! (per-pixel) error, with cᵢ the measured time and with the render loop's lookup cost model.
//!
//! `cargo run --release --example adaptive_ceiling -- scenes/smoke.toml 256`

use brume::render::pixel_sample;
use brume::scene::Scene;
use std::time::Instant;

struct Pixel {
    var_abs: f64,
    var_rel: f64,
    seconds: f64,
    lookups: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(file), n) = (
        args.get(1),
        args.get(2).and_then(|s| s.parse().ok()).unwrap_or(256u32),
    ) else {
        eprintln!("usage: adaptive_ceiling SCENE.toml [SAMPLES_PER_PIXEL]");
        std::process::exit(2);
    };
    let path = std::path::Path::new(file);
    let mut scene = match Scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    scene.width = (scene.width / 4).max(scene.width.min(16));
    scene.height = (scene.height / 4).max(scene.height.min(16));
    let mut pixels = Vec::new();
    let mut scratch = brume::render::SampleScene::default();
    for y in 0..scene.height {
        for x in 0..scene.width {
            let l0 = brume::stats::thread_lookups();
            let t0 = Instant::now();
            let (mut s1, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
            for s in 0..n {
                let v = pixel_sample(&scene, &mut scratch, 7, x, y, s, n);
                for (k, c) in [v.rgb.x, v.rgb.y, v.rgb.z].into_iter().enumerate() {
                    s1[k] += c;
                    s2[k] += c * c;
                }
            }
            let nf = n as f64;
            let (mut var, mut mean2) = (0.0, 0.0);
            for k in 0..3 {
                let m = s1[k] / nf;
                var += (s2[k] / nf - m * m).max(0.0) * nf / (nf - 1.0);
                mean2 += m * m;
            }
            pixels.push(Pixel {
                var_abs: var,
                var_rel: var / (mean2 + 1e-4),
                seconds: t0.elapsed().as_secs_f64() / nf,
                lookups: (brume::stats::thread_lookups() - l0) as f64 / nf,
            });
        }
    }
    // MSE × time of nᵢ ∝ √(vᵢ/ĉᵢ) (ĉ the cost the allocation believes) over uniform's.
    let gain = |v: fn(&Pixel) -> f64, believed: &dyn Fn(&Pixel) -> f64| {
        let (mut e, mut t, mut eu, mut tu) = (0.0, 0.0, 0.0, 0.0);
        for p in &pixels {
            let ni = (v(p) / believed(p)).sqrt().max(1e-12);
            e += v(p) / ni;
            t += p.seconds * ni;
            eu += v(p);
            tu += p.seconds;
        }
        e * t / (eu * tu)
    };
    let model = |p: &Pixel| 4.0 + p.lookups;
    let time = |p: &Pixel| p.seconds;
    println!(
        "{file} {}×{}, {n} spp: best MSE×time ÷ uniform's (RMSE ratio at equal time in brackets)",
        scene.width, scene.height
    );
    for (name, v) in [
        ("absolute", (|p: &Pixel| p.var_abs) as fn(&Pixel) -> f64),
        ("relative", |p: &Pixel| p.var_rel),
    ] {
        let (g_time, g_model) = (gain(v, &time), gain(v, &model));
        println!(
            "  {name} error: measured cost {g_time:.3} ({:.3}), lookup model {g_model:.3} ({:.3})",
            g_time.sqrt(),
            g_model.sqrt()
        );
    }
}
