//! Transmittance estimators along shadow rays: ratio, residual ratio and delta tracking through a
//! procedural cloud (64³, brick majorants), and the closed form against ratio tracking through a
//! homogeneous box.

use brume::math::{Ray, Vec3};
use brume::medium::Segment;
use brume::sampler::{mix64, Sampler};
use brume::scene::Scene;
use brume::tracking::{transmittance, Estimator, TransmittanceOptions};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

const CLOUD: &str = r#"
[integrator]
type = "path"
[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
[grids.density]
type = "procedural"
field = { type = "cloud", centre = [0, 0, 0], radii = [0.9, 0.6, 0.9], edge = 0.3, amplitude = 0.6, noise = { seed = 3, frequency = 2.0, octaves = 3 } }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [64, 64, 64] }
[[medium]]
type = "grid"
density = "density"
sigma_s = 4.0
sigma_a = 0.5
"#;

const BOX: &str = r#"
[integrator]
type = "path"
[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
[[medium]]
type = "homogeneous"
shape = { type = "box", min = [-1, -1, -1], max = [1, 1, 1] }
sigma_s = 1.5
sigma_a = 0.2
"#;

/// Rays from points on a sphere of radius 2 towards random points near the centre.
fn rays(n: usize) -> Vec<Ray> {
    let mut s = 17u64;
    let mut u = || {
        s = mix64(s);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let z: f64 = 2.0 * u() - 1.0;
            let phi = std::f64::consts::TAU * u();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let o = Vec3::new(r * phi.cos(), r * phi.sin(), z) * 2.0;
            let target = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 0.8;
            Ray::new(o, target - o)
        })
        .collect()
}

fn scene(text: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/tracking.toml");
    Scene::from_str(text, &path).expect("bench scene builds")
}

fn estimators(c: &mut Criterion) {
    let rays = rays(2048);
    let mut g = c.benchmark_group("transmittance");
    g.throughput(Throughput::Elements(rays.len() as u64));
    let cloud = scene(CLOUD);
    let homogeneous = scene(BOX);
    let cases = [
        ("cloud-ratio", &cloud, Estimator::Ratio, false),
        (
            "cloud-residual_ratio",
            &cloud,
            Estimator::ResidualRatio,
            false,
        ),
        ("cloud-delta", &cloud, Estimator::Delta, false),
        ("box-ratio", &homogeneous, Estimator::Ratio, false),
        ("box-closed_form", &homogeneous, Estimator::Ratio, true),
    ];
    for (label, scene, estimator, closed_form) in cases {
        let opts = TransmittanceOptions {
            estimator,
            closed_form,
            ..TransmittanceOptions::default()
        };
        let media = scene.media.as_slice();
        g.bench_function(label, |b| {
            let mut segments: Vec<Segment> = Vec::new();
            let mut sampler = Sampler::from_seed(1);
            b.iter(|| {
                rays.iter()
                    .map(|r| transmittance(media, r, 4.0, &opts, &mut sampler, &mut segments).x)
                    .sum::<f64>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, estimators);
criterion_main!(benches);
