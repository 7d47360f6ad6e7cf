//! The value policy on real files: NaN, ±Inf and negative voxels in raw, NRRD and VDB grids
//! used by a medium are refused with the file, grid, counts per kind and the first bad voxel;
//! with `sanitize` (per grid or for the whole load) exactly those values become 0, the counts are
//! reported and the rendered image is finite; `[volume]` data may be negative but not NaN.

mod common;
use common::files::temp_dir;

use brume::grid::policy::BadValues;
use brume::scene::{load_str_with, LoadOptions, LoadReport, Scene};
use std::path::{Path, PathBuf};

fn policy_data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/policy")
        .join(name)
}

/// A small path-traced scene whose medium takes its density from `[grids.density]` = `source`.
fn medium_scene(source: &str) -> String {
    format!(
        r#"
[render]
spp = 2
[integrator]
type = "path"
max_depth = 2
[camera]
type = "perspective"
position = [2, 2, 12]
look_at = [2, 2, 2]
fov = 30
[film]
resolution = [8, 8]
[grids.density]
{source}
[[medium]]
type = "grid"
density = "density"
sigma_s = 2
[[light]]
type = "directional"
direction = [0, -1, 0]
"#
    )
}

/// An X-ray scene over `[grids.ct]` = `source`.
fn volume_scene(source: &str) -> String {
    format!(
        r#"
[integrator]
type = "xray"
window = [-1000, 1000]
[camera]
type = "orthographic"
position = [8, 8, 40]
look_at = [8, 8, 8]
width = 20
[film]
resolution = [8, 8]
[grids.ct]
{source}
[volume]
grid = "ct"
"#
    )
}

fn load(dir: &Path, text: &str, sanitize: bool) -> brume::Result<(Scene, LoadReport)> {
    let opts = LoadOptions {
        max_memory: None,
        sanitize,
    };
    load_str_with(text, &dir.join("scene.toml"), &opts)
}

fn assert_finite_image(scene: &Scene) {
    let film = common::scenes::film(scene, 2, 7);
    for p in film.rgba_f32() {
        assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
    }
}

/// 4³ f32 voxels of 0.5 with NaN at (1,0,0), +Inf at (2,1,0), −Inf at (0,2,1), −0.5 at (3,3,3)
/// and −2 at (0,0,3).
fn write_bad_raw(dir: &Path) -> PathBuf {
    let mut v = vec![0.5f32; 64];
    let at = |x: usize, y: usize, z: usize| x + 4 * (y + 4 * z);
    v[at(1, 0, 0)] = f32::NAN;
    v[at(2, 1, 0)] = f32::INFINITY;
    v[at(0, 2, 1)] = f32::NEG_INFINITY;
    v[at(3, 3, 3)] = -0.5;
    v[at(0, 0, 3)] = -2.0;
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    let p = dir.join("density.raw");
    std::fs::write(&p, bytes).unwrap();
    p
}

const RAW: &str = r#"type = "raw"
file = "density.raw"
dims = [4, 4, 4]
kind = "f32""#;

const FIVE: BadValues = BadValues {
    nan: 1,
    pos_inf: 1,
    neg_inf: 1,
    negative: 2,
    tiles: 0,
    background: false,
    half_overflow: 0,
};

#[test]
fn raw_bad_values_are_refused_with_file_grid_counts_and_first_voxel() {
    let dir = temp_dir("raw");
    write_bad_raw(&dir);
    let e = load(&dir, &medium_scene(RAW), false)
        .unwrap_err()
        .to_string();
    for want in [
        "density.raw",
        "grid `density`",
        "5 values are not finite and ≥ 0",
        "medium[0] density",
        "1 NaN, 1 +Inf, 1 -Inf, 2 negative",
        "voxel [1, 0, 0] (world [1.0000, 0.0000, 0.0000])",
        "sanitize = true",
    ] {
        assert!(e.contains(want), "missing `{want}` in: {e}");
    }
}

#[test]
fn raw_sanitize_per_grid_and_global_report_exact_counts_and_render_finite() {
    let dir = temp_dir("raw-sanitize");
    write_bad_raw(&dir);
    let own = medium_scene(&format!("{RAW}\nsanitize = true"));
    for (text, global) in [(own.as_str(), false), (&medium_scene(RAW), true)] {
        let (scene, report) = load(&dir, text, global).unwrap();
        assert_eq!(report.grids.len(), 1);
        assert_eq!(report.grids[0].sanitized, FIVE);
        let brume::medium::Medium::Grid(m) = &scene.media[0] else {
            panic!("not a grid medium")
        };
        let g = &m.density;
        for ijk in [[1, 0, 0], [2, 1, 0], [0, 2, 1], [3, 3, 3], [0, 0, 3]] {
            assert_eq!(g.value(glam::IVec3::from_array(ijk)), 0.0, "{ijk:?}");
        }
        assert_eq!(g.value(glam::IVec3::new(1, 1, 1)), 0.5);
        assert_eq!(g.value_range(), (0.0, 0.5));
        assert_finite_image(&scene);
    }
}

#[test]
fn f64_samples_beyond_f32_are_infinite_and_refused() {
    let dir = temp_dir("raw-f64");
    let v = [1.0f64, 1e300, -1e300, 0.25];
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
    std::fs::write(dir.join("density.raw"), bytes).unwrap();
    let src = "type = \"raw\"\nfile = \"density.raw\"\ndims = [2, 2, 1]\nkind = \"f64\"\nendian = \"big\"";
    let e = load(&dir, &medium_scene(src), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("2 values") && e.contains("1 +Inf, 1 -Inf"),
        "{e}"
    );
}

#[test]
fn nrrd_bad_values_are_refused_and_sanitised() {
    let dir = temp_dir("nrrd");
    std::fs::write(
        dir.join("d.nrrd"),
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n\
         0.5 nan 0.5 inf -1 0.5 0.5 -inf\n",
    )
    .unwrap();
    let src = "type = \"nrrd\"\nfile = \"d.nrrd\"";
    let e = load(&dir, &medium_scene(src), false)
        .unwrap_err()
        .to_string();
    for want in [
        "d.nrrd",
        "grid `density`",
        "4 values",
        "1 NaN, 1 +Inf, 1 -Inf, 1 negative",
        "voxel [1, 0, 0]",
    ] {
        assert!(e.contains(want), "missing `{want}` in: {e}");
    }
    let (scene, report) = load(&dir, &medium_scene(src), true).unwrap();
    let s = report.grids[0].sanitized;
    assert_eq!((s.nan, s.pos_inf, s.neg_inf, s.negative), (1, 1, 1, 1));
    assert_finite_image(&scene);
}

#[test]
fn vdb_bad_values_and_tiles_are_counted() {
    let dir = temp_dir("vdb");
    let file = policy_data("bad_density.vdb");
    let src = format!("type = \"vdb\"\nfile = {:?}", file.display().to_string());
    let e = load(&dir, &medium_scene(&src), false)
        .unwrap_err()
        .to_string();
    for want in [
        "bad_density.vdb",
        "grid `density`",
        "8 values",
        "2 NaN, 1 +Inf, 1 -Inf, 4 negative (1 of them tile values)",
        "first -1 in the tile starting at voxel [64, 0, 0]",
    ] {
        assert!(e.contains(want), "missing `{want}` in: {e}");
    }
    let (scene, report) = load(&dir, &medium_scene(&src), true).unwrap();
    let s = report.grids[0].sanitized;
    assert_eq!(
        (s.nan, s.pos_inf, s.neg_inf, s.negative, s.tiles),
        (2, 1, 1, 4, 1)
    );
    let brume::medium::Medium::Grid(m) = &scene.media[0] else {
        panic!("not a grid medium")
    };
    assert_eq!(m.density.value(glam::IVec3::new(1, 2, 3)), 0.0);
    assert_eq!(m.density.value(glam::IVec3::new(66, 3, 3)), 0.0);
    assert_eq!(m.density.value_range(), (0.0, 0.5));
    assert_finite_image(&scene);
}

#[test]
fn vdb_nan_background_counts_once_plus_inactive_voxels() {
    let dir = temp_dir("vdb-bg");
    let file = policy_data("bad_density.vdb");
    let src = format!(
        "type = \"vdb\"\nfile = {:?}\ngrid = \"nan_background\"",
        file.display().to_string()
    );
    let e = load(&dir, &medium_scene(&src), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("512 values") && e.contains("the background is one"),
        "{e}"
    );
    let (_, report) = load(&dir, &medium_scene(&src), true).unwrap();
    let s = report.grids[0].sanitized;
    assert_eq!((s.nan, s.background), (512, true));
}

#[test]
fn volume_data_may_be_negative_but_not_nan() {
    let dir = temp_dir("volume");
    let file = policy_data("ct.vdb");
    let src = format!("type = \"vdb\"\nfile = {:?}", file.display().to_string());
    let (scene, report) = load(&dir, &volume_scene(&src), false).unwrap();
    assert_eq!(report.grids[0].sanitized, BadValues::default());
    assert_finite_image(&scene);
    // Negative i16 raw CT values are fine as well; a NaN in f32 data is not.
    let ct: Vec<u8> = (0..64i16)
        .flat_map(|i| (i * 20 - 600).to_le_bytes())
        .collect();
    std::fs::write(dir.join("ct.raw"), ct).unwrap();
    let raw = "type = \"raw\"\nfile = \"ct.raw\"\ndims = [4, 4, 4]\nkind = \"i16\"";
    load(&dir, &volume_scene(raw), false).unwrap();
    write_bad_raw(&dir);
    let bad = "type = \"raw\"\nfile = \"density.raw\"\ndims = [4, 4, 4]\nkind = \"f32\"";
    let e = load(&dir, &volume_scene(bad), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("3 values are not finite") && e.contains("[volume] data"),
        "{e}"
    );
}

#[test]
fn procedural_negative_density_is_refused() {
    let dir = temp_dir("procedural");
    let src = r#"type = "procedural"
field = { type = "gaussians", blobs = [{ centre = [2, 2, 2], sigma = 1, weight = -1 }] }
bake = { min = [0, 0, 0], max = [4, 4, 4], resolution = [8, 8, 8] }"#;
    let e = load(&dir, &medium_scene(src), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("512 values") && e.contains("512 negative"),
        "{e}"
    );
    let (_, report) = load(&dir, &medium_scene(src), true).unwrap();
    assert_eq!(report.grids[0].sanitized.negative, 512);
}

/// Seeded mutations of a raw file and its description (bytes flipped, file cut or extended,
/// dims, kind, byte order, header and policy varied): every load returns a grid or an error
/// naming the file, and a grid loaded under a policy holds only values the policy allows.
#[test]
fn seeded_raw_and_nrrd_mutations_never_panic_and_keep_the_policy() {
    use brume::grid::budget::MemoryBudget;
    use brume::grid::policy::{Requirement, ValuePolicy};
    use brume::grid::raw::{Endian, RawDesc, ScalarKind};
    use brume::grid::Storage;
    let dir = temp_dir("mutation");
    let kinds = [
        ScalarKind::U8,
        ScalarKind::I8,
        ScalarKind::U16,
        ScalarKind::I16,
        ScalarKind::U32,
        ScalarKind::I32,
        ScalarKind::F32,
        ScalarKind::F64,
    ];
    let mut s = 0x5eed_u64;
    let mut next = || {
        s = brume::sampler::mix64(s.wrapping_add(0x9e37_79b9_7f4a_7c15));
        s
    };
    let (mut ok, mut refused) = (0, 0);
    for i in 0..300 {
        let kind = kinds[(next() % 8) as usize];
        let dims = [
            1 + next() as usize % 9,
            1 + next() as usize % 9,
            1 + next() as usize % 9,
        ];
        let header = next() % 4;
        let mut bytes: Vec<u8> = (0..header
            + (dims.iter().product::<usize>() * kind.size()) as u64)
            .map(|_| next() as u8)
            .collect();
        match next() % 4 {
            0 => bytes.truncate(next() as usize % (bytes.len() + 1)),
            1 => bytes.push(next() as u8),
            _ => {}
        }
        let requirement = [
            Requirement::Any,
            Requirement::Finite,
            Requirement::NonNegative,
        ][(next() % 3) as usize];
        let policy = ValuePolicy::new(requirement, next() % 2 == 0);
        let storage = if next() % 3 == 0 {
            Storage::F16
        } else {
            Storage::F32
        };
        let (path, result) = if i % 3 == 2 {
            // The same samples behind an NRRD header.
            let t = match kind {
                ScalarKind::U8 => "uchar",
                ScalarKind::I8 => "signed char",
                ScalarKind::U16 => "ushort",
                ScalarKind::I16 => "short",
                ScalarKind::U32 => "uint",
                ScalarKind::I32 => "int",
                ScalarKind::F32 => "float",
                ScalarKind::F64 => "double",
            };
            let mut f = format!(
                "NRRD0004\ntype: {t}\ndimension: 3\nsizes: {} {} {}\nendian: big\n\n",
                dims[0], dims[1], dims[2]
            )
            .into_bytes();
            f.extend(&bytes[header as usize..]);
            let p = dir.join("m.nrrd");
            std::fs::write(&p, f).unwrap();
            let r = brume::grid::nrrd::load_checked(
                &p,
                "m",
                storage,
                policy,
                "data",
                &mut MemoryBudget::new(1 << 24),
            );
            (p, r)
        } else {
            let p = dir.join("m.raw");
            std::fs::write(&p, &bytes).unwrap();
            let d = RawDesc {
                path: p.clone(),
                dims,
                kind,
                endian: if next() % 2 == 0 {
                    Endian::Little
                } else {
                    Endian::Big
                },
                spacing: [1.0; 3],
                origin: [0.0; 3],
                header_bytes: header,
            };
            let r = d.load_checked(
                "m",
                storage,
                policy,
                "data",
                &mut MemoryBudget::new(1 << 24),
            );
            (p, r)
        };
        match result {
            Ok(l) => {
                ok += 1;
                let (lo, hi) = l.grid.value_range();
                if requirement != Requirement::Any {
                    assert!(lo.is_finite() && hi.is_finite(), "{i}: {lo} {hi}");
                }
                if requirement == Requirement::NonNegative {
                    assert!(lo >= 0.0, "{i}: {lo}");
                }
                if !policy.sanitize {
                    assert_eq!(l.sanitized.total(), 0);
                }
            }
            Err(e) => {
                refused += 1;
                let e = e.to_string();
                assert!(e.contains(&path.display().to_string()), "{i}: {e}");
            }
        }
    }
    // Both outcomes occur often enough for the assertions above to mean something.
    assert!(ok > 50 && refused > 50, "{ok} loaded, {refused} refused");
}

#[test]
fn cli_refuses_bad_values_and_sanitize_prints_the_counts() {
    let dir = temp_dir("cli");
    write_bad_raw(&dir);
    let scene = dir.join("bad.toml");
    std::fs::write(&scene, medium_scene(RAW)).unwrap();
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_brume"))
            .args(["render", "--spp", "1", "-o"])
            .arg(dir.join("bad.exr"))
            .args(extra)
            .arg(&scene)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("density.raw") && err.contains("5 values"),
        "{err}"
    );
    let out = run(&["--sanitize"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("grid `density`: sanitised 5 values to 0: 1 NaN, 1 +Inf, 1 -Inf, 2 negative"),
        "{err}"
    );
}
