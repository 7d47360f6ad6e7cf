//! Bounded work in the tracking estimators and the path tracer (hardening): a walk that cannot
//! advance is cut and counted, forced Russian roulette ends deep paths without bias, and a spike
//! in a brick no longer makes every crossing of the brick crawl.
//!
//! Each render runs on a helper thread with a generous liveness bound: before these fixes the
//! first two scenes never finished, so a hang fails the test instead of stalling the suite.

mod common;

use brume::math::Rgb;
use brume::medium::Medium;
use brume::render::{render, RenderOptions, RenderOutput};
use brume::sampler::Sampler;
use brume::scene::Scene;
use brume::tracking::{transmittance, Estimator, TransmittanceOptions};
use common::scenes::{assert_close, scene};
use glam::DVec3;
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

/// Render `text` with `spp` samples on a helper thread; panics if it has not finished within
/// `limit` (a liveness bound far above the expected time, not a speed assertion).
fn render_bounded(text: &str, spp: u32, seed: u64, limit: Duration) -> RenderOutput {
    render_scene_bounded(scene(text), spp, seed, limit)
}

/// [`render_bounded`] for a scene already built.
fn render_scene_bounded(s: Scene, spp: u32, seed: u64, limit: Duration) -> RenderOutput {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let out = render(
            &s,
            &RenderOptions {
                spp,
                seed,
                threads: Some(1),
                ..Default::default()
            },
        )
        .unwrap();
        let _ = tx.send(out);
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("the render did not finish within {limit:?}"))
}

const SPHERE_IN_LIGHT: &str = r#"
    [integrator]
    type = "path"
    [camera]
    type = "perspective"
    position = [0.0, 0.0, 5.0]
    look_at = [0.0, 0.0, 0.0]
    fov = 30
    [film]
    resolution = [16, 16]
    [[light]]
    type = "environment"
    radiance = 1.0
    [[medium]]
    type = "homogeneous"
    shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
    sigma_s = SIGMA
    "#;

#[test]
fn a_flight_that_cannot_advance_is_cut_and_counted() {
    // σs = 1e17: steps of ~1e-17 are below the resolution of t and of the points on the
    // sphere's surface, where paths scatter; a flight starting there met null collisions that
    // never moved it, and the render never ended. A scene file with this medium is refused at
    // build time (next test); the cap is the safety net behind that check, so the medium is
    // made dense here, after the build, through the library.
    let mut s = scene(&SPHERE_IN_LIGHT.replace("SIGMA", "1.0"));
    let Medium::Homogeneous(h) = &mut s.media[0] else {
        panic!("not a homogeneous medium");
    };
    h.coeffs.sigma_s = Rgb::splat(1e17);
    let out = render_scene_bounded(s, 1, 1, Duration::from_secs(300));
    assert!(out.stats.cut_walks > 0, "no walk was cut: {:?}", out.stats);
    for y in 0..16 {
        for x in 0..16 {
            let (m, _) = out.film.mean(x, y);
            assert!(
                m.is_finite() && m.min_element() >= 0.0,
                "pixel ({x}, {y}): {m:?}"
            );
        }
    }
}

/// The build error of `text` (a scene file `s.toml`), which must be one.
fn refused(text: &str) -> String {
    match Scene::from_str(text, Path::new("s.toml")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// A refusal of a medium too dense to track names the place and says what to do.
fn assert_opaque_refusal(e: &str, place: &str) {
    assert!(e.starts_with(place), "{e}");
    for needle in ["opaque at this density", "optical depth", "1e12", "surface"] {
        assert!(e.contains(needle), "no {needle:?} in: {e}");
    }
}

#[test]
fn media_too_dense_for_f64_tracking_are_refused_at_build_time() {
    // A homogeneous sphere with σs = 1e17 (σ·diagonal = 3.5e17).
    let text = SPHERE_IN_LIGHT.replace("SIGMA", "1e17");
    let e = refused(&text);
    assert_opaque_refusal(&e, "s.toml:17: key `medium[0].sigma_s`: ");
    // Just below the threshold (σ·diagonal = 3.46e11) it builds; just above (3.46e12), not.
    scene(&SPHERE_IN_LIGHT.replace("SIGMA", "1e11"));
    refused(&SPHERE_IN_LIGHT.replace("SIGMA", "1e12"));

    // A grid whose voxels are 1e100 long (a raw grid with that spacing; a VDB's transform is
    // the same `Transform`): σ·diagonal = 1.6e101.
    let dir = common::files::temp_dir("bounded_huge_voxels");
    let raw = dir.join("ones.raw");
    let ones: Vec<u8> = [1.0f32; 64].iter().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(&raw, ones).unwrap();
    let grid = format!(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "perspective"
        position = [0.0, 0.0, 5.0]
        look_at = [0.0, 0.0, 0.0]
        [[light]]
        type = "environment"
        radiance = 1.0
        [grids.d]
        type = "raw"
        file = "{}"
        dims = [4, 4, 4]
        kind = "f32"
        spacing = [SPACING, SPACING, SPACING]
        [[medium]]
        type = "grid"
        density = "d"
        "#,
        raw.display()
    );
    let e = refused(&grid.replace("SPACING", "1e100"));
    assert_opaque_refusal(&e, "s.toml:19: key `medium[0].density`: ");
    assert!(e.contains("1.559e101"), "{e}");
    scene(&grid.replace("SPACING", "0.25"));

    // A pbrt medium with σa = [1e299 .1 .1] in a unit sphere: the error names the
    // MakeNamedMedium line.
    let pbrt = r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "perspective" "float fov" 30
Film "rgb" "integer xresolution" 8 "integer yresolution" 8
WorldBegin
LightSource "infinite" "rgb L" [1 1 1]
MakeNamedMedium "dense" "string type" "homogeneous"
    "rgb sigma_a" [SIGMA .1 .1] "rgb sigma_s" [0 0 0]
AttributeBegin
MediumInterface "dense" ""
Material "interface"
Shape "sphere" "float radius" 1
AttributeEnd
"#;
    let e = match brume::scene::pbrt::from_str(
        &pbrt.replace("SIGMA", "1e299"),
        Path::new("s.pbrt"),
        false,
    ) {
        Ok(_) => panic!("the pbrt medium with σa = 1e299 was accepted"),
        Err(e) => e.to_string(),
    };
    assert_opaque_refusal(&e, "s.pbrt:6: medium \"dense\": ");
    brume::scene::pbrt::from_str(&pbrt.replace("SIGMA", "1"), Path::new("s.pbrt"), false).unwrap();
}

#[test]
fn forced_roulette_ends_deep_paths_without_bias() {
    // A furnace: an albedo-1 sphere 30 mean free paths in radius under a uniform environment of
    // radiance 1 gives L = 1 exactly. Escaping takes ~900 scattering events on average, so many
    // paths pass the path tracer's DEEP_DEPTH (1024) and are ended by forced roulette; with
    // `max_depth` and `rr_depth` at their largest nothing else would end them.
    let text = r#"
        [integrator]
        type = "path"
        max_depth = 4294967295
        rr_depth = 4294967295
        [camera]
        type = "radiance_meter"
        position = [0.0, 0.0, 0.0]
        direction = [0.0, 0.0, -1.0]
        [[light]]
        type = "environment"
        radiance = 1.0
        [[medium]]
        type = "homogeneous"
        shape = { type = "sphere", center = [0, 0, 0], radius = 30 }
        sigma_s = 1.0
        "#;
    let out = render_bounded(text, 1500, 7, Duration::from_secs(600));
    let (m, _) = out.film.mean(0, 0);
    let se = out.film.std_error(0, 0);
    assert_close(
        "deep furnace",
        [m.x, m.y, m.z],
        [se.x, se.y, se.z],
        [1.0; 3],
        5.0,
        0.0,
    );
}

#[test]
fn an_unbounded_albedo_one_medium_ends_every_path() {
    // Nothing ever leaves an albedo-1 medium filling all space: the answer is 0 (no light gets
    // in), and before forced roulette the render never ended.
    let out = render_bounded(
        r#"
        [integrator]
        type = "path"
        max_depth = 4294967295
        [camera]
        type = "radiance_meter"
        position = [0.0, 0.0, 0.0]
        direction = [0.0, 0.0, -1.0]
        [[light]]
        type = "directional"
        direction = [0.0, -1.0, 0.0]
        irradiance = 1.0
        [[medium]]
        type = "homogeneous"
        shape = { type = "everywhere" }
        sigma_s = 1.0
        "#,
        64,
        3,
        Duration::from_secs(300),
    );
    let (m, _) = out.film.mean(0, 0);
    assert_eq!([m.x, m.y, m.z], [0.0; 3]);
}

/// One voxel of 1e7 at index (7, 6, 5) in a 16³ block of 0.01 (σt = 1 per unit density and voxel),
/// written to a raw file under `tag`, and a path-traced scene of it.
fn spike_scene(tag: &str) -> String {
    let dir = common::files::temp_dir(tag);
    let n = 16usize;
    let mut v = vec![0.01f32; n * n * n];
    v[(5 * n + 6) * n + 7] = 1e7;
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(dir.join("spike.raw"), bytes).unwrap();
    format!(
        r#"
        [integrator]
        type = "path"
        [camera]
        type = "perspective"
        position = [8.0, 8.0, -30.0]
        look_at = [8.0, 8.0, 8.0]
        fov = 30
        [film]
        resolution = [16, 16]
        [grids.density]
        type = "raw"
        file = "{}"
        dims = [16, 16, 16]
        kind = "f32"
        [[medium]]
        type = "grid"
        density = "density"
        sigma_s = 0.9
        sigma_a = 0.1
        [[light]]
        type = "directional"
        direction = [0.0, -1.0, 0.3]
        irradiance = 1.0
        "#,
        dir.join("spike.raw").display()
    )
}

#[test]
fn a_spike_in_a_brick_is_reported_and_stays_cheap() {
    // The brick's majorant is 1e9 times the value around it. Sub-brick levels keep the rest of
    // the brick tight, and the cells at the spike are reported as loose at build time; there the
    // bound along each ray comes from the field itself (`majorant::loose`), so no walk is cut
    // (before: 68 of the 16×16×16 walks were, each after 65536 null collisions — darker there).
    let text = spike_scene("bounded_spike");
    let s = scene(&text);
    let Medium::Grid(g) = &s.media[0] else {
        panic!("not a grid medium");
    };
    let loose = g.loose.expect("the spike's cells are loose");
    // The spike is at index (7, 6, 5) (x varies fastest in the raw file), in brick 0.
    assert_eq!(loose.worst_brick.to_array(), [0, 0, 0]);
    assert!(loose.worst > 1e6, "{loose:?}");
    let out = render_bounded(&text, 16, 1, Duration::from_secs(300));
    assert_eq!(out.stats.cut_walks, 0, "{:?}", out.stats);
    assert_eq!(out.stats.violations, 0, "{:?}", out.stats);
    for y in 0..16 {
        for x in 0..16 {
            assert!(out.film.mean(x, y).0.is_finite());
        }
    }
}

/// `∫ f(o + t·d) dt` over `[t0, t1]` of the grid's trilinear field in index space: exact, by
/// two-point Gauss–Legendre on each piece between integer planes (the field is a cubic in `t`
/// there).
fn line_integral(grid: &brume::grid::Grid, o: DVec3, d: DVec3, t0: f64, t1: f64) -> f64 {
    let mut cuts = vec![t0, t1];
    for a in 0..3 {
        if d[a] == 0.0 {
            continue;
        }
        let (pa, pb) = (o[a] + d[a] * t0, o[a] + d[a] * t1);
        let (lo, hi) = (pa.min(pb).ceil() as i64, pa.max(pb).floor() as i64);
        for k in lo..=hi {
            let t = (k as f64 - o[a]) / d[a];
            if t > t0 && t < t1 {
                cuts.push(t);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let g = 0.5 / 3f64.sqrt();
    cuts.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (m, h) = (0.5 * (a + b), b - a);
            let f = |t: f64| grid.sample_index_f64(o + d * t);
            0.5 * h * (f(m - g * h) + f(m + g * h))
        })
        .sum()
}

#[test]
fn transmittance_past_a_spike_matches_the_exact_line_integral() {
    // Rays through the loose cells around the spike: one misses the spike's support (before the
    // loose-cell bounds every such walk was cut and returned 0), the others graze it where the
    // field is ~1e7·1e-7, so τ ≈ 1 comes mostly from the spike. Each estimator against
    // exp(−σt·∫density), within 5 standard errors of the mean of 4000 estimates.
    let s = scene(&spike_scene("bounded_spike_tr"));
    let Medium::Grid(g) = &s.media[0] else {
        panic!("not a grid medium");
    };
    let density = g.density.clone();
    let e = 3.2e-4;
    // x varies fastest in the raw file: the spike is at index (7, 6, 5), its support (where
    // the field exceeds 0.01) is (6, 8) × (5, 7) × (4, 6).
    let rays = [
        // Along x at y = z = 4.5: inside the loose cell [6, 8] × [4, 6] × [4, 6], field 0.01.
        (DVec3::new(-1.0, 4.5, 4.5), DVec3::new(1.0, 0.0, 0.0)),
        // Along x, e inside the support's edge in y and z: σ ≈ 1e7·e²·(1 − |x − 7|).
        (
            DVec3::new(-1.0, 5.0 + e, 6.0 - e),
            DVec3::new(1.0, 0.0, 0.0),
        ),
        // Oblique, through the same edge region.
        (
            DVec3::new(2.0, 5.0 + 2.0 * e, 6.0 - e),
            DVec3::new(1.0, -0.25 * e, 0.0).normalize(),
        ),
    ];
    for (ri, (o, d)) in rays.into_iter().enumerate() {
        let ray = brume::math::Ray { o, d };
        let tmax = 20.0;
        let (iray, _) = density.transform().world_ray_to_index(&ray);
        let tau = line_integral(&density, iray.o, iray.d, 0.0, tmax);
        // σt = σa + σs = 1 per unit density.
        let expect = (-tau).exp();
        assert!(
            (0.05..0.999).contains(&expect),
            "ray {ri}: T = {expect} (τ = {tau})"
        );
        for estimator in [Estimator::Ratio, Estimator::ResidualRatio, Estimator::Delta] {
            let opts = TransmittanceOptions {
                estimator,
                closed_form: false,
                ..Default::default()
            };
            let mut segs = Vec::new();
            let n = 4000u32;
            let mut samples = Vec::with_capacity(n as usize);
            for i in 0..n {
                let mut sampler = Sampler::for_pixel(17, ri as u32, 0, i);
                samples.push(transmittance(
                    s.media.as_slice(),
                    &ray,
                    tmax,
                    &opts,
                    &mut sampler,
                    &mut segs,
                ));
            }
            // (A cut walk returns 0: the comparison catches it; the global stats counters are
            // shared with the tests running alongside.)
            let (m, se) = common::scenes::mean_and_se(samples);
            assert_close(
                &format!("ray {ri} {estimator:?}"),
                m,
                se,
                [expect; 3],
                5.0,
                1e-9,
            );
        }
    }
}
