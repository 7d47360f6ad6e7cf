//! Helpers shared by the integrator tests: build a scene from TOML, render a meter or a few
//! pixels, and compare against a reference with a tolerance from the standard error.

#![allow(dead_code)]

use brume::film::Film;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;

pub fn scene(text: &str) -> Scene {
    match Scene::from_str(text, Path::new("test.toml")) {
        Ok(s) => s,
        Err(e) => panic!("{e}\n{text}"),
    }
}

pub fn film(scene: &Scene, spp: u32, seed: u64) -> Film {
    render(
        scene,
        &RenderOptions {
            spp,
            seed,
            ..Default::default()
        },
    )
    .unwrap()
    .film
}

/// Mean and standard error of a 1×1 meter scene, per channel.
pub fn meter(text: &str, spp: u32, seed: u64) -> ([f64; 3], [f64; 3]) {
    let s = scene(text);
    let f = film(&s, spp, seed);
    let (m, _) = f.mean(0, 0);
    let se = f.std_error(0, 0);
    ([m.x, m.y, m.z], [se.x, se.y, se.z])
}

/// Assert |mean − expect| ≤ k·σ + abs for every channel.
pub fn assert_close(what: &str, mean: [f64; 3], se: [f64; 3], expect: [f64; 3], k: f64, abs: f64) {
    for c in 0..3 {
        let err = (mean[c] - expect[c]).abs();
        assert!(
            err <= k * se[c] + abs,
            "{what}: channel {c}: {} ± {} vs {} (|err| = {err:.3e} = {:.2}σ)",
            mean[c],
            se[c],
            expect[c],
            err / se[c].max(1e-300)
        );
    }
}

/// Assert that two independent estimates (mean, standard error per channel) agree:
/// |a − b| ≤ k·√(σa² + σb²) for every channel.
pub fn assert_agree(what: &str, a: ([f64; 3], [f64; 3]), b: ([f64; 3], [f64; 3]), k: f64) {
    for c in 0..3 {
        let se = (a.1[c] * a.1[c] + b.1[c] * b.1[c]).sqrt();
        assert!(
            (a.0[c] - b.0[c]).abs() <= k * se,
            "{what}: channel {c}: {} ± {} against {} ± {}",
            a.0[c],
            a.1[c],
            b.0[c],
            b.1[c]
        );
    }
}

/// A 32×32 view of a scattering sphere lit by a directional light, with an optional constant
/// environment (`env`, e.g. `"[0.1, 0.15, 0.25]"`; `None` leaves the background empty).
pub fn lit_sphere(env: Option<&str>) -> Scene {
    let env = env
        .map(|r| format!("[[light]]\ntype = \"environment\"\nradiance = {r}\n"))
        .unwrap_or_default();
    scene(&format!(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "perspective"
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 40
        [film]
        resolution = [32, 32]
        [[light]]
        type = "directional"
        direction = [-1, -0.4, -0.5]
        irradiance = 3.0
        {env}
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "sphere", center = [0.3, 0.1, 0], radius = 0.7 }}
        sigma_s = [2.0, 3.0, 4.0]
        sigma_a = 0.2
        phase = {{ type = "hg", g = 0.6 }}
        "#
    ))
}

/// Mean and standard error of the mean of RGB samples, per channel (n − 1 in the variance).
pub fn mean_and_se(samples: impl IntoIterator<Item = brume::math::Rgb>) -> ([f64; 3], [f64; 3]) {
    use brume::math::Rgb;
    let (mut s1, mut s2, mut n) = (Rgb::ZERO, Rgb::ZERO, 0usize);
    for t in samples {
        s1 += t;
        s2 += t * t;
        n += 1;
    }
    let nf = n as f64;
    let m = s1 / nf;
    let v = (s2 / nf - m * m).max(Rgb::ZERO) / (nf - 1.0);
    (m.to_array(), [v.x.sqrt(), v.y.sqrt(), v.z.sqrt()])
}
