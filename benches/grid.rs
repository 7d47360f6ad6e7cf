//! Grid lookups and DDA throughput: random and coherent trilinear samples, segments per ray.

use brume::grid::procedural::{bake, Bake, Field, Noise};
use brume::grid::{Grid, Storage};
use brume::majorant::{DdaMode, RangeGrid, RangeParams};
use brume::sampler::mix64;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;

fn cloud(storage: Storage) -> Grid {
    let field = Field::Cloud {
        centre: [0.0; 3],
        radii: [0.9, 0.6, 0.9],
        density: 1.0,
        edge: 0.3,
        amplitude: 0.5,
        noise: Noise {
            frequency: 3.0,
            ..Noise::default()
        },
    };
    let b = Bake {
        min: [-1.0; 3],
        max: [1.0; 3],
        resolution: [128; 3],
        storage,
    };
    bake("cloud", &field, &b).unwrap()
}

fn points(n: usize, seed: u64) -> Vec<DVec3> {
    let mut s = seed;
    let mut u = || {
        s = mix64(s);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| DVec3::new(u(), u(), u()) * 130.0 - 1.0)
        .collect()
}

fn lookups(c: &mut Criterion) {
    let mut g = c.benchmark_group("trilinear");
    const N: usize = 1 << 16;
    g.throughput(Throughput::Elements(N as u64));
    for storage in [Storage::F32, Storage::F16] {
        let grid = cloud(storage);
        let random = points(N, 1);
        g.bench_function(format!("random-{storage:?}"), |b| {
            b.iter(|| random.iter().map(|p| grid.sample_index(*p)).sum::<f32>())
        });
        // Coherent: short steps along rays.
        let starts = points(N / 256, 2);
        g.bench_function(format!("coherent-{storage:?}"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for s in &starts {
                    let d = (DVec3::splat(64.0) - *s).normalize() * 0.37;
                    for k in 0..256 {
                        acc += grid.sample_index(*s + d * k as f64);
                    }
                }
                acc
            })
        });
    }
    g.finish();
}

fn dda(c: &mut Criterion) {
    let grid = cloud(Storage::F32);
    let rays: Vec<(DVec3, DVec3)> = points(4096, 3)
        .into_iter()
        .zip(points(4096, 4))
        .map(|(a, b)| (a * 3.0 - 128.0, (b - a).normalize()))
        .collect();
    let mut g = c.benchmark_group("dda");
    g.throughput(Throughput::Elements(rays.len() as u64));
    for (label, mode, merge) in [
        ("hierarchy", DdaMode::Hierarchy, 0.0),
        ("hierarchy-merge", DdaMode::Hierarchy, 0.1),
        ("global", DdaMode::Global, 0.0),
        ("uniform16", DdaMode::Uniform, 0.0),
    ] {
        let rg = RangeGrid::build(
            &grid,
            RangeParams {
                tight: 0.2,
                merge,
                mode,
                ..Default::default()
            },
        );
        g.bench_function(label, |b| {
            b.iter(|| {
                rays.iter()
                    .map(|(o, d)| rg.segments(*o, *d, 0.0, 1e6).count())
                    .sum::<usize>()
            })
        });
    }
    g.bench_function("build", |b| {
        b.iter(|| RangeGrid::build(black_box(&grid), RangeParams::default()).memory_bytes())
    });
    g.finish();
}

criterion_group!(benches, lookups, dda);
criterion_main!(benches);
