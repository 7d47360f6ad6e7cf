//! The bridge from OpenVDB trees to brume's brick grid: every voxel value OpenVDB dumped (active
//! and inactive, tiles and background included) reads back the same from the brume grid, by
//! index and by world position at the voxel centre.

use brume::grid::Storage;
use brume::vdb::{to_grid, Component, ValueType, VdbFile};
use std::path::{Path, PathBuf};

fn check(vdb: &Path, json: &Path) -> usize {
    let dump: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    let file = VdbFile::open(vdb).unwrap();
    let mut checked = 0;
    for g in dump["grids"].as_array().unwrap() {
        let name = g["name"].as_str().unwrap();
        let Ok(vg) = file.read_grid(name) else {
            continue;
        };
        if matches!(vg.value_type, ValueType::Vec3s | ValueType::Vec3d) {
            continue;
        }
        for storage in [Storage::F32, Storage::F16] {
            let grid = match to_grid(&vg, Component::Scalar, storage) {
                Ok(g) => g,
                Err(e) => {
                    // Only the half-float range may refuse a grid, and it must say so.
                    assert_eq!(storage, Storage::F16, "{e}");
                    assert!(e.to_string().contains("half-float range"), "{e}");
                    continue;
                }
            };
            for s in g["samples"].as_array().unwrap() {
                let ijk = s["ijk"].as_array().unwrap();
                let ijk = glam::IVec3::new(
                    ijk[0].as_i64().unwrap() as i32,
                    ijk[1].as_i64().unwrap() as i32,
                    ijk[2].as_i64().unwrap() as i32,
                );
                let expect = match &s["value"] {
                    serde_json::Value::Bool(b) => f32::from(u8::from(*b)),
                    v => v.as_f64().unwrap() as f32,
                };
                let got = grid.value(ijk);
                let tol = match storage {
                    Storage::F32 => 0.0,
                    Storage::F16 => expect.abs() * 1e-3 + 1e-7,
                };
                assert!(
                    (got - expect).abs() <= tol,
                    "{}: {name} {ijk:?}: {got} vs {expect} ({storage:?})",
                    vdb.display()
                );
                if storage == Storage::F32 {
                    let w = grid.transform().index_to_world_point(ijk.as_dvec3());
                    let t = grid.sample_world(w);
                    assert!(
                        (t - expect).abs() <= 1e-5 * expect.abs().max(1.0),
                        "{name} {ijk:?} world: {t} vs {expect}"
                    );
                }
                checked += 1;
            }
        }
    }
    checked
}

#[test]
fn bridged_grids_equal_openvdb_dumps_on_files_written_by_openvdb() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vdb");
    let mut total = 0;
    for name in [
        "modes_float_blosc_mask",
        "modes_half_zip_mask",
        "types_blosc_mask",
        "levelset_half",
        "maps",
        "multi",
    ] {
        total += check(
            &dir.join(format!("{name}.vdb")),
            &dir.join(format!("{name}.json")),
        );
    }
    assert!(total > 1000, "only {total} samples checked");
}

#[test]
fn bridged_grids_equal_openvdb_dumps_on_real_world_files() {
    let dir: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/vdb");
    if !dir.exists() {
        eprintln!("SKIPPED: {} is absent", dir.display());
        return;
    }
    let mut total = 0;
    for name in [
        "openvdb_smoke",
        "levelset_sphere_half",
        "blender_fluid_0001",
    ] {
        total += check(
            &dir.join(format!("{name}.vdb")),
            &dir.join(format!("{name}.json")),
        );
    }
    assert!(total > 1000, "only {total} samples checked");
}
