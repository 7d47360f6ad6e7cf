//! pbrt-v4 image `infinite` lights: equal-area octahedral maps in light space, `scale`,
//! `illuminance`, the light transform, and errors. Maps are written by the tests with brume's
//! EXR writer into a temporary folder next to the scene file that names them.

mod common;
use common::files::temp_dir;

use brume::camera::Camera;
use brume::light::equal_area::square_to_sphere;
use brume::light::Light;
use brume::math::{Rgb, Vec3};
use brume::scene::pbrt::{load, PbrtLoaded};
use common::scenes::{assert_close, film};
use std::f64::consts::PI;
use std::path::Path;

fn write_map(path: &Path, w: usize, h: usize, texel: impl Fn(usize, usize) -> Rgb) {
    let px: Vec<Rgb> = (0..w * h).map(|i| texel(i % w, i / w)).collect();
    common::files::write_rgb_exr(path, w, h, &px);
}

/// A pbrt scene in `dir` whose light section is `light` (the `LightSource` is on line 4).
fn scene(dir: &Path, light: &str) -> brume::Result<PbrtLoaded> {
    let text = format!(
        "Camera \"perspective\"\nFilm \"rgb\" \"integer xresolution\" 1 \"integer yresolution\" 1\nWorldBegin\n{light}\n"
    );
    let path = dir.join("scene.pbrt");
    std::fs::write(&path, text).unwrap();
    load(&path, false)
}

fn env(l: &PbrtLoaded) -> &brume::light::Environment {
    match &l.scene.lights[0] {
        Light::Environment(e) => e,
        other => panic!("not an environment: {other:?}"),
    }
}

/// Irradiance on a patch at the origin facing `normal`, rendered through the whole pipeline.
fn irradiance(l: &PbrtLoaded, normal: Vec3, spp: u32, seed: u64) -> ([f64; 3], [f64; 3]) {
    let mut s = l.scene.clone();
    s.camera = Camera::IrradianceMeter {
        position: Vec3::ZERO,
        normal,
    };
    let f = film(&s, spp, seed);
    let (m, _) = f.mean(0, 0);
    let se = f.std_error(0, 0);
    (m.to_array(), se.to_array())
}

/// ∫ Le(ω) max(0, n·ω) dω of the translated light by a fine midpoint rule on the equal-area
/// square (light space = world space here); nearest-texel radiance, so exact up to the
/// texels the fine cells straddle.
fn quadrature(e: &brume::light::Environment, n: Vec3) -> Rgb {
    let q = 1024;
    let mut sum = Rgb::ZERO;
    for i in 0..q * q {
        let d = square_to_sphere(
            ((i % q) as f64 + 0.5) / q as f64,
            ((i / q) as f64 + 0.5) / q as f64,
        );
        sum += e.le(d) * n.dot(d).max(0.0);
    }
    sum * (4.0 * PI / (q * q) as f64)
}

/// A grey 16×16 sky: a bright block at texels (9..12, 6..9) (upper hemisphere, towards +x −y),
/// a gradient elsewhere, and a bright lower-hemisphere corner that `illuminance` must ignore.
fn sky(x: usize, y: usize) -> Rgb {
    if (9..12).contains(&x) && (6..9).contains(&y) {
        Rgb::splat(25.0)
    } else if x < 2 && y < 2 {
        Rgb::splat(100.0)
    } else {
        Rgb::splat(0.3 + 0.05 * x as f64 + 0.02 * y as f64)
    }
}

#[test]
fn illuminance_sets_the_irradiance_of_an_upward_patch() {
    let dir = temp_dir("illum");
    write_map(&dir.join("sky.exr"), 16, 16, sky);
    let l = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"sky.exr\" \"float illuminance\" 5",
    )
    .unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("twice the requested value")),
        "{:?}",
        l.warnings
    );
    // The normalisation is pbrt-v4's midpoint sum over texel centres with 2π/N² per texel
    // (half the solid angle), so the map's true illuminance is 2 × 5 up to that sum's
    // quadrature error: check both.
    let truth = quadrature(env(&l), Vec3::Z);
    assert!(
        (truth.x / 10.0 - 1.0).abs() < 0.02,
        "map illuminance {truth}"
    );
    let (m, se) = irradiance(&l, Vec3::Z, 40_000, 1);
    assert_close("upward patch", m, se, truth.to_array(), 5.0, 1e-3 * truth.x);
}

#[test]
fn scale_multiplies_the_texels_and_a_constant_map_is_uniform() {
    let dir = temp_dir("scale");
    write_map(&dir.join("sky.exr"), 16, 16, sky);
    let l = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"sky.exr\" \"float scale\" 2",
    )
    .unwrap();
    let e = env(&l);
    for (x, y) in [(10, 7), (0, 0), (5, 12), (15, 15)] {
        let d = square_to_sphere((x as f64 + 0.5) / 16.0, (y as f64 + 0.5) / 16.0);
        // Texels are stored as f32.
        let want = sky(x, y).to_array().map(|c| c as f32 as f64 * 2.0);
        assert_eq!(e.le(d).to_array(), want, "texel ({x}, {y})");
    }
    // A constant coloured map with scale s: irradiance s·π·L on every patch.
    let c = Rgb::new(0.8, 0.4, 0.2);
    write_map(&dir.join("flat.exr"), 8, 8, |_, _| c);
    let l = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"flat.exr\" \"float scale\" 1.5",
    )
    .unwrap();
    let (m, se) = irradiance(&l, Vec3::new(0.3, -0.8, 0.2).normalize(), 500, 2);
    assert_close("constant map", m, se, (c * 1.5 * PI).to_array(), 5.0, 1e-6);
}

#[test]
fn the_map_is_oriented_as_in_pbrt() {
    let dir = temp_dir("orient");
    let n = 16;
    // Facts of pbrt-v4's layout: the image centre is light-space +z, the middle of the right
    // edge +x, the middle of the bottom edge (last row) +y, the corners −z. Mark those texels.
    let marks = |x: usize, y: usize| match (x, y) {
        (8, 8) => Rgb::new(1.0, 0.0, 0.0),
        (15, 8) => Rgb::new(0.0, 1.0, 0.0),
        (8, 15) => Rgb::new(0.0, 0.0, 1.0),
        (15, 15) => Rgb::new(1.0, 1.0, 0.0),
        _ => Rgb::ZERO,
    };
    write_map(&dir.join("marks.exr"), n, n, marks);
    let light = |xf: &str| {
        let l = scene(
            &dir,
            &format!("{xf}\nLightSource \"infinite\" \"string filename\" \"marks.exr\""),
        )
        .unwrap();
        env(&l).clone()
    };
    let e = light("");
    assert_eq!(e.le(Vec3::Z), Rgb::new(1.0, 0.0, 0.0));
    assert_eq!(e.le(Vec3::X), Rgb::new(0.0, 1.0, 0.0));
    assert_eq!(e.le(Vec3::Y), Rgb::new(0.0, 0.0, 1.0));
    assert_eq!(e.le(Vec3::new(0.01, 0.01, -1.0)), Rgb::new(1.0, 1.0, 0.0));
    assert_eq!(e.le(-Vec3::X), Rgb::ZERO);
    // `Rotate 90 1 0 0` before the light: light +z goes to world −y, light +y to world +z.
    let e = light("Rotate 90 1 0 0");
    assert_eq!(e.le(-Vec3::Y), Rgb::new(1.0, 0.0, 0.0));
    assert_eq!(e.le(Vec3::Z), Rgb::new(0.0, 0.0, 1.0));
    assert_eq!(e.le(Vec3::X), Rgb::new(0.0, 1.0, 0.0));
    // `Scale -1 1 1` mirrors the sky: light +x is world −x.
    let e = light("Scale -1 1 1");
    assert_eq!(e.le(-Vec3::X), Rgb::new(0.0, 1.0, 0.0));
    assert_eq!(e.le(Vec3::X), Rgb::ZERO);
}

#[test]
fn a_sky_bright_only_at_pbrt_z_lights_a_meter_from_z() {
    let dir = temp_dir("cap");
    // Bright texels: those whose centre is within ~25° of light-space +z.
    let n = 32;
    let cap = |x: usize, y: usize| {
        let d = square_to_sphere((x as f64 + 0.5) / n as f64, (y as f64 + 0.5) / n as f64);
        if d.z > 0.9 {
            Rgb::splat(10.0)
        } else {
            Rgb::ZERO
        }
    };
    write_map(&dir.join("cap.exr"), n, n, cap);
    let light = |xf: &str| {
        scene(
            &dir,
            &format!("{xf}\nLightSource \"infinite\" \"string filename\" \"cap.exr\""),
        )
        .unwrap()
    };
    // The cap's exact irradiance on a patch facing light-space +z (light = world here).
    let truth = quadrature(env(&light("")), Vec3::Z);
    assert!(truth.x > 1.0, "{truth}");
    // Default transform: the cap is at world +z. `Rotate -90 0 1 0` takes light +z to world −x.
    for (xf, towards) in [("", Vec3::Z), ("Rotate -90 0 1 0", -Vec3::X)] {
        let l = light(xf);
        let (m, se) = irradiance(&l, towards, 10_000, 3);
        assert_close(
            &format!("facing the cap ({xf})"),
            m,
            se,
            truth.to_array(),
            5.0,
            1e-3 * truth.x,
        );
        // Facing away from it: nothing at all.
        let (m, _) = irradiance(&l, -towards, 200, 4);
        assert_eq!(m, [0.0; 3], "{xf}: facing away");
    }
}

#[test]
fn bad_maps_are_errors_naming_the_file_and_line() {
    let dir = temp_dir("bad");
    write_map(&dir.join("wide.exr"), 8, 4, |_, _| Rgb::ONE);
    let e = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"wide.exr\"",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("scene.pbrt:4")
            && e.contains("wide.exr")
            && e.contains("8×4")
            && e.contains("square"),
        "{e}"
    );
    let e = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"none.exr\"",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("scene.pbrt:4") && e.contains("none.exr"), "{e}");
    write_map(&dir.join("nan.exr"), 4, 4, |x, _| {
        Rgb::splat(if x == 2 { f64::NAN } else { 1.0 })
    });
    let e = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"nan.exr\"",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("scene.pbrt:4") && e.contains("not finite"),
        "{e}"
    );
    // A map black over the upper hemisphere can't meet an illuminance target.
    write_map(&dir.join("low.exr"), 4, 4, |x, y| {
        Rgb::splat(if (1..3).contains(&x) && (1..3).contains(&y) {
            0.0
        } else {
            1.0
        })
    });
    let e = scene(
        &dir,
        "LightSource \"infinite\" \"string filename\" \"low.exr\" \"float illuminance\" 2",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("scene.pbrt:4") && e.contains("upper hemisphere"),
        "{e}"
    );
}
