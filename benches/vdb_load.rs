//! Load throughput (MB/s of file bytes) of brume's VDB reader against vdb-rs on the same
//! full-float files (the case vdb-rs reads correctly), plus brume alone on the real-world
//! Houdini smoke (half floats, which vdb-rs cannot read) when `../shared/data/vdb/` exists.

use brume::vdb::VdbFile;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::io::Cursor;
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn bench_pair(c: &mut Criterion, path: &Path, grid: &str) {
    let bytes = std::fs::read(path).unwrap();
    let name = path.file_stem().unwrap().to_string_lossy().to_string();
    let mut g = c.benchmark_group(format!("vdb_load/{name}"));
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("brume", |b| {
        b.iter(|| {
            let f = VdbFile::from_bytes(path, bytes.clone()).unwrap();
            f.read_grid(grid).unwrap().active_voxel_count()
        })
    });
    g.bench_function("vdb-rs", |b| {
        b.iter(|| {
            let mut r = vdb_rs::VdbReader::new(Cursor::new(bytes.as_slice())).unwrap();
            r.read_grid::<f32>(grid).unwrap().tree.root_nodes.len()
        })
    });
    g.finish();
}

fn loads(c: &mut Criterion) {
    bench_pair(
        c,
        &data("tests/data/vdb/modes_float_blosc_mask.vdb"),
        "modes",
    );
    bench_pair(c, &data("tests/data/vdb/modes_float_zip_mask.vdb"), "modes");
    let smoke = data("../shared/data/vdb/openvdb_smoke.vdb");
    if smoke.exists() {
        let bytes = std::fs::read(&smoke).unwrap();
        let mut g = c.benchmark_group("vdb_load/openvdb_smoke_half");
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.sample_size(10);
        g.bench_function("brume", |b| {
            b.iter(|| {
                let f = VdbFile::from_bytes(&smoke, bytes.clone()).unwrap();
                f.read_grid("density").unwrap().active_voxel_count()
            })
        });
        g.finish();
    } else {
        eprintln!("SKIPPED openvdb_smoke: ../shared/data/vdb absent");
    }
}

criterion_group!(benches, loads);
criterion_main!(benches);
