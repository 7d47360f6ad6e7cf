//! Sequences and shot controls: frame patterns, `--frames`, missing frames, `--skip-existing`,
//! one load of unchanging grids, `[[animate]]`, `--set`, `--resolution` and `--crop`.

mod common;

use brume::film::{read_exr, read_exr_window, ExrWindow};
use brume::render::{render, RenderOptions};
use brume::scene::{GridCache, LoadOptions, Scene, SceneTemplate};
use std::path::{Path, PathBuf};
use std::process::Command;

fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

const N: usize = 8;

/// An 8³ raw f32 density: a ball of `density` centred at voxel `cx` along x.
fn write_raw(path: &Path, cx: f64, density: f32) {
    let mut bytes = Vec::with_capacity(N * N * N * 4);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let d =
                    ((x as f64 - cx).powi(2) + (y as f64 - 3.5).powi(2) + (z as f64 - 3.5).powi(2))
                        .sqrt();
                let v = if d < 3.0 { density } else { 0.0 };
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    std::fs::write(path, bytes).unwrap();
}

/// A scene over raw grids: `density` (a path, may hold a pattern), emissive so frames render fast.
fn raw_scene(dir: &Path, density_file: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"name = "seq"
[render]
spp = 2
[integrator]
type = "emission_absorption"
step = 0.5
[camera]
type = "orthographic"
position = [4, 4, -20]
look_at = [4, 4, 0]
width = 10
[film]
resolution = [12, 10]
[grids.density]
type = "raw"
file = "{density_file}"
dims = [8, 8, 8]
kind = "f32"
[[medium]]
type = "grid"
density = "density"
sigma_a = 1
sigma_s = 0
emission = {{ type = "constant", radiance = [1, 0.5, 0.2] }}
{extra}"#
    );
    let p = dir.join("seq.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str], cwd: &Path) -> std::process::Output {
    brume().args(args).current_dir(cwd).output().unwrap()
}

fn ok(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn pixels(path: &Path) -> Vec<f32> {
    read_exr(path).unwrap().channel("R").unwrap().to_vec()
}

#[test]
fn a_sequence_renders_each_frame_and_frames_differ_where_the_data_do() {
    let d = common::files::temp_dir("seq-render");
    // Frames 1 and 2 hold the same data, frame 3 another ball position.
    write_raw(&d.join("d.0001.raw"), 3.5, 1.0);
    write_raw(&d.join("d.0002.raw"), 3.5, 1.0);
    write_raw(&d.join("d.0003.raw"), 5.0, 1.0);
    for (pattern, out) in [
        ("d.####.raw", "a.####.exr"),
        ("d.%04d.raw", "b.%04d.exr"),
        ("d.$F4.raw", "c.$F4.exr"),
        ("d.{frame:04}.raw", "e_{frame}.exr"),
    ] {
        let scene = raw_scene(&d, pattern, "");
        ok(&run(
            &[
                "render",
                scene.to_str().unwrap(),
                "--frames",
                "1-3",
                "-q",
                "-o",
                out,
            ],
            &d,
        ));
        let path = |f: i64| d.join(brume::scene::frames::expand_pattern(out, f).unwrap());
        let (a, b, c) = (pixels(&path(1)), pixels(&path(2)), pixels(&path(3)));
        assert_eq!(a, b, "{pattern}: same data, same image");
        assert_ne!(a, c, "{pattern}: different data, different image");
        assert_eq!(
            read_exr(&path(3)).unwrap().attribute("brume/frame"),
            Some(&brume::film::ExrMeta::Int(3))
        );
    }
    // The default output is NAME.####.exr; a step skips frames.
    let scene = raw_scene(&d, "d.####.raw", "");
    ok(&run(
        &["render", scene.to_str().unwrap(), "--frames", "1-3:2", "-q"],
        &d,
    ));
    assert!(d.join("seq.0001.exr").exists() && d.join("seq.0003.exr").exists());
    assert!(!d.join("seq.0002.exr").exists());
}

#[test]
fn a_missing_frame_is_an_error_unless_skipped() {
    let d = common::files::temp_dir("seq-missing");
    write_raw(&d.join("m.0001.raw"), 3.5, 1.0);
    write_raw(&d.join("m.0003.raw"), 3.5, 1.0);
    let scene = raw_scene(&d, "m.####.raw", "");
    let s = scene.to_str().unwrap();
    let out = run(
        &["render", s, "--frames", "1-3", "-q", "-o", "m.####.exr"],
        &d,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("frame 2") && err.contains("m.0002.raw") && err.contains("grids.density.file"),
        "{err}"
    );
    // The line of the key in the file.
    assert!(err.contains("seq.toml:16:"), "{err}");
    let out = run(
        &[
            "render",
            s,
            "--frames",
            "1-3",
            "--skip-missing",
            "-o",
            "m.####.exr",
        ],
        &d,
    );
    let stdout = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("skipped") && err.contains("2: ") && err.contains("m.0002.raw"),
        "{err}"
    );
    assert!(stdout.contains("2 of 3 frames rendered"), "{stdout}");
    assert!(d.join("m.0001.exr").exists() && d.join("m.0003.exr").exists());
    assert!(!d.join("m.0002.exr").exists());
}

#[test]
fn skip_existing_resumes_a_sequence() {
    let d = common::files::temp_dir("seq-resume");
    for f in 1..=3 {
        write_raw(&d.join(format!("r.{f:04}.raw")), 2.5 + f as f64, 1.0);
    }
    let scene = raw_scene(&d, "r.####.raw", "");
    let s = scene.to_str().unwrap();
    ok(&run(
        &["render", s, "--frames", "1-3", "-q", "-o", "r.####.exr"],
        &d,
    ));
    let full: Vec<Vec<f32>> = (1..=3)
        .map(|f| pixels(&d.join(format!("r.{f:04}.exr"))))
        .collect();
    // A stopped sequence: frame 2 and 3 never got written; frame 1 marked to detect rewrites.
    std::fs::remove_file(d.join("r.0002.exr")).unwrap();
    std::fs::remove_file(d.join("r.0003.exr")).unwrap();
    std::fs::write(d.join("r.0001.exr"), b"kept").unwrap();
    let stdout = ok(&run(
        &[
            "render",
            s,
            "--frames",
            "1-3",
            "--skip-existing",
            "-o",
            "r.####.exr",
        ],
        &d,
    ));
    assert!(
        stdout.contains("frame 1:") && stdout.contains("exists, skipped"),
        "{stdout}"
    );
    assert!(
        stdout.contains("2 of 3 frames rendered, 1 already written"),
        "{stdout}"
    );
    assert_eq!(std::fs::read(d.join("r.0001.exr")).unwrap(), b"kept");
    // The frames rendered again equal the first run's (the render seconds differ, the pixels not).
    for f in 2..=3 {
        assert_eq!(pixels(&d.join(format!("r.{f:04}.exr"))), full[f - 1]);
    }
}

#[test]
fn a_grid_without_a_pattern_is_loaded_once_per_sequence() {
    let d = common::files::temp_dir("seq-cache");
    for f in 1..=3 {
        write_raw(&d.join(format!("c.{f:04}.raw")), 3.5, f as f32);
    }
    write_raw(&d.join("static.raw"), 3.5, 0.5);
    let extra = r#"[grids.still]
type = "raw"
file = "static.raw"
dims = [8, 8, 8]
kind = "f32"
[[medium]]
type = "grid"
density = "still"
sigma_a = 1
sigma_s = 0
"#;
    let scene = raw_scene(&d, "c.####.raw", extra);
    let t = SceneTemplate::load(&scene).unwrap();
    assert!(t.has_frame_patterns());
    let mut cache = GridCache::default();
    let mut densities = Vec::new();
    for f in 1..=3 {
        let (s, _) = t.build_at(f, &LoadOptions::default(), &mut cache).unwrap();
        assert_eq!(s.frame, f);
        let brume::medium::Medium::Grid(g) = &s.media[0] else {
            panic!()
        };
        densities.push(g.density.value(glam::IVec3::new(3, 3, 3)));
    }
    assert_eq!(densities, vec![1.0, 2.0, 3.0]);
    assert_eq!(
        (cache.loads, cache.hits),
        (4, 2),
        "3 patterned loads + 1 static"
    );
}

fn film_of(scene: &Scene, crop: Option<[u32; 4]>) -> brume::film::Film {
    render(
        scene,
        &RenderOptions {
            spp: 3,
            seed: 7,
            crop,
            ..Default::default()
        },
    )
    .unwrap()
    .film
}

const PATH_SCENE: &str = r#"
[render]
spp = 3
[integrator]
type = "path"
max_depth = 4
[camera]
type = "perspective"
position = [0, 0.5, 4]
look_at = [0, 0, 0]
fov = 40
[film]
resolution = [20, 14]
[[medium]]
type = "homogeneous"
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
sigma_a = 0.3
sigma_s = [1.5, 1.0, 0.6]
[[light]]
type = "directional"
direction = [-1, -1, -0.5]
irradiance = 3
"#;

#[test]
fn a_keyframed_camera_equals_a_still_scene_with_the_interpolated_values() {
    let animated = format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"camera.position\"\nkeys = [[1, [0, 0.5, 4]], [5, [2, 0.5, 6]]]\n\
         [[animate]]\nkey = \"camera.fov\"\nkeys = [[1, 40], [3, 30], [5, 50]]\ninterpolation = \"smooth\"\n"
    );
    let t = SceneTemplate::from_str(&animated, Path::new("anim.toml")).unwrap();
    assert!(t.is_animated());
    let mut cache = GridCache::default();
    let (at3, _) = t.build_at(3, &LoadOptions::default(), &mut cache).unwrap();
    // Linear position at frame 3: halfway; smooth fov at a key: the key's value.
    let still = PATH_SCENE
        .replace("position = [0, 0.5, 4]", "position = [1.0, 0.5, 5.0]")
        .replace("fov = 40", "fov = 30");
    let still = common::scenes::scene(&still);
    assert_eq!(at3.camera, still.camera);
    let (a, b) = (film_of(&at3, None), film_of(&still, None));
    assert_eq!(a.rgba_f32(), b.rgba_f32());
    // Outside the keys the value is the end key's.
    let (at9, _) = t.build_at(9, &LoadOptions::default(), &mut cache).unwrap();
    let end = PATH_SCENE
        .replace("position = [0, 0.5, 4]", "position = [2, 0.5, 6]")
        .replace("fov = 40", "fov = 50");
    assert_eq!(at9.camera, common::scenes::scene(&end).camera);
    // Frame 2, smooth: between the keys 40 and 30, not on the straight line (35)... but close.
    let (at2, _) = t.build_at(2, &LoadOptions::default(), &mut cache).unwrap();
    let p = at2.camera.position();
    assert!((p.x - 0.5).abs() < 1e-12 && (p.z - 4.5).abs() < 1e-12);
}

/// Values written with integers (`position = [0, 0, 4]`) are animated as floats; only keys that
/// are integers by type (`render.spp`) are rounded.
#[test]
fn animated_integer_written_values_interpolate_as_floats() {
    let base = PATH_SCENE.replace("position = [0, 0.5, 4]", "position = [0, 0, 4]");
    let animated = format!(
        "{base}\n[[animate]]\nkey = \"camera.position\"\nkeys = [[1, [0, 0, 4]], [3, [1, 0, 5]]]\n\
         [[animate]]\nkey = \"render.spp\"\nkeys = [[1, 4], [3, 7]]\n"
    );
    let t = SceneTemplate::from_str(&animated, Path::new("anim.toml")).unwrap();
    let (at2, _) = t
        .build_at(2, &LoadOptions::default(), &mut GridCache::default())
        .unwrap();
    let p = at2.camera.position();
    assert!(
        (p.x - 0.5).abs() < 1e-12 && p.y == 0.0 && (p.z - 4.5).abs() < 1e-12,
        "{p:?}"
    );
    // 5.5 rounds to 6 (and is accepted as the integer spp).
    assert_eq!(at2.spp, 6);
}

fn template_error(text: &str) -> String {
    match SceneTemplate::from_str(text, Path::new("anim.toml"))
        .and_then(|t| t.build_at(1, &LoadOptions::default(), &mut GridCache::default()))
    {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_animations_are_reported_with_their_line() {
    let line = PATH_SCENE.lines().count() + 3; // the `key = ` line of the [[animate]] entry
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"camera.fvo\"\nkeys = [[1, 40], [3, 30]]\n"
    ));
    assert!(
        e.contains(&format!("anim.toml:{line}:")) && e.contains("fvo") && e.contains("[[animate]]"),
        "{e}"
    );
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"camera.position\"\nkeys = [[1, 40], [3, 30]]\n"
    ));
    assert!(
        e.contains(&format!("anim.toml:{line}:")) && e.contains("an array of 3 numbers"),
        "{e}"
    );
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"integrator.type\"\nkeys = [[1, 4]]\n"
    ));
    assert!(e.contains("not a number"), "{e}");
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"camera.fov\"\nkeys = [[3, 40], [1, 30]]\n"
    ));
    assert!(
        e.contains(&format!("anim.toml:{}:", line + 1)) && e.contains("increase"),
        "{e}"
    );
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"camera.fov\"\nkeys = [[1, -40], [3, 30]]\n"
    ));
    assert!(
        e.contains("degrees") && e.contains(&format!("anim.toml:{line}:")),
        "{e}"
    );
    let e = template_error(&format!(
        "{PATH_SCENE}\n[[animate]]\nkey = \"light[3].irradiance\"\nkeys = [[1, 1]]\n"
    ));
    assert!(e.contains("has 1 entry"), "{e}");
}

fn with_sets(sets: &[&str]) -> brume::Result<Scene> {
    let mut t = SceneTemplate::from_str(PATH_SCENE, Path::new("set.toml"))?;
    for s in sets {
        t.set(s)?;
    }
    Ok(
        t.build_still(&LoadOptions::default(), &mut GridCache::default())?
            .0,
    )
}

#[test]
fn set_overrides_every_kind_of_value() {
    // Float, integer, array, array element, RGB as one number, enum tag (bare word),
    // boolean, a key the file does not hold, a new table.
    let s = with_sets(&[
        "camera.fov=25.5",
        "render.spp=9",
        "camera.position=[0, 1, 5]",
        "camera.position[0]=0.25",
        "medium[0].sigma_s=2",
        "integrator.transmittance=delta",
        "integrator.closed_form=false",
        "render.seed=4",
        "background.color=[0.1, 0.2, 0.3]",
        "name=renamed",
    ])
    .unwrap();
    let still = common::scenes::scene(
        &PATH_SCENE
            .replace("fov = 40", "fov = 25.5")
            .replace("spp = 3", "spp = 9\nseed = 4")
            .replace("position = [0, 0.5, 4]", "position = [0.25, 1, 5]")
            .replace("sigma_s = [1.5, 1.0, 0.6]", "sigma_s = 2")
            .replace(
                "max_depth = 4",
                "max_depth = 4\ntransmittance = \"delta\"\nclosed_form = false",
            )
            .replace("[film]", "[background]\ncolor = [0.1, 0.2, 0.3]\n[film]"),
    );
    assert_eq!(s.camera, still.camera);
    assert_eq!((s.spp, s.seed), (9, 4));
    assert_eq!(s.background, still.background);
    assert_eq!(s.name, "renamed");
    assert_eq!(format!("{:?}", s.media), format!("{:?}", still.media));
    assert_eq!(
        format!("{:?}", s.integrator),
        format!("{:?}", still.integrator)
    );
    // The resolution shortcut is a --set.
    let s = with_sets(&["film.resolution=[64, 48]"]).unwrap();
    assert_eq!((s.width, s.height), (64, 48));

    for (set, want) in [
        ("camera.fvo=3", "did you mean `fov`"),
        ("camera.fov=abc", "invalid type"),
        ("camera.fov=-3", "degrees"),
        ("render.spp=2.5", "invalid type"),
        ("integrator.type=walk", "unknown variant"),
        ("medium[4].scale=1", "has 1 entry"),
        ("camera.fov.x=1", "not a table"),
        ("camera=1", "table"),
        (
            "camera.position=[1, 2]",
            "expected an array of 3 elements, got 2",
        ),
    ] {
        let e = with_sets(&[set]).unwrap_err().to_string();
        assert!(
            e.contains(want) && e.contains("--set") && e.contains("set.toml"),
            "{set}: {e}"
        );
    }
    assert!(with_sets(&["camera.fov"])
        .unwrap_err()
        .to_string()
        .contains("key.path=value"));
}

#[test]
fn cli_set_and_resolution() {
    let d = common::files::temp_dir("seq-set");
    let scene = d.join("s.toml");
    std::fs::write(&scene, PATH_SCENE).unwrap();
    let s = scene.to_str().unwrap();
    ok(&run(
        &[
            "render",
            s,
            "--resolution",
            "9x7",
            "--set",
            "render.spp=1",
            "-q",
            "-o",
            "o.exr",
        ],
        &d,
    ));
    let img = read_exr(&d.join("o.exr")).unwrap();
    assert_eq!((img.width, img.height), (9, 7));
    assert_eq!(
        img.attribute("brume/spp"),
        Some(&brume::film::ExrMeta::Int(1))
    );
    let out = run(&["render", s, "--set", "camera.fov=200", "-o", "o.exr"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--set camera.fov=200"),
        "{err}"
    );
    let out = run(&["render", s, "--resolution", "9by7"], &d);
    assert!(String::from_utf8_lossy(&out.stderr).contains("WIDTHxHEIGHT"));
}

#[test]
fn a_crop_equals_the_window_of_the_full_render() {
    let scene = common::scenes::scene(PATH_SCENE);
    let full = film_of(&scene, None);
    let [x0, y0, x1, y1] = [3u32, 2, 17, 9];
    let crop = film_of(&scene, Some([x0, y0, x1, y1]));
    assert_eq!((crop.width, crop.height), (x1 - x0, y1 - y0));
    let (f, c) = (full.rgba_f32(), crop.rgba_f32());
    let se = (full.std_error_planes(), crop.std_error_planes());
    for y in y0..y1 {
        for x in x0..x1 {
            let i = (y * full.width + x) as usize;
            let j = ((y - y0) * crop.width + (x - x0)) as usize;
            assert_eq!(f[i], c[j], "pixel ({x}, {y})");
            assert_eq!(se.0[0][i], se.1[0][j]);
        }
    }
    assert!(render(
        &scene,
        &RenderOptions {
            spp: 1,
            crop: Some([5, 5, 5, 9]),
            ..Default::default()
        }
    )
    .is_err());

    // The CLI: pixels and fractions, and the EXR's data window.
    let d = common::files::temp_dir("seq-crop");
    let p = d.join("c.toml");
    std::fs::write(&p, PATH_SCENE).unwrap();
    let s = p.to_str().unwrap();
    ok(&run(
        &["render", s, "--seed", "7", "-q", "-o", "full.exr"],
        &d,
    ));
    ok(&run(
        &[
            "render", s, "--seed", "7", "-q", "--crop", "3,2,17,9", "-o", "crop.exr",
        ],
        &d,
    ));
    ok(&run(
        &[
            "render",
            s,
            "--seed",
            "7",
            "-q",
            "--crop",
            "0.15,0.1,0.85,0.6",
            "-o",
            "frac.exr",
        ],
        &d,
    ));
    let (full, wf) = read_exr_window(&d.join("full.exr")).unwrap();
    assert_eq!(
        wf,
        ExrWindow {
            origin: (0, 0),
            display: (20, 14)
        }
    );
    for name in ["crop.exr", "frac.exr"] {
        let (img, w) = read_exr_window(&d.join(name)).unwrap();
        // 0.15·20 = 3, 0.1·14 = 1.4 → 2, 0.85·20 = 17, 0.6·14 = 8.4 → 9.
        assert_eq!(
            w,
            ExrWindow {
                origin: (3, 2),
                display: (20, 14)
            },
            "{name}"
        );
        assert_eq!((img.width, img.height), (14, 7));
        let (a, b) = (full.channel("G").unwrap(), img.channel("G").unwrap());
        for y in 0..7 {
            for x in 0..14 {
                assert_eq!(a[(y + 2) * 20 + x + 3], b[y * 14 + x]);
            }
        }
    }
    for bad in ["1,2,3", "5,5,2,9", "0,0,30,5", "1.5,0,4,4"] {
        let out = run(&["render", s, "--crop", bad, "-o", "bad.exr"], &d);
        assert!(
            !out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--crop"),
            "{bad}"
        );
    }
}
