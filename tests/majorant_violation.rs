//! Density above a majorant is detected and never silently biases: the run-time counters see it,
//! the estimators stay unbiased (ratio tracking's signed weights, weighted delta tracking in
//! transmittance and in the path tracer's free flights), and the build-time check widens a
//! corrupted range grid so that the violations disappear.
//!
//! Violated bounds are made on purpose: a `Media` wrapper that reports σmaj = f·σt for a
//! homogeneous medium, and a grid medium whose `RangeGrid` is scaled by 0.5 before use.

mod common;
use brume::grid::{Grid, GridBuilder, Storage, Transform};
use brume::majorant::{DdaMode, RangeGrid, RangeParams};
use brume::math::{Aabb, Ray, Rgb, Vec3};
use brume::medium::{
    Coefficients, GridEmission, GridMedium, Homogeneous, Medium, PointProperties, Segment,
};
use brume::phase::Phase;
use brume::render::{render, RenderOptions};
use brume::sampler::Sampler;
use brume::shape::{Cuboid, Shape};
use brume::stats;
use brume::tracking::{transmittance, Estimator, Media, TransmittanceOptions};
use common::scenes::{assert_close, scene};
use glam::IVec3;
use std::sync::{Arc, Mutex};

/// The statistics are process-wide: tests that read them take turns.
static STATS: Mutex<()> = Mutex::new(());

fn lock() -> std::sync::MutexGuard<'static, ()> {
    STATS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Media whose majorants are scaled: σmaj·`maj`, σmin·`min`.
struct Scaled<'a> {
    inner: &'a [Medium],
    maj: f64,
    min: f64,
}

impl Media for Scaled<'_> {
    fn properties(&self, p: Vec3, u: f64, hero: usize) -> PointProperties {
        self.inner.properties(p, u, hero)
    }
    fn sigma_t(&self, p: Vec3) -> Rgb {
        self.inner.sigma_t(p)
    }
    fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        self.inner.majorants(ray, tmin, tmax, out);
        for s in out.iter_mut() {
            s.sigma_maj *= self.maj;
            s.sigma_min *= self.min;
        }
    }
    fn optical_depth(&self, _: &Ray, _: f64, _: f64) -> Option<Rgb> {
        None
    }
}

fn slab(sigma_t: Rgb) -> Medium {
    Medium::Homogeneous(Homogeneous {
        shape: Shape::Cuboid(Cuboid {
            aabb: Aabb::new(Vec3::new(0.0, -10.0, -10.0), Vec3::new(1.0, 10.0, 10.0)),
        }),
        coeffs: Coefficients {
            sigma_a: sigma_t,
            sigma_s: Rgb::ZERO,
            emission: Rgb::ZERO,
        },
        phase: Phase::default(),
    })
}

/// Mean and standard error of `n` transmittance estimates along x through the slab.
fn estimate<M: Media + ?Sized>(
    media: &M,
    est: Estimator,
    n: u32,
    seed: u64,
) -> ([f64; 3], [f64; 3]) {
    let opts = TransmittanceOptions {
        estimator: est,
        closed_form: false,
        ..Default::default()
    };
    let ray = Ray {
        o: Vec3::new(-1.0, 0.0, 0.0),
        d: Vec3::X,
    };
    let mut segs = Vec::new();
    common::scenes::mean_and_se((0..n).map(|i| {
        let mut smp = Sampler::from_seed(seed.wrapping_mul(1_000_003) + i as u64);
        transmittance(media, &ray, 3.0, &opts, &mut smp, &mut segs)
    }))
}

#[test]
fn transmittance_stays_unbiased_under_a_violated_homogeneous_majorant() {
    let _g = lock();
    let st = Rgb::new(2.0, 1.0, 0.5);
    let media = [slab(st)];
    let expect = [(-2.0f64).exp(), (-1.0f64).exp(), (-0.5f64).exp()];
    let cases = [
        (Estimator::Ratio, 0.5, 0.0),
        (Estimator::ResidualRatio, 0.5, 0.25),
        (Estimator::Delta, 0.5, 0.0),
        (Estimator::Ratio, 0.8, 0.0),
        (Estimator::Delta, 0.8, 0.0),
    ];
    for (i, (est, maj, min)) in cases.into_iter().enumerate() {
        let wrapped = Scaled {
            inner: &media,
            maj,
            min,
        };
        stats::reset();
        let (m, se) = estimate(&wrapped, est, 40_000, 10 + i as u64);
        stats::flush();
        let t = stats::totals();
        assert!(t.violations > 0, "{est:?} ×{maj}: no violation counted");
        // The hero-free estimators compare σt against each channel's own σmaj: ratio 1/maj.
        assert!(
            (t.worst_violation - 1.0 / maj).abs() < 1e-9 * (1.0 / maj),
            "{est:?}: worst σt/σmaj {} vs {}",
            t.worst_violation,
            1.0 / maj
        );
        assert_close(&format!("{est:?} σmaj×{maj}"), m, se, expect, 5.0, 0.0);
    }
    // A correct bound counts nothing.
    let exact = Scaled {
        inner: &media,
        maj: 1.0,
        min: 1.0,
    };
    for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
        stats::reset();
        let (m, se) = estimate(&exact, est, 20_000, 99);
        stats::flush();
        assert_eq!(stats::totals().violations, 0, "{est:?}");
        assert_close(&format!("{est:?} exact"), m, se, expect, 5.0, 1e-12);
    }
}

/// A 16³ block of density 1 (voxels 0..16) with voxel size 1/16: along an axis-parallel ray at
/// integer lateral index coordinates inside it, the line integral of the trilinear density is
/// exactly 16 voxels = 1 world unit.
fn block() -> Arc<Grid> {
    let mut b = GridBuilder::new("block", 0.0, Transform::uniform(1.0 / 16.0, Vec3::ZERO));
    for x in 0..16 {
        for y in 0..16 {
            for z in 0..16 {
                b.set_voxel(IVec3::new(x, y, z), 1.0);
            }
        }
    }
    Arc::new(b.build(Storage::F32))
}

fn grid_medium(
    sigma_a: f64,
    sigma_s: f64,
    emission: GridEmission,
    scale: Option<f32>,
) -> GridMedium {
    let mut m = GridMedium::new(
        block(),
        RangeParams::default(),
        Rgb::splat(sigma_a),
        Rgb::splat(sigma_s),
        emission,
        Phase::default(),
    );
    assert_eq!(m.ranges_widened, 0, "a correct build needs no widening");
    if let Some(f) = scale {
        let mut rg: RangeGrid = (*m.ranges).clone();
        rg.scale_ranges_for_testing(f);
        m.ranges = Arc::new(rg);
    }
    m
}

fn meter_scene(position: [f64; 3], direction: [f64; 3], env: bool) -> String {
    let env = if env {
        "[[light]]\ntype = \"environment\"\nradiance = 1.0\n"
    } else {
        ""
    };
    format!(
        r#"
        [integrator]
        type = "path"
        max_depth = 1000
        rr_depth = 1000
        [camera]
        type = "radiance_meter"
        position = {position:?}
        direction = {direction:?}
        {env}
        "#
    )
}

fn run(
    mut s: brume::scene::Scene,
    m: GridMedium,
    spp: u32,
    seed: u64,
) -> ([f64; 3], [f64; 3], stats::Totals) {
    s.media = vec![Medium::Grid(m)];
    let out = render(
        &s,
        &RenderOptions {
            spp,
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    let (mean, _) = out.film.mean(0, 0);
    let se = out.film.std_error(0, 0);
    (mean.to_array(), se.to_array(), out.stats)
}

#[test]
fn free_flight_emission_stays_unbiased_under_a_violated_grid_majorant() {
    let _g = lock();
    // Emissive absorbing block, τ = 2 along the meter ray: L = Le·(1 − e^−2).
    let s = scene(&meter_scene([-0.5, 0.5, 0.5], [1.0, 0.0, 0.0], false));
    let le = Rgb::new(1.0, 2.0, 3.0);
    let k = 1.0 - (-2.0f64).exp();
    let expect = [k, 2.0 * k, 3.0 * k];
    let m = grid_medium(2.0, 0.0, GridEmission::Constant(le), Some(0.5));
    let (mean, se, st) = run(s.clone(), m, 40_000, 3);
    assert!(st.violations > 0, "violations not detected");
    assert!(
        (st.worst_violation - 2.0).abs() < 1e-3,
        "worst {}",
        st.worst_violation
    );
    assert_close("emissive block, σmaj×0.5", mean, se, expect, 5.0, 0.0);
    // The same block with its bound intact.
    let m = grid_medium(2.0, 0.0, GridEmission::Constant(le), None);
    let (mean, se, st) = run(s, m, 20_000, 4);
    assert_eq!(st.violations, 0);
    assert_close("emissive block", mean, se, expect, 5.0, 0.0);
}

#[test]
fn furnace_stays_at_one_under_a_violated_grid_majorant() {
    let _g = lock();
    // Albedo 1 under a unit environment: radiance 1 from everywhere, inside and outside. Each
    // violated collision multiplies |β| by (σs + |σn|)/σmaj > 1, so the variance grows
    // exponentially with the violation: a mild one (σmaj = 0.9·σt) keeps the test cheap.
    for (i, pos) in [[-0.5, 0.5, 0.5], [0.5, 0.5, 0.5]].into_iter().enumerate() {
        let s = scene(&meter_scene(pos, [1.0, 0.3, 0.2], true));
        let m = grid_medium(0.0, 2.0, GridEmission::None, Some(0.9));
        let (mean, se, st) = run(s, m, 20_000, 20 + i as u64);
        assert!(st.violations > 0);
        assert!((st.worst_violation - 1.0 / 0.9).abs() < 1e-3);
        assert_close(
            &format!("furnace at {pos:?}, σmaj×0.9"),
            mean,
            se,
            [1.0; 3],
            5.0,
            0.0,
        );
    }
}

#[test]
fn verification_widens_a_corrupted_range_grid() {
    let _g = lock();
    let grid = block();
    let mut rg = RangeGrid::build(&grid, RangeParams::default());
    assert_eq!(rg.clone().verify(&grid), 0, "a fresh build verifies clean");
    let fresh = rg.clone();
    rg.scale_ranges_for_testing(0.5);
    let widened = rg.verify(&grid);
    assert!(widened > 0);
    // After the fix every value along rays lies in its segment again, and the majorants are
    // back to the truth (max 1) — not just anything larger.
    assert_eq!(rg.global_range(), fresh.global_range());
    assert_eq!(rg.clone().verify(&grid), 0, "verification is idempotent");
    for y in 0..18 {
        let o = glam::DVec3::new(-3.0, y as f64 - 0.5, 7.25);
        for s in rg.segments(o, glam::DVec3::X, 0.0, 30.0) {
            assert_bounds_along_x(&grid, o, &s, y);
        }
    }
    // In a render, the verified copy shows no violation and the furnace holds.
    let s = scene(&meter_scene([0.5, 0.5, 0.5], [1.0, 0.3, 0.2], true));
    let mut m = grid_medium(0.0, 3.0, GridEmission::None, None);
    m.ranges = Arc::new(rg);
    let (mean, se, st) = run(s, m, 10_000, 31);
    assert_eq!(st.violations, 0);
    assert_close("furnace, verified ranges", mean, se, [1.0; 3], 5.0, 0.0);
}

#[test]
fn verification_widens_corrupted_uniform_cells() {
    let _g = lock();
    let grid = block();
    // 8³ cells over the block's support box, walked one by one: the segments a ray gets are the
    // cells themselves, so a cell left halved shows as a value above its segment's bound.
    let params = RangeParams {
        mode: DdaMode::Uniform,
        resolution: Some(8),
        merge: 0.0,
        ..Default::default()
    };
    let mut rg = RangeGrid::build(&grid, params);
    assert_eq!(rg.clone().verify(&grid), 0, "a fresh build verifies clean");
    let fresh = rg.clone();
    rg.scale_ranges_for_testing(0.5);
    let halved = |rg: &RangeGrid, o: glam::DVec3| {
        rg.segments(o, glam::DVec3::X, 0.0, 30.0)
            .any(|s| s.max < 1.0 && s.t1 > 4.0 && s.t0 < 16.0)
    };
    let o = glam::DVec3::new(-3.0, 7.5, 7.25);
    assert!(halved(&rg, o), "the corruption reaches the cells");
    assert!(rg.verify(&grid) > 0);
    assert_eq!(rg.clone().verify(&grid), 0, "verification is idempotent");
    for y in 0..18 {
        let o = glam::DVec3::new(-3.0, y as f64 - 0.5, 7.25);
        let a: Vec<_> = rg.segments(o, glam::DVec3::X, 0.0, 30.0).collect();
        let b: Vec<_> = fresh.segments(o, glam::DVec3::X, 0.0, 30.0).collect();
        // The maxima are back to the fresh build's, not just anything larger (the halved minima
        // stay: a lower minimum is still a bound, and verification only widens).
        assert_eq!(a.len(), b.len(), "y {y}");
        for (s, f) in a.iter().zip(&b) {
            assert_eq!(s.max, f.max, "y {y}");
            assert!(s.min <= f.min, "y {y}");
            assert_bounds_along_x(&grid, o, s, y);
        }
    }
}

#[test]
fn verification_covers_tiles_background_and_constant_bricks() {
    let _g = lock();
    // A tile of 0.25, a constant brick of 3 inside it, one leaf of ramps and a background of
    // 0.5 around: every kind of value a brick box can reach.
    let mut b = GridBuilder::new("mixed", 0.5, Transform::default());
    b.fill_tile(IVec3::new(0, 0, 0), 128, 0.25);
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                b.set_voxel(IVec3::new(120 + x, 40 + y, 64 + z), 3.0);
                b.set_voxel(IVec3::new(8 + x, 8 + y, 8 + z), (x + 2 * y + 3 * z) as f32);
            }
        }
    }
    let grid = b.build(Storage::F32);
    for params in [
        RangeParams::default(),
        RangeParams {
            tight: 0.0,
            merge: 0.0,
            ..Default::default()
        },
    ] {
        let mut rg = RangeGrid::build(&grid, params);
        assert_eq!(rg.clone().verify(&grid), 0, "{params:?}: fresh build");
        rg.scale_ranges_for_testing(0.0);
        assert!(rg.verify(&grid) > 0);
        // Rays crossing the tile edge, the constant brick and the leaf stay bounded.
        for (o, d) in [
            ([-4.0, 44.5, 67.5], [1.0, 0.0, 0.0]),
            ([124.0, -3.0, 66.0], [0.0, 1.0, 0.01]),
            ([10.0, 10.0, -5.0], [0.01, 0.02, 1.0]),
            ([-3.0, -3.0, -3.0], [1.0, 1.0, 1.0]),
        ] {
            let (o, d) = (glam::DVec3::from(o), glam::DVec3::from(d).normalize());
            for s in rg.segments(o, d, 0.0, 300.0) {
                for j in 0..=32 {
                    let t = s.t0 + (s.t1 - s.t0) * j as f64 / 32.0;
                    let v = grid.sample_index(o + d * t);
                    assert!(
                        bounded(s.min, s.max, v),
                        "{o} {d} t {t}: {v} ∉ [{}, {}]",
                        s.min,
                        s.max
                    );
                }
            }
        }
    }
}

/// A random grid: leaves of signed values (some sparse), constant bricks, large tiles and a
/// background, scattered far enough apart to use the hashed top level now and then.
fn random_grid(seed: u64) -> Grid {
    let mut s = seed;
    let mut next = move || {
        s = brume::sampler::mix64(s.wrapping_add(0x9e37_79b9_7f4a_7c15));
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let bg = if next() < 0.5 {
        0.0
    } else {
        next() as f32 - 0.3
    };
    let mut b = GridBuilder::new("random", bg, Transform::default());
    if next() < 0.6 {
        let o = IVec3::new(-128 + 128 * (next() * 3.0) as i32, 0, -128);
        b.fill_tile(o, 128, next() as f32 * 2.0);
    }
    let spread = if next() < 0.3 { 4000.0 } else { 60.0 };
    for _ in 0..(2 + (next() * 12.0) as usize) {
        let o = IVec3::new(
            ((next() - 0.5) * spread) as i32,
            ((next() - 0.5) * spread) as i32,
            ((next() - 0.5) * spread) as i32,
        ) & !7;
        if next() < 0.25 {
            let v = next() as f32 * 3.0 - 1.0;
            b.set_leaf(o, &[v; 512]);
        } else {
            let sparsity = next();
            let vals: [f32; 512] = std::array::from_fn(|_| {
                let u = next();
                if u < sparsity {
                    0.0
                } else {
                    (u * 4.0 - 1.0) as f32
                }
            });
            b.set_leaf(o, &vals);
        }
    }
    b.build(Storage::F32)
}

#[test]
fn verification_never_widens_a_correct_build() {
    // No false alarms: fresh builds of random grids verify clean under every parameter set,
    // and a zeroed copy is widened back into a bound that holds along rays.
    for seed in 0..12u64 {
        let grid = random_grid(seed);
        for params in [
            RangeParams::default(),
            RangeParams {
                tight: 0.0,
                merge: 0.0,
                ..Default::default()
            },
            RangeParams {
                tight: 10.0,
                merge: 0.5,
                ..Default::default()
            },
        ] {
            let mut rg = RangeGrid::build(&grid, params);
            assert_eq!(rg.clone().verify(&grid), 0, "seed {seed} {params:?}");
            rg.scale_ranges_for_testing(0.0);
            rg.verify(&grid);
            let Some((lo, hi)) = grid.index_bbox() else {
                continue;
            };
            let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
            for k in 0..8 {
                let a = lo - 2.0 + (hi - lo + 4.0) * glam::DVec3::new(0.13 * k as f64, 0.5, 0.71);
                let b =
                    lo - 2.0 + (hi - lo + 4.0) * glam::DVec3::new(0.97 - 0.1 * k as f64, 0.2, 0.05);
                let d = (b - a).normalize();
                let len = (b - a).length();
                for s in rg.segments(a, d, 0.0, len) {
                    for j in 0..=8 {
                        let t = s.t0 + (s.t1 - s.t0) * j as f64 / 8.0;
                        let v = grid.sample_index(a + d * t);
                        assert!(
                            bounded(s.min, s.max, v),
                            "seed {seed}: {v} ∉ [{}, {}]",
                            s.min,
                            s.max
                        );
                    }
                }
            }
        }
    }
}

/// `v ∈ [min, max]` up to the rounding of a sample point at a segment's end landing in the
/// neighbouring cell (as in `tests/grid_majorant.rs`).
fn bounded(min: f32, max: f32, v: f32) -> bool {
    let eps = 1e-5 * (1.0 + v.abs());
    min - eps <= v && v <= max + eps
}

/// The grid's value at 17 points along segment `s` of the ray from `o` along +x (the `y`-th of a
/// fan of rays) lies within the segment's range.
fn assert_bounds_along_x(grid: &Grid, o: glam::DVec3, s: &brume::majorant::Segment, y: i32) {
    for j in 0..=16 {
        let t = s.t0 + (s.t1 - s.t0) * j as f64 / 16.0;
        let v = grid.sample_index(o + glam::DVec3::X * t);
        assert!(
            bounded(s.min, s.max, v),
            "y {y}: value {v} outside [{}, {}]",
            s.min,
            s.max
        );
    }
}
