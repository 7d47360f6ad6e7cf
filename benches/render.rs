//! One pass (1 spp) of each bundled scene at low resolution.

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;

fn passes(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut group = c.benchmark_group("pass");
    group.sample_size(10);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for file in files {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let mut scene = Scene::load(&file).unwrap();
        scene.width = 160;
        scene.height = 120;
        let opts = RenderOptions {
            spp: 1,
            ..Default::default()
        };
        group.bench_function(&name, |b| b.iter(|| render(&scene, &opts).unwrap().spp));
    }
    group.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
