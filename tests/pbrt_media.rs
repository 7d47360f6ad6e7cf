//! pbrt-v4's `rgbgrid` and `cloud` media: parsing, translation (values, units, placement),
//! equivalence with a homogeneous medium, exact line integrals, majorant bounds, the cloud's
//! density bound and its transmittance estimators, and located errors.

use brume::grid::{Grid, Transform};
use brume::majorant::RangeParams;
use brume::math::{Ray, Rgb, Vec3};
use brume::medium::{Channel, ClipBox, CloudMedium, Medium, RgbGridMedium, Segment};
use brume::phase::Phase;
use brume::sampler::Sampler;
use brume::scene::pbrt::from_str;
use brume::tracking::{transmittance, Estimator, TransmittanceOptions};
use glam::{DAffine3, DMat4};
use std::path::Path;
use std::sync::Arc;

mod common;
use common::scenes::{film, scene};

/// pbrt-v4's `CIE_Y_integral` (its sensor's response to the un-normalised D65 of RGB (1,1,1)).
const CIE_Y: f64 = 106.856895;

fn load_media(text: &str) -> Vec<Medium> {
    match from_str(text, Path::new("scene.pbrt"), false) {
        Ok(s) => s.scene.media,
        Err(e) => panic!("{e}\n{text}"),
    }
}

fn fails(text: &str) -> String {
    match from_str(text, Path::new("scene.pbrt"), false) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Lines 1–5 of every test scene; the medium directive is on line 6.
const HEAD: &str = "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 60\n\
    Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4\nWorldBegin\nAttributeBegin\n";

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// pbrt-v4's `SampledGrid::Lookup` of one channel at medium-space `p`, written out
/// independently: samples at `p0 + (p1 − p0)·(i + ½)/n`, 0 outside `[0, n)`, trilinear.
fn pbrt_lookup(v: &[f64], n: [usize; 3], p0: Vec3, p1: Vec3, p: Vec3) -> f64 {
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
            v[i as usize + n[0] * (j as usize + n[1] * k as usize)]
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

/// Channel `c` of an interleaved rgb array.
fn channel(v: &[f64], c: usize) -> Vec<f64> {
    v.chunks(3).map(|x| x[c]).collect()
}

fn rng(seed: u64) -> Sampler {
    Sampler::for_pixel(seed, 0, 0, 0)
}

fn uniform3(r: &mut Sampler) -> Vec3 {
    Vec3::new(r.next_f64(), r.next_f64(), r.next_f64())
}

#[test]
fn rgbgrid_values_units_and_placement() {
    let n = [3usize, 2, 2];
    let cells = 12;
    let sa: Vec<f64> = (0..3 * cells).map(|i| ((i * 5) % 7) as f64 * 0.1).collect();
    let ss: Vec<f64> = (0..3 * cells)
        .map(|i| ((i * 3) % 11) as f64 * 0.2 + 0.1)
        .collect();
    let le: Vec<f64> = (0..3 * cells).map(|i| (i % 4) as f64 * 0.25).collect();
    let (p0, p1) = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(2.0, 1.0, 1.5));
    let text = format!(
        "{HEAD}Translate 1 2 3\nRotate 30 0 1 0\n\
         MakeNamedMedium \"rgb\" \"string type\" \"rgbgrid\" \"integer nx\" 3 \"integer ny\" 2 \"integer nz\" 2\n\
         \"point3 p0\" [-1 0 -0.5] \"point3 p1\" [2 1 1.5] \"float scale\" 2 \"float g\" 0.3\n\
         \"rgb sigma_a\" [{}]\n\"rgb sigma_s\" [{}]\n\"rgb Le\" [{}] \"float Lescale\" 0.5\n\
         AttributeEnd\nAttributeBegin\nMediumInterface \"rgb\" \"\"\nMaterial \"interface\"\n\
         Shape \"sphere\" \"float radius\" 100\nAttributeEnd\n",
        join(&sa),
        join(&ss),
        join(&le)
    );
    let media = load_media(&text);
    assert_eq!(media.len(), 1);
    let Medium::RgbGrid(m) = &media[0] else {
        panic!("not an rgb grid medium: {:?}", media[0]);
    };
    match m.phase {
        Phase::HenyeyGreenstein(h) => assert!((h.g() - 0.3).abs() < 1e-12),
        other => panic!("phase {other:?}"),
    }
    assert!(m.emits());
    let to_world = DMat4::from_translation(Vec3::new(1.0, 2.0, 3.0))
        * DMat4::from_rotation_y(30f64.to_radians());
    let mut r = rng(1);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        // Points inside the box and a margin outside it.
        let u = uniform3(&mut r) * 1.2 - 0.1;
        let pm = p0 + (p1 - p0) * u;
        let pw = to_world.transform_point3(pm);
        let inside = u.cmpge(Vec3::ZERO).all() && u.cmple(Vec3::ONE).all();
        let look = |v: &[f64]| -> Rgb {
            if !inside {
                return Rgb::ZERO;
            }
            Rgb::new(
                pbrt_lookup(&channel(v, 0), n, p0, p1, pm),
                pbrt_lookup(&channel(v, 1), n, p0, p1, pm),
                pbrt_lookup(&channel(v, 2), n, p0, p1, pm),
            )
        };
        let want_a = look(&sa) * 2.0;
        let want_s = look(&ss) * 2.0;
        let want_src = want_a * look(&le) * (0.5 * CIE_Y);
        let got = media[0].properties(pw);
        for (g, w) in [
            (got.sigma_a, want_a),
            (got.sigma_s, want_s),
            (got.source, want_src),
        ] {
            let e = (g - w).abs().max_element() / (1.0 + w.abs().max_element());
            worst = worst.max(e);
            assert!(e < 1e-5, "{pm} (inside {inside}): {g} vs {w}");
        }
    }
    eprintln!("rgbgrid vs pbrt lookup: worst relative difference {worst:.2e}");
}

#[test]
fn rgbgrid_absent_sigma_is_one_times_scale_inside_the_box() {
    let text = format!(
        "{HEAD}MakeNamedMedium \"r\" \"string type\" \"rgbgrid\" \"integer nx\" 2 \"float scale\" 3\n\
         \"rgb sigma_s\" [1 2 3 4 5 6]\nAttributeEnd\n"
    );
    let media = load_media(&text);
    let p = media[0].properties(Vec3::new(0.25, 0.5, 0.5));
    assert_eq!(p.sigma_a, Rgb::splat(3.0));
    // At the first sample's centre: exactly its value times scale.
    assert!((p.sigma_s - Rgb::new(3.0, 6.0, 9.0)).abs().max_element() < 1e-6);
    // The constant stops at the box (pbrt's [p0, p1]).
    assert_eq!(
        media[0].properties(Vec3::new(0.5, 1.001, 0.5)).sigma_a,
        Rgb::ZERO
    );
    assert_eq!(
        media[0].properties(Vec3::new(-0.001, 0.5, 0.5)).sigma_a,
        Rgb::ZERO
    );
    // The majorant covers the constant over the whole box interval and nothing outside.
    let mut segs = Vec::new();
    media[0].majorants(
        &Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X),
        0.0,
        10.0,
        &mut segs,
    );
    assert!((segs[0].t0 - 1.0).abs() < 1e-9 && (segs.last().unwrap().t1 - 2.0).abs() < 1e-9);
}

/// A medium with constant RGB σ in the world box [-1, 1]³ built from grids: 6³ samples of the
/// constant (zero outside) clipped to index box [0, 5]³, so every lookup reads only constants.
fn constant_rgb_grid(sa: Rgb, ss: Rgb) -> Medium {
    let t = Transform::from_affine(DAffine3::from_scale_rotation_translation(
        Vec3::splat(0.4),
        glam::DQuat::IDENTITY,
        Vec3::splat(-1.0),
    ))
    .unwrap();
    let ch = |v: f64, name: &str| {
        let g = Grid::from_dense(name, [6, 6, 6], &[v as f32; 216], t, 0.0).unwrap();
        Channel::grid(Arc::new(g), RangeParams::default())
    };
    let m = RgbGridMedium::new(
        [ch(sa.x, "ar"), ch(sa.y, "ag"), ch(sa.z, "ab")],
        [ch(ss.x, "sr"), ch(ss.y, "sg"), ch(ss.z, "sb")],
        1.0,
        None,
        Phase::default(),
        Some(ClipBox {
            transform: t,
            lo: Vec3::ZERO,
            hi: Vec3::splat(5.0),
        }),
    )
    .unwrap();
    Medium::RgbGrid(m)
}

/// σ values exactly representable in f32, so grid and homogeneous media agree bit for bit.
const SA: [f64; 3] = [0.25, 0.5, 0.75];
const SS: [f64; 3] = [1.5, 1.0, 0.5];

#[test]
fn constant_rgbgrid_equals_homogeneous_transmittance() {
    let grid = [constant_rgb_grid(Rgb::from(SA), Rgb::from(SS))];
    let st = Rgb::from(SA) + Rgb::from(SS);
    let ray = Ray::new(Vec3::new(-2.0, -0.3, 0.2), Vec3::new(1.0, 0.2, -0.1));
    // Exact optical depth: σt times the length inside [-1, 1]³.
    let (t0, t1) = brume::math::Aabb::new(Vec3::splat(-1.0), Vec3::ONE)
        .intersect(&ray, 0.0, 10.0)
        .unwrap();
    let want = brume::math::exp_neg(st * (t1 - t0));
    let mut segs = Vec::new();
    grid[0].majorants(&ray, 0.0, 10.0, &mut segs);
    let covered: f64 = segs.iter().map(|s| s.t1 - s.t0).sum();
    assert!(
        (covered - (t1 - t0)).abs() < 1e-9,
        "{covered} vs {}",
        t1 - t0
    );
    for s in &segs {
        assert!((s.sigma_maj - st).abs().max_element() < 1e-6, "{s:?}");
    }
    for est in [Estimator::Ratio, Estimator::Delta] {
        let opts = TransmittanceOptions {
            estimator: est,
            closed_form: false,
            rr_threshold: 0.0,
            ..Default::default()
        };
        let n = 20_000;
        let (mut sum, mut sq) = (Rgb::ZERO, Rgb::ZERO);
        for i in 0..n {
            let mut s = Sampler::for_pixel(7, 0, 0, i);
            let t = transmittance(&grid[..], &ray, 10.0, &opts, &mut s, &mut segs);
            sum += t;
            sq += t * t;
        }
        let mean = sum / n as f64;
        let se = ((sq / n as f64 - mean * mean).max(Rgb::ZERO) / n as f64).powf(0.5);
        for c in 0..3 {
            // Exact majorants make ratio tracking deterministic (se 0): allow rounding.
            let tol = 5.0 * se[c] + 1e-9;
            assert!(
                (mean[c] - want[c]).abs() <= tol,
                "{est:?} channel {c}: {} ± {} vs {}",
                mean[c],
                se[c],
                want[c]
            );
        }
    }
}

#[test]
fn constant_rgbgrid_equals_homogeneous_irradiance_meter() {
    let text = format!(
        "[camera]\ntype = \"irradiance_meter\"\nposition = [0.2, -0.1, 0.3]\nnormal = [0, 1, 0]\n\
         [integrator]\ntype = \"path\"\nmax_depth = 64\n\
         [[light]]\ntype = \"environment\"\nradiance = [1, 0.8, 0.6]\n\
         [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"box\", min = [-1, -1, -1], max = [1, 1, 1] }}\n\
         sigma_a = {:?}\nsigma_s = {:?}\n",
        SA, SS
    );
    let homog = scene(&text);
    let mut gridded = scene(&text);
    gridded.media = vec![constant_rgb_grid(Rgb::from(SA), Rgb::from(SS))];
    let (a, b) = (film(&homog, 3000, 21), film(&gridded, 3000, 22));
    let (ma, _) = a.mean(0, 0);
    let (mb, _) = b.mean(0, 0);
    let (sa, sb) = (a.std_error(0, 0), b.std_error(0, 0));
    for c in 0..3 {
        let se = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
        assert!(ma[c] > 0.0);
        assert!(
            (ma[c] - mb[c]).abs() <= 5.0 * se,
            "channel {c}: homogeneous {} vs rgb grid {} (σ {se})",
            ma[c],
            mb[c]
        );
    }
    eprintln!("irradiance: homogeneous {ma} ± {sa}, rgb grid {mb} ± {sb}");
}

/// A linear ramp per channel on an 8×3×2 grid, rotated and translated.
fn ramp_text() -> (String, Vec<f64>, [usize; 3], Vec3, Vec3, DMat4) {
    let n = [8usize, 3, 2];
    let mut ss = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let (x, y, z) = (i as f64, j as f64, k as f64);
                ss.extend([
                    0.2 * x + 0.1 * y + 0.05,
                    1.6 - 0.2 * x + 0.3 * z,
                    0.1 * x + 0.2 * y + 0.1 * z,
                ]);
            }
        }
    }
    let (p0, p1) = (Vec3::new(0.0, -0.5, -0.5), Vec3::new(4.0, 1.0, 0.5));
    let text = format!(
        "{HEAD}Translate 0.5 0 0\nRotate 20 0 0 1\n\
         MakeNamedMedium \"ramp\" \"string type\" \"rgbgrid\" \"integer nx\" 8 \"integer ny\" 3 \"integer nz\" 2\n\
         \"point3 p0\" [0 -0.5 -0.5] \"point3 p1\" [4 1 0.5] \"rgb sigma_a\" [{}] \"rgb sigma_s\" [{}]\nAttributeEnd\n",
        join(&vec![0.0; ss.len()]),
        join(&ss)
    );
    let to_world = DMat4::from_translation(Vec3::new(0.5, 0.0, 0.0))
        * DMat4::from_rotation_z(20f64.to_radians());
    (text, ss, n, p0, p1, to_world)
}

#[test]
fn ramp_transmittance_equals_the_exact_line_integral() {
    let (text, ss, n, p0, p1, to_world) = ramp_text();
    let media = load_media(&text);
    let world_to_medium = to_world.inverse();
    let cell = (p1 - p0) / Vec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
    let rays = [
        (Vec3::new(-1.0, 0.3, 0.1), Vec3::new(1.0, 0.15, 0.05)),
        (Vec3::new(2.0, 3.0, 0.2), Vec3::new(0.2, -1.0, -0.1)),
        (Vec3::new(5.0, 1.0, -1.0), Vec3::new(-1.0, -0.1, 0.4)),
    ];
    for (o, d) in rays {
        let ray = Ray::new(o, d);
        let tmax = 8.0;
        // Exact τ: along the ray in medium space, pbrt's interpolant is a cubic polynomial
        // between the crossings of sample-centre planes and box faces; Simpson's rule is exact
        // on each piece.
        let mo = world_to_medium.transform_point3(ray.o);
        let md = world_to_medium.transform_vector3(ray.d);
        let mut cuts = vec![0.0, tmax];
        for a in 0..3 {
            if md[a] == 0.0 {
                continue;
            }
            for i in 0..=n[a] {
                for x in [
                    p0[a] + cell[a] * i as f64,
                    p0[a] + cell[a] * (i as f64 + 0.5),
                ] {
                    let t = (x - mo[a]) / md[a];
                    if t > 0.0 && t < tmax {
                        cuts.push(t);
                    }
                }
            }
        }
        cuts.sort_by(|a, b| a.total_cmp(b));
        let sigma = |t: f64| -> Rgb {
            let pm = mo + md * t;
            if pm.cmplt(p0).any() || pm.cmpgt(p1).any() {
                return Rgb::ZERO;
            }
            Rgb::new(
                pbrt_lookup(&channel(&ss, 0), n, p0, p1, pm),
                pbrt_lookup(&channel(&ss, 1), n, p0, p1, pm),
                pbrt_lookup(&channel(&ss, 2), n, p0, p1, pm),
            )
        };
        let mut tau = Rgb::ZERO;
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b - a < 1e-12 {
                continue;
            }
            let e = 1e-12 * (b - a);
            tau += (sigma(a + e) + sigma(0.5 * (a + b)) * 4.0 + sigma(b - e)) * ((b - a) / 6.0);
        }
        assert!(tau.min_element() > 0.2, "ray misses the ramp: {tau}");
        let want = brume::math::exp_neg(tau);
        let mut segs = Vec::new();
        for est in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
            let opts = TransmittanceOptions {
                estimator: est,
                closed_form: false,
                rr_threshold: 0.0,
                ..Default::default()
            };
            let count = 8000;
            let (mut sum, mut sq) = (Rgb::ZERO, Rgb::ZERO);
            for i in 0..count {
                let mut s = Sampler::for_pixel(11, 1, 2, i);
                let t = transmittance(&media[..], &ray, tmax, &opts, &mut s, &mut segs);
                sum += t;
                sq += t * t;
            }
            let mean = sum / count as f64;
            let se = ((sq / count as f64 - mean * mean).max(Rgb::ZERO) / count as f64).powf(0.5);
            for c in 0..3 {
                assert!(
                    (mean[c] - want[c]).abs() <= 5.0 * se[c] + 1e-6,
                    "{est:?} ray {o}: channel {c}: {} ± {} vs exact {}",
                    mean[c],
                    se[c],
                    want[c]
                );
            }
        }
    }
}

/// Checks segments are ordered, inside `[tmin, tmax]`, and bound σt at many points.
fn check_majorants(m: &[Medium], ray: &Ray, tmax: f64, r: &mut Sampler) -> usize {
    let mut segs: Vec<Segment> = Vec::new();
    brume::tracking::Media::majorants(m, ray, 0.0, tmax, &mut segs);
    for w in segs.windows(2) {
        assert!(w[0].t1 <= w[1].t0 + 1e-12, "unordered: {w:?}");
    }
    let mut checked = 0;
    for s in &segs {
        assert!(
            s.t0 >= -1e-12 && s.t1 <= tmax + 1e-12 && s.t0 <= s.t1,
            "{s:?}"
        );
        for _ in 0..16 {
            let t = s.t0 + (s.t1 - s.t0) * r.next_f64();
            let st = brume::tracking::Media::sigma_t(m, ray.at(t));
            for c in 0..3 {
                assert!(
                    st[c] <= s.sigma_maj[c] * (1.0 + 1e-6) + 1e-9,
                    "channel {c} at t = {t}: σt {} > σmaj {}",
                    st[c],
                    s.sigma_maj[c]
                );
                assert!(
                    st[c] >= s.sigma_min[c] * (1.0 - 1e-6) - 1e-9,
                    "channel {c} at t = {t}: σt {} < σmin {}",
                    st[c],
                    s.sigma_min[c]
                );
            }
            checked += 1;
        }
    }
    // Outside every segment σt is 0.
    for _ in 0..32 {
        let t = tmax * r.next_f64();
        if !segs.iter().any(|s| s.t0 <= t && t <= s.t1) {
            assert_eq!(
                brume::tracking::Media::sigma_t(m, ray.at(t)),
                Rgb::ZERO,
                "t = {t} is in no segment"
            );
        }
    }
    checked
}

#[test]
fn rgbgrid_majorants_bound_every_channel() {
    // Random non-negative data, 13×9×11 (two bricks on some axes), only σs on some channels.
    let n = [13usize, 9, 11];
    let cells = n[0] * n[1] * n[2];
    let mut r = rng(5);
    let mut vals = |k: f64| -> Vec<f64> {
        (0..3 * cells)
            .map(|_| {
                let u = r.next_f64();
                if u < 0.3 {
                    0.0
                } else {
                    k * u * u
                }
            })
            .collect()
    };
    let (sa, ss) = (vals(0.5), vals(3.0));
    let text = format!(
        "{HEAD}Rotate 35 1 1 0\nMakeNamedMedium \"m\" \"string type\" \"rgbgrid\" \"integer nx\" 13 \"integer ny\" 9 \"integer nz\" 11\n\
         \"point3 p0\" [-1 -1 -1] \"point3 p1\" [1 1 1] \"rgb sigma_a\" [{}] \"rgb sigma_s\" [{}] \"float scale\" 1.5\nAttributeEnd\n",
        join(&sa),
        join(&ss)
    );
    let media = load_media(&text);
    let (mut checked, mut hits) = (0, 0);
    for _ in 0..200 {
        let o = (uniform3(&mut r) * 2.0 - 1.0) * 3.0;
        let target = (uniform3(&mut r) * 2.0 - 1.0) * 0.8;
        let ray = Ray::new(o, target - o);
        let k = check_majorants(&media, &ray, 10.0, &mut r);
        checked += k;
        hits += usize::from(k > 0);
    }
    // Every ray aims inside the box, so (almost) all of them must have been checked.
    assert!(hits >= 190, "{hits} rays with segments");
    eprintln!("rgbgrid majorants: {checked} points on {hits} rays");
}

#[test]
fn errors_name_file_and_line() {
    let med = "MakeNamedMedium \"m\" \"string type\" \"rgbgrid\" \"integer nx\" 2";
    // Wrong count, on the parameter's line (7).
    let e = fails(&format!("{HEAD}{med}\n\"rgb sigma_s\" [1 2 3]\n"));
    assert!(
        e.contains("scene.pbrt:7") && e.contains("expected nx·ny·nz = 2"),
        "{e}"
    );
    // Not whole triples.
    let e = fails(&format!("{HEAD}{med}\n\"rgb sigma_s\" [1 2 3 4 5 6 7]\n"));
    assert!(
        e.contains("scene.pbrt:7") && e.contains("multiple of 3"),
        "{e}"
    );
    // A negative value names its voxel and channel.
    let e = fails(&format!("{HEAD}{med}\n\n\"rgb sigma_a\" [1 2 3 4 -5 6]\n"));
    assert!(
        e.contains("scene.pbrt:8")
            && e.contains("voxel 1")
            && e.contains("channel g")
            && e.contains("-5"),
        "{e}"
    );
    let e = fails(&format!(
        "{HEAD}{med}\n\"rgb sigma_s\" [1 2 3 4 5 6] \"rgb Le\" [1 1 1 -1 0 0]\n"
    ));
    assert!(
        e.contains("scene.pbrt:7") && e.contains("`Le`") && e.contains("voxel 1"),
        "{e}"
    );
    // Le without σa (pbrt-v4 requires it).
    let e = fails(&format!(
        "{HEAD}{med}\n\"rgb sigma_s\" [1 2 3 4 5 6] \"rgb Le\" [1 1 1 1 1 1]\n"
    ));
    assert!(e.contains("scene.pbrt:6") && e.contains("sigma_a"), "{e}");
    // pbrt-v4's cloud has no `scale`: an unused parameter.
    let e = fails(&format!(
        "{HEAD}MakeNamedMedium \"c\" \"string type\" \"cloud\" \"float scale\" 2\n"
    ));
    assert!(e.contains("scene.pbrt:6") && e.contains("scale"), "{e}");
    let e = fails(&format!(
        "{HEAD}MakeNamedMedium \"c\" \"string type\" \"cloud\" \"point3 p0\" [0 2 0]\n"
    ));
    assert!(e.contains("scene.pbrt:6") && e.contains("p0 < p1"), "{e}");
}

fn cloud_text() -> String {
    format!(
        "{HEAD}Translate 0 -1 0\nScale 2 2 2\n\
         MakeNamedMedium \"c\" \"string type\" \"cloud\" \"point3 p0\" [-1 0 -1] \"point3 p1\" [1 1.2 1]\n\
         \"float density\" 0.8 \"float wispiness\" 1.5 \"float frequency\" 3\n\
         \"rgb sigma_a\" [0.1 0.2 0.3] \"rgb sigma_s\" [2 3 4] \"float g\" -0.4\nAttributeEnd\n"
    )
}

fn cloud_of(media: &[Medium]) -> &CloudMedium {
    match &media[0] {
        Medium::Cloud(c) => c,
        other => panic!("not a cloud: {other:?}"),
    }
}

#[test]
fn cloud_parses_and_translates() {
    let media = load_media(&cloud_text());
    let c = cloud_of(&media);
    assert_eq!(
        (c.p0, c.p1),
        (Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 1.2, 1.0))
    );
    assert_eq!((c.density, c.wispiness, c.frequency), (0.8, 1.5, 3.0));
    assert_eq!(
        (c.sigma_a, c.sigma_s),
        (Rgb::new(0.1, 0.2, 0.3), Rgb::new(2.0, 3.0, 4.0))
    );
    match c.phase {
        Phase::HenyeyGreenstein(h) => assert!((h.g() + 0.4).abs() < 1e-12),
        other => panic!("phase {other:?}"),
    }
    // World = 2·medium + (0, −1, 0): medium (0.5, 0.3, −0.2) is world (1, −0.4, −0.4).
    let pm = Vec3::new(0.5, 0.3, -0.2);
    let pw = Vec3::new(1.0, -0.4, -0.4);
    let d = c.density_medium(pm);
    assert!(d > 0.0);
    let p = media[0].properties(pw);
    assert!(
        (p.sigma_s - Rgb::new(2.0, 3.0, 4.0) * d)
            .abs()
            .max_element()
            < 1e-12
    );
    assert!(
        (p.sigma_a - Rgb::new(0.1, 0.2, 0.3) * d)
            .abs()
            .max_element()
            < 1e-12
    );
    assert_eq!(p.source, Rgb::ZERO);
    // Below y = 0 the formula would be dense (d ≥ 2·(½ − y) > 1), but the box ends there.
    assert_eq!(c.density_medium(Vec3::new(0.0, -0.1, 0.0)), 1.0);
    assert_eq!(
        media[0].properties(Vec3::new(0.0, -1.2, 0.0)).sigma_s,
        Rgb::ZERO
    );
    assert_eq!(
        media[0].properties(Vec3::new(2.1, 0.0, 0.0)).sigma_s,
        Rgb::ZERO
    );
}

#[test]
fn noise_is_zero_on_the_lattice_and_within_its_bound() {
    use brume::medium::cloud_noise;
    let mut r = rng(9);
    let mut max = 0.0f64;
    let (mut sum, count) = (0.0, 100_000);
    for _ in 0..count {
        let p = (uniform3(&mut r) * 2.0 - 1.0) * 300.0;
        let n = cloud_noise(p);
        max = max.max(n.abs());
        sum += n;
        assert_eq!(cloud_noise(p.floor()), 0.0);
    }
    assert!(max <= brume::medium::CLOUD_NOISE_BOUND, "{max}");
    // Gradient noise has mean 0; its standard deviation is below 1, so 5σ of the mean < 5/√n.
    assert!(
        (sum / count as f64).abs() < 5.0 / (count as f64).sqrt(),
        "{}",
        sum / count as f64
    );
    eprintln!(
        "noise: max |N| over {count} points {max:.4} (bound {})",
        brume::medium::CLOUD_NOISE_BOUND
    );
}

#[test]
fn cloud_density_respects_its_majorant_and_looks_like_a_cloud() {
    let media = load_media(&cloud_text());
    let c = cloud_of(&media);
    let mut r = rng(13);
    let (mut sum_top, mut n_top, mut partial) = (0.0, 0, 0);
    for _ in 0..100_000 {
        let pm = c.p0 + (c.p1 - c.p0) * uniform3(&mut r);
        let d = c.density_medium(pm);
        let (lo, hi) = c.density_bounds(pm.y, pm.y);
        assert!(
            (0.0..=1.0).contains(&d) && d <= hi && d >= lo,
            "{pm}: {d} not in [{lo}, {hi}]"
        );
        if pm.y > 0.5 {
            sum_top += d;
            n_top += 1;
            if d > 0.0 && d < 1.0 {
                partial += 1;
            }
        }
    }
    // Above y = ½ only the noise term remains: neither empty nor solid, with soft edges.
    let mean_top = sum_top / n_top as f64;
    assert!(mean_top > 0.02 && mean_top < 0.9, "{mean_top}");
    assert!(partial > n_top / 50, "{partial} of {n_top}");
    // Below y = ½ the altitude term guarantees d ≥ 2(½ − y): the mean over y ∈ [0, ½] ≥ ½.
    let mut sum_low = 0.0;
    for _ in 0..2000 {
        let mut u = uniform3(&mut r);
        u.y *= 0.5 / 1.2;
        sum_low += c.density_medium(c.p0 + (c.p1 - c.p0) * u);
    }
    assert!(sum_low / 2000.0 >= 0.5, "{}", sum_low / 2000.0);
    // Zero outside [p0, p1] (world box [-2, 2] × [-1, 1.4] × [-2, 2]), though the formula is not.
    let mut outside = 0;
    while outside < 2000 {
        let pw = (uniform3(&mut r) * 2.0 - 1.0) * 3.0;
        let pm = (pw - Vec3::new(0.0, -1.0, 0.0)) / 2.0;
        if pm.cmpge(c.p0).all() && pm.cmple(c.p1).all() {
            continue;
        }
        assert_eq!(media[0].properties(pw).sigma_s, Rgb::ZERO, "{pw}");
        outside += 1;
    }
    eprintln!("cloud: mean density above y=½ {mean_top:.3}, {partial}/{n_top} partial");
    // Ray majorants bound σt along random rays.
    let (mut checked, mut hits) = (0, 0);
    for _ in 0..100 {
        let o = (uniform3(&mut r) * 2.0 - 1.0) * 4.0;
        // Targets inside the world box [-2, 2] × [-1, 1.4] × [-2, 2] of the cloud.
        let target = Vec3::new(0.0, 0.2, 0.0) + (uniform3(&mut r) * 2.0 - 1.0) * 1.0;
        let k = check_majorants(&media, &Ray::new(o, target - o), 12.0, &mut r);
        checked += k;
        hits += usize::from(k > 0);
    }
    assert_eq!(hits, 100);
    eprintln!("cloud majorants: {checked} points on {hits} rays");
}

#[test]
fn cloud_transmittance_estimators_agree_with_quadrature() {
    let media = load_media(&cloud_text());
    let c = cloud_of(&media);
    let rays = [
        (Vec3::new(-3.0, 0.2, 0.1), Vec3::new(1.0, 0.05, 0.0)),
        (Vec3::new(0.3, 2.0, -0.2), Vec3::new(0.1, -1.0, 0.2)),
        (Vec3::new(2.5, 0.8, 2.5), Vec3::new(-1.0, -0.3, -1.0)),
    ];
    for (o, d) in rays {
        let ray = Ray::new(o, d);
        let tmax = 8.0;
        // Midpoint quadrature of the density, fine enough that its error is far below 5σ.
        let steps = 20_000;
        let h = tmax / steps as f64;
        let mut tau_d = 0.0;
        for i in 0..steps {
            tau_d += c.density_at(ray.at((i as f64 + 0.5) * h)) * h;
        }
        let want = brume::math::exp_neg((c.sigma_a + c.sigma_s) * tau_d);
        assert!(tau_d > 0.05, "ray misses the cloud: {tau_d}");
        let mut segs = Vec::new();
        let mut means = Vec::new();
        for est in [Estimator::Ratio, Estimator::Delta] {
            let opts = TransmittanceOptions {
                estimator: est,
                closed_form: false,
                rr_threshold: 0.0,
                ..Default::default()
            };
            let count = 3000;
            let (mut sum, mut sq) = (Rgb::ZERO, Rgb::ZERO);
            for i in 0..count {
                let mut s = Sampler::for_pixel(17, 3, 4, i);
                let t = transmittance(&media[..], &ray, tmax, &opts, &mut s, &mut segs);
                sum += t;
                sq += t * t;
            }
            let mean = sum / count as f64;
            let se = ((sq / count as f64 - mean * mean).max(Rgb::ZERO) / count as f64).powf(0.5);
            for k in 0..3 {
                assert!(
                    (mean[k] - want[k]).abs() <= 5.0 * se[k] + 2e-4,
                    "{est:?} ray {o}: channel {k}: {} ± {} vs quadrature {}",
                    mean[k],
                    se[k],
                    want[k]
                );
            }
            means.push((mean, se));
        }
        let ((ra, sa), (da, sd)) = (means[0], means[1]);
        for k in 0..3 {
            let se = (sa[k] * sa[k] + sd[k] * sd[k]).sqrt();
            assert!(
                (ra[k] - da[k]).abs() <= 5.0 * se + 1e-9,
                "ratio {ra} vs delta {da}"
            );
        }
    }
}

#[test]
fn toml_rgb_grid_and_pbrt_cloud() {
    let text = "[film]\nresolution = [2, 2]\n\
        [camera]\ntype = \"perspective\"\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 1, 0]\nfov = 40\n\
        [grids.a]\ntype = \"procedural\"\nfield = { type = \"sphere_sdf\", centre = [0, 0, 0], radius = 0.5 }\n\
        bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [8, 8, 8] }\n\
        [grids.b]\ntype = \"procedural\"\nfield = { type = \"gaussians\", blobs = [{ centre = [0, 0, 0], sigma = 0.4, weight = 2 }] }\n\
        bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [8, 8, 8] }\n\
        [[medium]]\ntype = \"rgb_grid\"\nsigma_s = [\"b\", \"a\", \"b\"]\nscale = 2\n\
        emission = { grids = [\"b\", \"b\", \"a\"], scale = [1, 2, 3] }\n\
        [[medium]]\ntype = \"pbrt_cloud\"\np0 = [-1, 0, -1]\np1 = [1, 1, 1]\ndensity = 0.7\n\
        sigma_s = [1, 2, 3]\nsigma_a = 0.5\ntranslate = [0, -0.5, 0]\nstretch = [1, 1, 2]\n";
    let s = scene(text);
    let Medium::RgbGrid(m) = &s.media[0] else {
        panic!("{:?}", s.media[0]);
    };
    let Medium::Cloud(c) = &s.media[1] else {
        panic!("{:?}", s.media[1]);
    };
    let p = Vec3::new(0.1, 0.05, -0.2);
    let (sa, ss) = m.coefficients(p);
    assert_eq!(sa, Rgb::ZERO);
    let (Channel::Grid { grid: b, .. }, Channel::Grid { grid: a, .. }) =
        (&m.sigma_s[0], &m.sigma_s[1])
    else {
        panic!("grid channels expected");
    };
    let (va, vb) = (a.sample_world(p).max(0.0) as f64, b.sample_world(p) as f64);
    assert!(vb > 0.0);
    assert!(
        (ss - Rgb::new(vb, va, vb) * 2.0).abs().max_element() < 1e-12,
        "{ss}"
    );
    // No σa, so no emission even with emission grids.
    assert!(!m.emits());
    // Cloud placement: world = (x, y − ½, 2z).
    let pm = Vec3::new(0.3, 0.6, -0.4);
    let pw = Vec3::new(0.3, 0.1, -0.8);
    assert!((c.density_at(pw) - c.density_medium(pm)).abs() < 1e-12);
    let e = match brume::scene::Scene::from_str(
        "[camera]\ntype = \"perspective\"\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 1, 0]\nfov = 40\n\
         [[medium]]\ntype = \"rgb_grid\"\nsigma_s = [\"x\", \"y\", \"z\"]\n",
        Path::new("t.toml"),
    ) {
        Ok(_) => panic!("missing grids accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("t.toml") && e.contains("medium[0].sigma_s"),
        "{e}"
    );
}

#[test]
fn bundled_cloud_example_builds() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pbrt/cloud.pbrt");
    let l = brume::scene::Scene::load_pbrt(&path, false).unwrap();
    assert!(l.scene.media.iter().any(|m| matches!(m, Medium::Cloud(_))));
    assert!(l.scene.width * l.scene.height <= 128 * 128);
}

#[test]
fn blackbody_uniformgrid_is_weighted_by_the_lescale_tent() {
    // 2×2×2 samples at 3000 K fill [0, 1]³ (cell-centred at ¼ and ¾), so T = 3000 K at
    // z ∈ [¼, ¾]; an absent Lescale is pbrt's 1×1×1 grid of 1: 1 at the centre, ¾ at z = ¼.
    let media = load_media(
        "WorldBegin\nMakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" 2 \"integer ny\" 2 \"integer nz\" 2\n\
         \"float density\" [1 1 1 1 1 1 1 1] \"rgb sigma_a\" [1 1 1] \"rgb sigma_s\" [0 0 0]\n\
         \"float temperature\" [3000 3000 3000 3000 3000 3000 3000 3000]\n\
         AttributeBegin\nMediumInterface \"g\" \"\"\nShape \"sphere\" \"float radius\" 10\nAttributeEnd",
    );
    let centre = media[0].properties(Vec3::new(0.5, 0.5, 0.5)).source;
    let low = media[0].properties(Vec3::new(0.5, 0.5, 0.25)).source;
    let b = brume::medium::BlackbodyTable::shared(true).get(3000.0);
    for c in 0..3 {
        assert!((centre[c] / b[c] - 1.0).abs() < 1e-5, "{centre} vs {b}");
        assert!(
            (low[c] / centre[c] - 0.75).abs() < 1e-5,
            "{low} vs {centre}"
        );
    }
}
