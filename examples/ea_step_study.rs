//! The speed/accuracy trade of emission–absorption ray marching: renders the bundled phantom
//! scene (`scenes/viz_phantom_ea.toml`, shading off) at steps of 2, 1, 0.5, 0.25 and 0.125
//! voxels against a converged reference at 1/64 voxel, and prints the RMS and max pixel error
//! (linear RGB) and the seconds per render. Same seed and spp everywhere, so the jitter pattern
//! per pixel is shared.
//!
//! Run: `cargo run --release --example ea_step_study [-- SPP]` (default 4 spp, 96×72 pixels).

use brume::integrator::Integrator;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;
use std::time::Instant;

fn main() -> brume::Result<()> {
    let spp: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/viz_phantom_ea.toml");
    let mut scene = Scene::load(&path)?;
    scene.width = 96;
    scene.height = 72;
    let opts = RenderOptions {
        spp,
        seed: 7,
        ..Default::default()
    };
    let mut at = |step: f64| -> brume::Result<(Vec<[f32; 4]>, f64)> {
        if let Integrator::RayMarch(r) = &mut scene.integrator {
            r.step = step;
            r.shading = None;
        }
        let t = Instant::now();
        let out = render(&scene, &opts)?;
        Ok((out.film.rgba_f32(), t.elapsed().as_secs_f64()))
    };
    let (reference, ref_secs) = at(1.0 / 64.0)?;
    println!("reference: step 1/64 voxel, {ref_secs:.2} s");
    println!("step (voxels)  RMS error    max error    seconds");
    for step in [2.0, 1.0, 0.5, 0.25, 0.125] {
        let (img, secs) = at(step)?;
        let (mut se, mut mx) = (0.0f64, 0.0f64);
        for (a, b) in img.iter().zip(&reference) {
            for c in 0..3 {
                let e = (a[c] - b[c]) as f64;
                se += e * e;
                mx = mx.max(e.abs());
            }
        }
        let rms = (se / (3 * img.len()) as f64).sqrt();
        println!("{step:>13}  {rms:.3e}    {mx:.3e}    {secs:.3}");
    }
    Ok(())
}
