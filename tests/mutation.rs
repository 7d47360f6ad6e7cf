//! Seeded mutation tests: bit flips, byte insertions/deletions and truncations of every bundled
//! scene file and of a small EXR environment map. Every case must end in Ok or an error — never a
//! panic. (The VDB reader has its own, larger mutation test in `vdb_mutation.rs`; the fuzz/
//! folder holds cargo-fuzz targets for the same inputs.)

use brume::scene::Scene;
use rand::{Rng, SeedableRng};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

fn mutate(rng: &mut rand_pcg::Pcg32, bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for _ in 0..rng.random_range(1..4) {
        if b.is_empty() {
            break;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..5) {
            0 => b[i] ^= 1 << rng.random_range(0..8),
            1 => b[i] = rng.random(),
            2 => {
                b.remove(i);
            }
            3 => b.insert(
                i,
                *b"[]{}=\",.#\n0e9-"
                    .get(rng.random_range(0..15))
                    .unwrap_or(&b'x'),
            ),
            _ => b.truncate(i),
        }
    }
    b
}

fn scene_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn mutated_scene_files_never_panic() {
    let mut rng = rand_pcg::Pcg32::seed_from_u64(2024);
    let mut cases = 0;
    for file in scene_files() {
        let text = std::fs::read(&file).unwrap();
        for case in 0..60 {
            let m = mutate(&mut rng, &text);
            let Ok(s) = String::from_utf8(m) else {
                continue;
            };
            // Resolve relative paths next to the real file, so data files are really read.
            let r = catch_unwind(AssertUnwindSafe(|| Scene::from_str(&s, &file).map(|_| ())));
            assert!(
                r.is_ok(),
                "{} case {case} panicked on:\n{s}",
                file.display()
            );
            cases += 1;
        }
    }
    assert!(cases > 300, "{cases}");
}

#[test]
fn mutated_environment_maps_never_panic() {
    let dir = std::env::temp_dir().join(format!("brume-mut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.exr");
    let (w, h) = (8, 4);
    let ch: Vec<f32> = (0..w * h).map(|i| i as f32 * 0.1).collect();
    brume::film::write_exr(
        &brume::film::ExrImage {
            width: w,
            height: h,
            channels: vec![
                ("R".into(), ch.clone()),
                ("G".into(), ch.clone()),
                ("B".into(), ch),
            ],
            attributes: vec![],
        },
        &good,
    )
    .unwrap();
    brume::scene::load_env_map(&good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let mut rng = rand_pcg::Pcg32::seed_from_u64(7);
    let bad = dir.join("bad.exr");
    for case in 0..300 {
        std::fs::write(&bad, mutate(&mut rng, &bytes)).unwrap();
        let r = catch_unwind(AssertUnwindSafe(|| {
            brume::scene::load_env_map(&bad).map(|_| ())
        }));
        assert!(r.is_ok(), "case {case} panicked");
    }
}
