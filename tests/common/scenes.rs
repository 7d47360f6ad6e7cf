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
