//! The image depends on (scene, spp, seed) only — not on the thread count.

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;

/// Render `scene_file` cropped to `w × h` with 1 and 2 threads; return both images.
fn one_and_two(scene_file: &str, w: u32, h: u32, spp: u32, seed: u64) -> [Vec<[f32; 4]>; 2] {
    one_and_two_with(scene_file, w, h, spp, seed, false)
}

fn one_and_two_with(
    scene_file: &str,
    w: u32,
    h: u32,
    spp: u32,
    seed: u64,
    adaptive: bool,
) -> [Vec<[f32; 4]>; 2] {
    let mut scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(scene_file)).unwrap();
    scene.width = w; // not a multiple of the tile size
    scene.height = h;
    [1, 2].map(|threads| {
        let o = RenderOptions {
            spp,
            seed,
            threads: Some(threads),
            adaptive,
            ..Default::default()
        };
        render(&scene, &o).unwrap().film.rgba_f32()
    })
}

fn identical(a: &[[f32; 4]], b: &[[f32; 4]]) -> bool {
    a.iter()
        .zip(b)
        .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()))
}

#[test]
fn one_and_two_threads_give_bit_identical_images() {
    let [a, b] = one_and_two("scenes/glow.toml", 37, 21, 5, 7);
    assert!(identical(&a, &b));
    // A different seed changes the (jittered) image.
    let [c, _] = one_and_two("scenes/glow.toml", 37, 21, 5, 8);
    assert_ne!(a, c);
}

#[test]
fn the_path_tracer_is_bit_identical_for_one_and_two_threads() {
    let [a, b] = one_and_two("scenes/smoke.toml", 19, 23, 3, 11);
    assert!(identical(&a, &b));
    assert!(a.iter().any(|p| p[3] > 0.0), "the crop sees the smoke");
}

#[test]
fn adaptive_sampling_is_bit_identical_for_one_and_two_threads() {
    // The allocation depends only on the samples (and their lookup counts), never on timing.
    let [a, b] = one_and_two_with("scenes/smoke.toml", 19, 23, 40, 11, true);
    assert!(identical(&a, &b));
    let [u, _] = one_and_two_with("scenes/smoke.toml", 19, 23, 40, 11, false);
    assert!(!identical(&a, &u), "adaptive sampling changed nothing");
}
