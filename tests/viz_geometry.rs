//! Isosurface, X-ray, MIP and slice contours against analytic answers; scene errors for bad
//! transfer functions. Deterministic (no Monte Carlo); tolerances come from the trilinear /
//! bilinear interpolation error bound h²/8·Σ|∂²f| where the data are sampled analytic fields.

mod common;
use brume::integrator::{Integrator, Isosurface, Mip, Xray};
use brume::math::{Ray, Vec3};
use brume::scene::Scene;
use brume::transfer::contour::marching_squares;
use brume::transfer::slice::{extract, Axis};
use common::scenes::scene;
use std::path::Path;

const H: f64 = 2.0 / 32.0; // voxel size of every bake below

fn viz(integrator: &str, field: &str) -> Scene {
    scene(&format!(
        r#"
[camera]
type = "orthographic"
position = [-3, 0, 0]
look_at = [0, 0, 0]
width = 2
[integrator]
{integrator}
[grids.f]
type = "procedural"
field = {field}
bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [33, 33, 33] }}
[volume]
grid = "f"
"#
    ))
}

const SPHERE_SDF: &str = r#"{ type = "sphere_sdf", centre = [0, 0, 0], radius = 0.6 }"#;

fn iso(s: &Scene) -> &Isosurface {
    match &s.integrator {
        Integrator::Isosurface(i) => i,
        o => panic!("{o:?}"),
    }
}

/// Rays from the −x side through points near the origin, some oblique.
fn rays() -> Vec<Ray> {
    let mut v = Vec::new();
    for (k, (y, z)) in [
        (0.0, 0.0),
        (0.13, -0.07),
        (0.31, 0.22),
        (-0.4, 0.05),
        (0.02, 0.45),
    ]
    .iter()
    .enumerate()
    {
        let d = Vec3::new(1.0, 0.05 * k as f64, -0.03 * k as f64).normalize();
        v.push(Ray::new(Vec3::new(0.0, *y, *z) - d * 3.0, d));
    }
    v
}

/// The first crossing of f = h by fine marching of the interpolant plus bisection.
fn reference_crossing(s: &Isosurface, ray: &Ray, h: f64) -> f64 {
    let g = &s.volume.grid;
    let f = |t: f64| g.sample_index_f64(g.transform().world_to_index_point(ray.at(t))) - h;
    let dt = 1e-3 * H;
    let mut t = 1.0;
    let f0 = f(t);
    while f(t + dt) * f0 > 0.0 {
        t += dt;
        assert!(t < 5.0, "no crossing");
    }
    let (mut a, mut b) = (t, t + dt);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if f(m) * f0 > 0.0 {
            a = m
        } else {
            b = m
        }
    }
    0.5 * (a + b)
}

#[test]
fn sphere_sdf_isosurface_hits_at_the_trilinear_crossing_with_radial_normals() {
    let s = viz(
        "type = \"isosurface\"\nisovalues = [{ value = 0.0, color = [1, 1, 1] }]",
        SPHERE_SDF,
    );
    let i = iso(&s);
    // |∂²(|x| − r)| summed over axes ≤ 2/|x| near the sphere: interpolation error ≤ h²/8·2/r,
    // and |∇f| = 1 turns it into a distance.
    let interp = H * H / 8.0 * 2.0 / 0.55;
    for ray in rays() {
        let hit = i.first_hit(&ray, f64::INFINITY).expect("hit");
        let t_ref = reference_crossing(i, &ray, 0.0);
        assert!(((hit.t - t_ref) / H).abs() < 1e-4, "{} vs {t_ref}", hit.t);
        let p = ray.at(hit.t);
        assert!((p.length() - 0.6).abs() < interp, "|p| = {}", p.length());
        let n = i.normal(p, -ray.d).expect("normal");
        // Central differences over one voxel of the interpolated SDF: direction error O(h/r).
        assert!(
            n.dot(p.normalize()) > 1.0 - H / 0.6,
            "n·r̂ = {}",
            n.dot(p.normalize())
        );
    }
    // A ray that misses the sphere misses.
    let miss = Ray::new(Vec3::new(-3.0, 0.8, 0.0), Vec3::X);
    assert!(i.first_hit(&miss, f64::INFINITY).is_none());
}

#[test]
fn gaussian_isosurface_is_found_where_f_equals_h() {
    let field = r#"{ type = "gaussians", blobs = [{ centre = [-0.2, 0, 0], sigma = 0.25, weight = 1.0 }, { centre = [0.25, 0.1, 0.05], sigma = 0.2, weight = 0.8 }] }"#;
    let s = viz(
        "type = \"isosurface\"\nisovalues = [{ value = 0.5, color = [1, 0, 0] }, { value = 0.3, color = [0, 1, 0] }]",
        field,
    );
    let i = iso(&s);
    let g = &i.volume.grid;
    let mut hits = 0;
    for ray in rays() {
        let Some(hit) = i.first_hit(&ray, f64::INFINITY) else {
            continue;
        };
        hits += 1;
        let h = i.isovalues[hit.index].value;
        let v = g.sample_index_f64(g.transform().world_to_index_point(ray.at(hit.t)));
        assert!((v - h).abs() <= 1e-5 * h, "f = {v} at the hit, h = {h}");
        // The outer isovalue (0.3) is met first from outside.
        assert_eq!(hit.index, 1);
        let t_ref = reference_crossing(i, &ray, 0.3);
        assert!(((hit.t - t_ref) / H).abs() < 1e-4);
    }
    assert!(hits >= 3, "{hits}");
}

#[test]
fn xray_is_the_line_integral_through_a_slab_and_a_sphere() {
    // Slab |x| < 0.25 (plateau 1 on |x| ≤ 0.1875, ramps to 0.25): ∫f = 0.4375/d.x for rays
    // crossing its x faces inside the y–z plateau; the per-cell integral is exact.
    let slab = r#"{ type = "sdf_fog", shapes = [{ type = "box", centre = [0, 0, 0], half_size = [0.25, 0.9, 0.9] }], edge = 0.0 }"#;
    let s = viz("type = \"xray\"\nwindow = [0, 1]", slab);
    let Integrator::Xray(x) = &s.integrator else {
        panic!()
    };
    let x: &Xray = x;
    for ray in rays() {
        let got = x.line_integral(&ray, f64::INFINITY);
        let exact = 0.4375 / ray.d.x;
        assert!((got - exact).abs() < 1e-9, "{got} vs {exact}");
    }
    // Sphere of density 1, radius 0.6, symmetric smoothstep edge e = 0.25: along a diameter
    // ∫f = 2R exactly for the continuous field. The ray along the x axis passes through voxel
    // points, so the interpolant is the piecewise-linear interpolant of samples of f and its
    // integral is the trapezoid rule: error ≤ (2e)·h²/12·max|f''| with max|f''| = 6/e².
    let ball = r#"{ type = "sdf_fog", shapes = [{ type = "sphere", centre = [0, 0, 0], radius = 0.6 }], edge = 0.25 }"#;
    let s = viz("type = \"xray\"\nwindow = [0, 1]", ball);
    let Integrator::Xray(x) = &s.integrator else {
        panic!()
    };
    let axis = Ray::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X);
    let got = x.line_integral(&axis, f64::INFINITY);
    let bound = 2.0 * 0.25 * H * H / 12.0 * 6.0 / (0.25 * 0.25);
    assert!((got - 1.2).abs() < bound, "{got} vs 1.2 (bound {bound})");
    // Exact per cell: an oblique ray against fine midpoint quadrature of the interpolant.
    let g = &x.volume.grid;
    let ray = &rays()[3];
    let n = 400_000;
    let (a, b) = (1.5, 4.5);
    let fine: f64 = (0..n)
        .map(|k| {
            let t = a + (b - a) * (k as f64 + 0.5) / n as f64;
            g.sample_index_f64(g.transform().world_to_index_point(ray.at(t)))
        })
        .sum::<f64>()
        * (b - a)
        / n as f64;
    assert!((x.line_integral(ray, f64::INFINITY) - fine).abs() < 1e-6);
}

#[test]
fn mip_equals_the_known_maximum() {
    let field =
        r#"{ type = "gaussians", blobs = [{ centre = [0, 0, 0], sigma = 0.3, weight = 2.0 }] }"#;
    let s = viz("type = \"mip\"", field);
    let Integrator::Mip(m) = &s.integrator else {
        panic!()
    };
    let m: &Mip = m;
    // Through the centre (a voxel point holding 2.0, the largest stored value): max = 2 exactly.
    for d in [Vec3::X, Vec3::new(1.0, 0.3, -0.2).normalize()] {
        let ray = Ray::new(-d * 3.0, d);
        assert_eq!(m.max_along(&ray, f64::INFINITY), 2.0f32 as f64);
    }
    // Off-centre: at least the densely sampled maximum and at most it plus slope × spacing.
    let g = &m.volume.grid;
    for ray in rays().iter().skip(1) {
        let got = m.max_along(ray, f64::INFINITY);
        let n = 100_000;
        let dense = (0..n)
            .map(|k| {
                let t = 1.5 + 3.0 * k as f64 / n as f64;
                g.sample_index_f64(g.transform().world_to_index_point(ray.at(t)))
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let slope = 2.0 / 0.3; // |∇f| ≤ w/σ·e^(−1/2) < w/σ
        assert!(
            got >= dense - 1e-12 && got <= dense + slope * 3.0 / n as f64,
            "{got} vs {dense}"
        );
    }
    assert_eq!(m.window, [0.0, 2.0f32 as f64]);
}

#[test]
fn contours_of_a_sliced_sphere_sdf_are_circles() {
    let s = viz("type = \"mip\"", SPHERE_SDF);
    let Integrator::Mip(m) = &s.integrator else {
        panic!()
    };
    let sl = extract(&m.volume.grid, Axis::Z, 16).unwrap();
    for level in [0.0, -0.2] {
        let r = 0.6 + level;
        let segs = marching_squares(&sl.values, sl.width, sl.height, level);
        assert!(segs.len() > 20);
        // Bilinear interpolation error of |x| − R: ≤ h²/8·(2/r); |∇f| = 1.
        let tol = H * H / 8.0 * 2.0 / (r - H);
        for seg in &segs {
            for (u, v) in seg {
                let x = -1.0 + (sl.origin.0 as f64 + u) * H;
                let y = -1.0 + (sl.origin.1 as f64 + v) * H;
                let rr = (x * x + y * y).sqrt();
                assert!((rr - r).abs() < tol, "radius {rr} vs {r}");
            }
        }
    }
}

fn scene_err(text: &str) -> (Option<usize>, String, String) {
    match Scene::from_str(text, Path::new("bad.toml")) {
        Err(brume::Error::Scene {
            line, key, message, ..
        }) => (line, key, message),
        Err(e) => panic!("not a scene error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

const TF_SCENE: &str = r#"[camera]
type = "orthographic"
position = [-3, 0, 0]
look_at = [0, 0, 0]
width = 2
[grids.f]
type = "procedural"
field = { type = "sphere_sdf", centre = [0, 0, 0], radius = 0.6 }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [9, 9, 9] }
[volume]
grid = "f"
transfer = { points = [[0, 1, 1, 1, 0], [1, 1, 1, 1, 2]] }
"#;

#[test]
fn bad_transfer_functions_name_the_key_and_line() {
    scene(TF_SCENE);
    let (line, key, msg) = scene_err(&TF_SCENE.replace("[1, 1, 1, 1, 2]", "[0, 1, 1, 1, 2]"));
    assert_eq!(
        (line, key.as_str()),
        (Some(12), "volume.transfer.points[1]")
    );
    assert!(msg.contains("strictly increasing"), "{msg}");
    let (line, key, msg) = scene_err(&TF_SCENE.replace("[1, 1, 1, 1, 2]", "[1, 1, 1, 1, -2]"));
    assert_eq!(
        (line, key.as_str()),
        (Some(12), "volume.transfer.points[1]")
    );
    assert!(msg.contains("opacity must be ≥ 0"), "{msg}");
    let cm = TF_SCENE.replace(
        "transfer = { points = [[0, 1, 1, 1, 0], [1, 1, 1, 1, 2]] }",
        "\ntransfer = { colormap = \"virdis\", range = [0, 1], opacity = [[0, 0], [1, 1]] }",
    );
    let (line, key, msg) = scene_err(&cm);
    assert_eq!(line, Some(13));
    assert!(key.starts_with("volume.transfer"), "{key}");
    assert!(msg.contains("virdis") && msg.contains("viridis"), "{msg}");
}
