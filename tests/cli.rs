//! The `brume` binary end to end: outputs, header, exit codes and messages.

use brume::film::{read_exr, ExrMeta};
use std::path::{Path, PathBuf};
use std::process::Command;

fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glow.toml")
}

#[test]
fn render_writes_exr_and_png_with_header_and_summary() {
    let d = tmpdir("ok");
    let exr = d.join("out.exr");
    let png = d.join("out.png");
    let out = brume()
        .args([
            "render",
            scene().to_str().unwrap(),
            "--spp",
            "2",
            "--seed",
            "9",
            "--threads",
            "2",
            "-o",
        ])
        .arg(&exr)
        .arg("--preview")
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("480×320") && stdout.contains("2 spp") && stdout.contains("Msamples/s"),
        "{stdout}"
    );
    let img = read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (480, 320));
    for c in ["R", "G", "B", "A"] {
        assert!(img.channel(c).is_some(), "channel {c}");
    }
    assert_eq!(img.attribute("brume/spp"), Some(&ExrMeta::Int(2)));
    assert_eq!(
        img.attribute("brume/seed"),
        Some(&ExrMeta::Text("9".into()))
    );
    assert_eq!(
        img.attribute("brume/scene"),
        Some(&ExrMeta::Text("glow.toml".into()))
    );
    assert!(matches!(img.attribute("brume/render_seconds"), Some(ExrMeta::Float(s)) if *s > 0.0));
    assert!(matches!(
        img.attribute("brume/version"),
        Some(ExrMeta::Text(_))
    ));
    let preview = image::open(&png).unwrap();
    assert_eq!((preview.width(), preview.height()), (480, 320));
}

#[test]
fn time_limit_stops_at_a_pass_boundary_and_records_the_spp_reached() {
    let d = tmpdir("limit");
    let exr = d.join("out.exr");
    let out = brume()
        .args([
            "render",
            scene().to_str().unwrap(),
            "--spp",
            "100000",
            "--time-limit",
            "0.000001",
            "--quiet",
            "-o",
        ])
        .arg(&exr)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "--quiet prints nothing");
    // The limit is checked per tile (issue 17): it runs out inside the first pass, which is
    // discarded, so the image is written with 0 spp and a warning says so.
    let img = read_exr(&exr).unwrap();
    assert_eq!(img.attribute("brume/spp"), Some(&ExrMeta::Int(0)));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("the image has no samples"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn errors_exit_non_zero_and_name_file_line_and_key() {
    let d = tmpdir("err");
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        "[camera]\ntype = \"perspective\"\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = -3\n",
    )
    .unwrap();
    let exr = d.join("keep.exr");
    std::fs::write(&exr, b"previous").unwrap();
    let out = brume()
        .arg("render")
        .arg(&bad)
        .arg("-o")
        .arg(&exr)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:5") && err.contains("camera.fov"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&exr).unwrap(),
        b"previous",
        "a failed render keeps the old file"
    );

    let out = brume()
        .args(["render", "no/such/file.toml"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/file.toml"));

    let out = brume()
        .args(["render", scene().to_str().unwrap(), "--spp", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_at_a_pass_boundary_and_writes_the_image() {
    let d = tmpdir("sigint");
    let exr = d.join("out.exr");
    let mut child = brume()
        .args([
            "render",
            scene().to_str().unwrap(),
            "--spp",
            "1000000",
            "--quiet",
            "-o",
        ])
        .arg(&exr)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    let img = read_exr(&exr).unwrap();
    match img.attribute("brume/spp") {
        Some(ExrMeta::Int(n)) => assert!(*n >= 1 && *n < 1_000_000, "spp {n}"),
        other => panic!("{other:?}"),
    }
}
