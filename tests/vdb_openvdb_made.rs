//! brume's VDB reader against small files written by the OpenVDB library (`tests/data/vdb/`,
//! made by `make_vdb.cpp`), each compared grid by grid and sample by sample with the JSON dump
//! OpenVDB produced by reading the same file back: every active-mask mode under none / ZIP / blosc
//! compression, full and half floats, all value types, all linear maps, tiles at every level,
//! several grids per file, a duplicate name and an instanced grid.

mod vdb_support;
use brume::vdb::{MapKind, Value, ValueType, VdbFile};
use glam::IVec3;
use vdb_support::*;

fn check(stem: &str) -> usize {
    let d = own_data();
    let n = check_file(
        &d.join(format!("{stem}.vdb")),
        &d.join(format!("{stem}.json")),
    );
    assert!(n > 50, "{stem}: only {n} samples");
    n
}

#[test]
fn modes_every_codec_full_and_half() {
    for stem in [
        "modes_float_none",
        "modes_float_mask",
        "modes_float_zip",
        "modes_float_zip_mask",
        "modes_float_blosc",
        "modes_float_blosc_mask",
        "modes_half_mask",
        "modes_half_zip_mask",
        "modes_half_blosc_mask",
    ] {
        check(stem);
        let f = VdbFile::open(&own_data().join(format!("{stem}.vdb"))).unwrap();
        let g = f.read_grid("modes").unwrap();
        let want = if stem.contains("half") {
            ValueType::Half
        } else {
            ValueType::Float
        };
        assert_eq!(g.value_type, want, "{stem}");
        // Root tiles: active at x in [4096, 8192), inactive at [-4096, 0).
        assert_eq!(
            g.value(IVec3::new(5000, 1, 2)),
            (Value::Scalar(4.5), true),
            "{stem}"
        );
        assert_eq!(
            g.value(IVec3::new(-1, 4095, 0)),
            (Value::Scalar(5.5), false),
            "{stem}"
        );
        let root_tiles = g.tiles().filter(|t| t.edge == 4096).count();
        assert_eq!(root_tiles, 2, "{stem}");
    }
}

#[test]
fn all_value_types() {
    for stem in [
        "types_blosc_mask",
        "types_zip_mask",
        "types_half_blosc_mask",
    ] {
        check(stem);
    }
    let f = VdbFile::open(&own_data().join("types_blosc_mask.vdb")).unwrap();
    let want = [
        ("double", ValueType::Double),
        ("int32", ValueType::Int32),
        ("int64", ValueType::Int64),
        ("bool", ValueType::Bool),
        ("mask", ValueType::Mask),
        ("vec3s", ValueType::Vec3s),
        ("vec3d", ValueType::Vec3d),
        ("float", ValueType::Float),
    ];
    for (name, vt) in want {
        assert_eq!(f.read_grid(name).unwrap().value_type, vt, "{name}");
    }
    let h = VdbFile::open(&own_data().join("types_half_blosc_mask.vdb")).unwrap();
    let g = h.read_grid("vec3d").unwrap();
    assert!(g.saved_as_half && g.value_type == ValueType::Vec3d);
}

#[test]
fn every_linear_map() {
    check("maps");
    let f = VdbFile::open(&own_data().join("maps.vdb")).unwrap();
    let kinds: Vec<&str> = f
        .grids()
        .iter()
        .map(|d| f.read_grid(&d.name).unwrap().map.type_name())
        .collect();
    // OpenVDB's Transform simplifies linear maps when built, so its files store a translation as
    // UniformScaleTranslateMap and a unitary map as AffineMap (TranslationMap and UnitaryMap are
    // covered by the transform unit tests).
    for k in [
        "UniformScaleMap",
        "ScaleMap",
        "ScaleTranslateMap",
        "UniformScaleTranslateMap",
        "AffineMap",
    ] {
        assert!(kinds.contains(&k), "{k} missing from {kinds:?}");
    }
    let g = f.read_grid("translation").unwrap();
    assert_eq!(
        g.map,
        MapKind::UniformScaleTranslate {
            scale: 1.0,
            translation: [10.0, 20.0, -30.0]
        }
    );
}

#[test]
fn frustum_is_a_clear_error() {
    let f = VdbFile::open(&own_data().join("frustum.vdb")).unwrap();
    let e = f
        .read_grid("frustum")
        .err()
        .expect("frustum must not load")
        .to_string();
    assert!(
        e.contains("frustum") && e.contains("NonlinearFrustumMap") && e.contains("unsupported"),
        "{e}"
    );
}

#[test]
fn several_grids_duplicates_and_instances() {
    check("multi");
    let f = VdbFile::open(&own_data().join("multi.vdb")).unwrap();
    let names: Vec<String> = f.grids().iter().map(|d| d.display_name()).collect();
    assert_eq!(
        names,
        [
            "density[0]",
            "density[1]",
            "density_instance",
            "temperature"
        ]
    );
    let inst = f.read_grid("density_instance").unwrap();
    assert!(inst.instance_of.is_some());
    let a = f.read_grid("density[0]").unwrap();
    assert!(f.grids()[2].is_instance());
    assert_eq!(inst.active_voxel_count(), a.active_voxel_count());
    assert_ne!(inst.index_to_world, a.index_to_world);
    let e = f.read_grid("pressure").err().unwrap().to_string();
    assert!(e.contains("density[1]") && e.contains("temperature"), "{e}");
}

#[test]
fn levelset_half_signs_and_bbox() {
    check("levelset_half");
    let f = VdbFile::open(&own_data().join("levelset_half.vdb")).unwrap();
    let g = f.read_grid("ls_sphere").unwrap();
    assert_eq!(g.class, "level set");
    // The sphere centre (index (20, 20, -1)) is inside: -background, inactive.
    let (v, a) = g.value(IVec3::new(20, 20, -1));
    assert!(!a && v == Value::Scalar(-1.5), "{v} {a}");
}

#[test]
fn index_bbox_matches_openvdb() {
    let d = own_data();
    for stem in [
        "modes_float_blosc_mask",
        "types_blosc_mask",
        "levelset_half",
        "multi",
    ] {
        let dump: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join(format!("{stem}.json"))).unwrap())
                .unwrap();
        let f = VdbFile::open(&d.join(format!("{stem}.vdb"))).unwrap();
        for g in dump["grids"].as_array().unwrap() {
            let grid = f.read_grid(g["name"].as_str().unwrap()).unwrap();
            let want = g.get("index_bbox").map(|b| {
                let v = |j: &serde_json::Value| {
                    let a: Vec<i32> = j
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_i64().unwrap() as i32)
                        .collect();
                    IVec3::new(a[0], a[1], a[2])
                };
                (v(&b[0]), v(&b[1]))
            });
            assert_eq!(grid.index_bbox(), want, "{stem}: {}", g["name"]);
        }
    }
}

#[test]
fn pyopenvdb_fog_and_half_vectors() {
    check("py_fog_vel_half");
    let f = VdbFile::open(&own_data().join("py_fog_vel_half.vdb")).unwrap();
    let v = f.read_grid("velocity").unwrap();
    assert!(v.saved_as_half && v.value_type == ValueType::Vec3s);
}
