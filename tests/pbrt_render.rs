//! pbrt-v4 scenes rendered by brume: the bundled example against its brume-format twin, and the
//! translation's conventions (camera fov, lights, grid lookups, errors).

use brume::camera::Camera;
use brume::math::{Rgb, Vec3};
use brume::medium::Medium;
use brume::pbrt::parse_str;
use brume::scene::pbrt::{from_str, translate, PbrtLoaded};
use brume::scene::Scene;
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/pbrt")
        .join(name)
}

mod common;
use common::scenes::film;

fn load(text: &str) -> PbrtLoaded {
    match from_str(text, Path::new("scene.pbrt"), false) {
        Ok(s) => s,
        Err(e) => panic!("{e}\n{text}"),
    }
}

fn fails(text: &str) -> String {
    match from_str(text, Path::new("scene.pbrt"), false) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn example_matches_its_brume_twin_pixel_by_pixel() {
    // Same aspect as the bundled files (320×200), at a low resolution.
    let (w, h) = (32, 20);
    let path = example("fog_box.pbrt");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut ir = parse_str(&text, &path, false).unwrap();
    ir.film.width = w;
    ir.film.height = h;
    let pbrt = translate(&ir, &path, false).unwrap().scene;
    let mut twin = Scene::load(&example("fog_box.toml")).unwrap();
    twin.width = w;
    twin.height = h;
    assert_eq!(pbrt.media.len(), 2);
    assert_eq!(pbrt.surfaces.len(), 13);
    let spp = 384;
    let (a, b) = (film(&pbrt, spp, 11), film(&twin, spp, 12));
    let mut worst = 0.0f64;
    let mut signal = 0.0;
    for y in 0..h {
        for x in 0..w {
            let (ma, _) = a.mean(x, y);
            let (mb, _) = b.mean(x, y);
            let se = (a.std_error(x, y).powf(2.0) + b.std_error(x, y).powf(2.0)).powf(0.5);
            for c in 0..3 {
                let z = (ma[c] - mb[c]).abs() / se[c].max(1e-12);
                assert!(
                    z <= 5.0,
                    "pixel ({x}, {y}) channel {c}: pbrt {} vs toml {} (combined σ {}, {z:.1}σ)",
                    ma[c],
                    mb[c],
                    se[c]
                );
                worst = worst.max(z);
            }
            signal += ma.x + ma.y + ma.z;
        }
    }
    assert!(signal > 0.0);
    // The picture is asymmetric: a horizontally mirrored camera would not match. Check that
    // the mirror image of the pbrt render does differ from the twin somewhere, by far.
    let mut mirrored_off = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let (ma, _) = a.mean(w - 1 - x, y);
            let (mb, _) = b.mean(x, y);
            let se = (a.std_error(w - 1 - x, y).powf(2.0) + b.std_error(x, y).powf(2.0)).powf(0.5);
            mirrored_off =
                mirrored_off.max(((ma - mb).abs() / se.max(Rgb::splat(1e-12))).max_element());
        }
    }
    assert!(
        mirrored_off > 20.0,
        "mirror image is too close: {mirrored_off:.1}σ (worst match {worst:.1}σ)"
    );
}

fn camera_scene(res: (u32, u32), extra: &str) -> String {
    format!(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 60\n\
         Film \"rgb\" \"integer xresolution\" {} \"integer yresolution\" {}\n{extra}\nWorldBegin\n",
        res.0, res.1
    )
}

#[test]
fn fov_spans_the_shorter_axis_and_the_image_is_not_mirrored() {
    let t = (30f64).to_radians().tan();
    // Landscape: the top edge centre is 30° up; portrait: the right edge centre is 30° across.
    let s = load(&camera_scene((200, 100), "")).scene;
    let top = s.camera.ray(100.0, 0.0, 200, 100).d;
    assert!((top.y / -top.z - t).abs() < 1e-12, "{top}");
    let s = load(&camera_scene((100, 200), "")).scene;
    let right = s.camera.ray(100.0, 100.0, 100, 200).d;
    assert!((right.x.abs() / -right.z - t).abs() < 1e-12, "{right}");
    let top = s.camera.ray(50.0, 0.0, 100, 200).d;
    assert!((top.y / -top.z - 2.0 * t).abs() < 1e-12, "{top}");
    assert_eq!(
        brume::scene::pbrt::camera::vertical_fov(60.0, 100, 200),
        2.0 * (2.0 * t).atan().to_degrees()
    );
    // A plain LookAt: pbrt's image +x is world −x (left-handed camera space).
    assert!(right.x < 0.0);
    // With the usual exporter's `Scale -1 1 1` it is world +x.
    let s = load(&format!("Scale -1 1 1\n{}", camera_scene((100, 200), ""))).scene;
    assert!(s.camera.ray(100.0, 100.0, 100, 200).d.x > 0.0);
    // Orthographic: the default window [-1, 1] spans the shorter axis.
    let text = "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"orthographic\"\n\
                Film \"rgb\" \"integer xresolution\" 300 \"integer yresolution\" 100\nWorldBegin\n";
    let s = load(text).scene;
    let r = s.camera.ray(300.0, 0.0, 300, 100);
    assert!(
        (r.o - Vec3::new(-3.0, 1.0, 5.0)).length() < 1e-12,
        "{:?}",
        r.o
    );
    assert!(matches!(s.camera, Camera::Orthographic(_)));
}

#[test]
fn film_sampler_integrator_and_lights_translate() {
    let text = format!(
        "{}LightSource \"distant\" \"point3 from\" [0 2 0] \"point3 to\" [0 0 0] \"rgb L\" [1 2 3] \"float scale\" 2\n\
         LightSource \"point\" \"point3 from\" [1 2 3] \"rgb I\" [4 4 4]\n\
         LightSource \"spot\" \"point3 from\" [0 0 0] \"point3 to\" [0 0 -1] \"float coneangle\" 40 \"float conedelta\" 10\n\
         LightSource \"infinite\" \"rgb L\" [0.5 0.5 0.5]\n",
        camera_scene(
            (40, 30),
            "Sampler \"independent\" \"integer pixelsamples\" 7\nIntegrator \"volpath\" \"integer maxdepth\" 3\nPixelFilter \"box\""
        )
        .replace("Film \"rgb\"", "Film \"rgb\" \"string filename\" \"out/pic.png\"")
    );
    let s = from_str(&text, Path::new("dir/scene.pbrt"), false)
        .unwrap()
        .scene;
    assert_eq!((s.width, s.height, s.spp), (40, 30, 7));
    // Outputs are relative to the current folder, not the scene file's.
    assert_eq!(s.output.as_deref(), Some(Path::new("out/pic.exr")));
    let brume::integrator::Integrator::Path(p) = &s.integrator else {
        panic!("not the path tracer");
    };
    assert_eq!(p.max_depth, 3);
    use brume::light::Light;
    // Distant: irradiance scale·L on a patch facing the light, arriving from +y.
    let d = s.lights[0].sample(Vec3::ZERO, (0.5, 0.5)).unwrap();
    assert!((d.wi - Vec3::Y).length() < 1e-12 && d.delta);
    assert!((d.li - Rgb::new(2.0, 4.0, 6.0)).length() < 1e-12);
    // Point: I / r².
    let pt = s.lights[1]
        .sample(Vec3::new(1.0, 2.0, 1.0), (0.5, 0.5))
        .unwrap();
    assert!((pt.li - Rgb::splat(1.0)).length() < 1e-12);
    // Spot: full inside 30°, zero beyond 40°, in between smooth.
    let Light::Spot(spot) = &s.lights[2] else {
        panic!("not a spot");
    };
    let at = |deg: f64| {
        spot.falloff(Vec3::new(
            deg.to_radians().sin(),
            0.0,
            -deg.to_radians().cos(),
        ))
    };
    assert_eq!((at(29.9), at(40.1)), (1.0, 0.0));
    let mid = at(35.0);
    assert!((mid - 0.5).abs() < 0.05, "{mid}");
    assert_eq!(s.lights[3].le(Vec3::X), Rgb::splat(0.5));
}

/// pbrt-v4's `SampledGrid::Lookup` at medium-space `p`, written out independently.
fn pbrt_lookup(v: &[f32], n: [usize; 3], p0: Vec3, p1: Vec3, p: Vec3) -> f64 {
    let u = (p - p0) / (p1 - p0);
    let s = [
        u.x * n[0] as f64 - 0.5,
        u.y * n[1] as f64 - 0.5,
        u.z * n[2] as f64 - 0.5,
    ];
    let at = |i: i64, j: i64, k: i64| -> f64 {
        if i < 0 || j < 0 || k < 0 || i >= n[0] as i64 || j >= n[1] as i64 || k >= n[2] as i64 {
            0.0
        } else {
            v[i as usize + n[0] * (j as usize + n[1] * k as usize)] as f64
        }
    };
    let b = s.map(|x| x.floor());
    let d = [s[0] - b[0], s[1] - b[1], s[2] - b[2]];
    let (i, j, k) = (b[0] as i64, b[1] as i64, b[2] as i64);
    let mut sum = 0.0;
    for (dz, wz) in [(0, 1.0 - d[2]), (1, d[2])] {
        for (dy, wy) in [(0, 1.0 - d[1]), (1, d[1])] {
            for (dx, wx) in [(0, 1.0 - d[0]), (1, d[0])] {
                sum += wx * wy * wz * at(i + dx, j + dy, k + dz);
            }
        }
    }
    sum
}

#[test]
fn uniform_grid_density_equals_pbrts_lookup() {
    let n = [3usize, 2, 4];
    let vals: Vec<f32> = (0..24)
        .map(|i| ((i * 7) % 11) as f32 * 0.25 + 0.5)
        .collect();
    let list = vals
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let text = format!(
        "{}AttributeBegin\nTranslate 1 2 3\nRotate 30 0 1 0\n\
         MakeNamedMedium \"smoke\" \"string type\" \"uniformgrid\" \"integer nx\" 3 \"integer ny\" 2 \"integer nz\" 4\n\
         \"point3 p0\" [-1 0 -0.5] \"point3 p1\" [2 1 1.5] \"float density\" [{list}]\n\
         \"rgb sigma_a\" [0.5 0.5 0.5] \"rgb sigma_s\" [1 2 3] \"float scale\" 2\n\
         \"rgb Le\" [1 1 1]\nAttributeEnd\n\
         AttributeBegin\nMediumInterface \"smoke\" \"\"\nMaterial \"interface\"\nShape \"sphere\" \"float radius\" 100\nAttributeEnd\n",
        camera_scene((8, 8), "")
    );
    let s = load(&text).scene;
    let ir = parse_str(&text, Path::new("scene.pbrt"), false).unwrap();
    let brume::pbrt::PbrtMediumKind::UniformGrid { le, .. } = &ir.media[0].kind else {
        panic!("not a uniform grid");
    };
    let Medium::Grid(g) = &s.media[0] else {
        panic!("not a grid medium");
    };
    let to_world = glam::DMat4::from_translation(Vec3::new(1.0, 2.0, 3.0))
        * glam::DMat4::from_rotation_y(30f64.to_radians());
    let (p0, p1) = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(2.0, 1.0, 1.5));
    let mut rng = brume::sampler::Sampler::for_pixel(3, 0, 0, 0);
    for _ in 0..50 {
        let u = Vec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        let pm = p0 + (p1 - p0) * u;
        let pw = to_world.transform_point3(pm);
        let d = pbrt_lookup(&vals, n, p0, p1, pm);
        let props = g.properties(pw);
        let want_s = Rgb::new(2.0, 4.0, 6.0) * d;
        assert!(
            (props.sigma_s - want_s).abs().max_element() < 1e-5 * (1.0 + d),
            "{pm}: {} vs {want_s}",
            props.sigma_s
        );
        // Emission: σa·Le with pbrt-v4's constant Lescale stored as a 1×1×1 grid (a tent).
        let tent = pbrt_lookup(&[1.0], [1, 1, 1], p0, p1, pm);
        let want_src = *le * (d * tent);
        assert!(
            (props.source - want_src).abs().max_element() < 1e-5 * (1.0 + d),
            "{pm}: {} vs {want_src}",
            props.source
        );
    }
}

/// The box [0, 1]×[0, 2]×[0, 3] as six bilinear-patch shapes `[p00 p10 p01 p11]` with
/// outward normals `(p10 − p00) × (p01 − p00)`.
fn box_patches() -> String {
    let sides = [
        "0 0 0  0 0 3  0 2 0  0 2 3",
        "1 0 0  1 2 0  1 0 3  1 2 3",
        "0 0 0  1 0 0  0 0 3  1 0 3",
        "0 2 0  0 2 3  1 2 0  1 2 3",
        "0 0 0  0 2 0  1 0 0  1 2 0",
        "0 0 3  1 0 3  0 2 3  1 2 3",
    ];
    sides
        .iter()
        .map(|p| format!("Shape \"bilinearmesh\" \"point3 P\" [{p}]"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn regions_and_surfaces() {
    // A closed box (bilinear patches) bounding a medium becomes a box region; a diffuse
    // sphere and a quad become surfaces; the camera medium fills space.
    let text = format!(
        "{}MakeNamedMedium \"air\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [0.01 0.01 0.01] \"rgb sigma_s\" [0 0 0]\n\
         MediumInterface \"\" \"air\"\nWorldBegin\n\
         MakeNamedMedium \"g\" \"string type\" \"homogeneous\"\n\
         AttributeBegin\nMediumInterface \"g\" \"air\"\nMaterial \"interface\"\n{}\n\
         AttributeEnd\nMaterial \"diffuse\"\nShape \"sphere\" \"float radius\" 0.5\n\
         Shape \"bilinearmesh\" \"point3 P\" [-5 -1 -5  5 -1 -5  -5 -1 5  5 -1 5]\n",
        camera_scene((8, 8), "").replace("WorldBegin\n", ""),
        box_patches()
    );
    let loaded = load(&text);
    let s = loaded.scene;
    use brume::shape::Shape;
    let shapes: Vec<Shape> = s
        .media
        .iter()
        .map(|m| match m {
            Medium::Homogeneous(h) => h.shape.clone(),
            _ => panic!("unexpected medium"),
        })
        .collect();
    assert_eq!(shapes[0], Shape::Everywhere);
    let Shape::Cuboid(c) = shapes[1] else {
        panic!("{:?}", shapes[1]);
    };
    assert_eq!(
        (c.aabb.min, c.aabb.max),
        (Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0))
    );
    assert_eq!(s.surfaces.len(), 3);
    // The box interface sits inside the everywhere medium "air": reported.
    assert!(
        loaded.warnings.iter().any(|w| w.contains("not clipped")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn unsupported_constructs_name_file_and_line() {
    let head = camera_scene((8, 8), "");
    let e = fails(&format!(
        "{head}\nMakeNamedMedium \"v\" \"string type\" \"nanovdb\" \"string filename\" \"smoke.nvdb\"\n"
    ));
    assert!(
        e.contains("scene.pbrt:7") && e.contains("NanoVDB") && e.contains(".vdb"),
        "{e}"
    );
    let e = fails(&format!(
        "{head}\nMakeNamedMedium \"c\" \"string type\" \"fancy\"\n"
    ));
    assert!(e.contains("scene.pbrt:7") && e.contains("fancy"), "{e}");
    // An open tetrahedron (a face missing) bounding a medium is no region.
    let e = fails(&format!(
        "{head}MakeNamedMedium \"m\" \"string type\" \"homogeneous\"\nMediumInterface \"m\" \"\"\n\n\
         Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0  0 0 1] \"integer indices\" [0 2 1  0 1 3  0 3 2]\n"
    ));
    assert!(
        e.contains("scene.pbrt:9") && e.contains("\"m\"") && e.contains("box"),
        "{e}"
    );
    // A box with inward normals would hold the medium outside it.
    let e = fails(&format!(
        "{head}MakeNamedMedium \"m\" \"string type\" \"homogeneous\"\nReverseOrientation\nMediumInterface \"m\" \"\"\n\
         Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1]\n\
         \"integer indices\" [0 3 2  0 2 1  4 5 6  4 6 7  0 4 7  0 7 3  1 2 6  1 6 5  0 1 5  0 5 4  3 7 6  3 6 2]\n"
    ));
    assert!(
        e.contains("scene.pbrt:9") && e.contains("into the box"),
        "{e}"
    );
    // Lenient mode: a warning, and the medium is dropped.
    let l = from_str(
        &format!("{head}\nMakeNamedMedium \"c\" \"string type\" \"nanovdb\" \"string filename\" \"c.nvdb\"\n"),
        Path::new("scene.pbrt"),
        true,
    )
    .unwrap();
    assert!(l.scene.media.is_empty());
    assert!(
        l.warnings
            .iter()
            .any(|w| w.starts_with("scene.pbrt:7:") && w.contains("NanoVDB")),
        "{:?}",
        l.warnings
    );
}

#[test]
fn bundled_example_loads_with_the_cli_entry() {
    let l = Scene::load_pbrt(&example("fog_box.pbrt"), false).unwrap();
    assert_eq!((l.scene.width, l.scene.height, l.scene.spp), (320, 200, 16));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    assert_eq!(
        l.scene.output,
        Some(std::path::PathBuf::from("fog_box.exr"))
    );
}
