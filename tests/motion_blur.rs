//! Motion blur: a box of absorbing medium moving at a uniform velocity, blurred over the shutter,
//! against the average of still renders of the box translated by v·t (for a uniform velocity the
//! first-order advection is exact, so any difference is noise); zero velocity gives the unblurred
//! image bit-identically; no majorant violations; keyframed placement and camera move within the
//! shutter; velocity grids from VDB (Vec3s, staggered MAC, Houdini split grids).

mod common;

use brume::medium::Medium;
use brume::render::{render, RenderOptions};
use glam::DVec3;
use std::path::Path;
use std::sync::Mutex;

/// Renders reset the global work counters: one at a time in this binary.
static STATS: Mutex<()> = Mutex::new(());

const W: u32 = 12;
const H: u32 = 2;
const V: f64 = 0.8;

/// An orthographic view down −z of an absorbing box (half size 0.3) over a white background.
/// `extra_camera` and `extra` add keys to `[camera]` and the end of the file; `translate` moves
/// the density grid.
fn text(translate: f64, extra_camera: &str, extra: &str) -> String {
    format!(
        r#"[render]
seed = 3
[integrator]
type = "path"
[camera]
type = "orthographic"
position = [0.4, 0, 5]
look_at = [0.4, 0, 0]
width = 2.4
{extra_camera}
[film]
resolution = [{W}, {H}]
[background]
color = [1, 1, 1]
[grids.d]
type = "procedural"
field = {{ type = "sdf_fog", shapes = [{{ type = "box", centre = [0, 0, 0], half_size = [0.3, 0.3, 0.3] }}], edge = 0.1 }}
bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [41, 41, 41] }}
translate = [{translate:?}, 0.0, 0.0]
[grids.vx]
type = "procedural"
field = {{ type = "sdf_fog", shapes = [{{ type = "box", centre = [0, 0, 0], half_size = [9, 9, 9] }}], edge = 0, density = {V} }}
bake = {{ min = [-3, -3, -3], max = [3, 3, 3], resolution = [4, 4, 4] }}
[grids.zero]
type = "procedural"
field = {{ type = "sdf_fog", shapes = [{{ type = "box", centre = [0, 0, 0], half_size = [9, 9, 9] }}], edge = 0, density = 0 }}
bake = {{ min = [-3, -3, -3], max = [3, 3, 3], resolution = [4, 4, 4] }}
[[medium]]
type = "grid"
density = "d"
sigma_a = 2.5
sigma_s = 0
{extra}
"#
    )
}

fn film(text: &str, spp: u32) -> (brume::film::Film, brume::stats::Totals) {
    let s = common::scenes::scene(text);
    let out = render(
        &s,
        &RenderOptions {
            spp,
            seed: 11,
            ..Default::default()
        },
    )
    .unwrap();
    (out.film, out.stats)
}

fn means(f: &brume::film::Film) -> Vec<(f64, f64)> {
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| (f.mean(x, y).0.x, f.std_error(x, y).x))
        .collect()
}

/// The time average over the shutter [0, 1] of still renders at 16 shifted positions.
fn reference() -> Vec<(f64, f64)> {
    let n = 16;
    let mut acc = vec![(0.0, 0.0); (W * H) as usize];
    for j in 0..n {
        let t = (j as f64 + 0.5) / n as f64;
        let (f, _) = film(&text(V * t, "", ""), 48);
        for (a, (m, se)) in acc.iter_mut().zip(means(&f)) {
            a.0 += m / n as f64;
            a.1 += se * se / (n * n) as f64;
        }
    }
    acc.into_iter().map(|(m, v)| (m, v.sqrt())).collect()
}

fn assert_matches(what: &str, got: &[(f64, f64)], want: &[(f64, f64)]) {
    for (i, ((a, sa), (b, sb))) in got.iter().zip(want).enumerate() {
        let z = (a - b) / (sa * sa + sb * sb).sqrt().max(1e-9);
        // 4.5σ per pixel, and a small allowance for the 16-point quadrature of the reference.
        assert!(
            z.abs() < 4.5 || (a - b).abs() < 2e-3,
            "{what}: pixel {i}: {a} ± {sa} vs {b} ± {sb} ({z:.2}σ)"
        );
    }
}

#[test]
fn uniform_velocity_blur_is_the_average_of_shifted_stills() {
    let _g = STATS.lock().unwrap_or_else(|e| e.into_inner());
    let want = reference();
    let blurred = text(
        0.0,
        "shutter = [0, 1]",
        "velocity = [\"vx\", \"zero\", \"zero\"]\nvelocity_units = \"frame\"",
    );
    let (f, stats) = film(&blurred, 768);
    let got = means(&f);
    assert_matches("velocity blur", &got, &want);
    assert_eq!(stats.violations, 0, "majorant violations: {stats:?}");
    // The blur is visible: the still box at the shutter's middle differs by far more than noise.
    let (still, _) = film(&text(V * 0.5, "", ""), 768);
    let worst = means(&still)
        .iter()
        .zip(&got)
        .map(|((a, sa), (b, sb))| (a - b).abs() / (sa * sa + sb * sb).sqrt().max(1e-9))
        .fold(0.0, f64::max);
    assert!(worst > 10.0, "blur not visible: {worst:.1}σ");
    // Per second: the same motion at velocity_scale = fps.
    let per_second = text(
        0.0,
        "shutter = [0, 1]\nfps = 12",
        "velocity = [\"vx\", \"zero\", \"zero\"]\nvelocity_scale = 12",
    );
    assert_matches("per second", &means(&film(&per_second, 768).0), &want);
    // Keyframed placement moving within the shutter: the same motion again.
    let keyed = text(
        0.0,
        "shutter = [0, 1]",
        &format!(
            "[[animate]]\nkey = \"grids.d.translate\"\nkeys = [[1, [0, 0, 0]], [2, [{V}, 0, 0]]]"
        ),
    );
    let (f, stats) = film(&keyed, 768);
    assert_matches("keyframed translate", &means(&f), &want);
    assert_eq!(stats.violations, 0);
}

#[test]
fn zero_velocity_gives_the_unblurred_image_bit_identically() {
    let _g = STATS.lock().unwrap_or_else(|e| e.into_inner());
    let still = film(&text(0.0, "", ""), 16).0;
    let zero = text(
        0.0,
        "shutter = [-0.5, 0.5]",
        "velocity = [\"zero\", \"zero\", \"zero\"]",
    );
    let blurred = film(&zero, 16).0;
    assert_eq!(still.pixels(), blurred.pixels());
    let s = common::scenes::scene(&zero);
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    assert!(g.motion.is_none(), "a still medium gets no motion");
}

#[test]
fn keyframed_camera_moves_within_the_shutter() {
    let t = text(
        0.0,
        "shutter = [0, 1]",
        "[[animate]]\nkey = \"camera.position\"\nkeys = [[1, [0.4, 0, 5]], [2, [1.4, 0, 5]]]\n\
         [[animate]]\nkey = \"camera.look_at\"\nkeys = [[1, [0.4, 0, 0]], [2, [1.4, 0, 0]]]",
    );
    let s = common::scenes::scene(&t);
    let sh = s.shutter.as_ref().unwrap();
    assert_eq!(sh.cameras.len(), brume::scene::motion::SHUTTER_STEPS);
    for (tt, x) in [(0.0, 0.4), (0.3, 0.7), (1.0, 1.4)] {
        let r = sh.ray(tt, 6.0, 1.0, W, H);
        let still = common::scenes::scene(&text(0.0, "", "").replace(
            "position = [0.4, 0, 5]\nlook_at = [0.4, 0, 0]",
            &format!("position = [{x}, 0, 5]\nlook_at = [{x}, 0, 0]"),
        ));
        let want = still.camera.ray(6.0, 1.0, W, H);
        assert!(
            (r.o - want.o).length() < 1e-9 && (r.d - want.d).length() < 1e-9,
            "{tt}: {r:?} {want:?}"
        );
    }
    // Without keyframes the camera is one entry (no interpolation).
    let s = common::scenes::scene(&text(0.0, "shutter = [0, 1]", ""));
    assert_eq!(s.shutter.unwrap().cameras.len(), 1);
}

#[test]
fn bad_shutters_and_velocities_are_errors() {
    for (cam, extra, key) in [
        ("shutter = [1, 0]", "", "camera.shutter"),
        ("shutter = [0, 1]\nfps = 0", "", "camera.fps"),
        ("", "velocity = \"nope\"", "medium[0].velocity"),
        ("shutter = [0, 1]", "velocity = \"d\"", "medium[0].velocity"),
    ] {
        let e = brume::scene::Scene::from_str(&text(0.0, cam, extra), Path::new("m.toml"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{cam} {extra}: {e}");
    }
}

/// A scene whose medium takes its velocity from the VDB fixture.
fn vdb_velocity(velocity: &str, grids: &str) -> brume::grid::velocity::Motion {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vdb");
    let t = text(
        0.0,
        "shutter = [0, 1]",
        &format!("velocity = {velocity}\nvelocity_units = \"frame\"\n{grids}"),
    );
    let s = brume::scene::Scene::from_str(&t, &dir.join("m.toml")).unwrap();
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    (**g.motion.as_ref().expect("moving")).clone()
}

#[test]
fn velocity_grids_from_vdb_vec3_staggered_and_split() {
    let vel = |m: &brume::grid::velocity::Motion, p: DVec3| m.velocity.as_ref().unwrap().sample(p);
    // Voxel (1, 2, 1) sits at world (0.5, 1, 0.5): the stored vector there is (1, 4, −1).
    let p = DVec3::new(0.5, 1.0, 0.5);
    let plain = vdb_velocity(
        "\"vel\"",
        "[grids.vel]\ntype = \"vdb\"\nfile = \"velocity_fields.vdb\"",
    );
    assert!(
        (vel(&plain, p) - DVec3::new(1.0, 4.0, -1.0)).length() < 1e-6,
        "{}",
        vel(&plain, p)
    );
    // Source point at t = 0.5 frames: p − v·t.
    assert!((plain.source_point_at(p, 0.5) - (p - DVec3::new(0.5, 2.0, -0.5))).length() < 1e-6);
    // Houdini's split grids, found from the base name.
    let split = vdb_velocity(
        "\"hv\"",
        "[grids.hv]\ntype = \"vdb\"\nfile = \"velocity_fields.vdb\"",
    );
    assert!((vel(&split, p) - vel(&plain, p)).length() < 1e-6);
    // A staggered grid's component c sits half a voxel lower along c: at the voxel centre it
    // reads the mean of two faces, (i + ½, 2(j + ½), −(k + ½)).
    let mac = vdb_velocity(
        "\"mac\"",
        "[grids.mac]\ntype = \"vdb\"\nfile = \"velocity_fields.vdb\"",
    );
    assert!(
        (vel(&mac, p) - DVec3::new(1.5, 5.0, -1.5)).length() < 1e-6,
        "{}",
        vel(&mac, p)
    );
    // The velocity table's placement turns the vectors (Z-up: (x, y, z) ↦ (x, z, −y)).
    let turned = vdb_velocity(
        "\"vel\"",
        "[grids.vel]\ntype = \"vdb\"\nfile = \"velocity_fields.vdb\"\nup_axis = \"z\"",
    );
    let q = DVec3::new(0.5, 0.5, -1.0); // where voxel (1, 2, 1) lands
    assert!(
        (vel(&turned, q) - DVec3::new(1.0, -1.0, -4.0)).length() < 1e-6,
        "{}",
        vel(&turned, q)
    );
}

#[test]
fn the_bundled_vdb_sequence_renders_with_motion_blur_and_frames_differ() {
    let dir = common::files::temp_dir("plume_sequence");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/plume_sequence.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_brume"))
        .arg("render")
        .arg(&scene)
        .args([
            "--frames",
            "1-3",
            "--resolution",
            "12x16",
            "--spp",
            "2",
            "--quiet",
            "-o",
        ])
        .arg(dir.join("p.####.exr"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frames: Vec<Vec<f32>> = (1..=3)
        .map(|f| {
            let p = dir.join(format!("p.{f:04}.exr"));
            brume::film::read_exr(&p)
                .unwrap()
                .channel("R")
                .unwrap()
                .to_vec()
        })
        .collect();
    assert_ne!(frames[0], frames[1]);
    assert_ne!(frames[1], frames[2]);
    let s = brume::scene::Scene::load(&scene).unwrap();
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    assert!(g.motion.is_some() && s.shutter.is_some());
}

/// The plume sequence's density (one file per frame) with a velocity from `velocity_file`.
fn plume_template(density_file: &str, velocity_file: &str) -> brume::scene::SceneTemplate {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let t = format!(
        r#"[camera]
type = "orthographic"
position = [0.5, 1, 4]
look_at = [0.5, 1, 0]
width = 2
shutter = [-0.25, 0.25]
[film]
resolution = [4, 4]
[grids.density]
type = "vdb"
file = "{density_file}"
[grids.vel]
type = "vdb"
file = "{velocity_file}"
[[medium]]
type = "grid"
density = "density"
velocity = "vel"
"#
    );
    brume::scene::SceneTemplate::from_str(&t, &dir.join("v.toml")).unwrap()
}

#[test]
fn a_velocity_grid_without_a_pattern_is_loaded_once_per_sequence() {
    use brume::scene::{GridCache, LoadOptions};
    let t = plume_template("data/plume/plume.####.vdb", "data/plume/plume.0001.vdb");
    let mut cache = GridCache::default();
    let mut velocities = Vec::new();
    for f in 1..=3 {
        let (s, report) = t.build_at(f, &LoadOptions::default(), &mut cache).unwrap();
        let Medium::Grid(g) = &s.media[0] else {
            panic!()
        };
        let v = g.motion.as_ref().unwrap().velocity.as_ref().unwrap();
        velocities.push(v.components.clone());
        // The components are reported (and counted against the budget) every frame.
        let names: Vec<&str> = report.grids.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["density", "vel.x", "vel.y", "vel.z"], "frame {f}");
        let vel_bytes: u64 = report.grids[1..].iter().map(|r| r.bytes).sum();
        assert!(vel_bytes > 0 && report.budget_used >= vel_bytes + report.grids[0].bytes);
    }
    // 3 densities (one per frame) + the velocity once; the velocity reused twice.
    assert_eq!((cache.loads, cache.hits), (4, 2));
    for (a, b) in velocities[0].iter().zip(&velocities[2]) {
        assert!(std::sync::Arc::ptr_eq(a, b));
    }
    // A patterned velocity is read per frame.
    let t = plume_template("data/plume/plume.####.vdb", "data/plume/plume.####.vdb");
    let mut cache = GridCache::default();
    for f in 1..=3 {
        t.build_at(f, &LoadOptions::default(), &mut cache).unwrap();
    }
    assert_eq!((cache.loads, cache.hits), (6, 0));
}

#[test]
fn a_velocity_grid_beyond_the_memory_budget_is_refused_naming_it() {
    use brume::scene::{GridCache, LoadOptions};
    let t = plume_template("data/plume/plume.####.vdb", "data/plume/plume.0001.vdb");
    let (_, report) = t
        .build_at(1, &LoadOptions::default(), &mut GridCache::default())
        .unwrap();
    // Room for the density's load (its peak estimate) but not for the velocity beside it.
    let (density, vel_x) = (&report.grids[0], &report.grids[1]);
    let limit = density.estimate.max(density.bytes + 1);
    assert!(limit - density.bytes < vel_x.estimate, "{report:?}");
    let opts = LoadOptions {
        max_memory: Some(limit),
        ..Default::default()
    };
    let e = t
        .build_at(1, &opts, &mut GridCache::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plume.0001.vdb") && e.contains("grid 'vel'") && e.contains("budget"),
        "{e}"
    );
    // The same holds when the velocity comes from the cache (a later frame).
    let t = plume_template("data/plume/plume.0001.vdb", "data/plume/plume.0001.vdb");
    let mut cache = GridCache::default();
    t.build_at(1, &LoadOptions::default(), &mut cache).unwrap();
    let opts = LoadOptions {
        max_memory: Some(density.bytes + vel_x.bytes / 2),
        ..Default::default()
    };
    let e = t
        .build_at(2, &opts, &mut cache)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("grids.vel") && e.contains("grid `vel.x`") && e.contains("--max-memory"),
        "{e}"
    );
}

#[test]
fn the_shading_gradient_is_advected_with_the_density() {
    let t = text(
        0.0,
        "shutter = [0, 1]",
        "velocity = [\"vx\", \"zero\", \"zero\"]\nvelocity_units = \"frame\"",
    );
    let s = brume::scene::Scene::from_str(&t, Path::new("m.toml")).unwrap();
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    let p = DVec3::new(0.68, 0.05, 0.0); // at the box's +x face once it moved
    brume::grid::velocity::set_time(0.5);
    let moved = s.media[0].density_gradient(p);
    brume::grid::velocity::set_time(0.0);
    let still = s.media[0].density_gradient(p);
    // The data's gradient at p − v·t, with v = (V, 0, 0) per frame.
    let want = g.density.gradient_world(p - DVec3::new(V * 0.5, 0.0, 0.0)) * g.sigma_t_scale();
    // (The velocity is stored as f32.)
    assert!(
        (moved - want).length() <= 1e-6 * want.length(),
        "{moved} vs {want}"
    );
    assert!(want.length() > 0.1 && (moved - still).length() > 0.1 * want.length());
}

/// A scattering slab lit from the side by a directional light over a black background;
/// `light` completes the light's table, `extra` ends the file.
fn lit(camera: &str, light: &str, extra: &str) -> String {
    format!(
        r#"[render]
seed = 5
[integrator]
type = "path"
max_depth = 4
[camera]
type = "orthographic"
position = [0, 0, 5]
look_at = [0, 0, 0]
width = 2.4
{camera}
[film]
resolution = [{W}, {H}]
[[medium]]
type = "homogeneous"
shape = {{ type = "box", min = [-0.8, -0.8, -0.4], max = [0.8, 0.8, 0.4] }}
sigma_a = 0.3
sigma_s = 2.0
[[light]]
type = "directional"
{light}
{extra}
"#
    )
}

#[test]
fn a_light_ramping_within_the_shutter_equals_its_mean_intensity() {
    let _g = STATS.lock().unwrap_or_else(|e| e.into_inner());
    // Irradiance 0 → (4, 2, 1) linearly over the shutter [0, 1] of frame 1: its mean is
    // (2, 1, ½), and radiance is linear in it (the frame's own value is 0: black).
    let ramp = lit(
        "shutter = [0, 1]",
        "direction = [-1, -0.3, -0.2]\nirradiance = [0, 0, 0]",
        "[[animate]]\nkey = \"light[0].irradiance\"\nkeys = [[1, [0, 0, 0]], [2, [4, 2, 1]]]",
    );
    let s = common::scenes::scene(&ramp);
    assert!(s.shutter.as_ref().unwrap().values.is_some());
    let mean = lit(
        "",
        "direction = [-1, -0.3, -0.2]\nirradiance = [2, 1, 0.5]",
        "",
    );
    let (got, want) = (film(&ramp, 512).0, film(&mean, 512).0);
    for c in 0..3 {
        let px = |f: &brume::film::Film| -> Vec<(f64, f64)> {
            (0..H)
                .flat_map(|y| (0..W).map(move |x| (x, y)))
                .map(|(x, y)| (f.mean(x, y).0[c], f.std_error(x, y)[c]))
                .collect()
        };
        assert_matches("irradiance ramp", &px(&got), &px(&want));
    }
    // The light is seen at all (a black image would match trivially).
    assert!(want.mean(6, 1).0.x > 0.05, "{:?}", want.mean(6, 1));
    // The direction turning within the shutter: the sample's light at time t is the light
    // built from the interpolated direction.
    let turn = lit(
        "shutter = [0, 1]",
        "direction = [-1, 0, 0]\nirradiance = 2",
        "[[animate]]\nkey = \"light[0].direction\"\nkeys = [[1, [-1, 0, 0]], [2, [0, -1, 0]]]",
    );
    let s = common::scenes::scene(&turn);
    let mut scratch = brume::render::SampleScene::default();
    let at = scratch.at(&s, 0.5);
    let want = brume::light::Light::Directional(brume::light::Directional::new(
        DVec3::new(-0.5, -0.5, 0.0),
        brume::math::Rgb::splat(2.0),
        0.0,
    ));
    assert_eq!(at.lights[0], want);
}

#[test]
fn a_density_scale_ramping_within_the_shutter_is_the_average_of_stills() {
    let _g = STATS.lock().unwrap_or_else(|e| e.into_inner());
    // medium[0].scale over the shutter [−½, ½] of frame 1: 1 until the frame, then down to 0
    // at t = ½ (and 1 before the first key), against 16 stills at the midpoint times.
    // Transmittance is not linear in the scale, so this checks that each sample sees the scale
    // of its own time, not a mean.
    let scale_at = |t: f64| if t <= 0.0 { 1.0 } else { 1.0 - 2.0 * t };
    let ramp = text(
        0.0,
        "shutter = [-0.5, 0.5]",
        "[[animate]]\nkey = \"medium[0].scale\"\nkeys = [[1, 1.0], [1.5, 0.0]]",
    );
    let s = common::scenes::scene(&ramp);
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    // The built medium bounds every time of the shutter (σa at the largest scale, 1).
    assert!((g.sigma_a.x - 2.5).abs() < 1e-9, "{:?}", g.sigma_a);
    let n = 16;
    let mut want = vec![(0.0, 0.0); (W * H) as usize];
    for j in 0..n {
        let scale = scale_at(-0.5 + (j as f64 + 0.5) / n as f64);
        let (f, _) = film(&text(0.0, "", &format!("scale = {scale:?}")), 256);
        for (a, (m, se)) in want.iter_mut().zip(means(&f)) {
            a.0 += m / n as f64;
            a.1 += se * se / (n * n) as f64;
        }
    }
    let want: Vec<(f64, f64)> = want.into_iter().map(|(m, v)| (m, v.sqrt())).collect();
    let (f, stats) = film(&ramp, 4096);
    let got = means(&f);
    assert_matches("scale ramp", &got, &want);
    assert_eq!(stats.violations, 0, "majorant violations: {stats:?}");
    // Not the frame's value: the still at scale 1 differs by far more than noise.
    let (still, _) = film(&text(0.0, "", ""), 4096);
    let worst = means(&still)
        .iter()
        .zip(&got)
        .map(|((a, sa), (b, sb))| (a - b).abs() / (sa * sa + sb * sb).sqrt().max(1e-9))
        .fold(0.0, f64::max);
    assert!(worst > 10.0, "the ramp is not seen: {worst:.1}σ");
}

#[test]
fn a_shutter_without_changing_values_renders_as_before() {
    let _g = STATS.lock().unwrap_or_else(|e| e.into_inner());
    // Keys that do not change within the shutter (constant beyond the last key) and a shutter
    // on a still scene: no per-sample values, and the image of the scene as written.
    let keyed = lit(
        "shutter = [0, 1]",
        "direction = [-1, -0.3, -0.2]\nirradiance = [2, 1, 0.5]",
        "[[animate]]\nkey = \"light[0].irradiance\"\nkeys = [[-3, [0, 0, 0]], [0, [2, 1, 0.5]]]",
    );
    let s = common::scenes::scene(&keyed);
    assert!(s.shutter.as_ref().unwrap().values.is_none());
    let plain = lit(
        "shutter = [0, 1]",
        "direction = [-1, -0.3, -0.2]\nirradiance = [2, 1, 0.5]",
        "",
    );
    assert_eq!(film(&keyed, 8).0.pixels(), film(&plain, 8).0.pixels());
}
