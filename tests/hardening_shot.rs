//! Hostile input to the shot pipeline (issue 35, "crashes, silent mixes, wrong results"): one
//! regression test per class. Every run of the binary is a child process killed after a bound,
//! so a hang fails the test instead of stalling the suite; the bounds are hang detectors, not
//! timing assertions.

mod common;
use brume::film::{read_exr, ExrMeta};
use common::child::{assert_no_panic, run_in, run_interrupted, stderr, stdout, tmpdir, QUICK};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

fn assert_no_crash(o: &Output) {
    assert_no_panic(o);
    let e = stderr(o);
    assert!(!e.contains("memory allocation"), "{e}");
    // Killed by a signal (an abort) has no exit code.
    assert!(o.status.code().is_some(), "killed by a signal: {e}");
}

fn assert_ok(o: &Output) {
    assert_no_crash(o);
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        stdout(o),
        stderr(o)
    );
}

/// A failure with a clear message containing every one of `needles`, and no crash.
fn assert_error(o: &Output, needles: &[&str]) {
    assert_no_crash(o);
    let e = stderr(o);
    assert!(
        !o.status.success(),
        "expected an error containing {needles:?}: {e}"
    );
    assert!(e.contains("error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in: {e}");
    }
}

const CAMERA: &str =
    "[camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 40\n";

/// A tiny emission–absorption scene: one glowing sphere, `size`² pixels.
fn tiny_scene(size: u32, extra: &str) -> String {
    format!(
        "[render]\nspp = 2\n{extra}\n[integrator]\ntype = \"emission_absorption\"\n{CAMERA}[film]\nresolution = [{size}, {size}]\n\
         [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n\
         sigma_a = 1.0\nemission = 1.0\n"
    )
}

/// A ray-marched scene whose first pass takes many seconds (about 10⁴ samples per ray, no early
/// termination) but whose tiles take about a second each; `--set integrator.step=0.5` makes it
/// instant.
fn slow_scene() -> String {
    format!(
        "[render]\nspp = 4\n[integrator]\ntype = \"emission_absorption\"\nstep = 3e-4\nepsilon = 0\n{CAMERA}\
         [film]\nresolution = [64, 64]\n\
         [grids.g]\ntype = \"procedural\"\n\
         field = {{ type = \"gaussians\", blobs = [ {{ centre = [0, 0, 0], sigma = 0.55, weight = 1.0 }} ] }}\n\
         bake = {{ min = [-1.2, -1.2, -1.2], max = [1.2, 1.2, 1.2], resolution = [16, 16, 16] }}\n\
         [volume]\ngrid = \"g\"\n\
         transfer = {{ colormap = \"inferno\", range = [0.0, 1.0], opacity = [[0, 0.001], [1, 0.001]] }}\n"
    )
}

/// A fresh folder `name` holding `s.toml`, the tiny scene at `size`² pixels.
fn tiny_dir(name: &str, size: u32) -> PathBuf {
    let d = tmpdir(name);
    std::fs::write(d.join("s.toml"), tiny_scene(size, "")).unwrap();
    d
}

/// A fresh folder `name` holding `slow.toml`, the slow scene.
fn slow_dir(name: &str) -> PathBuf {
    let d = tmpdir(name);
    std::fs::write(d.join("slow.toml"), slow_scene()).unwrap();
    d
}

fn int_attr(img: &brume::film::ExrImage, name: &str) -> Option<i32> {
    match img.attribute(name) {
        Some(ExrMeta::Int(i)) => Some(*i),
        _ => None,
    }
}

/// `brume render slow.toml --frames FRAMES EXTRA… -o f.####.exr` in `d`, killed after `secs`.
fn render_sequence(d: &Path, frames: &str, extra: &[&str], secs: u64) -> Output {
    let mut args = vec!["render", "slow.toml", "--frames", frames];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", "f.####.exr"]);
    run_in(d, &args, secs)
}

/// Frames 1 to `n` of `d/f.####.exr` all record `brume/complete` = `complete`.
fn assert_frames_complete(d: &Path, n: i32, complete: i32) {
    for f in 1..=n {
        let img = read_exr(&d.join(format!("f.{f:04}.exr"))).unwrap();
        assert_eq!(
            int_attr(&img, "brume/complete"),
            Some(complete),
            "frame {f}"
        );
    }
}

// ---- Film files (parts, checkpoints) opened and re-sealed, as an attacker would ----

/// A film file's format version, header and raw (decompressed) payload.
fn open(bytes: &[u8]) -> (u32, serde_json::Value, Vec<u8>) {
    let format = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    let hlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[16..16 + hlen]).unwrap();
    let p0 = 16 + hlen + 8;
    let plen = u64::from_le_bytes(bytes[16 + hlen..p0].try_into().unwrap()) as usize;
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[p0..p0 + plen])
        .read_to_end(&mut raw)
        .unwrap();
    (format, header, raw)
}

/// A film file of `format`, `header` and raw payload `raw`, sealed.
fn close(format: u32, header: &serde_json::Value, raw: &[u8]) -> Vec<u8> {
    let json = serde_json::to_vec(header).unwrap();
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(raw).unwrap();
    let payload = z.finish().unwrap();
    let mut out = b"BRUMEFLM".to_vec();
    out.extend_from_slice(&format.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&[0; 16]);
    brume::film::filmfile::reseal(&mut out);
    out
}

/// A film file of the earlier format (version 1): `header` without its build identity.
fn close_v1(header: &mut serde_json::Value, raw: &[u8]) -> Vec<u8> {
    header.as_object_mut().unwrap().remove("build_id");
    header.as_object_mut().unwrap().remove("build_commit");
    close(1, header, raw)
}

/// Edit a film file's header in place (and re-seal it).
fn edit_header(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let (format, mut h, raw) = open(&std::fs::read(path).unwrap());
    edit(&mut h);
    std::fs::write(path, close(format, &h, &raw)).unwrap();
}

/// Render samples `a..b` of the 8×8 tiny scene in `d` to `part`.
fn render_part(d: &Path, a: u32, b: u32, part: &str, extra: &[&str]) {
    let samples = format!("{a}..{b}");
    let mut args = vec![
        "render",
        "s.toml",
        "--spp",
        "4",
        "--samples",
        &samples,
        "--part",
        part,
        "--quiet",
    ];
    args.extend_from_slice(extra);
    assert_ok(&run_in(d, &args, QUICK));
}

// ---- 1. Frame-pattern widths ----

#[test]
fn frame_pattern_widths_beyond_the_cap_are_refused_naming_the_pattern() {
    let d = tiny_dir("width", 4);
    for (args, needle) in [
        (vec!["-o", "a.%70000d.exr"], "a.%70000d.exr"),
        (
            vec!["--frames", "1-2", "-o", "a.$F65536.exr"],
            "a.$F65536.exr",
        ),
        (
            vec!["-o", "a.{frame:99999999999999999999}.exr"],
            "a.{frame:99999999999999999999}.exr",
        ),
        (vec!["-o", "a.%33d.exr"], "a.%33d.exr"),
        (
            vec!["-o", "o.exr", "--preview", "p.%70000d.png"],
            "p.%70000d.png",
        ),
    ] {
        let mut a = vec!["render", "s.toml"];
        a.extend(args.iter());
        let o = run_in(&d, &a, QUICK);
        assert_error(&o, &[needle, "32"]);
    }
    // At the cap, a pattern is fine.
    let o = run_in(
        &d,
        &["render", "s.toml", "-o", "b.%032d.exr", "--quiet"],
        QUICK,
    );
    assert_ok(&o);
    assert!(d.join(format!("b.{:032}.exr", 1)).exists());

    // A grid path in the scene: the error names the key (and the line).
    std::fs::write(
        d.join("g.toml"),
        "[render]\nspp = 1\n[integrator]\ntype = \"emission_absorption\"\n[camera]\ntype = \"perspective\"\n\
         position = [0, 0, 4]\nlook_at = [0, 0, 0]\n[film]\nresolution = [4, 4]\n\
         [grids.density]\ntype = \"vdb\"\nfile = \"x.$F70000.vdb\"\n\
         [[medium]]\ntype = \"grid\"\ndensity = \"density\"\nsigma_a = 1\n",
    )
    .unwrap();
    let o = run_in(&d, &["render", "g.toml", "--frames", "1-2"], QUICK);
    assert_error(&o, &["grids.density.file", "x.$F70000.vdb", "32"]);
    // The same path from --set.
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--set",
            "grids.d.file=y.%99999999999999999999d.vdb",
        ],
        QUICK,
    );
    assert_error(&o, &["grids.d.file", "--set"]);
}

// ---- 2. Frames outside i32 ----

#[test]
fn frames_outside_the_exr_int_range_are_refused() {
    let d = tiny_dir("frame32", 4);
    for f in ["4294967297", "-2147483649", "2147483647-2147483648"] {
        let arg = format!("--frames={f}");
        let o = run_in(&d, &["render", "s.toml", &arg, "-o", "o.exr"], QUICK);
        assert_error(&o, &["--frames", "2147483647"]);
        assert!(!d.join("o.exr").exists());
    }
    // The edges of the range render and are recorded as they are.
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--frames",
            "2147483647",
            "-o",
            "o.exr",
            "--quiet",
        ],
        QUICK,
    );
    assert_ok(&o);
    assert_eq!(
        int_attr(&read_exr(&d.join("o.exr")).unwrap(), "brume/frame"),
        Some(i32::MAX)
    );
    // A part file that claims such a frame (edited, re-sealed) is refused by merge.
    render_part(&d, 0, 4, "p.brpart", &["--frames", "7"]);
    edit_header(&d.join("p.brpart"), |h| h["frame"] = 4294967297u64.into());
    let o = run_in(&d, &["merge", "p.brpart", "-o", "m.exr"], QUICK);
    assert_error(&o, &["4294967297"]);
    assert!(!d.join("m.exr").exists());
}

// ---- 3. Resume under another crop ----

#[test]
fn resume_refuses_a_checkpoint_of_another_crop_window() {
    let d = tiny_dir("crop", 16);
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--crop",
            "0,0,8,8",
            "--checkpoint",
            "0",
            "--spp",
            "4",
            "-o",
            "o.exr",
            "--quiet",
        ],
        QUICK,
    );
    assert_ok(&o);
    assert!(d.join("o.exr.checkpoint").exists());
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--crop",
            "8,8,16,16",
            "--resume",
            "--spp",
            "8",
            "-o",
            "o.exr",
        ],
        QUICK,
    );
    assert_error(&o, &["0,0..8,8", "8,8..16,16"]);
    // Without a crop (the whole frame) it is refused too; with the same crop it resumes.
    let o = run_in(
        &d,
        &["render", "s.toml", "--resume", "--spp", "8", "-o", "o.exr"],
        QUICK,
    );
    assert_error(&o, &["0,0..8,8", "0,0..16,16"]);
    let o = run_in(
        &d,
        &[
            "render", "s.toml", "--crop", "0,0,8,8", "--resume", "--spp", "8", "-o", "o.exr",
            "--quiet",
        ],
        QUICK,
    );
    assert_ok(&o);
    assert_eq!(
        int_attr(&read_exr(&d.join("o.exr")).unwrap(), "brume/spp"),
        Some(8)
    );
}

// ---- 4. Build identity ----

#[test]
fn parts_and_checkpoints_of_another_build_are_refused() {
    let d = tiny_dir("build", 8);
    render_part(&d, 0, 2, "a.brpart", &[]);
    render_part(&d, 2, 4, "b.brpart", &[]);
    let (_, h, _) = open(&std::fs::read(d.join("a.brpart")).unwrap());
    let mine = h["build_id"]
        .as_str()
        .expect("a part records its build")
        .to_string();
    assert!(!mine.is_empty());
    // The two parts of this build merge.
    assert_ok(&run_in(
        &d,
        &["merge", "a.brpart", "b.brpart", "-o", "m.exr", "--quiet"],
        QUICK,
    ));
    // One part from "another build": refused, naming both builds.
    edit_header(&d.join("b.brpart"), |h| {
        h["build_id"] = "0123456789abcdef".into()
    });
    std::fs::remove_file(d.join("m.exr")).unwrap();
    let o = run_in(&d, &["merge", "a.brpart", "b.brpart", "-o", "m.exr"], QUICK);
    assert_error(&o, &["0123456789abcdef", &mine, "b.brpart"]);
    assert!(!d.join("m.exr").exists());

    // A checkpoint of another build is not resumed.
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--checkpoint",
            "0",
            "--spp",
            "2",
            "-o",
            "o.exr",
            "--quiet",
        ],
        QUICK,
    );
    assert_ok(&o);
    let ckpt = d.join("o.exr.checkpoint");
    let good = std::fs::read(&ckpt).unwrap();
    edit_header(&ckpt, |h| h["build_id"] = "fedcba9876543210".into());
    let o = run_in(
        &d,
        &["render", "s.toml", "--resume", "--spp", "4", "-o", "o.exr"],
        QUICK,
    );
    assert_error(&o, &["fedcba9876543210", &mine, "o.exr.checkpoint"]);

    // A file of the earlier format (version 1, no build identity): refused naming the version.
    let (format, mut h, raw) = open(&good);
    assert!(format >= 2, "the format records a build identity");
    std::fs::write(&ckpt, close_v1(&mut h, &raw)).unwrap();
    let o = run_in(
        &d,
        &["render", "s.toml", "--resume", "--spp", "4", "-o", "o.exr"],
        QUICK,
    );
    assert_error(&o, &["format version 1"]);
    let (_, mut h, raw) = open(&std::fs::read(d.join("a.brpart")).unwrap());
    std::fs::write(d.join("old.brpart"), close_v1(&mut h, &raw)).unwrap();
    let o = run_in(&d, &["merge", "old.brpart", "-o", "m.exr"], QUICK);
    assert_error(&o, &["format version 1", "old.brpart"]);
}

// ---- 5. --skip-existing and cut frames ----

#[test]
fn skip_existing_rerenders_a_frame_that_was_cut() {
    let d = slow_dir("skip");
    // Frame 1 is cut by the time limit (its first pass takes minutes): written, but partial.
    let o = render_sequence(&d, "1", &["--time-limit", "0.3"], 120);
    assert_ok(&o);
    let cut = read_exr(&d.join("f.0001.exr")).unwrap();
    assert_eq!(int_attr(&cut, "brume/spp"), Some(0));
    assert_eq!(int_attr(&cut, "brume/complete"), Some(0));
    // --skip-existing renders it again (fast settings now), and frame 2 too.
    let o = render_sequence(
        &d,
        "1-2",
        &["--skip-existing", "--set", "integrator.step=0.5"],
        120,
    );
    assert_ok(&o);
    assert!(
        !stdout(&o).contains("frame 1: f.0001.exr exists, skipped"),
        "{}",
        stdout(&o)
    );
    for f in ["f.0001.exr", "f.0002.exr"] {
        let img = read_exr(&d.join(f)).unwrap();
        assert_eq!(int_attr(&img, "brume/spp"), Some(4), "{f}");
        assert_eq!(int_attr(&img, "brume/complete"), Some(1), "{f}");
    }
    // Now both are complete: skipped.
    let o = render_sequence(&d, "1-2", &["--skip-existing"], QUICK);
    assert_ok(&o);
    assert!(
        stdout(&o).contains("0 of 2 frames rendered, 2 already written"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn ctrl_c_in_a_sequence_stops_it_and_skip_existing_renders_the_cut_frame_again() {
    let d = slow_dir("ctrlc");
    // Loading takes milliseconds, the first frame's pass many seconds.
    let o = run_interrupted(
        &d,
        &["render", "slow.toml", "--frames", "1-3", "-o", "f.####.exr"],
        Duration::from_secs(2),
        120,
        "sequence after Ctrl-C",
    );
    assert_ok(&o);
    assert!(stderr(&o).contains("stopped at frame 1"), "{}", stderr(&o));
    assert_eq!(
        int_attr(&read_exr(&d.join("f.0001.exr")).unwrap(), "brume/complete"),
        Some(0)
    );
    assert!(!d.join("f.0002.exr").exists(), "Ctrl-C ends the sequence");
    let o = render_sequence(
        &d,
        "1-3",
        &["--skip-existing", "--set", "integrator.step=0.5"],
        QUICK,
    );
    assert_ok(&o);
    assert!(
        stdout(&o).contains("3 of 3 frames rendered"),
        "{}",
        stdout(&o)
    );
    assert_frames_complete(&d, 3, 1);
}

// ---- 6. --time-limit in a sequence ----

#[test]
fn time_limit_applies_to_each_frame_of_a_sequence() {
    let d = slow_dir("tlseq");
    let o = render_sequence(&d, "1-3", &["--time-limit", "0.3"], 180);
    assert_ok(&o);
    assert!(
        stdout(&o).contains("3 of 3 frames rendered"),
        "{}",
        stdout(&o)
    );
    assert_frames_complete(&d, 3, 0);
    assert!(stderr(&o).contains("--time-limit"), "{}", stderr(&o));
}

// ---- 7. Path-guiding training under --time-limit ----

#[test]
fn guide_training_stops_at_the_time_limit_and_says_so() {
    let d = tmpdir("guide");
    // A dense, purely scattering box: each training path takes thousands of events, so the
    // 65,536 training paths take far longer than the time limit.
    std::fs::write(
        d.join("g.toml"),
        format!(
            "[render]\nspp = 4\n[integrator]\ntype = \"path\"\nguiding = true\nmax_depth = 3000\n{CAMERA}\
             [film]\nresolution = [8, 8]\n\
             [[light]]\ntype = \"environment\"\nradiance = 1.0\n\
             [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"box\", min = [-1, -1, -1], max = [1, 1, 1] }}\n\
             sigma_s = 40.0\nsigma_a = 0.0\n"
        ),
    )
    .unwrap();
    let o = run_in(
        &d,
        &["render", "g.toml", "--time-limit", "0.2", "-o", "o.exr"],
        120,
    );
    assert_ok(&o);
    let e = stderr(&o);
    assert!(e.contains("training the path guide"), "{e}");
    let img = read_exr(&d.join("o.exr")).unwrap();
    assert_eq!(int_attr(&img, "brume/spp"), Some(0));
    assert_eq!(int_attr(&img, "brume/complete"), Some(0));
    assert!(img.channel("R").unwrap().iter().all(|v| *v == 0.0));
}

// ---- 8. Merge of a part whose header claims a huge film ----

#[test]
fn merge_checks_a_part_before_allocating_its_film() {
    let d = tiny_dir("huge", 8);
    render_part(&d, 0, 4, "p.brpart", &[]);
    let good = std::fs::read(d.join("p.brpart")).unwrap();
    for size in [60000u32, 3000] {
        let claim = |h: &mut serde_json::Value| {
            h["width"] = size.into();
            h["height"] = size.into();
            h["window"] = serde_json::json!([0, 0, size, size]);
            h["frame_size"] = serde_json::json!([size, size]);
        };
        // Re-sealed: the payload is far too small for the claimed film.
        let (format, mut h, raw) = open(&good);
        claim(&mut h);
        std::fs::write(d.join("big.brpart"), close(format, &h, &raw)).unwrap();
        let o = run_in(&d, &["merge", "big.brpart", "-o", "m.exr"], QUICK);
        assert_error(&o, &["big.brpart", &format!("{size}×{size}")]);
        // Not re-sealed: refused as damaged.
        let mut bytes = close(format, &h, &raw);
        let n = bytes.len();
        bytes[n - 1] ^= 0x55;
        std::fs::write(d.join("bad.brpart"), &bytes).unwrap();
        let o = run_in(&d, &["merge", "bad.brpart", "-o", "m.exr"], QUICK);
        assert_error(&o, &["bad.brpart", "checksum"]);
        assert!(!d.join("m.exr").exists());
    }
    // A real part whose film does not fit --max-memory is refused before it is read.
    let o = run_in(
        &d,
        &["merge", "p.brpart", "-o", "m.exr", "--max-memory", "1K"],
        QUICK,
    );
    assert_error(&o, &["memory"]);
    assert!(!d.join("m.exr").exists());
    assert_ok(&run_in(
        &d,
        &[
            "merge",
            "p.brpart",
            "-o",
            "m.exr",
            "--max-memory",
            "64M",
            "--quiet",
        ],
        QUICK,
    ));
}

// ---- 9. render.seed beyond i64 ----

#[test]
fn seeds_up_to_u64_max_are_accepted_in_the_scene_and_from_set() {
    let d = tmpdir("seed");
    let max = "18446744073709551615";
    std::fs::write(
        d.join("s.toml"),
        tiny_scene(4, &format!("seed = \"{max}\"")),
    )
    .unwrap();
    let seed_of = |f: &str| match read_exr(&d.join(f)).unwrap().attribute("brume/seed") {
        Some(ExrMeta::Text(t)) => t.clone(),
        other => panic!("brume/seed: {other:?}"),
    };
    assert_ok(&run_in(
        &d,
        &["render", "s.toml", "-o", "a.exr", "--quiet"],
        QUICK,
    ));
    assert_eq!(seed_of("a.exr"), max);
    // The same seed from --set and from --seed gives the same image.
    std::fs::write(d.join("t.toml"), tiny_scene(4, "seed = 3")).unwrap();
    assert_ok(&run_in(
        &d,
        &[
            "render",
            "t.toml",
            "--set",
            &format!("render.seed={max}"),
            "-o",
            "b.exr",
            "--quiet",
        ],
        QUICK,
    ));
    assert_eq!(seed_of("b.exr"), max);
    assert_ok(&run_in(
        &d,
        &["render", "t.toml", "--seed", max, "-o", "c.exr", "--quiet"],
        QUICK,
    ));
    let px = |f: &str| read_exr(&d.join(f)).unwrap().channels;
    assert_eq!(px("b.exr"), px("c.exr"));
    assert_eq!(px("a.exr"), px("c.exr"));
    // An integer in i64's range still works; negative numbers, other strings and values past
    // u64::MAX are refused naming the key.
    assert_ok(&run_in(
        &d,
        &[
            "render",
            "t.toml",
            "--set",
            "render.seed=9223372036854775807",
            "-o",
            "e.exr",
            "--quiet",
        ],
        QUICK,
    ));
    assert_eq!(seed_of("e.exr"), "9223372036854775807");
    for bad in [
        "-1",
        "\"12x\"",
        "\"18446744073709551616\"",
        "18446744073709551616",
        "1.5",
    ] {
        let o = run_in(
            &d,
            &[
                "render",
                "t.toml",
                "--set",
                &format!("render.seed={bad}"),
                "-o",
                "f.exr",
            ],
            QUICK,
        );
        assert_error(&o, &["render.seed"]);
    }
    std::fs::write(d.join("n.toml"), tiny_scene(4, "seed = -5")).unwrap();
    let o = run_in(&d, &["render", "n.toml", "-o", "f.exr"], QUICK);
    assert_error(&o, &["render.seed", "n.toml"]);
}
