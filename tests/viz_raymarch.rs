//! Emission–absorption ray marching on grids: convergence order on a constant box (against the
//! closed form), agreement with the path tracer at albedo 0 on a heterogeneous emissive grid,
//! and empty-space skipping not changing the result. Fixed seeds.

mod common;
use brume::integrator::{Integrator, RayMarch};
use brume::math::{Ray, Vec3};
use brume::sampler::Sampler;
use brume::scene::Scene;
use common::scenes::{meter, scene};

/// A slab of density 1 for |x| < 0.25, |y|, |z| < 0.9 baked on a 33³ lattice over [−1, 1]³
/// (voxel 1/16): voxels at x = ±0.1875 are the last inside, so across the slab the interpolant
/// is 1 on [−0.1875, 0.1875] with linear ramps to 0 at ±0.25: ∫f dx = 0.4375.
fn box_scene(step: f64) -> Scene {
    scene(&format!(
        r#"
[camera]
type = "radiance_meter"
position = [-3, 0, 0]
direction = [1, 0, 0]

[integrator]
type = "emission_absorption"
step = {step}
epsilon = 0

[grids.box]
type = "procedural"
field = {{ type = "sdf_fog", shapes = [{{ type = "box", centre = [0, 0, 0], half_size = [0.25, 0.9, 0.9] }}], edge = 0.0 }}
bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [33, 33, 33] }}

[volume]
grid = "box"
transfer = {{ points = [[0, 1, 1, 1, 0], [1, 1, 1, 1, 4.0]] }}
"#
    ))
}

fn marcher(s: &Scene) -> &RayMarch {
    match &s.integrator {
        Integrator::RayMarch(r) => r,
        other => panic!("expected the ray marcher, got {other:?}"),
    }
}

#[test]
fn constant_box_converges_at_second_order() {
    // Colour is constant (1), so L = 1 − exp(−τ) with τ = 4·∫f = 4·0.4375/d.x exactly for rays
    // through the origin at 30°–55° from x (they cross the slab inside the y–z plateau). The
    // jittered midpoint sum of a continuous piecewise-linear σ(t) has error O(Δ²) (Poisson
    // summation: the kinks' Fourier coefficients decay as 1/ξ²). Rays this oblique put the
    // ramp lengths at varied fractions of Δ (nearly axis-aligned rays sit in a pre-asymptotic
    // regime where the ramps' errors cancel to first order). We fit the order over four step
    // sizes from the RMS error over 64 random rays and jitters.
    let steps = [1.0, 0.5, 0.25, 0.125];
    let mut rms = Vec::new();
    for &step in &steps {
        let s = box_scene(step);
        let rm = marcher(&s);
        let mut dirs = Sampler::from_seed(11);
        let mut e2 = 0.0;
        let n = 64;
        for i in 0..n {
            let (a, b) = dirs.next_2d();
            let theta = (30.0 + 25.0 * a).to_radians();
            let phi = std::f64::consts::TAU * b;
            let d = Vec3::new(
                theta.cos(),
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
            );
            let ray = Ray::new(Vec3::ZERO - d * 3.0, d);
            let exact = 1.0 - (-4.0 * 0.4375 / d.x).exp();
            let mut smp = Sampler::from_seed(1000 + i);
            let got = rm.radiance(&s, &ray, &mut smp).rgb.x;
            e2 += (got - exact).powi(2);
        }
        rms.push((e2 / n as f64).sqrt());
    }
    // Least-squares slope of log(error) against log(step).
    let xs: Vec<f64> = steps.iter().map(|s: &f64| s.ln()).collect();
    let ys: Vec<f64> = rms.iter().map(|e| e.ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / 4.0, ys.iter().sum::<f64>() / 4.0);
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    eprintln!("observed order {slope:.3}, RMS errors {rms:?}");
    assert!(
        (slope - 2.0).abs() < 0.4,
        "observed order {slope:.2}, RMS errors {rms:?}"
    );
    assert!(rms[3] < 1e-3, "{rms:?}");
}

const EMISSIVE: &str = r#"
[camera]
type = "radiance_meter"
position = [-3, 0.1, 0.05]
direction = [1, -0.02, 0.01]

[grids.density]
type = "procedural"
field = { type = "gaussians", blobs = [{ centre = [0, 0, 0], sigma = 0.35, weight = 1.0 }, { centre = [0.4, 0.1, 0], sigma = 0.2, weight = 1.5 }] }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [33, 33, 33] }

[grids.heat]
type = "procedural"
field = { type = "gaussians", blobs = [{ centre = [-0.3, 0, 0], sigma = 0.3, weight = 2.0 }] }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [33, 33, 33] }

[[medium]]
type = "grid"
density = "density"
sigma_a = 2.0
sigma_s = 0.0
emission = { type = "grid", grid = "heat", scale = [1.0, 0.6, 0.3] }
"#;

#[test]
fn ray_marching_agrees_with_the_path_tracer_at_albedo_zero() {
    let ea = EMISSIVE.replace(
        "[[medium]]",
        "[integrator]\ntype = \"emission_absorption\"\nstep = 0.125\nepsilon = 0\n\n[[medium]]",
    );
    let path = EMISSIVE.replace("[[medium]]", "[integrator]\ntype = \"path\"\n\n[[medium]]");
    assert!(matches!(scene(&ea).integrator, Integrator::RayMarch(_)));
    let (m_ea, se_ea) = meter(&ea, 256, 5);
    let (m_p, se_p) = meter(&path, 40000, 6);
    for c in 0..3 {
        let se = (se_ea[c].powi(2) + se_p[c].powi(2)).sqrt();
        let err = (m_ea[c] - m_p[c]).abs();
        assert!(
            err <= 5.0 * se,
            "channel {c}: EA {} ± {} vs path {} ± {} ({:.2}σ)",
            m_ea[c],
            se_ea[c],
            m_p[c],
            se_p[c],
            err / se
        );
        assert!(m_ea[c] > 0.01, "{m_ea:?}");
    }
}

#[test]
fn skipping_empty_space_changes_nothing() {
    // Opacity 0 below 0.2: segments with max < 0.2 are skipped; the samples kept are the same
    // lattice points, so a transfer function that is 0 there by a tiny margin gives the same sum.
    let base = box_scene(0.5);
    let text = |tf: &str| {
        format!(
            r#"
[camera]
type = "radiance_meter"
position = [-3, 0.05, 0]
direction = [1, 0.1, 0.05]
[integrator]
type = "emission_absorption"
[grids.g]
type = "procedural"
field = {{ type = "gaussians", blobs = [{{ centre = [0, 0, 0], sigma = 0.3, weight = 1.0 }}] }}
bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [33, 33, 33] }}
[volume]
grid = "g"
transfer = {{ points = {tf} }}
"#
        )
    };
    let a = scene(&text("[[0.2, 1, 0.5, 0.2, 0], [1, 1, 0.5, 0.2, 3]]"));
    let b = scene(&text(
        "[[-1, 1, 0.5, 0.2, 0], [0.2, 1, 0.5, 0.2, 0], [1, 1, 0.5, 0.2, 3]]",
    ));
    let ray = Ray::new(Vec3::new(-3.0, 0.05, 0.0), Vec3::new(1.0, 0.1, 0.05));
    for i in 0..8 {
        let va = marcher(&a)
            .radiance(&a, &ray, &mut Sampler::from_seed(i))
            .rgb;
        let vb = marcher(&b)
            .radiance(&b, &ray, &mut Sampler::from_seed(i))
            .rgb;
        assert_eq!(va, vb);
        assert!(va.x > 0.05);
    }
    drop(base);
}
