//! brume's VDB reader against real-world files written by Houdini, Blender and OpenVDB 7, with
//! values dumped by OpenVDB itself. The files live in `../shared/data/vdb/` (not redistributed);
//! the tests print a SKIPPED message and pass when that folder is absent.

mod vdb_support;
use brume::vdb::{Value, ValueType, VdbFile};
use vdb_support::*;

fn check(stem: &str) {
    let Some(dir) = shared_data() else { return };
    let n = check_file(
        &dir.join(format!("{stem}.vdb")),
        &dir.join(format!("{stem}.json")),
    );
    assert!(n > 0);
    println!("{stem}: {n} samples match OpenVDB");
}

#[test]
fn openvdb_smoke_houdini_v222_half() {
    check("openvdb_smoke");
}

#[test]
fn levelset_sphere_half_keeps_inactive_sign() {
    check("levelset_sphere_half");
    let Some(dir) = shared_data() else { return };
    let f = VdbFile::open(&dir.join("levelset_sphere_half.vdb")).unwrap();
    let g = f.read_grid("ls_sphere").unwrap();
    assert_eq!(g.value_type, ValueType::Half);
    // The centre of the sphere is far inside: an inactive tile or voxel of value -background.
    let (v, active) = g.value(glam::IVec3::ZERO);
    assert!(!active);
    assert_eq!(v, Value::Scalar(-0.1500244140625));
}

#[test]
fn blender_fluid_eight_grids() {
    check("blender_fluid_0001");
}

#[test]
fn smoke_double_loads() {
    let Some(dir) = shared_data() else { return };
    let f = VdbFile::open(&dir.join("smoke_double.vdb")).unwrap();
    assert_eq!(f.grids().len(), 1);
    let g = f.read_index(0).unwrap();
    assert_eq!(g.value_type, ValueType::Double);
    let n = g.active_voxel_count();
    assert!((500_000..550_000).contains(&n), "active voxels {n}");
    let mut max = 0.0f64;
    for leaf in g.leaves() {
        for i in 0..512 {
            if let Value::Scalar(v) = leaf.value(i) {
                assert!(v.is_finite() && v >= 0.0, "density {v}");
                max = max.max(v);
            } else {
                panic!("double grid gave a non-scalar");
            }
        }
    }
    assert!(max > 0.0 && max < 1e3, "max density {max}");
    println!("smoke_double: {n} active voxels, max {max}");
}
