//! Compositing AOVs of the path tracer against closed forms: depth of the first scattering
//! event in a slab, the single-scattering albedo there, the transmittance to the background,
//! and exact depth on a surface.

mod common;
use brume::render::{render, RenderOptions};

#[test]
fn depth_albedo_and_transmittance_match_the_slab_closed_forms() {
    let (sigma_t, albedo, d, z0) = (1.5_f64, 0.6_f64, 1.2_f64, 3.0_f64);
    let s = common::scenes::scene(&format!(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "orthographic"
        position = [0, 0, {z0}]
        look_at = [0, 0, -1]
        width = 0.5
        [film]
        resolution = [2, 2]
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "box", min = [-5, -5, {zmin}], max = [5, 5, 0] }}
        sigma_s = {ss}
        sigma_a = {sa}
        "#,
        zmin = -d,
        ss = sigma_t * albedo,
        sa = sigma_t * (1.0 - albedo)
    ));
    let n = 20000u32;
    let out = render(
        &s,
        &RenderOptions {
            spp: n,
            seed: 5,
            aovs: true,
            ..Default::default()
        },
    )
    .unwrap();
    let q = (-sigma_t * d).exp();
    // First-event distance: z0 + t, t ~ Exp(σt) truncated to [0, d].
    let mean_t = 1.0 / sigma_t - d * q / (1.0 - q);
    let mean_t2 = 2.0 / (sigma_t * sigma_t) - (d * d + 2.0 * d / sigma_t) * q / (1.0 - q);
    let se_t = ((mean_t2 - mean_t * mean_t) / (n as f64 * (1.0 - q))).sqrt();
    let se_tr = (q * (1.0 - q) / n as f64).sqrt();
    for (depth, alb, tr) in out.film.aov_means() {
        assert!(
            (depth - (z0 + mean_t)).abs() < 5.0 * se_t,
            "depth {depth} vs {} ± {se_t}",
            z0 + mean_t
        );
        assert!(
            (alb - brume::math::Rgb::splat(albedo)).abs().max_element() < 1e-12,
            "{alb:?}"
        );
        assert!(
            (tr.x - q).abs() < 5.0 * se_tr,
            "transmittance {} vs {q} ± {se_tr}",
            tr.x
        );
    }
}

#[test]
fn a_surface_gives_its_exact_depth_and_albedo_and_no_transmittance() {
    let s = common::scenes::scene(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "orthographic"
        position = [0, 4, 0]
        look_at = [0, 0, 0]
        up = [0, 0, -1]
        width = 1.0
        [film]
        resolution = [2, 2]
        [[surface]]
        type = "plane"
        albedo = [0.2, 0.4, 0.6]
        "#,
    );
    let out = render(
        &s,
        &RenderOptions {
            spp: 8,
            seed: 1,
            aovs: true,
            ..Default::default()
        },
    )
    .unwrap();
    for (depth, alb, tr) in out.film.aov_means() {
        assert!((depth - 4.0).abs() < 1e-9, "{depth}");
        assert!(
            (alb - brume::math::Rgb::new(0.2, 0.4, 0.6))
                .abs()
                .max_element()
                < 1e-12
        );
        assert_eq!(tr, brume::math::Rgb::ZERO);
    }
}
