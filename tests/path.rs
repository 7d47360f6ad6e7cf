//! The path tracer against analytic answers: furnace, NEE of each light, emission–absorption
//! limit, and chromatic media (spectral MIS). Fixed seeds; tolerances are 5 standard errors.

mod common;
use common::scenes::{assert_agree, assert_close, film, meter, scene};

fn furnace(sigma_s: &str, g: f64, radius: f64) -> String {
    format!(
        r#"
        [integrator]
        type = "path"
        max_depth = 100000
        [camera]
        type = "radiance_meter"
        position = [0.0, 0.0, 5.0]
        direction = [0.05, 0.02, -1.0]
        [[light]]
        type = "environment"
        radiance = 1.0
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "sphere", center = [0, 0, 0], radius = {radius} }}
        sigma_s = {sigma_s}
        phase = {{ type = "hg", g = {g} }}
        "#
    )
}

#[test]
fn furnace_albedo_one_renders_one_for_any_density_and_g() {
    for (i, (sigma_s, g, r)) in [
        ("0.3", 0.0, 1.0),
        ("4.0", 0.9, 1.0),
        ("2.0", -0.7, 1.5),
        ("[0.5, 2.0, 8.0]", 0.5, 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let (m, se) = meter(&furnace(sigma_s, g, r), 20000, 11 + i as u64);
        assert_close(
            &format!("furnace σs={sigma_s} g={g}"),
            m,
            se,
            [1.0; 3],
            5.0,
            1e-9,
        );
    }
}

#[test]
fn lambert_ground_under_a_delta_sun_and_a_sun_disc() {
    // L = ρ/π · E · cos θ for a delta light; a disc of radius α overhead gives E·(1 + cos α)/2.
    let text = |angular: f64| {
        format!(
            r#"
            [integrator]
            type = "path"
            [camera]
            type = "radiance_meter"
            position = [0.0, 1.0, 1.0]
            direction = [0.0, -1.0, -1.0]
            [[light]]
            type = "directional"
            direction = [0.0, -1.0, 0.0]
            irradiance = [2.0, 1.0, 0.5]
            angular_radius = {angular}
            [[surface]]
            type = "plane"
            albedo = [0.8, 0.5, 0.25]
            "#
        )
    };
    let pi = std::f64::consts::PI;
    let (m, se) = meter(&text(0.0), 64, 1);
    let expect = [0.8 * 2.0 / pi, 0.5 / pi, 0.25 * 0.5 / pi];
    assert_close("delta sun", m, se, expect, 5.0, 1e-9);
    let a = 10f64.to_radians();
    let k = (1.0 + a.cos()) / 2.0;
    let (m, se) = meter(&text(10.0), 20000, 2);
    assert_close(
        "sun disc",
        m,
        se,
        [expect[0] * k, expect[1] * k, expect[2] * k],
        5.0,
        1e-9,
    );
}

#[test]
fn point_and_spot_lights_give_inverse_square_irradiance() {
    let text = |light: &str| {
        format!(
            r#"
            [integrator]
            type = "path"
            [camera]
            type = "irradiance_meter"
            position = [0.0, 0.0, 0.0]
            normal = [0.0, 1.0, 0.0]
            {light}
            "#
        )
    };
    // Point at distance 2, 60° off the normal: E = I cos θ / r².
    let (m, se) = meter(&text("[[light]]\ntype = \"point\"\nposition = [1.7320508075688772, 1.0, 0.0]\nintensity = 8.0"), 16, 1);
    assert_close("point", m, se, [8.0 * 0.5 / 4.0; 3], 5.0, 1e-9);
    // Spot aimed at the meter from straight above, 3 away: E = I / 9; aimed away: 0.
    let spot = |look: &str| {
        format!("[[light]]\ntype = \"spot\"\nposition = [0, 3, 0]\nlook_at = {look}\nintensity = 9.0\ncone_angle = 20\ncone_delta = 5")
    };
    let (m, se) = meter(&text(&spot("[0, 0, 0]")), 16, 1);
    assert_close("spot", m, se, [1.0; 3], 5.0, 1e-9);
    let (m, _) = meter(&text(&spot("[3, 0, 0]")), 16, 1);
    assert_eq!(m, [0.0; 3]);
}

#[test]
fn absorbing_emitting_medium_matches_the_emission_absorption_integral() {
    // albedo 0: path = EA closed form, pixel by pixel (orthographic through a slab).
    let make = |integrator: &str| {
        scene(&format!(
            r#"
            [integrator]
            type = "{integrator}"
            [camera]
            type = "orthographic"
            position = [0, 0, 10]
            look_at = [0, 0, 0]
            width = 1.0
            [film]
            resolution = [2, 2]
            [background]
            color = [0.2, 0.4, 0.1]
            [[medium]]
            type = "homogeneous"
            shape = {{ type = "box", min = [-1, -1, 0], max = [1, 1, 1.5] }}
            sigma_a = [0.3, 1.0, 3.0]
            emission = [2.0, 1.0, 0.5]
            "#
        ))
    };
    let ea = film(&make("emission_absorption"), 1, 0);
    let pt = film(&make("path"), 4000, 3);
    for (x, y) in [(0, 0), (1, 1)] {
        let (e, ea_alpha) = ea.mean(x, y);
        let (p, pt_alpha) = pt.mean(x, y);
        let se = pt.std_error(x, y);
        assert_close(
            "albedo 0",
            [p.x, p.y, p.z],
            [se.x, se.y, se.z],
            [e.x, e.y, e.z],
            5.0,
            1e-9,
        );
        // Alpha: the path tracer's escape estimate of 1 − T (binary-ish; loose 5σ bound).
        assert!(
            (pt_alpha - ea_alpha).abs() < 0.05,
            "{pt_alpha} vs {ea_alpha}"
        );
    }
}

#[test]
fn nothing_to_see_is_the_background_and_no_light_is_black() {
    let (m, _) = meter(
        "[integrator]\ntype = \"path\"\n[camera]\ntype = \"radiance_meter\"\nposition = [0,0,0]\ndirection = [0,0,-1]\n[background]\ncolor = [0.1, 0.2, 0.3]",
        4,
        0,
    );
    assert_eq!(m, [0.1, 0.2, 0.3]);
}

#[test]
fn an_equirect_exr_environment_lights_like_its_integral() {
    // A map that is 2 in the upper hemisphere and 0 below: an upward irradiance meter sees
    // E = ∫ L cosθ dω = 2π (piecewise-constant rows split exactly at the horizon).
    let dir = std::env::temp_dir().join(format!("brume-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (16, 8);
    let ch = |v: f32| -> Vec<f32> {
        (0..w * h)
            .map(|i| if i / w < h / 2 { v } else { 0.0 })
            .collect()
    };
    let img = brume::film::ExrImage {
        width: w,
        height: h,
        channels: vec![
            ("R".into(), ch(2.0)),
            ("G".into(), ch(2.0)),
            ("B".into(), ch(2.0)),
        ],
        attributes: vec![],
    };
    brume::film::write_exr(&img, &dir.join("sky.exr")).unwrap();
    let text = |map: &str| {
        format!(
            "[integrator]\ntype = \"path\"\n[camera]\ntype = \"irradiance_meter\"\nposition = [0, 0, 0]\nnormal = [0, 1, 0]\n[[light]]\ntype = \"environment\"\nmap = \"{}\"\n",
            dir.join(map).display()
        )
    };
    let (m, se) = meter(&text("sky.exr"), 4000, 8);
    assert_close("env map", m, se, [2.0 * std::f64::consts::PI; 3], 5.0, 1e-9);
    let e = brume::scene::Scene::from_str(&text("missing.exr"), std::path::Path::new("t.toml"))
        .unwrap_err();
    assert!(e.to_string().contains("missing.exr"), "{e}");
}

#[test]
fn grids_no_medium_names_are_never_loaded() {
    let text = r#"
        [integrator]
        type = "path"
        [camera]
        type = "radiance_meter"
        position = [0, 0, 0]
        direction = [0, 0, -1]
        [grids.unused]
        type = "vdb"
        file = "does/not/exist.vdb"
    "#;
    scene(text);
    let used = format!("{text}\n[[medium]]\ntype = \"grid\"\ndensity = \"unused\"\n");
    let e = brume::scene::Scene::from_str(&used, std::path::Path::new("t.toml")).unwrap_err();
    assert!(e.to_string().contains("does/not/exist.vdb"), "{e}");
    let typo = format!("{text}\n[[medium]]\ntype = \"grid\"\ndensity = \"unusd\"\n");
    let e = brume::scene::Scene::from_str(&typo, std::path::Path::new("t.toml")).unwrap_err();
    assert!(e.to_string().contains("did you mean `unused`"), "{e}");
}

/// A homogeneous sphere (albedo 0.8, forward HG, chromatic σs) over a Lambert floor, under a
/// constant sky and a sun, seen by a radiance meter; `environment_nee` switches how the sky is
/// sampled.
fn sky_scene(environment_nee: bool) -> String {
    format!(
        r#"
        [integrator]
        type = "path"
        environment_nee = {environment_nee}
        [camera]
        type = "radiance_meter"
        position = [0.0, 1.0, 5.0]
        direction = [0.05, -0.1, -1.0]
        [[light]]
        type = "directional"
        direction = [-0.3, -1.0, -0.2]
        irradiance = [2.0, 1.8, 1.5]
        [[light]]
        type = "environment"
        radiance = [0.3, 0.5, 1.0]
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "sphere", center = [0, 1, 0], radius = 1 }}
        sigma_s = [1.2, 1.6, 2.0]
        sigma_a = 0.3
        phase = {{ type = "hg", g = 0.6 }}
        [[surface]]
        type = "plane"
        albedo = 0.5
        "#
    )
}

#[test]
fn a_constant_sky_gives_the_same_light_with_and_without_next_event_estimation() {
    // Unbiased either way: escaping rays take the sky with weight 1 when it is not
    // light-sampled, with the balance heuristic when it is.
    let without = meter(&sky_scene(false), 40000, 3);
    let with = meter(&sky_scene(true), 40000, 4);
    assert_agree("sky without NEE against with it", without, with, 5.0);
    for c in 0..3 {
        assert!(without.0[c] > 0.01, "channel {c}: {}", without.0[c]);
    }
}

#[test]
fn a_lambert_floor_under_a_constant_sky_is_exact_per_sample_without_sky_nee() {
    // L = ρ·Lsky: cosine sampling follows the integrand exactly, and the sky is not
    // light-sampled, so every sample is the answer. Light-sampling it (uniform sphere
    // directions, MIS) is still unbiased, but noisy.
    let text = |nee: bool| {
        format!(
            r#"
            [integrator]
            type = "path"
            environment_nee = {nee}
            [camera]
            type = "radiance_meter"
            position = [0.0, 1.0, 1.0]
            direction = [0.0, -1.0, -1.0]
            [[light]]
            type = "environment"
            radiance = [0.3, 0.5, 1.0]
            [[surface]]
            type = "plane"
            albedo = [0.8, 0.5, 0.25]
            "#
        )
    };
    let expect = [0.8 * 0.3, 0.5 * 0.5, 0.25];
    let (m, se) = meter(&text(false), 256, 1);
    for c in 0..3 {
        assert!((m[c] - expect[c]).abs() <= 1e-12, "channel {c}: {}", m[c]);
        assert!(se[c] <= 1e-12, "channel {c}: standard error {}", se[c]);
    }
    let (m, se) = meter(&text(true), 20000, 2);
    assert_close("sky light-sampled", m, se, expect, 5.0, 1e-12);
    assert!(se[0] > 1e-4, "light-sampled: standard error {}", se[0]);
}

#[test]
fn roulette_at_any_threshold_keeps_an_emitting_infinite_medium_at_its_emission() {
    // An infinite medium of albedo α with source σa·Le is in equilibrium at L = Le
    // (L = (σa·Le + σs·L)/σt). The throughput falls as αⁿ, so roulette ends every path:
    // below 1 from the first event at rr_threshold = 1, only once αⁿ < 0.25 at the default,
    // and with survival β/4 (always rouletting) at 4. Each stays unbiased.
    let text = |threshold: f64| {
        format!(
            r#"
            [integrator]
            type = "path"
            rr_depth = 0
            rr_threshold = {threshold}
            [camera]
            type = "radiance_meter"
            position = [0.0, 0.0, 0.0]
            direction = [0.3, -0.2, 1.0]
            [[medium]]
            type = "homogeneous"
            shape = {{ type = "everywhere" }}
            sigma_s = [0.8, 0.5, 0.9]
            sigma_a = [0.2, 0.5, 0.1]
            emission = [1.0, 2.0, 0.5]
            phase = {{ type = "hg", g = 0.5 }}
            "#
        )
    };
    for (i, threshold) in [1.0, 0.25, 4.0].into_iter().enumerate() {
        let (m, se) = meter(&text(threshold), 20000, 31 + i as u64);
        assert_close(
            &format!("rr_threshold = {threshold}"),
            m,
            se,
            [1.0, 2.0, 0.5],
            5.0,
            1e-9,
        );
        assert!(se[0] > 0.0, "roulette must make some noise");
    }
}

#[test]
fn a_floor_under_sun_and_sky_gives_the_same_light_at_any_roulette_threshold() {
    // Roulette from the first event, so the floor's bounce (β = its albedo 0.5) is
    // rouletted at rr_threshold = 1 and left alone at 0.25.
    let text = |threshold: f64| {
        sky_scene(false).replace(
            "type = \"path\"",
            &format!("type = \"path\"\n        rr_depth = 0\n        rr_threshold = {threshold}"),
        )
    };
    let (a, sa) = meter(&text(1.0), 40000, 5);
    let (b, sb) = meter(&text(0.25), 40000, 6);
    for c in 0..3 {
        let se = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
        assert!(
            (a[c] - b[c]).abs() <= 5.0 * se,
            "channel {c}: classic {} ± {}, threshold 0.25 {} ± {}",
            a[c],
            sa[c],
            b[c],
            sb[c]
        );
    }
    // Fewer paths end early, so the estimate is less noisy.
    assert!(sb[0] < sa[0], "standard errors {} and {}", sb[0], sa[0]);
}
