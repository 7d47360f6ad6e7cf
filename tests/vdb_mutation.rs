//! Seeded mutation test: bit flips, byte overwrites with extreme integers, and truncations of
//! OpenVDB-made files. Every case must return `Ok` or `Err` from open + reading every grid and
//! touching its data: a panic fails the test and names the case number.

mod vdb_support;
use brume::vdb::VdbFile;
use rand::{Rng, SeedableRng};
use std::path::Path;

fn exercise(bytes: Vec<u8>) -> usize {
    let Ok(f) = VdbFile::from_bytes(Path::new("mutant.vdb"), bytes) else {
        return 0;
    };
    let mut ok = 0;
    for i in 0..f.grids().len() {
        if let Ok(g) = f.read_index(i) {
            ok += 1;
            let _ = g.active_voxel_count();
            let _ = g.index_bbox();
            let _ = g.value(glam::IVec3::new(3, 4, 5));
            g.leaves().for_each(|l| {
                std::hint::black_box(l.value(511));
            });
            let _ = g.tiles().take(100).count();
        }
    }
    ok
}

fn mutate_file(stem: &str, seed: u64, cases: usize) {
    let orig = std::fs::read(vdb_support::own_data().join(format!("{stem}.vdb"))).unwrap();
    assert!(
        exercise(orig.clone()) > 0,
        "{stem}: the unmutated file must read"
    );
    let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
    let (mut errs, mut oks) = (0, 0);
    for case in 0..cases {
        let mut b = orig.clone();
        match rng.random_range(0..4) {
            0 => {
                for _ in 0..rng.random_range(1..=4) {
                    let i = rng.random_range(0..b.len());
                    b[i] ^= 1 << rng.random_range(0..8);
                }
            }
            1 => {
                let len = rng.random_range(0..b.len());
                b.truncate(len);
            }
            2 => {
                let extremes: [u32; 5] = [0, 0xffff_ffff, 0x7fff_ffff, 0x8000_0000, 0x0010_0000];
                let v = extremes[rng.random_range(0..extremes.len())];
                let i = rng.random_range(0..b.len() - 4);
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ => {
                // Overwrite an i64 (sizes and offsets are i64) with a random or negative value.
                let i = rng.random_range(0..b.len() - 8);
                let v: i64 = if rng.random_bool(0.5) {
                    rng.random()
                } else {
                    -rng.random_range(0..100_000i64)
                };
                b[i..i + 8].copy_from_slice(&v.to_le_bytes());
            }
        }
        let r = std::panic::catch_unwind(move || exercise(b));
        match r {
            Ok(0) => errs += 1,
            Ok(_) => oks += 1,
            Err(_) => panic!("{stem}: mutation case {case} (seed {seed}) panicked"),
        }
    }
    println!("{stem}: {cases} mutants, {oks} read at least one grid, {errs} rejected");
    assert!(errs > 0, "some mutants must be rejected");
}

#[test]
fn mutants_never_panic_blosc_half() {
    mutate_file("modes_half_blosc_mask", 0x5eed_0001, 300);
}

#[test]
fn mutants_never_panic_zip_types() {
    mutate_file("types_zip_mask", 0x5eed_0002, 200);
}

#[test]
fn mutants_never_panic_multi_instances() {
    mutate_file("multi", 0x5eed_0003, 150);
}
