//! Range hierarchy and DDA: bounds hold along rays, segments tile the ray, merging and the
//! global and uniform modes are consistent.

use brume::grid::{Grid, GridBuilder, Storage, Transform};
use brume::majorant::{DdaMode, Depth, RangeGrid, RangeParams, Segment};
use brume::math::Aabb;
use glam::{DVec3, IVec3};
use proptest::prelude::*;

fn grid_from(leaves: &[(IVec3, u64, f32)], tile: Option<f32>, bg: f32) -> Grid {
    let mut b = GridBuilder::new("m", bg, Transform::default());
    if let Some(v) = tile {
        b.fill_tile(IVec3::new(-128, 0, -128), 128, v);
    }
    for (o, seed, sparsity) in leaves {
        let mut s = *seed;
        let vals: [f32; 512] = std::array::from_fn(|_| {
            s = brume::sampler::mix64(s);
            let u = (s >> 40) as f32 / (1u64 << 24) as f32;
            if u < *sparsity {
                0.0
            } else {
                u * 4.0 - 1.0
            }
        });
        b.set_leaf(*o, &vals);
    }
    b.build(Storage::F32)
}

fn support(g: &Grid) -> Aabb {
    let (lo, hi) = g.index_bbox().unwrap();
    Aabb::new(lo.as_dvec3() - 1.0, hi.as_dvec3() + 1.0)
}

/// Checks order, contiguity, coverage and the value bounds at sample points.
fn check(
    g: &Grid,
    rg: &RangeGrid,
    o: DVec3,
    d: DVec3,
    t0: f64,
    t1: f64,
    depth: Depth,
) -> Result<Vec<Segment>, String> {
    let mut it = rg.segments_to(o, d, t0, t1, depth);
    let segs: Vec<Segment> = it.by_ref().collect();
    let steps = it.steps();
    // The internal walk (what the media use) hands over the iterator's segments, and stops
    // when told to.
    let mut walked = Vec::new();
    assert!(rg.segments_to(o, d, t0, t1, depth).walk(|s| {
        walked.push(s);
        true
    }));
    if walked != segs {
        return Err(format!(
            "walk {walked:?} differs from the iterator {segs:?}"
        ));
    }
    if segs.len() > 1 {
        let mut n = 0;
        let finished = rg.segments_to(o, d, t0, t1, depth).walk(|_| {
            n += 1;
            n < 2
        });
        if finished || n != 2 {
            return Err(format!("walk went on after being stopped ({n} visits)"));
        }
    }
    let clip = support(g).intersect(&brume::math::Ray { o, d }, t0, t1);
    let Some((ta, tb)) = clip else {
        return if segs.is_empty() {
            Ok(segs)
        } else {
            Err("segments for a missing ray".into())
        };
    };
    if tb > ta && segs.is_empty() {
        return Err(format!("no segments for overlap [{ta}, {tb}]"));
    }
    if segs.is_empty() {
        return Ok(segs);
    }
    let tol = 1e-9 * (1.0 + tb.abs());
    if (segs[0].t0 - ta).abs() > tol || (segs[segs.len() - 1].t1 - tb).abs() > tol {
        return Err(format!(
            "coverage {:?}..{:?} vs [{ta}, {tb}]",
            segs[0],
            segs.last()
        ));
    }
    // No more pieces than cells crossed (the step cap must never be what ends a walk): bricks,
    // or the 2-voxel cells of the finest level where bricks were refined.
    let edge = if rg.params().mode == DdaMode::Uniform {
        let (lo, hi) = g.index_bbox().unwrap();
        let r = rg.params().resolution.unwrap_or(16) as f64;
        (hi - lo + 2).as_dvec3().min_element() / r
    } else if rg.refined_bricks() > 0 && depth == Depth::Cells {
        2.0
    } else {
        8.0
    };
    let cells: f64 = (0..3)
        .map(|a| (d[a] * (tb - ta)).abs() / edge + 2.0)
        .sum::<f64>()
        + 1.0;
    if segs.len().max(steps as usize) as f64 > cells {
        return Err(format!(
            "{} segments, {steps} steps for {cells} cells",
            segs.len()
        ));
    }
    for w in segs.windows(2) {
        if w[0].t1 != w[1].t0 {
            return Err(format!("gap {:?} {:?}", w[0], w[1]));
        }
    }
    for s in &segs {
        if s.t1 <= s.t0 || s.min > s.max {
            return Err(format!("bad segment {s:?}"));
        }
        for k in 0..=8 {
            let t = s.t0 + (s.t1 - s.t0) * k as f64 / 8.0;
            let v = g.sample_index_f64(o + d * t);
            let eps = 1e-5 * (1.0 + v.abs());
            if v < s.min as f64 - eps || v > s.max as f64 + eps {
                return Err(format!("value {v} at t={t} outside {s:?}"));
            }
        }
    }
    Ok(segs)
}

fn params(tight: f32, merge: f32, mode: DdaMode) -> RangeParams {
    RangeParams {
        tight,
        merge,
        mode,
        ..Default::default()
    }
}

fn leaf_strategy() -> impl Strategy<Value = (IVec3, u64, f32)> {
    ((-4i32..4, -2i32..3, -4i32..4), any::<u64>(), 0.0f32..1.0)
        .prop_map(|((x, y, z), s, p)| (IVec3::new(x, y, z) * 8, s, p))
}

fn dir_strategy() -> impl Strategy<Value = DVec3> {
    prop_oneof![
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter("nonzero", |(x, y, z)| x * x + y * y + z * z > 1e-4)
            .prop_map(|(x, y, z)| DVec3::new(x, y, z)),
        prop::sample::select(vec![
            DVec3::X,
            -DVec3::Y,
            DVec3::Z,
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(-1.0, 1.0, 0.0),
            DVec3::new(0.0, -2.0, 1.0),
        ]),
    ]
}

fn origin_strategy() -> impl Strategy<Value = DVec3> {
    prop_oneof![
        (-60.0f64..60.0, -30.0f64..40.0, -60.0f64..60.0).prop_map(|(x, y, z)| DVec3::new(x, y, z)),
        // On brick faces, edges and corners.
        (-6i32..6, -3i32..4, -6i32..6)
            .prop_map(|(x, y, z)| DVec3::new(x as f64, y as f64, z as f64) * 8.0),
        (-6i32..6, -40.0f64..40.0, -6i32..6).prop_map(|(x, y, z)| DVec3::new(
            x as f64 * 8.0,
            y,
            z as f64 * 8.0
        )),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
    #[test]
    fn segments_bound_values_and_tile_the_ray(
        leaves in prop::collection::vec(leaf_strategy(), 1..8),
        tile in prop::option::of(-1.0f32..3.0),
        bg in prop::sample::select(vec![0.0f32, 0.5]),
        tight in prop::sample::select(vec![0.0f32, 0.2, 1.0]),
        rays in prop::collection::vec((origin_strategy(), dir_strategy(), 0.0f64..10.0, 1.0f64..200.0), 12),
    ) {
        let g = grid_from(&leaves, tile, bg);
        let raw = RangeGrid::build(&g, params(tight, 0.0, DdaMode::Hierarchy));
        let merged = RangeGrid::build(&g, params(tight, 0.3, DdaMode::Hierarchy));
        let global = RangeGrid::build(&g, params(tight, 0.0, DdaMode::Global));
        // pbrt-v4's majorant grid, and a finer one whose cells are smaller than a voxel.
        let uniform = RangeGrid::build(&g, params(tight, 0.0, DdaMode::Uniform));
        let uniform_fine = RangeGrid::build(&g, RangeParams { resolution: Some(100), ..params(tight, 0.3, DdaMode::Uniform) });
        // Sub-brick levels: an opacity that makes every varying brick thick, a small slack.
        let fine = RangeGrid::build(&g, RangeParams { opacity: 4.0, slack: 0.25, fine_slack: 0.25, ..params(tight, 0.0, DdaMode::Hierarchy) });
        let (glo, ghi) = global.global_range();
        let (vlo, vhi) = g.value_range();
        prop_assert!(glo <= vlo && ghi >= vhi);
        for (o, d, t0, len) in rays {
            let t1 = t0 + len;
            let cells = Depth::Cells;
            let a = check(&g, &raw, o, d, t0, t1, cells).map_err(TestCaseError::fail)?;
            let m = check(&g, &merged, o, d, t0, t1, cells).map_err(TestCaseError::fail)?;
            let gs = check(&g, &global, o, d, t0, t1, cells).map_err(TestCaseError::fail)?;
            for u in [&uniform, &uniform_fine] {
                for s in check(&g, u, o, d, t0, t1, cells).map_err(TestCaseError::fail)? {
                    prop_assert!(s.min >= glo && s.max <= ghi);
                }
            }
            let f = check(&g, &fine, o, d, t0, t1, cells).map_err(TestCaseError::fail)?;
            for s in &f {
                prop_assert!(s.min >= glo && s.max <= ghi);
            }
            // Walked to bricks only, the refined hierarchy gives fewer segments, each bounding
            // every finer one it covers; without refined bricks the two depths agree.
            let fb = check(&g, &fine, o, d, t0, t1, Depth::Bricks).map_err(TestCaseError::fail)?;
            prop_assert!(fb.len() <= f.len());
            for s in &f {
                let tm = 0.5 * (s.t0 + s.t1);
                let c = fb.iter().find(|b| b.t0 <= tm && tm <= b.t1);
                prop_assert!(c.is_some_and(|c| c.min <= s.min && c.max >= s.max), "{s:?} in {c:?}");
            }
            let ab = check(&g, &raw, o, d, t0, t1, Depth::Bricks).map_err(TestCaseError::fail)?;
            prop_assert_eq!(&ab, &a);
            prop_assert!(gs.len() <= 1 && m.len() <= a.len());
            // Each merged segment is exactly the union of the raw segments it spans.
            let mut i = 0;
            for s in &m {
                prop_assert_eq!(a[i].t0, s.t0);
                let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                while i < a.len() && a[i].t1 <= s.t1 {
                    lo = lo.min(a[i].min);
                    hi = hi.max(a[i].max);
                    i += 1;
                }
                prop_assert_eq!(a[i - 1].t1, s.t1);
                prop_assert_eq!((lo, hi), (s.min, s.max));
            }
            prop_assert_eq!(i, a.len());
            for s in a.iter().chain(&m) {
                prop_assert!(s.min >= glo && s.max <= ghi);
            }
        }
    }
}

#[test]
fn empty_space_is_skipped_with_tight_bounds() {
    // Two dense leaves 200 voxels apart; the ray between them sees background.
    let g = grid_from(
        &[(IVec3::ZERO, 1, 0.0), (IVec3::new(200, 0, 0), 2, 0.0)],
        None,
        0.0,
    );
    let rg = RangeGrid::build(&g, params(0.2, 0.0, DdaMode::Hierarchy));
    let o = DVec3::new(-5.0, 3.5, 4.5);
    let segs = check(&g, &rg, o, DVec3::X, 0.0, 1e9, Depth::Cells).unwrap();
    let empty: f64 = segs
        .iter()
        .filter(|s| s.max == 0.0)
        .map(|s| s.t1 - s.t0)
        .sum();
    // Exactly x ∈ [8, 192] is empty: brick 24 ([192, 200]) reaches voxel 200 of the second leaf.
    assert!((empty - 184.0).abs() < 1e-9, "{empty} {segs:?}");
    assert!(segs.len() < 40, "{}", segs.len());
    // Merging neighbours with equal ranges shortens the list.
    let mg = RangeGrid::build(&g, params(0.2, 0.05, DdaMode::Hierarchy));
    let merged: Vec<Segment> = mg.segments(o, DVec3::X, 0.0, 1e9).collect();
    assert!(merged.len() < segs.len());
    // A ray missing the grid yields nothing; a degenerate direction too.
    assert_eq!(
        rg.segments(DVec3::new(0.0, 50.0, 0.0), DVec3::X, 0.0, 1e9)
            .count(),
        0
    );
    assert_eq!(rg.segments(o, DVec3::ZERO, 0.0, 1e9).count(), 0);
    assert_eq!(rg.segments(o, DVec3::splat(f64::NAN), 0.0, 1e9).count(), 0);
}

#[test]
fn ranges_include_the_high_apron() {
    // A single non-zero voxel at the low corner of brick (1,0,0): brick (0,0,0)'s box reaches it.
    let mut b = GridBuilder::new("a", 0.0, Transform::default());
    b.set_voxel(IVec3::new(8, 0, 0), 1.0);
    let g = b.build(Storage::F32);
    let rg = RangeGrid::build(&g, params(0.0, 0.0, DdaMode::Hierarchy));
    let o = DVec3::new(7.9, 0.0, 0.5);
    let segs = check(&g, &rg, o, DVec3::Y, -0.5, 0.5, Depth::Cells).unwrap();
    assert!(g.sample_index(o) > 0.0);
    assert!(segs.iter().all(|s| s.max >= 1.0), "{segs:?}");
    // Far from it, ranges are exactly the background.
    let far: Vec<Segment> = rg
        .segments(DVec3::new(20.0, 0.0, 0.5), DVec3::Y, -0.5, 0.5)
        .collect();
    assert!(far.is_empty() || far.iter().all(|s| s.max == 0.0));
}

#[test]
fn dense_noise_grid_walks_are_bounded() {
    use brume::grid::procedural::{bake, Bake, Field, Noise};
    let field = Field::Cloud {
        centre: [0.0; 3],
        radii: [0.9, 0.6, 0.9],
        density: 1.0,
        edge: 0.3,
        amplitude: 0.5,
        noise: Noise::default(),
    };
    let b = Bake {
        min: [-1.0; 3],
        max: [1.0; 3],
        resolution: [64; 3],
        storage: Storage::F32,
    };
    let g = bake("cloud", &field, &b).unwrap();
    let rg = RangeGrid::build(&g, params(0.2, 0.1, DdaMode::Hierarchy));
    let mut s = 99u64;
    let mut u = || {
        s = brume::sampler::mix64(s);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..300 {
        let a = DVec3::new(u(), u(), u()) * 200.0 - 70.0;
        let t = DVec3::new(u(), u(), u()) * 66.0 - 1.0;
        check(&g, &rg, a, (t - a).normalize(), 0.0, 1e6, Depth::Cells).unwrap();
    }
}
