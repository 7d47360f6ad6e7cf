//! pbrt-v4 grid media clipped to their interface shapes, as pbrt-v4 clips them: a `uniformgrid`
//! whose box p0/p1 reaches beyond the shape that bounds it (a grid padded inside a trianglemesh
//! cube, or around a sphere) is the grid restricted to the shape — each ray's interval is
//! clipped to the shape. These files used to be refused.

mod common;

use brume::math::{Ray, Vec3};
use brume::medium::Medium;
use brume::sampler::Sampler;
use brume::scene::Scene;
use brume::tracking::{transmittance, TransmittanceOptions};
use glam::DMat3;
use std::path::Path;

fn load(name: &str, text: &str, lenient: bool) -> brume::Result<brume::scene::pbrt::PbrtLoaded> {
    let d = common::files::temp_dir(name);
    let p = d.join("s.pbrt");
    std::fs::write(&p, text).unwrap();
    Scene::load_pbrt(&p, lenient)
}

fn scene_text(body: &str) -> String {
    format!(
        "LookAt 0 0.3 -5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 36\n\
         Film \"rgb\" \"integer xresolution\" 32 \"integer yresolution\" 16\n\
         Sampler \"zsobol\" \"integer pixelsamples\" 4\nPixelFilter \"box\"\nWorldBegin\n\
         LightSource \"infinite\" \"rgb L\" [0.3 0.3 0.3]\n{body}"
    )
}

/// A uniformgrid of `n³` ones on the box `centre ± half` (world space), purely absorbing.
fn grid(name: &str, n: usize, centre: Vec3, half: f64, sigma_a: f64) -> String {
    let (lo, hi) = (centre - half, centre + half);
    format!(
        "MakeNamedMedium \"{name}\" \"string type\" \"uniformgrid\" \"integer nx\" {n} \
         \"integer ny\" {n} \"integer nz\" {n} \"point3 p0\" [{} {} {}] \"point3 p1\" [{} {} {}] \
         \"rgb sigma_a\" [{sigma_a} {sigma_a} {sigma_a}] \"rgb sigma_s\" [0 0 0] \
         \"float density\" [{}]\n",
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        vec!["1"; n * n * n].join(" ")
    )
}

/// The cube `centre + rot·[−half, half]³` as a trianglemesh with outward normals, bounding
/// `medium`.
fn cube(medium: &str, centre: Vec3, rot: DMat3, half: f64) -> String {
    let p: Vec<String> = (0..8)
        .map(|i: usize| {
            let s = |on: bool| if on { half } else { -half };
            // pbrt's usual corner order: 0 (−,−,−) 1 (+,−,−) 2 (+,+,−) 3 (−,+,−), then z = +.
            let local = Vec3::new(s(matches!(i % 4, 1 | 2)), s(i % 4 >= 2), s(i >= 4));
            let v = centre + rot * local;
            format!("{} {} {}", v.x, v.y, v.z)
        })
        .collect();
    format!(
        "AttributeBegin\nMediumInterface \"{medium}\" \"\"\nMaterial \"interface\"\n\
         Shape \"trianglemesh\" \"point3 P\" [{}]\n\
         \"integer indices\" [0 3 2  0 2 1  4 5 6  4 6 7  0 4 7  0 7 3  1 2 6  1 6 5  \
         0 1 5  0 5 4  3 7 6  3 6 2]\nAttributeEnd\n",
        p.join("  ")
    )
}

fn sphere(medium: &str, centre: Vec3, radius: f64) -> String {
    format!(
        "AttributeBegin\nMediumInterface \"{medium}\" \"\"\nMaterial \"interface\"\n\
         Translate {} {} {}\nShape \"sphere\" \"float radius\" {radius}\nAttributeEnd\n",
        centre.x, centre.y, centre.z
    )
}

/// Length of the ray's chord through the box `centre + rot·[−half, half]³` (t ≥ 0).
fn cube_chord(ray: &Ray, centre: Vec3, rot: DMat3, half: f64) -> f64 {
    let inv = rot.transpose();
    let (o, d) = (inv * (ray.o - centre), inv * ray.d);
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a].abs() > half {
                return 0.0;
            }
            continue;
        }
        let (x, y) = ((-half - o[a]) / d[a], (half - o[a]) / d[a]);
        t0 = t0.max(x.min(y));
        t1 = t1.min(x.max(y));
    }
    (t1 - t0).max(0.0) * d.length()
}

fn sphere_chord(ray: &Ray, centre: Vec3, radius: f64) -> f64 {
    let d = ray.d.normalize();
    let b = (centre - ray.o).dot(d);
    let q = (centre - ray.o - d * b).length_squared();
    let h2 = radius * radius - q;
    if h2 <= 0.0 {
        return 0.0;
    }
    let h = h2.sqrt();
    ((b + h).max(0.0) - (b - h).max(0.0)).max(0.0)
}

/// For every pixel centre's camera ray, the transmittance through the scene's media (ratio
/// tracking, `n` estimates) against `exp(−τ(ray))`, within 5 binomial standard errors (the
/// estimator is binary here: the majorant equals σt inside the shapes). Returns how many rays
/// met a medium.
fn check_transmittance(scene: &Scene, n: u32, tau: impl Fn(&Ray) -> f64) -> usize {
    let opts = TransmittanceOptions {
        closed_form: false,
        ..Default::default()
    };
    let mut segs = Vec::new();
    let mut met = 0;
    for y in 0..scene.height {
        for x in 0..scene.width {
            let ray = scene
                .camera
                .ray(x as f64 + 0.5, y as f64 + 0.5, scene.width, scene.height);
            let want = (-tau(&ray)).exp();
            let mut sum = 0.0;
            for i in 0..n {
                let mut s = Sampler::for_pixel(5, x, y, i);
                sum += transmittance(scene.media.as_slice(), &ray, 1e3, &opts, &mut s, &mut segs).y;
            }
            let mean = sum / n as f64;
            let se = (want * (1.0 - want) / n as f64).sqrt();
            assert!(
                (mean - want).abs() <= 5.0 * se + 1e-12,
                "pixel ({x}, {y}): transmittance {mean} against exp(-τ) = {want} (± {se})"
            );
            if want < 1.0 {
                met += 1;
            }
        }
    }
    met
}

#[test]
fn padded_grids_are_clipped_to_their_cube_and_sphere() {
    // A turned cube (a convex-mesh region) with a grid of ones padded well beyond it, and a
    // sphere whose grid box is so large that it covers the cube too: a lookup in the cube must
    // not read the sphere's grid (media overlap and add in brume), nor either grid its pad.
    let rot = DMat3::from_rotation_y(0.6) * DMat3::from_rotation_x(0.3);
    let (cc, ch) = (Vec3::new(-0.9, 0.0, 0.0), 0.5);
    let (sc, sr) = (Vec3::new(0.9, 0.1, 0.0), 0.6);
    let body = [
        grid("a", 8, cc, 1.0, 1.0),
        grid("b", 4, sc, 2.5, 2.0),
        cube("a", cc, rot, ch),
        sphere("b", sc, sr),
    ]
    .concat();
    let loaded = load("pbrtclip_both", &scene_text(&body), false).unwrap();
    let s = &loaded.scene;
    assert_eq!(s.media.len(), 2);
    let met = check_transmittance(s, 3000, |r| {
        cube_chord(r, cc, rot, ch) + 2.0 * sphere_chord(r, sc, sr)
    });
    assert!(met > 50, "only {met} rays met a medium");
    // Each medium alone (the single-medium path, where lookups are not tested against the
    // shape: the ray's interval is clipped).
    let alone = [grid("a", 8, cc, 1.0, 1.0), cube("a", cc, rot, ch)].concat();
    let loaded = load("pbrtclip_cube", &scene_text(&alone), false).unwrap();
    check_transmittance(&loaded.scene, 3000, |r| cube_chord(r, cc, rot, ch));
    let alone = [grid("b", 4, sc, 2.5, 2.0), sphere("b", sc, sr)].concat();
    let loaded = load("pbrtclip_sphere", &scene_text(&alone), false).unwrap();
    check_transmittance(&loaded.scene, 3000, |r| 2.0 * sphere_chord(r, sc, sr));
}

#[test]
fn a_grid_padded_by_a_voxel_inside_an_axis_aligned_trianglemesh_cube() {
    // The ordinary case: 6³ voxels on [−0.75, 0.75]³ inside the cube [−0.5, 0.5]³ (a brume box).
    let c = Vec3::new(0.2, 0.0, 0.0);
    let body = [
        grid("g", 6, c, 0.75, 1.5),
        cube("g", c, DMat3::IDENTITY, 0.5),
    ]
    .concat();
    let loaded = load("pbrtclip_box", &scene_text(&body), false).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let met = check_transmittance(&loaded.scene, 3000, |r| {
        1.5 * cube_chord(r, c, DMat3::IDENTITY, 0.5)
    });
    assert!(met > 20, "only {met} rays met the medium");
}

#[test]
fn a_homogeneous_medium_inside_a_turned_cube_has_the_cube_chord() {
    // The convex-mesh region serves homogeneous media too (closed form).
    let rot = DMat3::from_rotation_z(0.5) * DMat3::from_rotation_y(0.4);
    let c = Vec3::new(0.0, 0.1, 0.3);
    let body = format!(
        "MakeNamedMedium \"h\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [0.7 0.7 0.7] \
         \"rgb sigma_s\" [0 0 0]\n{}",
        cube("h", c, rot, 0.8)
    );
    let loaded = load("pbrtclip_homog", &scene_text(&body), false).unwrap();
    let s = &loaded.scene;
    let mut segs = Vec::new();
    let mut met = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            let ray = s
                .camera
                .ray(x as f64 + 0.5, y as f64 + 0.5, s.width, s.height);
            let t = transmittance(
                s.media.as_slice(),
                &ray,
                1e3,
                &TransmittanceOptions::default(),
                &mut Sampler::from_seed(1),
                &mut segs,
            );
            let chord = cube_chord(&ray, c, rot, 0.8);
            assert!((t.y - (-0.7 * chord).exp()).abs() < 1e-9, "({x}, {y})");
            met += usize::from(chord > 0.0);
        }
    }
    assert!(met > 20);
}

#[test]
fn the_bundled_clipped_grid_scene_renders_with_the_background_in_the_pad() {
    // scenes/pbrt/clipped_grid.pbrt: two grids padded beyond their shapes (was refused).
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pbrt/clipped_grid.pbrt");
    let loaded = Scene::load_pbrt(&file, false).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let mut s = loaded.scene;
    s.width = 32;
    s.height = 32;
    let grids: Vec<_> = s
        .media
        .iter()
        .filter_map(|m| match m {
            Medium::Grid(g) => Some(g),
            _ => None,
        })
        .collect();
    assert_eq!(grids.len(), 2);
    let film = common::scenes::film(&s, 8, 3);
    // The file's shapes (a little inflated: the pixels near their silhouettes are left out).
    let rot =
        DMat3::from_rotation_y(35f64.to_radians()) * DMat3::from_rotation_x(20f64.to_radians());
    let hits_shape = |r: &Ray| {
        cube_chord(r, Vec3::new(-0.85, 0.0, 0.0), rot, 0.52) > 0.0
            || sphere_chord(r, Vec3::new(0.8, 0.0, 0.0), 0.62) > 0.0
    };
    // Pixels all of whose rays miss the shapes but cross a grid box: an unclipped medium shows
    // there; a clipped one leaves the sky (0.3) exactly.
    let mut pad = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            let (m, _) = film.mean(x, y);
            assert!(m.is_finite(), "({x}, {y}) {m}");
            let (mut shape, mut grid_box) = (false, false);
            for a in 0..9 {
                for b in 0..9 {
                    let r = s.camera.ray(
                        x as f64 + a as f64 / 8.0,
                        y as f64 + b as f64 / 8.0,
                        s.width,
                        s.height,
                    );
                    shape |= hits_shape(&r);
                    for g in &grids {
                        grid_box |= g.density.world_bbox().intersect(&r, 0.0, 1e9).is_some();
                    }
                }
            }
            if grid_box && !shape {
                pad += 1;
                assert!(
                    (m - Vec3::splat(0.3)).abs().max_element() < 1e-6,
                    "({x}, {y}) {m}"
                );
            }
        }
    }
    assert!(pad >= 20, "only {pad} pad pixels");
}

/// A closed cube [0, 1]³ whose +z face is pushed in to a point at its centre: not convex.
fn dimpled(medium: &str) -> String {
    format!(
        "AttributeBegin\nMediumInterface \"{medium}\" \"\"\nMaterial \"interface\"\n\
         Shape \"trianglemesh\" \"point3 P\" [0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  \
         0 1 1  0.5 0.5 0.5]\n\
         \"integer indices\" [0 3 2  0 2 1  0 4 7  0 7 3  1 2 6  1 6 5  0 1 5  0 5 4  3 7 6  \
         3 6 2  4 5 8  5 6 8  6 7 8  7 4 8]\nAttributeEnd\n"
    )
}

#[test]
fn non_convex_and_open_interface_meshes_are_refused_naming_the_shape() {
    let body = [grid("g", 4, Vec3::splat(0.5), 0.75, 1.0), dimpled("g")].concat();
    let text = scene_text(&body);
    let line = text.lines().position(|l| l.starts_with("Shape")).unwrap() + 1;
    for lenient in [false, true] {
        let e = load("pbrtclip_concave", &text, lenient)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("s.pbrt:{line}"))
                && e.contains("medium \"g\"")
                && e.contains("not convex"),
            "{e}"
        );
    }
    // The same mesh without its dimple's last triangle: open.
    let open = text.replace("  7 4 8]", "]");
    let e = load("pbrtclip_open", &open, false)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not closed") && e.contains("medium \"g\""),
        "{e}"
    );
}
