//! brume against Mitsuba 3 without Mitsuba: the twin scenes rendered by brume agree with
//! committed Mitsuba references (made by `bench/peers/make_references.py`) within the combined
//! noise; the committed Mitsuba jobs and `.vol` are what brume's translation produces today; the
//! `.vol` writer places the density so Mitsuba's cell-centred field equals brume's.

use brume::grid::{Grid, Transform};
use brume_bench::peer::{self, agreement, Image, PeerOptions};
use brume_bench::vol;
use glam::{DAffine3, DMat3, DVec3, IVec3};
use std::path::{Path, PathBuf};

/// Resolution of the committed references (the twins' 64×48 halved: same picture).
const REF_RES: [u32; 2] = [32, 24];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn data() -> PathBuf {
    root().join("tests/data/mitsuba")
}

/// brume at `spp` vs the committed Mitsuba reference of `name`.
fn check_against_reference(name: &str, spp: u32) {
    let file = root().join(format!("scenes/bench/{name}.toml"));
    let scene = peer::load_at(&file, Some(REF_RES)).unwrap();
    let b = peer::render_brume(&scene, spp, 7, None).unwrap();
    let m = Image::read_exr(&data().join(format!("{name}_ref.exr"))).unwrap();
    let se = Image::read_exr(&data().join(format!("{name}_se.exr"))).unwrap();
    m.check_size(&b.mean, name).unwrap();
    se.check_size(&b.mean, name).unwrap();
    let m_var = se.zip(&se, |a, _| a * a);
    let a = agreement(&b.mean, &b.var, &m, &m_var);
    println!(
        "{name}: RMSE {:.4e} vs expected {:.4e} (z {:+.2}), mean ratio {:?}, mean z {:?}",
        a.rmse,
        a.expected,
        a.z(),
        a.mean_ratio,
        a.mean_z
    );
    assert!(
        a.z().abs() < 5.0,
        "{name}: images differ beyond noise: {a:?}"
    );
    for c in 0..3 {
        assert!(
            a.mean_z[c].abs() < 5.0,
            "{name}: channel {c} mean differs: {a:?}"
        );
    }
    // The comparison has power: the picture is not flat noise around a constant.
    let contrast = m.rgb.iter().map(|p| p[0]).fold(0.0, f64::max) - m.rgb[0][0];
    assert!(
        contrast > 20.0 * a.expected,
        "{name}: reference has no structure"
    );
}

#[test]
fn brume_agrees_with_mitsuba_on_the_homogeneous_cube() {
    check_against_reference("mitsuba_cube", 1024);
}

#[test]
fn brume_agrees_with_mitsuba_on_the_heterogeneous_grid() {
    check_against_reference("mitsuba_grid", 512);
}

/// JSON equality with numbers equal to 1e-12 (serde_json's default parser is not exactly
/// round-trip).
fn same(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value as V;
    match (a, b) {
        (V::Number(x), V::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1.0)
        }
        (V::Array(x), V::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
        }
        (V::Object(x), V::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

#[test]
fn committed_mitsuba_jobs_match_the_twin_scenes() {
    for name in ["mitsuba_cube", "mitsuba_grid"] {
        let file = root().join(format!("scenes/bench/{name}.toml"));
        let t = peer::twin(&file, Some(REF_RES)).unwrap();
        let text = std::fs::read_to_string(data().join(format!("{name}.job.json"))).unwrap();
        let committed: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(
            same(&t.job, &committed),
            "{name}: re-run bench/peers/make_references.py\n{}\n{committed}",
            t.job
        );
        if let Some(bytes) = t.vol {
            let committed = std::fs::read(data().join(format!("{name}.vol"))).unwrap();
            assert!(bytes == committed, "{name}.vol differs from the export");
        }
    }
    // Conventions the translation must keep.
    let t = peer::twin(&root().join("scenes/bench/mitsuba_cube.toml"), None).unwrap();
    assert_eq!(t.job["max_depth"], 4, "Mitsuba max_depth = brume's 3 + 1");
    assert_eq!(t.job["camera"]["fov_y"], 35.0);
}

#[test]
fn scenes_mitsuba_cannot_express_are_refused_with_the_key() {
    let e = peer::twin(&root().join("scenes/fog.toml"), None).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("no Mitsuba twin"), "{msg}");
    assert!(msg.contains("fog.toml"), "{msg}");
}

/// Mitsuba's `gridvolume` lookup as documented: cell-centred over the unit cube, trilinear,
/// clamped to the edge cells.
fn mitsuba_lookup(v: &vol::VolFile, u: DVec3) -> f64 {
    let n = DVec3::new(v.dims[0] as f64, v.dims[1] as f64, v.dims[2] as f64);
    let p = (u * n - 0.5).clamp(DVec3::ZERO, n - 1.0);
    let f = p.floor();
    let t = p - f;
    let i0 = f.as_ivec3();
    let mut sum = 0.0;
    for c in 0..8 {
        let o = IVec3::new(c >> 2 & 1, c >> 1 & 1, c & 1);
        let q = (i0 + o).min(IVec3::new(
            v.dims[0] as i32 - 1,
            v.dims[1] as i32 - 1,
            v.dims[2] as i32 - 1,
        ));
        let w = |k: i32, t: f64| if k == 1 { t } else { 1.0 - t };
        let wt = w(o.x, t.x) * w(o.y, t.y) * w(o.z, t.z);
        sum += wt * v.at(q.x as u32, q.y as u32, q.z as u32).unwrap() as f64;
    }
    sum
}

fn test_grid() -> Grid {
    // 6×5×4 voxels, the x = 5 slab zero (trimmed by the export), an anisotropic transform.
    let dims = [6usize, 5, 4];
    let mut data = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let v = if x == 5 {
                    0.0
                } else {
                    1.0 + ((x * 7 + y * 3 + z * 5) % 11) as f32 * 0.25
                };
                data.push(v);
            }
        }
    }
    let t = Transform::from_affine(DAffine3::from_mat3_translation(
        DMat3::from_diagonal(DVec3::new(0.3, 0.2, 0.25)),
        DVec3::new(-0.4, 0.1, 0.7),
    ))
    .unwrap();
    Grid::from_dense("d", dims, &data, t, 0.0).unwrap()
}

#[test]
fn vol_writer_round_trips_and_matches_brumes_field() {
    let grid = test_grid();
    let (bytes, place) = vol::vol_bytes(&grid).unwrap();
    let v = vol::parse_vol(&bytes, Path::new("t.vol")).unwrap();
    // Header: nonzero box 5×5×4 plus one padding voxel each side.
    assert_eq!(&bytes[0..4], b"VOL\x03");
    assert_eq!(v.dims, [7, 7, 6]);
    assert_eq!(place.dims, v.dims);
    assert_eq!(v.channels, 1);
    assert_eq!(place.first_voxel, [-1, -1, -1]);
    assert_eq!(bytes.len(), vol::HEADER_BYTES + 4 * 7 * 7 * 6);
    for i in 0..3 {
        assert_eq!(v.bbox[i], place.world_min[i] as f32);
        assert_eq!(v.bbox[3 + i], place.world_max[i] as f32);
    }
    // World box: index [-1.5, 5.5]×[-1.5, 5.5]×[-1.5, 4.5] through the transform.
    assert!((place.world_min[0] - (-0.4 - 1.5 * 0.3)).abs() < 1e-12);
    assert!((place.world_max[0] - (-0.4 + 5.5 * 0.3)).abs() < 1e-12);
    assert!((place.world_max[2] - (0.7 + 4.5 * 0.25)).abs() < 1e-12);
    // Values: the grid's at sample positions, zeros on the padding.
    for z in 0..6u32 {
        for y in 0..7u32 {
            for x in 0..7u32 {
                let ijk = IVec3::new(x as i32 - 1, y as i32 - 1, z as i32 - 1);
                let pad = x == 0 || y == 0 || z == 0 || x == 6 || y == 6 || z == 5;
                let got = v.at(x, y, z).unwrap();
                assert_eq!(got, grid.value(ijk), "cell {x} {y} {z}");
                if pad {
                    assert_eq!(got, 0.0);
                }
            }
        }
    }
    // Fields: Mitsuba's lookup through cube_to_world equals brume's trilinear field.
    let m = place.cube_to_world;
    let a = DAffine3::from_mat3_translation(
        DMat3::from_cols(
            DVec3::new(m[0][0], m[1][0], m[2][0]),
            DVec3::new(m[0][1], m[1][1], m[2][1]),
            DVec3::new(m[0][2], m[1][2], m[2][2]),
        ),
        DVec3::new(m[0][3], m[1][3], m[2][3]),
    );
    let mut state = 12345u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut max_err: f64 = 0.0;
    for _ in 0..2000 {
        let cube = DVec3::new(rnd(), rnd(), rnd()) * 2.0 - 1.0;
        let world = a.transform_point3(cube);
        let u = (cube + 1.0) * 0.5;
        let want = grid.sample_world(world) as f64;
        let got = mitsuba_lookup(&v, u);
        max_err = max_err.max((want - got).abs());
    }
    assert!(max_err < 1e-5, "fields differ by up to {max_err}");
    // Parse errors are values.
    assert!(vol::parse_vol(&bytes[..40], Path::new("t.vol")).is_err());
    assert!(vol::parse_vol(&bytes[..bytes.len() - 4], Path::new("t.vol")).is_err());
    let mut bad = bytes.clone();
    bad[3] = 2;
    assert!(vol::parse_vol(&bad, Path::new("t.vol")).is_err());
    // A grid with a nonzero background cannot be padded with zeros.
    let g2 = Grid::from_dense("b", [2, 2, 2], &[1.0; 8], Transform::default(), 0.5).unwrap();
    assert!(vol::vol_bytes(&g2).is_err());
}

#[test]
fn peer_section_skips_absent_peers_with_a_message() {
    // No interpreter and no pbrt binary under these names: both parts are skipped, cheaply.
    std::env::set_var("BRUME_PYTHON", "brume-no-such-python");
    std::env::set_var("BRUME_PBRT", root().join("no-such-pbrt"));
    let s = peer::peer_section(&PeerOptions {
        out_dir: std::env::temp_dir().join("brume_peer_skip"),
        quick: true,
        threads: Some(1),
        peers: peer::Peers::All,
    })
    .unwrap();
    assert!(s
        .markdown
        .contains("### Mitsuba 3\n\nSkipped: cannot run `brume-no-such-python`"));
    assert!(s
        .markdown
        .contains("### pbrt-v4\n\nSkipped: no pbrt binary"));
}

/// Writes the reference jobs (run by `bench/peers/make_references.py`).
#[test]
#[ignore]
fn write_reference_jobs() {
    for name in ["mitsuba_cube", "mitsuba_grid"] {
        let file = root().join(format!("scenes/bench/{name}.toml"));
        peer::write_twin(&file, Some(REF_RES), &data()).unwrap();
    }
}

/// The whole peer section (needs Mitsuba; run by hand with `--ignored --nocapture`; quick
/// settings unless `BRUME_PEER_FULL` is set).
#[test]
#[ignore]
fn peer_section_report() {
    let dir = std::env::temp_dir().join("brume_peer_section");
    std::fs::create_dir_all(&dir).unwrap();
    let s = peer::peer_section(&PeerOptions {
        out_dir: dir,
        quick: std::env::var("BRUME_PEER_FULL").is_err(),
        threads: Some(2),
        peers: peer::Peers::All,
    })
    .unwrap();
    println!("{}", s.markdown);
}

/// The pbrt path end to end with a stand-in `pbrt`: a script taking pbrt-v4's flags that runs
/// brume's own CLI on the `.pbrt` file (other seeds). Checks the plumbing (flags, output EXR,
/// timing, tables), not pbrt; run by hand with `--ignored --nocapture` (about a minute).
#[test]
#[ignore]
fn pbrt_path_with_a_stand_in_binary() {
    let dir = std::env::temp_dir().join("brume_peer_pbrt_stub");
    std::fs::create_dir_all(&dir).unwrap();
    let stub = dir.join("pbrt");
    let script = format!(
        "#!/bin/sh\nwhile [ $# -gt 1 ]; do case $1 in\n  --outfile) out=$2; shift 2;;\n  \
         --spp) spp=$2; shift 2;;\n  --seed) seed=$2; shift 2;;\n  --nthreads) th=$2; shift 2;;\n  \
         --quiet) shift;;\n  --pixelbounds) shift 2;;\n  *) echo \"unknown flag $1\" >&2; exit 2;;\nesac; done\n\
         exec '{}' render \"$1\" -o \"$out\" --spp \"$spp\" --seed $((seed + 1000)) --threads \"$th\" -q\n",
        env!("CARGO_BIN_EXE_brume")
    );
    std::fs::write(&stub, script).unwrap();
    std::process::Command::new("chmod")
        .arg("+x")
        .arg(&stub)
        .status()
        .unwrap();
    std::env::set_var("BRUME_PYTHON", "brume-no-such-python");
    std::env::set_var("BRUME_PBRT", &stub);
    let s = peer::peer_section(&PeerOptions {
        out_dir: dir,
        quick: true,
        threads: Some(2),
        peers: peer::Peers::All,
    })
    .unwrap();
    println!("{}", s.markdown);
    assert!(
        s.markdown.contains("| fog_box.pbrt | 40×25 |"),
        "{}",
        s.markdown
    );
}
