//! Grid media: tracking estimators against known optical depths through heterogeneous grids, a
//! constant-density grid against the homogeneous medium, and the height fog's closed form
//! against tracking. Fixed seeds; tolerances are 5 standard errors.

mod common;
use brume::grid::{Grid, Transform};
use brume::majorant::RangeParams;
use brume::math::{Ray, Rgb, Vec3};
use brume::medium::{GridEmission, GridMedium, HeightFog, Medium};
use brume::phase::Phase;
use brume::sampler::Sampler;
use brume::tracking::{transmittance, Estimator, Media, TransmittanceOptions};
use common::scenes::assert_close;
use std::sync::Arc;

/// A 33³ grid (voxel size 1/32 over [0, 1]³) with density ρ = value(i, j, k).
fn grid(f: impl Fn(usize, usize, usize) -> f32) -> Arc<Grid> {
    let n = 33;
    let mut v = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                v.push(f(i, j, k));
            }
        }
    }
    Arc::new(
        Grid::from_dense(
            "d",
            [n, n, n],
            &v,
            Transform::uniform(1.0 / 32.0, Vec3::ZERO),
            0.0,
        )
        .unwrap(),
    )
}

fn medium(g: Arc<Grid>, sigma: f64) -> Medium {
    Medium::Grid(GridMedium::new(
        g,
        RangeParams::default(),
        Rgb::ZERO,
        Rgb::splat(sigma),
        GridEmission::None,
        Phase::default(),
    ))
}

/// Mean and standard error of an estimator over `n` runs.
fn estimate(
    media: &[Medium],
    ray: &Ray,
    tmax: f64,
    est: Estimator,
    n: u32,
    seed: u64,
) -> (f64, f64) {
    let opts = TransmittanceOptions {
        estimator: est,
        closed_form: false,
        ..Default::default()
    };
    let mut segs = Vec::new();
    let (mut s, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let mut smp = Sampler::from_seed(seed.wrapping_mul(1_000_003) + i as u64);
        let t = transmittance(media, ray, tmax, &opts, &mut smp, &mut segs).y;
        s += t;
        s2 += t * t;
    }
    let m = s / n as f64;
    (m, ((s2 / n as f64 - m * m).max(0.0) / n as f64).sqrt())
}

#[test]
fn tracking_estimators_give_exp_minus_tau_through_a_heterogeneous_grid() {
    // ρ = x on the voxels (exact under trilinear interpolation) and a linear ramp to the
    // background 0 over the last voxel: along y = z = 0.5 in +x, ∫ρ dx = 1/2 + 1/64.
    let g = grid(|i, _, _| i as f32 / 32.0);
    let ray = Ray::new(Vec3::new(-0.5, 0.5, 0.5), Vec3::X);
    let integral = 0.5 + 1.0 / 64.0;
    for tau in [1e-4, 1e-2, 0.5, 2.0, 8.0, 20.0, 50.0] {
        let media = [medium(g.clone(), tau / integral)];
        let expect = (-tau).exp();
        for (k, est) in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta]
            .into_iter()
            .enumerate()
        {
            let (m, se) = estimate(&media, &ray, 10.0, est, 20000, 7 + k as u64);
            // At τ ≥ 20 (T ≤ 2e-9) 20 000 runs cannot resolve T; there the estimate must only be
            // finite and within 1e-6 of it.
            let floor = if tau >= 20.0 { 1e-6 } else { 1e-12 };
            // At tiny τ a run meets a tentative collision with probability ≈ τ_maj, so the sample
            // standard error can be 0 by chance; each estimator's per-run variance is at most
            // about τ_maj there, which bounds the true standard error from above.
            let mut segs = Vec::new();
            media[..].majorants(&ray, 0.0, 10.0, &mut segs);
            let tau_maj: f64 = segs.iter().map(|s| s.sigma_maj.y * (s.t1 - s.t0)).sum();
            let se = se.max((tau_maj.min(1.0) / 20000.0).sqrt());
            assert!(m.is_finite() && se.is_finite());
            assert!(
                (m - expect).abs() <= 5.0 * se + floor,
                "{est:?} τ={tau}: {m} ± {se} vs {expect}"
            );
        }
    }
}

#[test]
fn a_blobby_grid_matches_quadrature_of_its_own_interpolant() {
    let g = grid(|i, j, k| {
        let (x, y, z) = (
            i as f32 / 32.0 - 0.5,
            j as f32 / 32.0 - 0.4,
            k as f32 / 32.0 - 0.55,
        );
        (-(x * x + y * y + z * z) * 12.0).exp() * 3.0
    });
    let ray = Ray::new(Vec3::new(-0.2, 0.1, 0.0), Vec3::new(1.0, 0.6, 0.9));
    let n = 200_000;
    let mut q = 0.0;
    for s in 0..n {
        let t = 3.0 * (s as f64 + 0.5) / n as f64;
        q += g.sample_world(ray.at(t)) as f64;
    }
    let tau = 2.0 * q * 3.0 / n as f64; // σ = 2
    let expect = (-tau).exp();
    let media = [medium(g, 2.0)];
    for (k, est) in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta]
        .into_iter()
        .enumerate()
    {
        let (m, se) = estimate(&media, &ray, 3.0, est, 20000, 99 + k as u64);
        assert!(
            (m - expect).abs() <= 5.0 * se + 1e-6,
            "{est:?}: {m} ± {se} vs {expect} (τ = {tau})"
        );
    }
}

#[test]
fn height_fog_tracking_matches_its_closed_form_on_slanted_rays() {
    let fog = Medium::HeightFog(HeightFog {
        density: 0.8,
        falloff: 1.2,
        ground: 0.0,
        sigma_a: Rgb::splat(0.2),
        sigma_s: Rgb::splat(0.8),
        phase: Phase::default(),
    });
    for (i, d) in [
        Vec3::new(1.0, 0.25, 0.0),
        Vec3::new(0.3, -0.6, 1.0),
        Vec3::new(1.0, 0.0, 0.1),
    ]
    .into_iter()
    .enumerate()
    {
        let ray = Ray::new(Vec3::new(0.0, 1.5, 0.0), d);
        let tmax = 6.0;
        let exact = (-fog.optical_depth(&ray, 0.0, tmax).unwrap().y).exp();
        let media = [fog.clone()];
        for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
            let (m, se) = estimate(&media, &ray, tmax, est, 20000, 300 + i as u64);
            assert!(
                (m - exact).abs() <= 5.0 * se + 1e-12,
                "{est:?} {d:?}: {m} ± {se} vs {exact}"
            );
        }
    }
}

#[test]
fn a_constant_density_grid_renders_like_the_homogeneous_medium() {
    // Density 1 on every voxel and as background: the grid medium is exactly constant over its
    // bounds, so it must render like a homogeneous box with those bounds.
    let text = r#"
        [integrator]
        type = "path"
        [camera]
        type = "radiance_meter"
        position = [0.3, 0.4, 3.0]
        direction = [0.0, 0.05, -1.0]
        [[light]]
        type = "directional"
        direction = [-0.5, -1.0, -0.3]
        irradiance = [2.0, 1.5, 1.0]
        [[light]]
        type = "environment"
        radiance = 0.2
        [[medium]]
        type = "homogeneous"
        shape = { type = "box", min = [0, 0, 0], max = [1, 1, 1] }
        sigma_s = [2.0, 3.0, 4.0]
        sigma_a = 0.5
        phase = { type = "hg", g = 0.6 }
    "#;
    let mut homogeneous = common::scenes::scene(text);
    let g = Arc::new(
        Grid::from_dense(
            "d",
            [9, 9, 9],
            &[1.0; 729],
            Transform::uniform(1.0 / 8.0, Vec3::ZERO),
            1.0,
        )
        .unwrap(),
    );
    let bounds = g.world_bbox();
    let Medium::Homogeneous(h) = &mut homogeneous.media[0] else {
        unreachable!()
    };
    h.shape = brume::shape::Shape::Cuboid(brume::shape::Cuboid { aabb: bounds });
    let phase = h.phase;
    let mut gridded = homogeneous.clone();
    gridded.media = vec![Medium::Grid(GridMedium::new(
        g,
        RangeParams::default(),
        Rgb::splat(0.5),
        Rgb::new(2.0, 3.0, 4.0),
        GridEmission::None,
        phase,
    ))];
    let run = |s: &brume::scene::Scene, seed| {
        let f = common::scenes::film(s, 40000, seed);
        let (m, _) = f.mean(0, 0);
        let se = f.std_error(0, 0);
        ([m.x, m.y, m.z], [se.x, se.y, se.z])
    };
    let (a, sa) = run(&gridded, 1);
    let (b, sb) = run(&homogeneous, 2);
    let se = [0, 1, 2].map(|c| (sa[c] * sa[c] + sb[c] * sb[c]).sqrt());
    assert_close("grid vs homogeneous", a, se, b, 5.0, 0.0);
}

#[test]
fn furnace_holds_in_a_heterogeneous_grid_with_and_without_gradient_shading() {
    for (i, shading) in ["", "gradient_shading = { weight = 1.0, scale = 2.0 }"]
        .into_iter()
        .enumerate()
    {
        let text = format!(
            r#"
            [integrator]
            type = "path"
            max_depth = 100000
            {shading}
            [camera]
            type = "radiance_meter"
            position = [0.1, 0.0, 4.0]
            direction = [0.0, 0.02, -1.0]
            [[light]]
            type = "environment"
            radiance = 1.0
            [grids.blob]
            type = "procedural"
            field = {{ type = "gaussians", blobs = [{{ centre = [0, 0, 0], sigma = 0.5, weight = 1.0 }}, {{ centre = [0.4, 0.3, 0], sigma = 0.3, weight = 0.8 }}] }}
            bake = {{ min = [-1.5, -1.5, -1.5], max = [1.5, 1.5, 1.5], resolution = [24, 24, 24] }}
            [[medium]]
            type = "grid"
            density = "blob"
            sigma_s = [3.0, 6.0, 12.0]
            phase = {{ type = "hg", g = 0.7 }}
            "#
        );
        let (m, se) = common::scenes::meter(&text, 20000, 40 + i as u64);
        assert_close(
            &format!("grid furnace {shading}"),
            m,
            se,
            [1.0; 3],
            5.0,
            1e-9,
        );
    }
}

#[test]
fn tracking_estimators_give_exp_minus_tau_through_a_homogeneous_medium() {
    use brume::medium::{Coefficients, Homogeneous};
    use brume::shape::{Cuboid, Shape};
    let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
    for tau in [1e-4, 1e-2, 1.0, 5.0, 20.0, 50.0] {
        let media = [Medium::Homogeneous(Homogeneous {
            shape: Shape::Cuboid(Cuboid {
                aabb: brume::math::Aabb::new(Vec3::ZERO, Vec3::ONE),
            }),
            coeffs: Coefficients {
                sigma_a: Rgb::splat(tau * 0.3),
                sigma_s: Rgb::splat(tau * 0.7),
                emission: Rgb::ZERO,
            },
            phase: Phase::default(),
        })];
        let expect = (-tau).exp();
        for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
            let (m, se) = estimate(&media, &ray, 10.0, est, 20000, 500);
            // With a tight majorant every estimator is binary (a collision zeroes it), so the
            // binomial σ = sqrt(T(1 − T)/n) bounds the error even when no collision was seen.
            let se = se.max((expect * (1.0 - expect) / 20000.0).sqrt());
            let floor = if tau >= 20.0 { 1e-6 } else { 1e-12 };
            assert!(
                (m - expect).abs() <= 5.0 * se + floor + 1e-12 * expect,
                "{est:?} τ={tau}: {m} ± {se} vs {expect}"
            );
        }
        // Residual ratio tracking with the exact control is exact.
        let (m, se) = estimate(&media, &ray, 10.0, Estimator::ResidualRatio, 10, 1);
        assert!(
            (m - expect).abs() <= 1e-12 * expect + 1e-300,
            "τ={tau}: {m} ± {se}"
        );
    }
}
