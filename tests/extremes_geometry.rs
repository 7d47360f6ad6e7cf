//! Geometric extremes stay finite and correct: voxel sizes from 1e-6 to 1e6, a grid 1e6 away from
//! the origin, the camera inside a medium, rays exactly along brick faces and through brick
//! corners (including the trilinear apron at a brick's high face), an empty grid and a single
//! active voxel.
//!
//! The reference is the exact line integral of the trilinear density: along a line the
//! interpolant is a cubic polynomial in t inside each cell, so Simpson's rule on every piece
//! between cell-boundary crossings integrates it exactly. Estimates are compared with e^−τ with
//! fixed seeds and 5σ tolerances (the sample standard error, floored by the binomial one of a
//! binary estimator with the same mean, for cases where no collision may happen at all).

mod common;
use brume::grid::{Grid, GridBuilder, Storage, Transform};
use brume::majorant::RangeParams;
use brume::math::{Ray, Rgb};
use brume::medium::{GridEmission, GridMedium, Medium, Segment};
use brume::phase::Phase;
use brume::render::{render, RenderOptions};
use brume::sampler::Sampler;
use brume::scene::Scene;
use brume::tracking::{transmittance, Estimator, Media, TransmittanceOptions};
use common::scenes::{assert_close, scene};
use glam::{DVec3, IVec3};
use std::sync::Arc;

const ESTIMATORS: [Estimator; 3] = [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta];

/// ∫ density along the world ray over [t0, t1]: Simpson on each piece between the crossings of
/// integer index planes (exact for the cubic the trilinear interpolant is on each piece).
fn line_integral(grid: &Grid, ray: &Ray, t0: f64, t1: f64) -> f64 {
    let (iray, _) = grid.transform().world_ray_to_index(ray);
    let mut cuts = vec![t0, t1];
    for a in 0..3 {
        let (o, d) = (iray.o[a], iray.d[a]);
        if d == 0.0 {
            continue;
        }
        let (ia, ib) = (o + d * t0, o + d * t1);
        let (lo, hi) = (ia.min(ib).floor() as i64, ia.max(ib).ceil() as i64);
        for k in lo..=hi {
            let t = (k as f64 - o) / d;
            if t > t0 && t < t1 {
                cuts.push(t);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let f = |t: f64| grid.sample_index_f64(iray.o + iray.d * t);
    cuts.windows(2)
        .map(|w| (w[1] - w[0]) / 6.0 * (f(w[0]) + 4.0 * f(0.5 * (w[0] + w[1])) + f(w[1])))
        .sum()
}

fn medium(grid: Arc<Grid>, sigma: Rgb, emission: GridEmission, params: RangeParams) -> Medium {
    Medium::Grid(GridMedium::new(
        grid,
        params,
        sigma * 0.5,
        sigma * 0.5,
        emission,
        Phase::default(),
    ))
}

/// A 3×2×2-brick grid of smooth but non-separable positive values, distinct in every brick.
fn bumpy(h: f64, origin: DVec3) -> Arc<Grid> {
    let mut b = GridBuilder::new("bumpy", 0.0, Transform::uniform(h, origin));
    for x in 0..24 {
        for y in 0..16 {
            for z in 0..16 {
                let v = 1.0
                    + 0.5 * ((x as f64) * 0.7).sin() * ((y as f64) * 0.4 + (z as f64) * 0.3).cos()
                    + 0.25 * (((x / 8) + 2 * (y / 8) + 3 * (z / 8)) % 4) as f64;
                b.set_voxel(IVec3::new(x, y, z), v as f32);
            }
        }
    }
    Arc::new(b.build(Storage::F32))
}

/// Mean and floored standard error of `n` transmittance estimates along `ray` to `tmax`.
fn estimate(
    media: &[Medium],
    est: Estimator,
    ray: &Ray,
    tmax: f64,
    n: u32,
    seed: u64,
) -> (f64, f64) {
    let opts = TransmittanceOptions {
        estimator: est,
        closed_form: false,
        ..Default::default()
    };
    let mut segs = Vec::new();
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let mut smp = Sampler::from_seed(seed * 104_729 + i as u64);
        let t = transmittance(media, ray, tmax, &opts, &mut smp, &mut segs);
        assert!(brume::math::is_finite(t), "non-finite {t}");
        assert!(t.x == t.y && t.y == t.z || est == Estimator::Delta);
        s1 += t.x;
        s2 += t.x * t.x;
    }
    let nf = n as f64;
    let m = s1 / nf;
    (m, ((s2 / nf - m * m).max(0.0) / (nf - 1.0)).sqrt())
}

fn check_t(what: &str, media: &[Medium], ray: &Ray, tmax: f64, tau: f64, seed: u64) {
    let n = 1500;
    let expect = (-tau).exp();
    for est in ESTIMATORS {
        let (m, se) = estimate(media, est, ray, tmax, n, seed);
        let floor = (expect * (1.0 - expect) / n as f64).sqrt();
        assert_close(
            &format!("{what} {est:?} τ={tau}"),
            [m; 3],
            [se.max(floor); 3],
            [expect; 3],
            5.0,
            0.0,
        );
    }
}

#[test]
fn voxel_sizes_from_1e_minus_6_to_1e6_give_the_same_transmittance() {
    // The same optical depth in voxel units: σ = 0.08/h. Rays are the same in index space.
    let dirs = [
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 0.37, 0.21).normalize(),
        DVec3::new(0.3, 1.0, -0.6).normalize(),
    ];
    let origins = [
        DVec3::new(-2.0, 7.3, 5.5),
        DVec3::new(-2.0, 1.5, 2.25),
        DVec3::new(11.0, -3.0, 14.0),
    ];
    let mut taus: Vec<f64> = Vec::new();
    for (k, h) in [1e-6, 1.0, 1e6].into_iter().enumerate() {
        let grid = bumpy(h, DVec3::ZERO);
        let sigma = 0.08 / h;
        let m = [medium(
            grid.clone(),
            Rgb::splat(sigma),
            GridEmission::None,
            RangeParams::default(),
        )];
        for (i, (o, d)) in origins.iter().zip(dirs).enumerate() {
            let ray = Ray { o: *o * h, d };
            let tmax = 60.0 * h;
            let tau = sigma * line_integral(&grid, &ray, 0.0, tmax);
            if k == 0 {
                taus.push(tau);
            } else {
                let rel = (tau - taus[i]).abs() / taus[i];
                assert!(rel < 1e-9, "h={h}: τ {tau} vs {} at h=1e-6", taus[i]);
            }
            assert!(tau > 0.3 && tau < 5.0, "a useful optical depth: {tau}");
            check_t(
                &format!("h={h:e} ray {i}"),
                &m,
                &ray,
                tmax,
                tau,
                10 + i as u64,
            );
        }
        // Free flights: the meter through the emissive absorbing grid sees Le·(1 − e^−τ).
        let ray = Ray {
            o: origins[1] * h,
            d: dirs[1],
        };
        let tau = sigma * line_integral(&grid, &ray, 0.0, 60.0 * h);
        emissive_meter(&format!("h={h:e}"), grid, sigma, &ray, tau, 20 + k as u64);
    }
}

/// The meter along `ray` through `grid` as a purely absorbing emitter of σa = `sigma`·density.
fn emissive_meter(what: &str, grid: Arc<Grid>, sigma: f64, ray: &Ray, tau: f64, seed: u64) {
    let le = Rgb::new(1.0, 3.0, 0.5);
    let mut s = meter(ray.o, ray.d, None);
    s.media = vec![Medium::Grid(GridMedium::new(
        grid,
        RangeParams::default(),
        Rgb::splat(sigma),
        Rgb::ZERO,
        GridEmission::Constant(le),
        Phase::default(),
    ))];
    let (mean, se) = run(&s, 3000, seed);
    let k = -(-tau).exp_m1();
    let what = format!("{what}: emissive meter, τ={tau}");
    assert_close(&what, mean, se, (le * k).to_array(), 5.0, 0.0);
}

#[test]
fn a_grid_1e6_from_the_origin_matches_the_one_at_the_origin() {
    let h = 0.01;
    let shift = DVec3::new(1e6, -1e6, 1e6);
    let near = bumpy(h, DVec3::ZERO);
    let far = bumpy(h, shift);
    let sigma = 8.0;
    let m = [medium(
        far.clone(),
        Rgb::splat(sigma),
        GridEmission::None,
        RangeParams::default(),
    )];
    for (i, (o, d)) in [
        (DVec3::new(-0.02, 0.073, 0.055), DVec3::X),
        (
            DVec3::new(-0.02, 0.015, 0.0225),
            DVec3::new(1.0, 0.37, 0.21).normalize(),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let tau = sigma * line_integral(&near, &Ray { o, d }, 0.0, 1.0);
        let ray = Ray { o: o + shift, d };
        let tau_far = sigma * line_integral(&far, &ray, 0.0, 1.0);
        assert!(
            (tau_far - tau).abs() < 1e-6 * tau,
            "τ {tau_far} vs {tau} at the origin"
        );
        check_t(
            &format!("shifted ray {i}"),
            &m,
            &ray,
            1.0,
            tau,
            30 + i as u64,
        );
        let what = format!("shifted ray {i}");
        emissive_meter(&what, far.clone(), sigma, &ray, tau, 40 + i as u64);
    }
}

/// A 3×3×3-brick grid whose values jump from brick to brick (and vary inside), so that a ray
/// along a face or through a corner sees values of several bricks at once.
fn blocky() -> Arc<Grid> {
    let mut b = GridBuilder::new("blocky", 0.0, Transform::default());
    for x in 0..24 {
        for y in 0..24 {
            for z in 0..24 {
                let brick = (x / 8) + 3 * (y / 8) + 9 * (z / 8);
                let v = 0.05
                    + 0.1 * ((brick * 7) % 11) as f64
                    + 0.01 * ((x + 2 * y + 3 * z) % 5) as f64;
                b.set_voxel(IVec3::new(x, y, z), v as f32);
            }
        }
    }
    Arc::new(b.build(Storage::F32))
}

#[test]
fn rays_along_brick_faces_and_through_brick_corners() {
    let grid = blocky();
    let rays: Vec<(&str, Ray)> = vec![
        (
            "along the edge y = z = 8",
            Ray {
                o: DVec3::new(-3.0, 8.0, 8.0),
                d: DVec3::X,
            },
        ),
        (
            "in the face x = 16 (high-face apron of brick 1)",
            Ray {
                o: DVec3::new(16.0, -3.0, 4.5),
                d: DVec3::new(0.0, 1.0, 0.35).normalize(),
            },
        ),
        (
            "along the edge x = 8, z = 16",
            Ray {
                o: DVec3::new(8.0, 30.0, 16.0),
                d: -DVec3::Y,
            },
        ),
        (
            "through the corners (8,8,8), (16,16,16)",
            Ray {
                o: DVec3::splat(-2.0),
                d: DVec3::ONE.normalize(),
            },
        ),
        (
            "through the corner (16, 8, 16) obliquely",
            Ray {
                o: DVec3::new(16.0 - 12.0, 8.0 - 6.0, 16.0 - 4.0),
                d: DVec3::new(12.0, 6.0, 4.0).normalize(),
            },
        ),
        (
            "in the high-face ramp x = 23.5 (last data at 23)",
            Ray {
                o: DVec3::new(23.5, -1.0, 3.0),
                d: DVec3::new(0.0, 1.0, 0.0),
            },
        ),
        (
            "in the grid's low data face z = 0",
            Ray {
                o: DVec3::new(-2.0, 4.0, 0.0),
                d: DVec3::new(1.0, 0.5, 0.0).normalize(),
            },
        ),
        (
            "along the edge x = y = 24 (zero density: τ = 0 exactly)",
            Ray {
                o: DVec3::new(24.0, 24.0, -5.0),
                d: DVec3::Z,
            },
        ),
    ];
    let sigma = 0.12;
    for params in [
        RangeParams::default(),
        RangeParams {
            tight: 0.0,
            merge: 0.0,
            ..Default::default()
        },
    ] {
        let m = [medium(
            grid.clone(),
            Rgb::splat(sigma),
            GridEmission::None,
            params,
        )];
        for (i, (name, ray)) in rays.iter().enumerate() {
            let tmax = 60.0;
            let tau = sigma * line_integral(&grid, ray, 0.0, tmax);
            // Majorants bound the density at many points of every segment.
            let mut segs: Vec<Segment> = Vec::new();
            m[..].majorants(ray, 0.0, tmax, &mut segs);
            for s in &segs {
                for j in 0..=64 {
                    let t = s.t0 + (s.t1 - s.t0) * j as f64 / 64.0;
                    let st = m[..].sigma_t(ray.at(t)).x;
                    assert!(
                        st <= s.sigma_maj.x * (1.0 + 1e-6) && st >= s.sigma_min.x * (1.0 - 1e-6),
                        "{name}: σt {st} ∉ [{}, {}] at t {t}",
                        s.sigma_min.x,
                        s.sigma_maj.x
                    );
                }
            }
            check_t(
                &format!("{name} ({params:?})"),
                &m,
                ray,
                tmax,
                tau,
                50 + i as u64,
            );
        }
    }
}

#[test]
fn an_empty_grid_is_transparent() {
    let grid = Arc::new(
        GridBuilder::new("empty", 0.0, Transform::uniform(0.1, DVec3::ZERO)).build(Storage::F32),
    );
    assert!(grid.index_bbox().is_none());
    let m = [medium(
        grid,
        Rgb::splat(5.0),
        GridEmission::Constant(Rgb::ONE),
        RangeParams::default(),
    )];
    let ray = Ray {
        o: DVec3::new(-1.0, 0.2, 0.3),
        d: DVec3::new(1.0, 0.1, 0.0).normalize(),
    };
    let mut segs = vec![Segment {
        t0: 0.0,
        t1: 1.0,
        sigma_maj: Rgb::ONE,
        sigma_min: Rgb::ZERO,
    }];
    m[..].majorants(&ray, 0.0, f64::INFINITY, &mut segs);
    assert!(
        segs.is_empty(),
        "majorant segments of an empty grid: {segs:?}"
    );
    for est in ESTIMATORS {
        let (mean, se) = estimate(&m, est, &ray, f64::INFINITY, 50, 1);
        assert_eq!((mean, se), (1.0, 0.0), "{est:?}");
    }
    let mut s = meter(DVec3::new(-1.0, 0.0, 0.0), DVec3::X, Some(0.25));
    s.media = m.to_vec();
    let (mean, se) = run(&s, 200, 2);
    for c in 0..3 {
        assert!(
            (mean[c] - 0.25).abs() < 1e-12 && se[c] < 1e-7,
            "{mean:?} ± {se:?}"
        );
    }
}

#[test]
fn a_single_active_voxel_integrates_as_a_tent() {
    let h = 0.5;
    let mut b = GridBuilder::new("one", 0.0, Transform::uniform(h, DVec3::ZERO));
    b.set_voxel(IVec3::new(3, 4, 5), 2.0);
    let grid = Arc::new(b.build(Storage::F32));
    let sigma = 1.5;
    let m = [medium(
        grid.clone(),
        Rgb::splat(sigma),
        GridEmission::None,
        RangeParams::default(),
    )];
    // Along x through the voxel's centre the density is a tent of height 2 and half-width one
    // voxel: ∫ = 2·h, in closed form.
    let axis = Ray {
        o: DVec3::new(0.0, 4.0 * h, 5.0 * h),
        d: DVec3::X,
    };
    let tent = line_integral(&grid, &axis, 0.0, 10.0);
    assert!((tent - 2.0 * h).abs() < 1e-12, "tent integral {tent}");
    check_t("single voxel, axis", &m, &axis, 10.0, sigma * tent, 70);
    // Obliquely through the voxel and off-centre: the cubic pieces, integrated exactly.
    let oblique = Ray {
        o: DVec3::new(1.0, 1.6, 2.9) * h,
        d: DVec3::new(2.0, 2.5, 2.0).normalize(),
    };
    let tau = sigma * line_integral(&grid, &oblique, 0.0, 10.0);
    assert!(tau > 0.1, "the oblique ray meets the voxel: τ {tau}");
    check_t("single voxel, oblique", &m, &oblique, 10.0, tau, 71);
}

fn meter(position: DVec3, direction: DVec3, env: Option<f64>) -> Scene {
    let env = env
        .map(|r| format!("[[light]]\ntype = \"environment\"\nradiance = {r}\n"))
        .unwrap_or_default();
    scene(&format!(
        "[integrator]\ntype = \"path\"\nmax_depth = 10000\n[camera]\ntype = \"radiance_meter\"\nposition = {:?}\ndirection = {:?}\n{env}",
        position.to_array(),
        direction.to_array()
    ))
}

fn run(s: &Scene, spp: u32, seed: u64) -> ([f64; 3], [f64; 3]) {
    let out = render(
        s,
        &RenderOptions {
            spp,
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(out.nonfinite, 0);
    let (m, _) = out.film.mean(0, 0);
    (m.to_array(), out.film.std_error(0, 0).to_array())
}

#[test]
fn the_camera_inside_a_medium() {
    // Inside an emissive absorbing medium the meter sees Le·(1 − e^−τ) with τ from the camera to
    // the far side only.
    let le = Rgb::new(1.0, 0.5, 2.0);
    let spp = 6000;
    let homog = scene(&format!(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "radiance_meter"
        position = [0.3, 0.5, 0.5]
        direction = [1, 0.5, 0]
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "box", min = [0, 0, 0], max = [1, 1, 1] }}
        sigma_a = 2.0
        emission = {:?}
        "#,
        le.to_array()
    ));
    let k = -(-2.0f64 * 0.7 * (1.25f64).sqrt()).exp_m1();
    let (mean, se) = run(&homog, spp, 3);
    assert_close(
        "camera inside a homogeneous medium",
        mean,
        se,
        (le * k).to_array(),
        5.0,
        0.0,
    );
    // Inside a grid medium (voxel size 1/24), emitting, starting between voxels of two bricks.
    let grid = {
        let g = blocky();
        let mut b = GridBuilder::new("blocky", 0.0, Transform::uniform(1.0 / 24.0, DVec3::ZERO));
        for x in 0..24 {
            for y in 0..24 {
                for z in 0..24 {
                    let i = IVec3::new(x, y, z);
                    b.set_voxel(i, g.value(i));
                }
            }
        }
        Arc::new(b.build(Storage::F32))
    };
    let sigma = 4.0;
    let pos = DVec3::new(8.0, 11.5, 12.25) / 24.0;
    let dir = DVec3::new(1.0, -0.3, 0.45).normalize();
    let tau = sigma * line_integral(&grid, &Ray { o: pos, d: dir }, 0.0, 10.0);
    let mut s = meter(pos, dir, None);
    s.media = vec![Medium::Grid(GridMedium::new(
        grid,
        RangeParams::default(),
        Rgb::splat(sigma),
        Rgb::ZERO,
        GridEmission::Constant(le),
        Phase::default(),
    ))];
    let (mean, se) = run(&s, spp, 4);
    let k = -(-tau).exp_m1();
    assert_close(
        &format!("camera inside a grid, τ={tau}"),
        mean,
        se,
        (le * k).to_array(),
        5.0,
        0.0,
    );
    // And a scattering one under a unit sky (furnace): exactly 1 in expectation.
    let mut s = meter(pos, dir, Some(1.0));
    let g = blocky();
    s.media = vec![Medium::Grid(GridMedium::new(
        Arc::new(g.as_ref().clone()),
        RangeParams::default(),
        Rgb::ZERO,
        Rgb::new(0.5, 1.0, 2.0),
        GridEmission::None,
        Phase::default(),
    ))];
    let (mean, se) = run(&s, 2000, 5);
    assert_close("furnace inside a grid", mean, se, [1.0; 3], 5.0, 0.0);
}
