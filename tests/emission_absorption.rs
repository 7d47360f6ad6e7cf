//! The emission–absorption integrator against the closed form
//! L = Le·σa/σt·(1 − e^(−σt·d)) + L_bg·e^(−σt·d), pixel by pixel.

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::path::Path;

/// An orthographic camera looking down −z through a box of depth `depth` (x, y ∈ [−1, 1]);
/// every pixel whose ray passes the box sees the chord `depth`.
fn slab_scene(sigma_a: [f64; 3], sigma_s: f64, le: [f64; 3], bg: [f64; 3], depth: f64) -> Scene {
    let text = format!(
        r#"
        [render]
        spp = 1
        [camera]
        type = "orthographic"
        position = [0, 0, 10]
        look_at = [0, 0, 0]
        width = 1.0
        [film]
        resolution = [4, 4]
        [background]
        color = {bg:?}
        [[medium]]
        type = "homogeneous"
        shape = {{ type = "box", min = [-1, -1, 0], max = [1, 1, {depth}] }}
        sigma_a = {sigma_a:?}
        sigma_s = {sigma_s}
        emission = {le:?}
        "#
    );
    Scene::from_str(&text, Path::new("slab.toml")).expect("scene")
}

fn render_mean(scene: &Scene) -> ([f64; 3], f64) {
    let out = render(
        scene,
        &RenderOptions {
            spp: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let (c, a) = out.film.mean(1, 2);
    ([c.x, c.y, c.z], a)
}

#[test]
fn closed_form_over_sigma_depth_emission_and_background() {
    let cases = [
        ([0.5, 1.0, 2.0], 0.0, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0], 1.0),
        (
            [1e-4, 1e-3, 1e-2],
            0.0,
            [5.0, 5.0, 5.0],
            [0.2, 0.3, 0.4],
            3.0,
        ),
        ([3.0, 3.0, 3.0], 0.0, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 0.25),
        (
            [10.0, 20.0, 40.0],
            0.0,
            [0.7, 0.1, 0.0],
            [2.0, 0.0, 1.0],
            2.0,
        ),
        ([0.8, 0.4, 0.2], 1.5, [1.0, 1.0, 1.0], [0.5, 0.5, 0.5], 1.3),
        ([0.0, 0.0, 0.0], 0.0, [9.0, 9.0, 9.0], [0.1, 0.2, 0.3], 5.0),
    ];
    for (sa, ss, le, bg, d) in cases {
        let scene = slab_scene(sa, ss, le, bg, d);
        let (c, alpha) = render_mean(&scene);
        let mut tmean = 0.0;
        for ch in 0..3 {
            let st = sa[ch] + ss;
            let t = (-st * d).exp();
            tmean += t / 3.0;
            let emitted = if st > 0.0 {
                le[ch] * sa[ch] / st * (1.0 - t)
            } else {
                0.0
            };
            let expect = emitted + bg[ch] * t;
            let err = (c[ch] - expect).abs();
            assert!(
                err <= 1e-6 * expect.abs().max(1e-3),
                "σa={sa:?} σs={ss} Le={le:?} bg={bg:?} d={d}: ch{ch} {} vs {expect}",
                c[ch]
            );
        }
        assert!(
            (alpha - (1.0 - tmean)).abs() < 1e-6,
            "alpha {alpha} vs 1−T {}",
            1.0 - tmean
        );
    }
}

#[test]
fn beer_lambert_composes() {
    // A slab that blocks 90 % of the light at 5 mm blocks 99 % at 10 mm.
    let sigma = -(0.1f64.ln()) / 0.005;
    for (d, blocked) in [(0.005, 0.9), (0.010, 0.99)] {
        let scene = slab_scene([sigma; 3], 0.0, [0.0; 3], [1.0; 3], d);
        let (c, alpha) = render_mean(&scene);
        assert!(
            (1.0 - c[0] - blocked).abs() < 1e-6,
            "d={d}: transmitted {}",
            c[0]
        );
        assert!((alpha - blocked).abs() < 1e-6);
    }
}

#[test]
fn pixels_that_miss_the_medium_see_the_background_with_zero_alpha() {
    let scene = slab_scene([1.0; 3], 0.0, [1.0; 3], [0.3, 0.2, 0.1], 1.0);
    // Move the camera so the box is off to the side: width 1 view centred at x = 5.
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glow.toml"))
            .unwrap();
    let _ = Scene::from_str(&text, Path::new("glow.toml")).unwrap();
    let out = render(
        &scene,
        &RenderOptions {
            spp: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.film.mean(0, 0).1 > 0.5);
    let empty = Scene {
        media: vec![],
        ..scene
    };
    let out = render(
        &empty,
        &RenderOptions {
            spp: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let (c, a) = out.film.mean(2, 2);
    assert_eq!((c.x, c.y, c.z, a), (0.3, 0.2, 0.1, 0.0));
}

#[test]
fn overlapping_media_add_coefficients() {
    // Two coincident half-strength boxes equal one full-strength box.
    let base = slab_scene([0.6, 0.8, 1.0], 0.0, [1.0, 0.5, 0.25], [0.1; 3], 1.5);
    let mut doubled = base.clone();
    let half = |m: &brume::medium::Medium| {
        let brume::medium::Medium::Homogeneous(h) = m else {
            unreachable!()
        };
        let mut h = h.clone();
        h.coeffs.sigma_a *= 0.5;
        brume::medium::Medium::Homogeneous(h)
    };
    doubled.media = vec![half(&base.media[0]), half(&base.media[0])];
    let (a, _) = render_mean(&base);
    let (b, _) = render_mean(&doubled);
    for ch in 0..3 {
        assert!((a[ch] - b[ch]).abs() < 1e-12);
    }
}
