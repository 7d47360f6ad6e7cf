//! vdb-rs as an independent oracle on full-float grids (the case it reads correctly): every
//! active voxel vdb-rs reports must have the same value and be active in brume's reader, and the
//! active leaf-voxel counts must agree.

mod vdb_support;
use brume::vdb::{Value, VdbFile};
use std::io::BufReader;

fn oracle(path: &std::path::Path, grid: &str) -> usize {
    let file = std::fs::File::open(path).unwrap();
    let mut r = vdb_rs::VdbReader::new(BufReader::new(file)).unwrap();
    let theirs = r.read_grid::<f32>(grid).unwrap();
    let ours = VdbFile::open(path).unwrap().read_grid(grid).unwrap();
    let mut n = 0;
    for (pos, v, level) in theirs.iter() {
        if level != vdb_rs::VdbLevel::Voxel {
            continue;
        }
        let ijk = glam::IVec3::new(pos.x as i32, pos.y as i32, pos.z as i32);
        let (mine, active) = ours.value(ijk);
        assert!(active, "{}: {ijk} active in vdb-rs only", path.display());
        assert_eq!(
            mine,
            Value::Scalar(f64::from(v)),
            "{}: voxel {ijk}",
            path.display()
        );
        n += 1;
    }
    let leaf_active: usize = ours
        .leaves()
        .map(|l| (0..512).filter(|&i| l.is_active(i)).count())
        .sum();
    assert_eq!(n, leaf_active, "{}: active leaf voxels", path.display());
    n
}

#[test]
fn same_leaf_values_as_vdb_rs() {
    let d = vdb_support::own_data();
    let n = oracle(&d.join("modes_float_blosc_mask.vdb"), "modes")
        + oracle(&d.join("modes_float_zip_mask.vdb"), "modes")
        + oracle(&d.join("types_blosc_mask.vdb"), "float");
    assert!(n > 100);
    println!("{n} active voxels agree with vdb-rs");
}
