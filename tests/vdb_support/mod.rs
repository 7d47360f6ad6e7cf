//! Shared helpers for the `.vdb` reader tests: compare a file, grid by grid, with a JSON dump
//! made by the OpenVDB library itself (type, class, background, transform samples, active voxel
//! count, leaf count and sampled voxels with value and active state).
#![allow(dead_code)]

use brume::vdb::{Value, VdbFile, VdbGrid};
use glam::{DVec3, IVec3};
use serde_json::Value as J;
use std::path::{Path, PathBuf};

/// `tests/data/vdb/` inside the crate.
pub fn own_data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vdb")
}

/// `../shared/data/vdb/` next to the crate, if present.
pub fn shared_data() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/vdb");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!(
            "SKIPPED: {} is absent; real-world VDB checks did not run",
            p.display()
        );
        None
    }
}

fn json_value(j: &J) -> Value {
    match j {
        J::Bool(b) => Value::Bool(*b),
        J::Number(n) if n.is_i64() && !n.to_string().contains('.') => {
            Value::Int(n.as_i64().unwrap())
        }
        J::Number(n) => Value::Scalar(n.as_f64().unwrap()),
        J::Array(a) => {
            let v: Vec<f64> = a
                .iter()
                .map(|x| match json_value(x) {
                    Value::Scalar(f) => f,
                    Value::Int(i) => i as f64,
                    other => panic!("bad vector component {other}"),
                })
                .collect();
            Value::Vec3([v[0], v[1], v[2]])
        }
        J::String(s) if s == "nan" => Value::Scalar(f64::NAN),
        J::String(s) if s == "inf" => Value::Scalar(f64::INFINITY),
        J::String(s) if s == "-inf" => Value::Scalar(f64::NEG_INFINITY),
        other => panic!("unexpected JSON value {other}"),
    }
}

/// Float equality to 1e-12 relative (the dumps print some f32 vectors one double ulp off).
fn feq(p: f64, q: f64) -> bool {
    p == q || (p.is_nan() && q.is_nan()) || (p - q).abs() <= 1e-12 * p.abs().max(q.abs())
}

/// Equality of values; JSON integers may stand for whole floats, NaN equals NaN.
pub fn same(a: Value, b: Value) -> bool {
    let num = |v: Value| match v {
        Value::Scalar(x) => Some(x),
        Value::Int(i) => Some(i as f64),
        Value::Bool(b) => Some(if b { 1.0 } else { 0.0 }),
        Value::Vec3(_) => None,
    };
    match (a, b) {
        (Value::Vec3(x), Value::Vec3(y)) => x.iter().zip(&y).all(|(p, q)| feq(*p, *q)),
        (Value::Int(x), Value::Int(y)) => x == y,
        (Value::Bool(x), Value::Bool(y)) => x == y,
        (x, y) => match (num(x), num(y)) {
            (Some(p), Some(q)) => feq(p, q),
            _ => false,
        },
    }
}

fn ivec(j: &J) -> IVec3 {
    let a: Vec<i32> = j
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap() as i32)
        .collect();
    IVec3::new(a[0], a[1], a[2])
}

/// Compares one grid with its dump; returns the number of voxel samples checked.
pub fn check_grid(file: &str, grid: &VdbGrid, g: &J) -> usize {
    let name = g["name"].as_str().unwrap();
    let ctx = format!("{file}: grid '{name}'");
    assert_eq!(
        grid.class,
        g["grid_class"].as_str().unwrap(),
        "{ctx}: class"
    );
    assert!(
        same(grid.background, json_value(&g["background"])),
        "{ctx}: background {} vs {}",
        grid.background,
        g["background"]
    );
    assert_eq!(
        grid.active_voxel_count(),
        g["active_voxel_count"].as_u64().unwrap(),
        "{ctx}: active voxel count"
    );
    if let Some(lc) = g.get("leaf_count") {
        assert_eq!(
            grid.leaf_count() as u64,
            lc.as_u64().unwrap(),
            "{ctx}: leaf count"
        );
    }
    if let Some(t) = g.get("transform_type") {
        assert_eq!(grid.map.type_name(), t.as_str().unwrap(), "{ctx}: map type");
    }
    for s in g["index_to_world"].as_array().unwrap() {
        let ijk = ivec(&s["ijk"]).as_dvec3();
        let xyz: Vec<f64> = s["xyz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let w = grid.index_to_world.transform_point3(ijk);
        let want = DVec3::new(xyz[0], xyz[1], xyz[2]);
        assert!(
            (w - want).length() <= 1e-9 * (1.0 + want.length()),
            "{ctx}: index {ijk} -> {w}, OpenVDB {want}"
        );
    }
    let samples = g["samples"].as_array().unwrap();
    for s in samples {
        let ijk = ivec(&s["ijk"]);
        let (v, a) = grid.value(ijk);
        let want = json_value(&s["value"]);
        assert!(
            same(v, want) && a == s["active"].as_bool().unwrap(),
            "{ctx}: voxel {ijk} ({}) brume {v} active {a}, OpenVDB {want} active {}",
            s["kind"],
            s["active"]
        );
    }
    samples.len()
}

/// Compares every grid in the dump at `json` with the file at `vdb`; returns samples checked.
pub fn check_file(vdb: &Path, json: &Path) -> usize {
    let dump: J = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    let f = VdbFile::open(vdb).unwrap_or_else(|e| panic!("{e}"));
    let file = vdb.file_name().unwrap().to_string_lossy().to_string();
    if let Some(m) = dump.get("file_metadata").and_then(|m| m.as_object()) {
        for (k, v) in m {
            if let Some(s) = v.as_str() {
                assert_eq!(
                    f.metadata().get_str(k),
                    Some(s),
                    "{file}: file metadata {k}"
                );
            }
        }
    }
    let grids = dump["grids"].as_array().unwrap();
    assert_eq!(f.grids().len(), grids.len(), "{file}: grid count");
    let mut n = 0;
    for g in grids {
        let name = g["name"].as_str().unwrap();
        let grid = f.read_grid(name).unwrap_or_else(|e| panic!("{e}"));
        n += check_grid(&file, &grid, g);
    }
    n
}
