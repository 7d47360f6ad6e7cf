//! `brume info` and `brume probe` end to end on files written by the real OpenVDB library.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/vdb")
        .join(name)
}

fn run(args: &[&str], stdin: &str) -> (bool, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_brume"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn info_json_lists_every_grid_with_openvdb_counts() {
    let file = data("multi.vdb");
    let dump: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("multi.json")).unwrap()).unwrap();
    let (ok, out, err) = run(&["info", file.to_str().unwrap(), "--json"], "");
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let grids = v["grids"].as_array().unwrap();
    for g in dump["grids"].as_array().unwrap() {
        let name = g["name"].as_str().unwrap();
        let ours = grids
            .iter()
            .find(|x| x["name"] == name)
            .unwrap_or_else(|| panic!("grid {name} missing"));
        assert_eq!(ours["active_voxels"], g["active_voxel_count"], "{name}");
    }
    let (ok, out, _) = run(&["info", file.to_str().unwrap()], "");
    assert!(ok && out.contains("grid `"), "{out}");
}

#[test]
fn probe_prints_openvdb_values_in_index_mode_and_trilinear_values_in_world_mode() {
    let dump: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("modes_float_zip_mask.json")).unwrap())
            .unwrap();
    let g = &dump["grids"][0];
    let name = g["name"].as_str().unwrap();
    let samples = g["samples"].as_array().unwrap();
    let input: String = samples
        .iter()
        .map(|s| format!("{} {} {}\n", s["ijk"][0], s["ijk"][1], s["ijk"][2]))
        .collect();
    let file = data("modes_float_zip_mask.vdb");
    let (ok, out, err) = run(&["probe", file.to_str().unwrap(), "--grid", name], &input);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), samples.len());
    for (l, s) in lines.iter().zip(samples) {
        let got: f64 = l.parse().unwrap();
        assert_eq!(got as f32, s["value"].as_f64().unwrap() as f32, "{s}");
    }
    // World mode at a voxel centre returns the voxel's value (transform from `brume info`).
    let (_, info, _) = run(&["info", file.to_str().unwrap(), "--json"], "");
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    let m = &info["grids"][0]["index_to_world"];
    let f = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    let world: String = samples
        .iter()
        .map(|s| {
            let ijk = [0, 1, 2].map(|a| s["ijk"][a].as_f64().unwrap());
            let w =
                [0, 1, 2].map(|c| f(0, c) * ijk[0] + f(1, c) * ijk[1] + f(2, c) * ijk[2] + f(3, c));
            format!("{} {} {}\n", w[0], w[1], w[2])
        })
        .collect();
    let (ok, out, err) = run(
        &["probe", file.to_str().unwrap(), "--grid", name, "--world"],
        &world,
    );
    assert!(ok, "{err}");
    for (l, s) in out.lines().zip(samples) {
        let got: f64 = l.parse().unwrap();
        let want = s["value"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-5 * want.abs().max(1.0),
            "world {s}: {got} vs {want}"
        );
    }
    let (ok, _, err) = run(&["probe", file.to_str().unwrap(), "--grid", name], "1 2\n");
    assert!(!ok && err.contains("line 1"), "{err}");
    let (ok, _, err) = run(&["probe", file.to_str().unwrap(), "--grid", "nope"], "");
    assert!(!ok && err.contains("nope"), "{err}");
}

#[test]
fn slice_writes_a_png_of_the_cross_section_and_reports_bad_input() {
    let dir = std::env::temp_dir().join(format!("brume-slice-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("s.png");
    let vdb = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/data/smoke_plume.vdb");
    let (ok, _, err) = run(
        &[
            "slice",
            vdb.to_str().unwrap(),
            "--grid",
            "density",
            "--axis",
            "z",
            "--index",
            "20",
            "--contours",
            "0.1,0.5",
            "--colormap",
            "inferno",
            "-o",
            png.to_str().unwrap(),
        ],
        "",
    );
    assert!(ok, "{err}");
    let img = image::open(&png).unwrap().to_rgb8();
    assert!(
        img.width() >= 40 && img.height() >= 80,
        "{}×{}",
        img.width(),
        img.height()
    );
    // The plume's core is brighter than the empty corner in inferno.
    let corner = img.get_pixel(0, 0).0;
    let mut brightest = 0u32;
    for p in img.pixels() {
        brightest = brightest.max(p.0.iter().map(|&c| c as u32).sum());
    }
    assert!(brightest > corner.iter().map(|&c| c as u32).sum::<u32>() + 100);
    let (ok, _, err) = run(
        &[
            "slice",
            vdb.to_str().unwrap(),
            "--grid",
            "nope",
            "-o",
            png.to_str().unwrap(),
        ],
        "",
    );
    assert!(!ok && err.contains("nope"), "{err}");
    let (ok, _, err) = run(
        &[
            "slice",
            vdb.to_str().unwrap(),
            "--grid",
            "density",
            "--colormap",
            "virdis",
            "-o",
            png.to_str().unwrap(),
        ],
        "",
    );
    assert!(!ok && err.contains("virdis"), "{err}");
}
