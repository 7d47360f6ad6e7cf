//! Equal-area octahedral environment maps: the mapping (round trips, equal area), `EnvMap`'s
//! sampling against its pdf for both parameterisations (with and without an orientation), and
//! renders: a constant map is a constant sky, and a radiance field stored both ways lights a
//! meter alike.

mod common;
use common::files::{temp_dir, write_rgb_exr as write_map};

use brume::light::environment::{dir_to_uv, EnvMap, Mapping};
use brume::light::equal_area::{sphere_to_square, square_to_sphere, JACOBIAN};
use brume::math::{luminance, Rgb, Vec3};
use brume::sampler::Sampler;
use common::chi2::chi2_counts;
use common::scenes::{assert_agree, assert_close, meter};
use glam::DMat3;
use std::f64::consts::PI;
use std::path::Path;

/// Directions: a Fibonacci lattice plus axes, octant and edge diagonals, near-pole points.
fn directions() -> Vec<Vec3> {
    let n = 40_000;
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut v: Vec<Vec3> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    for x in [-1.0, 0.0, 1.0] {
        for y in [-1.0, 0.0, 1.0] {
            for z in [-1.0, 0.0, 1.0] {
                if x != 0.0 || y != 0.0 || z != 0.0 {
                    v.push(Vec3::new(x, y, z).normalize());
                }
            }
        }
    }
    for e in [1e-9, 1e-6, 1e-3] {
        v.push(Vec3::new(e, -e, 1.0).normalize());
        v.push(Vec3::new(-e, e * 0.5, -1.0).normalize());
        v.push(Vec3::new(1.0, e, -e).normalize());
    }
    v
}

#[test]
fn sphere_square_sphere_round_trip() {
    let mut worst = 0.0f64;
    for d in directions() {
        let (s, t) = sphere_to_square(d);
        assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t), "{d}");
        let back = square_to_sphere(s, t);
        worst = worst.max((back - d).length());
    }
    assert!(worst < 1e-12, "worst round-trip error {worst:e}");
}

#[test]
fn square_sphere_square_round_trip() {
    let n = 400;
    let mut points: Vec<(f64, f64)> = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            points.push((i as f64 / n as f64, j as f64 / n as f64));
        }
        let a = (i as f64 + 0.37) / (n as f64 + 1.0);
        // Both diagonals (the diamond |u| + |v| = 1 passes through their quarter points).
        points.extend([
            (a, a),
            (a, 1.0 - a),
            (0.5 + 0.5 * a, a * 0.5),
            (a * 0.5, 0.5 - 0.5 * a),
        ]);
    }
    let mut worst = 0.0f64;
    for (s, t) in points {
        let d = square_to_sphere(s, t);
        assert!((d.length() - 1.0).abs() < 1e-14, "({s}, {t}) → {d}");
        let (s2, t2) = sphere_to_square(d);
        let on_edge = s == 0.0 || s == 1.0 || t == 0.0 || t == 1.0;
        let err = ((s2 - s).powi(2) + (t2 - t).powi(2)).sqrt();
        if on_edge && err > 1e-12 {
            // The square's edges are glued to themselves: (0, t) ~ (0, 1 − t) and so on. The
            // point found must be one of the glued partners (same direction).
            let partners = [(s, 1.0 - t), (1.0 - s, t), (1.0 - s, 1.0 - t)];
            let e = partners
                .iter()
                .map(|p| ((s2 - p.0).powi(2) + (t2 - p.1).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(e < 1e-12, "edge ({s}, {t}) → ({s2}, {t2})");
            assert!((square_to_sphere(s2, t2) - d).length() < 1e-12);
        } else {
            worst = worst.max(err);
        }
    }
    assert!(worst < 1e-12, "worst round-trip error {worst:e}");
}

#[test]
fn the_mapping_preserves_area() {
    // |∂ω/∂s × ∂ω/∂t| = 4π at random points away from the creases (u = 0, v = 0, |u|+|v| = 1),
    // by central differences.
    let mut rng = Sampler::from_seed(41);
    let h = 1e-6;
    let mut checked = 0;
    for _ in 0..4000 {
        let (s, t) = rng.next_2d();
        let (u, v) = (2.0 * s - 1.0, 2.0 * t - 1.0);
        let margin = 1e-4;
        if u.abs() < margin
            || v.abs() < margin
            || (u.abs() + v.abs() - 1.0).abs() < margin
            || s < margin
            || t < margin
            || s > 1.0 - margin
            || t > 1.0 - margin
        {
            continue;
        }
        let ds = (square_to_sphere(s + h, t) - square_to_sphere(s - h, t)) / (2.0 * h);
        let dt = (square_to_sphere(s, t + h) - square_to_sphere(s, t - h)) / (2.0 * h);
        let j = ds.cross(dt).length();
        assert!((j / JACOBIAN - 1.0).abs() < 1e-6, "({s}, {t}): |J| = {j}");
        checked += 1;
    }
    assert!(checked > 3900);

    // Uniform square samples give uniform directions: χ² over 8 z-bands × 16 azimuth sectors,
    // all of solid angle 4π/128 (Archimedes: equal z widths are equal areas).
    let (nz, nphi, n) = (8, 16, 128_000);
    let mut counts = vec![0.0; nz * nphi];
    for _ in 0..n {
        let (s, t) = rng.next_2d();
        let d = square_to_sphere(s, t);
        let iz = (((d.z + 1.0) * 0.5 * nz as f64) as usize).min(nz - 1);
        let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI);
        let ip = ((phi / (2.0 * PI) * nphi as f64) as usize).min(nphi - 1);
        counts[iz * nphi + ip] += 1.0;
    }
    let expected = vec![n as f64 / (nz * nphi) as f64; nz * nphi];
    chi2_counts(&counts, &expected, 5.0).assert_accepts(1e-4, "uniform directions");
}

/// A small map: smooth variation plus a bright texel block.
fn test_texels(w: usize, h: usize) -> Vec<Rgb> {
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if (3..5).contains(&x) && (2..4).contains(&y) {
                Rgb::new(40.0, 30.0, 20.0)
            } else {
                Rgb::new(0.2 + 0.05 * (x % 4) as f64, 0.3, 0.1 + 0.02 * y as f64)
            }
        })
        .collect()
}

/// World direction → (texel index, dω_map/dω) for a map oriented by `m`.
fn texel_of(map: &EnvMap, m: DMat3, dir: Vec3) -> (usize, f64) {
    let inv = m.inverse();
    let q = inv * dir;
    let jac = inv.determinant().abs() / q.length().powi(3);
    let q = q.normalize();
    let (u, v) = match map.mapping {
        Mapping::Equirect => dir_to_uv(q),
        Mapping::EqualArea => sphere_to_square(q),
    };
    let x = ((u * map.width as f64) as usize).min(map.width - 1);
    let y = ((v * map.height as f64) as usize).min(map.height - 1);
    (y * map.width + x, jac)
}

/// Map-space direction at the centre of texel `i`, and the texel's solid angle.
fn texel_centre(map: &EnvMap, i: usize) -> (Vec3, f64) {
    let (w, h) = (map.width, map.height);
    let (u, v) = (
        ((i % w) as f64 + 0.5) / w as f64,
        ((i / w) as f64 + 0.5) / h as f64,
    );
    match map.mapping {
        Mapping::EqualArea => (square_to_sphere(u, v), 4.0 * PI / (w * h) as f64),
        Mapping::Equirect => {
            let (t0, t1) = (
                PI * (i / w) as f64 / h as f64,
                PI * (i / w + 1) as f64 / h as f64,
            );
            (
                brume::light::environment::uv_to_dir(u, v),
                2.0 * PI / w as f64 * (t0.cos() - t1.cos()),
            )
        }
    }
}

fn check_sampling(map: &EnvMap, m: DMat3, what: &str, seed: u64) {
    let mut rng = Sampler::from_seed(seed);
    // 1. Every sample's pdf is the pdf of its direction; histogram over texels (in map space)
    //    against the probability the pdf gives each texel: ∫_texel pdf dω = p_map(centre)·Ω_texel
    //    for equal-area texels (pdf constant per texel in map space); for equirect texels the
    //    map-space density is p_uv/(2π² sinθ), whose integral over the texel is p_uv/(W·H).
    let n = 60_000;
    let mut counts = vec![0.0; map.width * map.height];
    for _ in 0..n {
        let s = map.sample(rng.next_2d()).unwrap();
        assert!((s.dir.length() - 1.0).abs() < 1e-12);
        let p = map.pdf(s.dir);
        assert!(
            (p - s.pdf).abs() <= 1e-9 * s.pdf,
            "{what}: {p} vs {}",
            s.pdf
        );
        counts[texel_of(map, m, s.dir).0] += 1.0;
    }
    let expected: Vec<f64> = (0..counts.len())
        .map(|i| {
            let (c, omega) = texel_centre(map, i);
            let world = (m * c).normalize();
            let (j, jac) = texel_of(map, m, world);
            assert_eq!(j, i, "{what}: texel centre maps back to its texel");
            let p_map = map.pdf(world) / jac;
            let prob = match map.mapping {
                Mapping::EqualArea => p_map * omega,
                Mapping::Equirect => {
                    let st = c.y.clamp(-1.0, 1.0).acos().sin();
                    p_map * 2.0 * PI * PI * st / (map.width * map.height) as f64
                }
            };
            prob * n as f64
        })
        .collect();
    let total: f64 = expected.iter().sum();
    assert!(
        (total / n as f64 - 1.0).abs() < 1e-9,
        "{what}: Σ texel probabilities {}",
        total / n as f64
    );
    chi2_counts(&counts, &expected, 5.0).assert_accepts(1e-4, what);
    // 2. The pdf integrates to one over the sphere: E[4π·pdf(ω)] = 1 for uniform ω.
    let k = 200_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..k {
        let (a, b) = rng.next_2d();
        let z = 1.0 - 2.0 * a;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let d = Vec3::new(r * (2.0 * PI * b).cos(), r * (2.0 * PI * b).sin(), z);
        let f = 4.0 * PI * map.pdf(d);
        sum += f;
        sum2 += f * f;
    }
    let mean = sum / k as f64;
    let se = ((sum2 / k as f64 - mean * mean) / k as f64).sqrt();
    assert!(
        (mean - 1.0).abs() < 5.0 * se,
        "{what}: ∫pdf = {mean} ± {se}"
    );
}

#[test]
fn sampling_matches_the_pdf_for_both_mappings_and_orientations() {
    let rot = DMat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.9);
    let skew = rot * DMat3::from_diagonal(Vec3::new(1.0, 2.5, 0.6));
    let cases = [(Mapping::EqualArea, 16, 16), (Mapping::Equirect, 32, 16)];
    for (seed, (mapping, w, h)) in cases.into_iter().enumerate() {
        for (k, m) in [DMat3::IDENTITY, rot, skew].into_iter().enumerate() {
            let map = EnvMap::with_mapping(w, h, test_texels(w, h), mapping).unwrap();
            let map = if k == 0 {
                map
            } else {
                map.oriented(m).unwrap()
            };
            check_sampling(
                &map,
                m,
                &format!("{mapping:?} orientation {k}"),
                7 + 3 * seed as u64 + k as u64,
            );
        }
    }
    // Non-square equal-area maps and singular orientations are errors.
    assert!(EnvMap::with_mapping(8, 4, vec![Rgb::ONE; 32], Mapping::EqualArea).is_err());
    let map = EnvMap::with_mapping(4, 4, vec![Rgb::ONE; 16], Mapping::EqualArea).unwrap();
    assert!(map
        .oriented(DMat3::from_diagonal(Vec3::new(1.0, 0.0, 1.0)))
        .is_err());
}

fn meter_scene(map: &Path, mapping: &str, normal: Vec3) -> String {
    format!(
        "[integrator]\ntype = \"path\"\n[camera]\ntype = \"irradiance_meter\"\nposition = [0, 0, 0]\nnormal = [{}, {}, {}]\n[[light]]\ntype = \"environment\"\nmap = \"{}\"\nmapping = \"{mapping}\"\n",
        normal.x,
        normal.y,
        normal.z,
        map.display()
    )
}

#[test]
fn a_constant_equal_area_map_is_a_constant_environment() {
    let dir = temp_dir("ea-const");
    let l = Rgb::new(0.7, 0.5, 0.3);
    write_map(&dir.join("c.exr"), 8, 8, &[l; 64]);
    let normal = Vec3::new(0.2, 0.9, -0.3).normalize();
    let (m, se) = meter(
        &meter_scene(&dir.join("c.exr"), "equal_area", normal),
        2000,
        3,
    );
    // Irradiance of uniform radiance L on any patch: π·L (importance sampling a constant map
    // is exact per sample, so the error is the rounding of f32 texels only).
    assert_close("constant map", m, se, (l * PI).to_array(), 5.0, 1e-6);
    // A non-square map declared equal-area is an error naming the key and the file.
    write_map(&dir.join("r.exr"), 8, 4, &[l; 32]);
    let e = brume::scene::Scene::from_str(
        &meter_scene(&dir.join("r.exr"), "equal_area", normal),
        Path::new("t.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("light[0].map") && e.contains("r.exr") && e.contains("square"),
        "{e}"
    );
    let e = brume::scene::Scene::from_str(
        &meter_scene(&dir.join("c.exr"), "octahedral", normal),
        Path::new("t.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("equal_area"), "{e}");
}

/// Radiance by the signs of x and y: exactly representable by an equal-area map (texel edges
/// at s = ½, t = ½ are the planes x = 0, y = 0) and by an equirect one (+y up: the row edge at
/// v = ½ is y = 0, the column edges at u = 0, ½ are x = 0).
fn quadrant_field(d: Vec3) -> Rgb {
    match (d.x > 0.0, d.y > 0.0) {
        (true, true) => Rgb::new(30.0, 20.0, 10.0),
        (true, false) => Rgb::new(0.5, 0.5, 0.5),
        (false, true) => Rgb::new(1.0, 2.0, 0.5),
        (false, false) => Rgb::new(0.2, 0.1, 0.4),
    }
}

#[test]
fn the_same_field_as_equal_area_and_equirect_gives_the_same_irradiance() {
    let dir = temp_dir("ea-quad");
    let (n, w, h) = (16, 32, 16);
    let ea: Vec<Rgb> = (0..n * n)
        .map(|i| {
            let d = square_to_sphere(
                ((i % n) as f64 + 0.5) / n as f64,
                ((i / n) as f64 + 0.5) / n as f64,
            );
            quadrant_field(d)
        })
        .collect();
    let er: Vec<Rgb> = (0..w * h)
        .map(|i| {
            let d = brume::light::environment::uv_to_dir(
                ((i % w) as f64 + 0.5) / w as f64,
                ((i / w) as f64 + 0.5) / h as f64,
            );
            quadrant_field(d)
        })
        .collect();
    write_map(&dir.join("ea.exr"), n, n, &ea);
    write_map(&dir.join("er.exr"), w, h, &er);
    // Reference: midpoint quadrature of ∫ L(ω) max(0, n·ω) dω over a fine equal-area grid.
    let normal = Vec3::new(0.5, 0.7, 0.3).normalize();
    let q = 1024;
    let mut exact = Rgb::ZERO;
    for i in 0..q * q {
        let d = square_to_sphere(
            ((i % q) as f64 + 0.5) / q as f64,
            ((i / q) as f64 + 0.5) / q as f64,
        );
        exact += quadrant_field(d) * normal.dot(d).max(0.0);
    }
    let exact = exact * (4.0 * PI / (q * q) as f64);
    let (ma, sa) = meter(
        &meter_scene(&dir.join("ea.exr"), "equal_area", normal),
        20_000,
        5,
    );
    let (mb, sb) = meter(
        &meter_scene(&dir.join("er.exr"), "equirect", normal),
        20_000,
        6,
    );
    assert_agree("equal-area against equirect", (ma, sa), (mb, sb), 5.0);
    // Quadrature error of the reference: the kink of max(0, n·ω) on a 1024² grid, ≲ 1e-4·E.
    let tol = 1e-4 * luminance(exact);
    assert_close("equal-area", ma, sa, exact.to_array(), 5.0, tol);
    assert_close("equirect", mb, sb, exact.to_array(), 5.0, tol);
}
