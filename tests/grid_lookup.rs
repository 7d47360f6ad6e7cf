//! Grid lookups against a dense reference, storage precision, gradients, memory.

use brume::grid::{trilinear_lerp, Grid, GridBuilder, Storage, Transform};
use glam::{DAffine3, DMat3, DVec3, IVec3};
use proptest::prelude::*;
use std::collections::HashMap;

#[derive(Clone, Debug)]
enum Op {
    Leaf(IVec3, Vec<f32>),
    Voxel(IVec3, f32),
    Small(IVec3, i32, f32),
}

/// A reference model: explicit voxels over big tiles over the background.
struct Reference {
    voxels: HashMap<IVec3, f32>,
    big: Vec<(IVec3, i32, f32)>,
    bg: f32,
}

impl Reference {
    fn value(&self, p: IVec3) -> f32 {
        if let Some(v) = self.voxels.get(&p) {
            return *v;
        }
        for (o, s, v) in &self.big {
            if p.cmpge(*o).all() && p.cmplt(*o + *s).all() {
                return *v;
            }
        }
        self.bg
    }
    fn sample(&self, p: DVec3) -> f64 {
        let f = p.floor();
        let c = f.as_ivec3();
        let v: [f32; 8] = std::array::from_fn(|i| {
            self.value(c + IVec3::new((i >> 2 & 1) as i32, (i >> 1 & 1) as i32, (i & 1) as i32))
        });
        trilinear_lerp(&v, p - f)
    }
}

fn op_strategy() -> impl Strategy<Value = Op> {
    let brick = (-3i32..4, -3i32..4, -3i32..4).prop_map(|(x, y, z)| IVec3::new(x, y, z) * 8);
    let voxel = (-24i32..32, -24i32..32, -24i32..32).prop_map(|(x, y, z)| IVec3::new(x, y, z));
    prop_oneof![
        (brick.clone(), prop::collection::vec(-5.0f32..5.0, 512)).prop_map(|(o, v)| Op::Leaf(o, v)),
        (voxel.clone(), -5.0f32..5.0).prop_map(|(p, v)| Op::Voxel(p, v)),
        (voxel, 1i32..12, -5.0f32..5.0).prop_map(|(p, s, v)| Op::Small(p, s, v)),
        (brick, Just(8), -5.0f32..5.0).prop_map(|(p, s, v)| Op::Small(p, s, v)),
    ]
}

fn build(ops: &[Op], big: bool, bg: f32, storage: Storage) -> (Grid, Reference) {
    let mut b = GridBuilder::new("t", bg, Transform::default());
    let mut r = Reference {
        voxels: HashMap::new(),
        big: Vec::new(),
        bg,
    };
    if big {
        b.fill_tile(IVec3::splat(-128), 128, 2.5);
        r.big.push((IVec3::splat(-128), 128, 2.5));
    }
    for op in ops {
        match op {
            Op::Leaf(o, v) => {
                let arr: [f32; 512] = v.clone().try_into().unwrap();
                b.set_leaf(*o, &arr);
                for (i, x) in arr.iter().enumerate() {
                    let l = IVec3::new((i >> 6) as i32, (i >> 3 & 7) as i32, (i & 7) as i32);
                    r.voxels.insert(*o + l, *x);
                }
            }
            Op::Voxel(p, v) => {
                b.set_voxel(*p, *v);
                r.voxels.insert(*p, *v);
            }
            Op::Small(p, s, v) => {
                b.fill_tile(*p, *s, *v);
                for x in 0..*s {
                    for y in 0..*s {
                        for z in 0..*s {
                            r.voxels.insert(*p + IVec3::new(x, y, z), *v);
                        }
                    }
                }
            }
        }
    }
    (b.build(storage), r)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    #[test]
    fn lookups_equal_dense_reference(
        ops in prop::collection::vec(op_strategy(), 0..12),
        big in any::<bool>(),
        bg in -1.0f32..1.0,
        pts in prop::collection::vec((-34.0f64..42.0, -34.0f64..42.0, -34.0f64..42.0), 200),
    ) {
        let (g, r) = build(&ops, big, bg, Storage::F32);
        for (x, y, z) in pts {
            let p = DVec3::new(x, y, z);
            let got = g.sample_index_f64(p);
            let want = r.sample(p);
            prop_assert!((got - want).abs() <= 1e-5 * (1.0 + want.abs()), "{p} {got} {want}");
            // Snap to brick faces and edges too.
            let q = (p / 8.0).round() * 8.0 + DVec3::new(0.0, 0.5, -0.25);
            prop_assert!((g.sample_index_f64(q) - r.sample(q)).abs() <= 1e-5 * (1.0 + r.sample(q).abs()));
            let c = p.floor().as_ivec3();
            prop_assert_eq!(g.value(c), r.value(c));
        }
        let (lo, hi) = g.value_range();
        for v in r.voxels.values() {
            prop_assert!(*v >= lo && *v <= hi);
        }
    }
}

#[test]
fn f16_storage_matches_rounded_values() {
    let mut b = GridBuilder::new("h", 0.0, Transform::default());
    let mut vals = [0.0f32; 512];
    for (i, v) in vals.iter_mut().enumerate() {
        *v = (i as f32 * 0.37).sin() * 3.1 + 0.001 * i as f32;
    }
    b.set_leaf(IVec3::new(8, -8, 0), &vals);
    let g = b.build(Storage::F16);
    assert_eq!(g.storage(), Storage::F16);
    for (i, v) in vals.iter().enumerate() {
        let p = IVec3::new(
            8 + (i >> 6) as i32,
            -8 + (i >> 3 & 7) as i32,
            (i & 7) as i32,
        );
        assert_eq!(g.value(p), half::f16::from_f32(*v).to_f32());
    }
    assert_eq!(g.memory_report().payload_bytes, 1024);
}

fn linear_grid(transform: Transform) -> Grid {
    let n = 20usize;
    let mut data = vec![0.0f32; n * n * n];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                data[x + n * (y + n * z)] = 2.0 * x as f32 - 3.0 * y as f32 + 0.5 * z as f32 + 1.0;
            }
        }
    }
    Grid::from_dense("lin", [n, n, n], &data, transform, 0.0).unwrap()
}

#[test]
fn gradient_of_linear_field_is_exact() {
    let m = DMat3::from_cols(
        DVec3::new(0.5, 0.1, 0.0),
        DVec3::new(0.0, 0.25, 0.2),
        DVec3::new(0.3, 0.0, 2.0),
    );
    let t = Transform::from_affine(DAffine3::from_mat3_translation(
        m,
        DVec3::new(1.0, 2.0, 3.0),
    ))
    .unwrap();
    let g = linear_grid(t);
    let gi = DVec3::new(2.0, -3.0, 0.5);
    let gw_expected = m.inverse().transpose() * gi;
    for p in [
        DVec3::new(5.3, 7.7, 9.1),
        DVec3::new(8.0, 8.0, 8.0),
        DVec3::new(3.5, 15.2, 12.9),
    ] {
        assert!((g.gradient_index(p) - gi).length() < 1e-9);
        let w = t.index_to_world_point(p);
        assert!((g.gradient_world(w) - gw_expected).length() < 1e-8);
        let v = g.sample_index_f64(p);
        assert!((v - (gi.dot(p) + 1.0)).abs() < 1e-9);
    }
}

#[test]
fn normal_of_sphere_sdf_is_radial() {
    let n = 32usize;
    let c = DVec3::splat(15.5);
    let mut data = vec![0.0f32; n * n * n];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = DVec3::new(x as f64, y as f64, z as f64);
                data[x + n * (y + n * z)] = ((p - c).length() - 10.0) as f32;
            }
        }
    }
    let t = Transform::uniform(0.1, DVec3::new(-1.0, 0.0, 0.0));
    let g = Grid::from_dense("sdf", [n, n, n], &data, t, 100.0).unwrap();
    for dir in [
        DVec3::X,
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(-0.3, 0.8, 0.5),
        -DVec3::Z,
    ] {
        let d = dir.normalize();
        let w = t.index_to_world_point(c + d * 10.0);
        let nrm = g.normal_world(w).unwrap();
        // −∇f of an SDF points inward.
        assert!(nrm.dot(-d) > 0.995, "{nrm} vs {d}");
    }
    assert!(g.normal_world(DVec3::splat(1e6)).is_none());
}

#[test]
fn memory_of_dense_grid_is_close_to_payload() {
    let n = 64usize;
    let data: Vec<f32> = (0..n * n * n).map(|i| 1.0 + (i % 97) as f32).collect();
    let g = Grid::from_dense("d", [n, n, n], &data, Transform::default(), 0.0).unwrap();
    let r = g.memory_report();
    assert_eq!(r.active_voxels, (n * n * n) as u64);
    assert!(r.bytes_per_active_voxel <= 1.15 * 4.0, "{r:?}");
    assert!(r.bytes >= r.payload_bytes && r.payload_bytes == n * n * n * 4);
    assert_eq!(g.brick_count(), 512);
    assert_eq!(g.index_bbox(), Some((IVec3::ZERO, IVec3::splat(63))));
}

#[test]
fn large_tiles_cost_o1_and_read_back() {
    let mut b = GridBuilder::new("tile", 0.0, Transform::uniform(0.5, DVec3::ZERO));
    b.fill_tile(IVec3::splat(-4096), 4096, 3.0);
    b.set_voxel(IVec3::splat(-1), 5.0);
    let g = b.build(Storage::F32);
    assert_eq!(g.tile_count(), 32 * 32 * 32);
    assert_eq!(g.brick_count(), 1);
    assert!(g.memory_bytes() < 4 << 20, "{}", g.memory_bytes());
    assert_eq!(g.value(IVec3::splat(-4000)), 3.0);
    assert_eq!(g.value(IVec3::splat(-2)), 3.0);
    assert_eq!(g.value(IVec3::splat(-1)), 5.0);
    assert_eq!(g.value(IVec3::ZERO), 0.0);
    assert!((g.sample_index(DVec3::splat(-0.5)) - 0.625).abs() < 1e-6);
    assert_eq!(
        g.index_bbox(),
        Some((IVec3::splat(-4096), IVec3::splat(-1)))
    );
    let wb = g.world_bbox();
    assert!((wb.min - DVec3::splat(-2048.5)).length() < 1e-9);
    assert!((wb.max - DVec3::splat(0.0)).length() < 1e-9);
    assert_eq!(g.value_range(), (0.0, 5.0));
    // Far away and non-finite points read the background.
    assert_eq!(g.sample_index(DVec3::splat(f64::NAN)), 0.0);
    assert_eq!(g.sample_index(DVec3::splat(-1e12)), 0.0);
}

#[test]
fn constant_leaves_become_constant_bricks() {
    let mut b = GridBuilder::new("c", 0.0, Transform::default());
    b.set_leaf(IVec3::ZERO, &[1.5; 512]);
    b.set_leaf(IVec3::new(8, 0, 0), &[0.0; 512]);
    let g = b.build(Storage::F32);
    assert_eq!((g.brick_count(), g.tile_count()), (0, 1));
    assert_eq!(g.value(IVec3::new(3, 4, 5)), 1.5);
    assert_eq!(g.index_bbox(), Some((IVec3::ZERO, IVec3::splat(7))));
    assert!(Grid::from_dense("x", [2, 2, 2], &[0.0; 7], Transform::default(), 0.0).is_err());
}
