//! Lost data (issue 35): outputs that would replace an input, each other, or a file that is not
//! theirs. Every run of the binary is a child process killed after a bound, so a hang fails the
//! test instead of stalling the suite (the bounds are hang detectors, not timing assertions).
//!
//! Nothing here writes to the system's own devices: a device output is a symbolic link to
//! `/dev/null` in a temporary folder (replacing that link is the bug; `/dev/null` itself is only
//! ever opened for writing).

#![cfg(unix)]

mod common;
use brume::film::{read_exr, write_exr, ExrImage};
use common::child::{assert_error, run_in, stderr, tmpdir, QUICK};
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

/// The first bytes of every OpenEXR file.
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

const CAMERA: &str =
    "[camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 40\n";

/// A tiny emission–absorption scene: one glowing sphere.
fn tiny_scene() -> String {
    format!(
        "[render]\nspp = 2\n[integrator]\ntype = \"emission_absorption\"\n{CAMERA}[film]\nresolution = [4, 4]\n\
         [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n\
         sigma_a = 1.0\nemission = 1.0\n"
    )
}

/// A tiny path-traced scene lit by the environment map `map` (a path, maybe with a frame
/// pattern).
fn env_scene(map: &str) -> String {
    format!(
        "[render]\nspp = 2\n[integrator]\ntype = \"path\"\n{CAMERA}[film]\nresolution = [4, 4]\n\
         [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n\
         sigma_a = 1.0\n[[light]]\ntype = \"environment\"\nmap = \"{map}\"\n"
    )
}

/// A 2×1 RGB environment map of value `v`.
fn write_map(path: &Path, v: f32) {
    let map = ExrImage {
        width: 2,
        height: 1,
        channels: ["R", "G", "B"]
            .iter()
            .map(|c| (c.to_string(), vec![v; 2]))
            .collect(),
        attributes: Vec::new(),
    };
    write_exr(&map, path).unwrap();
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

fn is_symlink(p: &Path) -> bool {
    std::fs::symlink_metadata(p)
        .map(|m| m.file_type().is_symlink())
        .unwrap_or(false)
}

/// Names in `dir` that look like a leftover temporary file.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n.contains("brume-write-test"))
        .collect()
}

/// A fresh folder `name` holding `s.toml`, the environment-lit scene of `sky.exr` (value 0.5).
fn sky_dir(name: &str) -> PathBuf {
    let d = tmpdir(name);
    write_map(&d.join("sky.exr"), 0.5);
    std::fs::write(d.join("s.toml"), env_scene("sky.exr")).unwrap();
    d
}

/// `brume render s.toml --samples 0..2 --part PART` in `d`.
fn render_part(d: &Path, part: &str) -> Output {
    run_in(
        d,
        &["render", "s.toml", "--samples", "0..2", "--part", part],
        QUICK,
    )
}

/// `brume render seq.toml --frames FRAMES -o OUT` in `d`.
fn render_frames(d: &Path, frames: &str, out: &str) -> Output {
    run_in(
        d,
        &["render", "seq.toml", "--frames", frames, "-o", out],
        QUICK,
    )
}

/// `brume slice s.toml --grid g -o OUT` in `d`.
fn slice(d: &Path, out: &str) -> Output {
    run_in(d, &["slice", "s.toml", "--grid", "g", "-o", out], QUICK)
}

#[test]
fn a_part_that_is_an_input_is_refused() {
    let d = sky_dir("part");
    let (scene, sky) = (bytes(&d.join("s.toml")), bytes(&d.join("sky.exr")));
    // The scene file itself.
    let o = render_part(&d, "s.toml");
    assert!(!o.status.success(), "--part s.toml: {}", stderr(&o));
    // A symbolic link to the scene, a symbolic link and a hard link to the map the scene reads.
    std::os::unix::fs::symlink("s.toml", d.join("scene.brpart")).unwrap();
    std::os::unix::fs::symlink("sky.exr", d.join("sky.brpart")).unwrap();
    std::fs::hard_link(d.join("sky.exr"), d.join("hard.brpart")).unwrap();
    for part in ["scene.brpart", "sky.brpart", "hard.brpart"] {
        assert_error(&render_part(&d, part), "is an input of the scene");
    }
    assert!(is_symlink(&d.join("scene.brpart")) && is_symlink(&d.join("sky.brpart")));
    assert_eq!(bytes(&d.join("s.toml")), scene);
    assert_eq!(bytes(&d.join("sky.exr")), sky);
    assert_eq!(bytes(&d.join("hard.brpart")), sky);
    // A part named like an image is refused as -o names are.
    assert_error(&render_part(&d, "p.exr"), "must end in .brpart");
    // A good part is still written.
    assert_ok(&render_part(&d, "p.brpart"));
    assert!(d.join("p.brpart").is_file());
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn merge_checks_its_outputs_against_every_input_and_each_other() {
    let d = sky_dir("merge");
    assert_ok(&render_part(&d, "p.brpart"));
    let (scene, sky) = (bytes(&d.join("s.toml")), bytes(&d.join("sky.exr")));
    let merge = |args: &[&str]| {
        let mut all = vec!["merge", "p.brpart"];
        all.extend_from_slice(args);
        run_in(&d, &all, QUICK)
    };
    // The scene and the map the parts were rendered from.
    assert_error(&merge(&["-o", "s.toml"]), "must end in .exr");
    assert_error(&merge(&["-o", "sky.exr"]), "is an input of the scene");
    std::os::unix::fs::symlink("s.toml", d.join("scene.exr")).unwrap();
    assert_error(&merge(&["-o", "scene.exr"]), "is an input of the scene");
    assert_error(
        &merge(&["-o", "m.exr", "--preview", "s.toml"]),
        "must end in .png",
    );
    // Two outputs that are one file.
    assert_error(
        &merge(&["-o", "same.exr", "--preview", "same.exr"]),
        "must end in .png",
    );
    std::fs::write(d.join("same.exr"), b"keep").unwrap();
    std::os::unix::fs::symlink("same.exr", d.join("alias.png")).unwrap();
    assert_error(
        &merge(&["-o", "same.exr", "--preview", "alias.png"]),
        "the same file",
    );
    assert_eq!(bytes(&d.join("same.exr")), b"keep");
    // An EXR named like a PNG, as `brume render -o x.png` refuses it.
    assert_error(&merge(&["-o", "m.png"]), "must end in .exr");
    assert!(!d.join("m.png").exists());
    assert_eq!(bytes(&d.join("s.toml")), scene);
    assert_eq!(bytes(&d.join("sky.exr")), sky);
    // A merge from another folder: the parts' inputs are found as they recorded them, and
    // refused there too (absolute paths always compare).
    let sub = d.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    let o = run_in(
        &sub,
        &[
            "merge",
            "../p.brpart",
            "-o",
            d.join("sky.exr").to_str().unwrap(),
        ],
        QUICK,
    );
    assert_error(&o, "is an input of the scene");
    // The good case still merges.
    assert_ok(&merge(&["-o", "m.exr", "--preview", "m.png"]));
    assert!(read_exr(&d.join("m.exr")).is_ok() && d.join("m.png").is_file());
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_output_is_checked_against_the_files_each_frame_reads() {
    let d = sky_dir("reads");
    write_map(&d.join("other.exr"), 0.25);
    let other = bytes(&d.join("other.exr"));
    // A map named by --set, not by the scene file.
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--set",
            "light[0].map=\"other.exr\"",
            "-o",
            "other.exr",
        ],
        QUICK,
    );
    assert_error(&o, "is an input of the scene");
    assert_eq!(bytes(&d.join("other.exr")), other);
    // A map with a frame pattern: frame 1 reads sky.0001.exr, the output pattern names it too.
    for f in 1..=2 {
        write_map(&d.join(format!("sky.{f:04}.exr")), f as f32);
    }
    std::fs::write(d.join("seq.toml"), env_scene("sky.####.exr")).unwrap();
    let (one, two) = (
        bytes(&d.join("sky.0001.exr")),
        bytes(&d.join("sky.0002.exr")),
    );
    for frames in ["1", "1-2"] {
        let o = render_frames(&d, frames, "sky.####.exr");
        assert_error(&o, "is an input of the scene");
    }
    let o = run_in(
        &d,
        &[
            "render",
            "seq.toml",
            "--frames",
            "2",
            "-o",
            "x.exr",
            "--preview",
            "sky.0002.exr",
        ],
        QUICK,
    );
    assert_error(&o, "must end in .png");
    assert_eq!(bytes(&d.join("sky.0001.exr")), one);
    assert_eq!(bytes(&d.join("sky.0002.exr")), two);
    // Different names render.
    assert_ok(&render_frames(&d, "1-2", "out.####.exr"));
    assert!(d.join("out.0001.exr").is_file() && d.join("out.0002.exr").is_file());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_planted_link_at_a_temporary_name_is_not_followed() {
    // The old temporary name was `.NAME.PID.tmp`: plant a link there (this process writes) to a
    // file that is not the output, and links at a few other guessable names.
    let d = tmpdir("planted");
    let victim = d.join("victim.txt");
    std::fs::write(&victim, b"not an image").unwrap();
    let pid = std::process::id();
    for name in [
        format!(".o.exr.{pid}.tmp"),
        ".o.exr.tmp".to_string(),
        format!("o.exr.{pid}.tmp"),
    ] {
        std::os::unix::fs::symlink(&victim, d.join(name)).unwrap();
    }
    let out = d.join("o.exr");
    write_map(&out, 0.75);
    assert_eq!(
        bytes(&victim),
        b"not an image",
        "the image went through the link"
    );
    let meta = std::fs::symlink_metadata(&out).unwrap();
    assert!(meta.file_type().is_file(), "o.exr is not a regular file");
    assert_eq!(
        read_exr(&out).unwrap().channel("R").unwrap(),
        &[0.75f32, 0.75][..]
    );
    // Only the planted links are left beside the output: the temporary was renamed.
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 5, "{names:?}");
    // Many writes in a row: each temporary name is fresh (a retry on a collision would show as
    // an error here if names repeated).
    for i in 0..20 {
        write_map(&out, i as f32);
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 5);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn outputs_that_are_not_regular_files_are_written_through() {
    let d = tmpdir("special");
    std::fs::write(d.join("s.toml"), tiny_scene()).unwrap();
    // A FIFO: written through (its reader gets the EXR), never replaced by a regular file.
    let fifo = d.join("f.exr");
    let made = Command::new("mkfifo").arg(&fifo).status();
    match made {
        Ok(s) if s.success() => {
            let (tx, rx) = std::sync::mpsc::channel();
            let reader = fifo.clone();
            std::thread::spawn(move || {
                let _ = tx.send(std::fs::read(&reader));
            });
            let o = run_in(&d, &["render", "s.toml", "-o", "f.exr", "--quiet"], QUICK);
            let meta = std::fs::symlink_metadata(&fifo).unwrap();
            assert!(meta.file_type().is_fifo(), "the FIFO was replaced");
            assert_ok(&o);
            let got = rx
                .recv_timeout(Duration::from_secs(QUICK))
                .expect("nothing written to the FIFO")
                .unwrap();
            assert!(
                got.len() > 4 && got[..4] == EXR_MAGIC,
                "{} bytes",
                got.len()
            );
        }
        _ => eprintln!("skipped the FIFO case: mkfifo failed"),
    }
    // A symbolic link to a character device: the device is written, the link stays.
    if std::fs::metadata("/dev/null").is_ok_and(|m| m.file_type().is_char_device()) {
        std::os::unix::fs::symlink("/dev/null", d.join("null.exr")).unwrap();
        std::os::unix::fs::symlink("/dev/null", d.join("null.png")).unwrap();
        let o = run_in(
            &d,
            &[
                "render",
                "s.toml",
                "-o",
                "null.exr",
                "--preview",
                "null.png",
            ],
            QUICK,
        );
        assert_ok(&o);
        assert!(is_symlink(&d.join("null.exr")) && is_symlink(&d.join("null.png")));
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        // A part and a merge through a link to the device.
        std::os::unix::fs::symlink("/dev/null", d.join("null.brpart")).unwrap();
        assert_ok(&render_part(&d, "null.brpart"));
        assert!(is_symlink(&d.join("null.brpart")));
    }
    // A symbolic link to a regular file: the target is replaced atomically, the link stays.
    std::fs::create_dir_all(d.join("real")).unwrap();
    std::fs::write(d.join("real/t.exr"), b"old").unwrap();
    std::os::unix::fs::symlink("real/t.exr", d.join("link.exr")).unwrap();
    // A dangling link: its target is created.
    std::os::unix::fs::symlink("real/new.png", d.join("dangling.png")).unwrap();
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "-o",
            "link.exr",
            "--preview",
            "dangling.png",
        ],
        QUICK,
    );
    assert_ok(&o);
    assert!(is_symlink(&d.join("link.exr")) && is_symlink(&d.join("dangling.png")));
    assert!(read_exr(&d.join("real/t.exr")).is_ok());
    assert!(std::fs::metadata(d.join("real/new.png")).unwrap().is_file());
    // An existing output keeps its permissions (as editors keep them).
    std::fs::write(d.join("o.exr"), b"old").unwrap();
    std::fs::set_permissions(d.join("o.exr"), std::fs::Permissions::from_mode(0o600)).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
    assert_ok(&o);
    let meta = std::fs::metadata(d.join("o.exr")).unwrap();
    assert_eq!(meta.mode() & 0o777, 0o600);
    assert!(read_exr(&d.join("o.exr")).is_ok());
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    assert!(leftovers(&d.join("real")).is_empty());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn slice_checks_its_output_and_writes_it_atomically() {
    let d = tmpdir("slice");
    std::fs::write(
        d.join("s.toml"),
        format!(
            "{CAMERA}[grids.g]\ntype = \"procedural\"\n\
             field = {{ type = \"gaussians\", blobs = [ {{ centre = [0, 0, 0], sigma = 0.55, weight = 1.0 }} ] }}\n\
             bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [8, 8, 8] }}\n"
        ),
    )
    .unwrap();
    let scene = bytes(&d.join("s.toml"));
    std::os::unix::fs::symlink("s.toml", d.join("scene.png")).unwrap();
    assert_error(&slice(&d, "scene.png"), "is an input of the scene");
    assert_error(&slice(&d, "s.jpg"), "must end in .png");
    assert_eq!(bytes(&d.join("s.toml")), scene);
    // Through a link to a file elsewhere: the link stays, its target gets the image.
    std::fs::create_dir_all(d.join("real")).unwrap();
    std::os::unix::fs::symlink("real/s.png", d.join("out.png")).unwrap();
    assert_ok(&slice(&d, "out.png"));
    assert!(is_symlink(&d.join("out.png")));
    assert_eq!(bytes(&d.join("real/s.png"))[..4], [0x89, b'P', b'N', b'G']);
    assert!(leftovers(&d.join("real")).is_empty());
    std::fs::remove_dir_all(&d).ok();
}
