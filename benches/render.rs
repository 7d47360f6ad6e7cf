//! One pass (1 spp) of each bundled scene at low resolution.

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;

fn passes(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut group = c.benchmark_group("pass");
    group.sample_size(10);
    for name in ["glow"] {
        let mut scene = Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
        scene.width = 160;
        scene.height = 120;
        let opts = RenderOptions {
            spp: 1,
            ..Default::default()
        };
        group.bench_function(name, |b| b.iter(|| render(&scene, &opts).unwrap().spp));
    }
    group.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
