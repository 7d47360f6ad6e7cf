//! The kernels of tracking through the bundled smoke (`scenes/smoke.toml`, a 40×80×40 OpenVDB
//! plume with brick majorants), timed per tentative collision so a traversal or lookup
//! regression shows: free-flight sampling to the first real collision, ratio-tracking
//! transmittance, the lazy majorant walk alone (per ray and per segment), and trilinear density
//! lookups (random and along rays). Small and quick (about half a minute):
//! `cargo bench --bench kernels`.
//!
//! Throughput: the free-flight and transmittance groups count *tentative collisions*, measured
//! once before timing with the same rays and seed (the count of one pass; the timed passes draw
//! other random numbers, so it is the expected count to within a percent or so).

use brume::grid::Storage;
use brume::math::{Ray, Vec3};
use brume::medium::Segment;
use brume::sampler::{mix64, Sampler};
use brume::scene::Scene;
use brume::tracking::{free_flight, transmittance, Depth, Estimator, Media, TransmittanceOptions};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;
use std::path::Path;
use std::time::Duration;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = mix64(s);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Rays from a sphere of radius 2 around the plume's centre towards points inside it.
fn rays(n: usize) -> Vec<Ray> {
    let centre = Vec3::new(0.625, 1.25, 0.625);
    let mut u = uniform(29);
    (0..n)
        .map(|_| {
            let z: f64 = 2.0 * u() - 1.0;
            let phi = std::f64::consts::TAU * u();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let o = centre + Vec3::new(r * phi.cos(), r * phi.sin(), z) * 2.0;
            let target = centre + Vec3::new(u() - 0.5, 2.0 * u() - 1.0, u() - 0.5) * 0.8;
            Ray::new(o, target - o)
        })
        .collect()
}

/// One free flight per ray to its first real collision (probability σt/σmaj at each tentative
/// one, as the path tracer's scatter-or-absorb choice); returns the tentative collisions seen.
fn flights<M: Media + ?Sized>(
    media: &M,
    rays: &[Ray],
    sampler: &mut Sampler,
    segs: &mut Vec<Segment>,
) -> u64 {
    let mut n = 0u64;
    for r in rays {
        free_flight(media, r, 4.0, 0, sampler, segs, |c, s| {
            n += 1;
            let st = c.props.sigma_a.x + c.props.sigma_s.x;
            s.next_f64() * c.sigma_maj.x >= st
        });
    }
    n
}

/// Tentative collisions of a flight that never stops (what ratio tracking visits, in
/// expectation, with the same majorants).
fn crossings<M: Media + ?Sized>(
    media: &M,
    rays: &[Ray],
    sampler: &mut Sampler,
    segs: &mut Vec<Segment>,
) -> u64 {
    let mut n = 0u64;
    for r in rays {
        free_flight(media, r, 4.0, 0, sampler, segs, |_, _| {
            n += 1;
            true
        });
    }
    n
}

fn tracking(c: &mut Criterion) {
    let scene = Scene::load(&root().join("scenes/smoke.toml")).expect("scenes/smoke.toml loads");
    let media = scene.media.as_slice();
    let rays = rays(1024);
    let mut segs = Vec::new();

    let mut g = c.benchmark_group("smoke");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));

    let n = flights(media, &rays, &mut Sampler::from_seed(1), &mut segs);
    g.throughput(Throughput::Elements(n));
    g.bench_function("free_flight/per-tentative-collision", |b| {
        let mut s = Sampler::from_seed(1);
        b.iter(|| flights(media, &rays, &mut s, &mut segs))
    });

    let n = crossings(media, &rays, &mut Sampler::from_seed(2), &mut segs);
    g.throughput(Throughput::Elements(n));
    let opts = TransmittanceOptions {
        estimator: Estimator::Ratio,
        ..TransmittanceOptions::default()
    };
    g.bench_function("transmittance-ratio/per-tentative-collision", |b| {
        let mut s = Sampler::from_seed(2);
        b.iter(|| {
            rays.iter()
                .map(|r| transmittance(media, r, 4.0, &opts, &mut s, &mut segs).x)
                .sum::<f64>()
        })
    });

    let mut count = 0u64;
    for r in &rays {
        media.walk_majorants(r, 0.0, 4.0, Depth::Cells, &mut segs, |_| {
            count += 1;
            true
        });
    }
    g.throughput(Throughput::Elements(count));
    g.bench_function("majorant-walk/per-segment", |b| {
        b.iter(|| {
            let mut sum = 0.0f64;
            for r in &rays {
                media.walk_majorants(r, 0.0, 4.0, Depth::Cells, &mut segs, |s| {
                    sum += s.sigma_maj.x * (s.t1 - s.t0);
                    true
                });
            }
            sum
        })
    });
    g.finish();
}

fn lookups(c: &mut Criterion) {
    let grid = brume::vdb::load_grid(
        &root().join("scenes/data/smoke_plume.vdb"),
        "density",
        Storage::F32,
    )
    .expect("the smoke plume loads");
    let (lo, hi) = grid.index_bbox().expect("the plume is not empty");
    let (lo, size) = (lo.as_dvec3(), (hi - lo).as_dvec3());
    let mut u = uniform(5);
    let mut point = move || lo + size * DVec3::new(u(), u(), u());
    const N: usize = 1 << 14;
    let random: Vec<DVec3> = (0..N).map(|_| point()).collect();
    let starts: Vec<(DVec3, DVec3)> = (0..N / 64)
        .map(|_| {
            let (a, b) = (point(), point());
            (a, (b - a).normalize_or_zero() * 0.5)
        })
        .collect();

    let mut g = c.benchmark_group("smoke-trilinear");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(N as u64));
    g.bench_function("random", |b| {
        b.iter(|| random.iter().map(|p| grid.sample_index(*p)).sum::<f32>())
    });
    g.bench_function("along-rays", |b| {
        b.iter(|| {
            let mut acc = 0.0f32;
            for (s, d) in &starts {
                for k in 0..64 {
                    acc += grid.sample_index(*s + *d * k as f64);
                }
            }
            acc
        })
    });
    g.finish();
}

criterion_group!(benches, tracking, lookups);
criterion_main!(benches);
