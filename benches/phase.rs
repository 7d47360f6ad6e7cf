//! Henyey–Greenstein sample + eval throughput for g = 0 and g = 0.9.

use brume::math::Vec3;
use brume::phase::{Hg, Phase};
use brume::sampler::Sampler;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};

const BATCH: u64 = 1024;

fn hg_sample_eval(c: &mut Criterion) {
    let mut group = c.benchmark_group("hg_sample_eval");
    group.throughput(Throughput::Elements(BATCH));
    for g in [0.0, 0.9] {
        let phase = match Hg::new(g) {
            Ok(hg) => Phase::HenyeyGreenstein(hg),
            Err(e) => panic!("bench setup: {e}"),
        };
        let wo = Vec3::new(0.3, -0.8, 0.52).normalize();
        let mut rng = Sampler::from_seed(1);
        let us: Vec<(f64, f64)> = (0..BATCH).map(|_| rng.next_2d()).collect();
        group.bench_function(format!("g={g}"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for &u in &us {
                    if let Some(s) = phase.sample(black_box(wo), u) {
                        acc += phase.eval(wo, s.wi) / s.pdf;
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, hg_sample_eval);
criterion_main!(benches);
