//! The image depends on (scene, spp, seed) only — not on the thread count.

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;

#[test]
fn one_and_two_threads_give_bit_identical_images() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glow.toml");
    let mut scene = Scene::load(&path).unwrap();
    scene.width = 37; // not a multiple of the tile size
    scene.height = 21;
    let run = |threads| {
        let o = RenderOptions {
            spp: 5,
            seed: 7,
            threads: Some(threads),
            ..Default::default()
        };
        render(&scene, &o).unwrap().film.rgba_f32()
    };
    let a = run(1);
    let b = run(2);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits())));
    // A different seed changes the (jittered) image.
    let o = RenderOptions {
        spp: 5,
        seed: 8,
        threads: Some(2),
        ..Default::default()
    };
    let c = render(&scene, &o).unwrap().film.rgba_f32();
    assert_ne!(a, c);
}

#[test]
fn the_path_tracer_is_bit_identical_for_one_and_two_threads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/smoke.toml");
    let mut scene = Scene::load(&path).unwrap();
    scene.width = 19;
    scene.height = 23;
    let run = |threads| {
        let o = RenderOptions {
            spp: 3,
            seed: 11,
            threads: Some(threads),
            ..Default::default()
        };
        render(&scene, &o).unwrap().film.rgba_f32()
    };
    let a = run(1);
    let b = run(2);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits())));
    assert!(a.iter().any(|p| p[3] > 0.0), "the crop sees the smoke");
}
