//! Hostile input and faults (issue 17): one regression test per class. Every run of the binary is
//! a child process killed after a bound, so a hang fails the test instead of stalling the suite.
//! The bounds are generous (a shared machine); they are hang detectors, not timing assertions.

mod common;
use brume::film::{read_exr, ExrMeta};
use common::child::{
    assert_error, assert_no_panic, bounded, brume, run_in, run_interrupted, stderr, tmpdir, QUICK,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

const CAMERA: &str =
    "[camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 40\n";

/// A tiny emission–absorption scene: one glowing sphere.
fn tiny_scene(emission: &str) -> String {
    format!(
        "[render]\nspp = 2\n[integrator]\ntype = \"emission_absorption\"\n{CAMERA}[film]\nresolution = [8, 8]\n\
         [[medium]]\ntype = \"homogeneous\"\nshape = {{ type = \"sphere\", center = [0, 0, 0], radius = 1 }}\n\
         sigma_a = 1.0\nemission = {emission}\n"
    )
}

/// A ray-marched scene whose single pass takes minutes (about 10⁶ samples per ray, no early
/// termination) but whose tiles take about a second each.
fn slow_scene() -> String {
    format!(
        "[render]\nspp = 4\n[integrator]\ntype = \"emission_absorption\"\nstep = 3e-5\nepsilon = 0\n{CAMERA}\
         [film]\nresolution = [128, 128]\n\
         [grids.g]\ntype = \"procedural\"\n\
         field = {{ type = \"gaussians\", blobs = [ {{ centre = [0, 0, 0], sigma = 0.55, weight = 1.0 }} ] }}\n\
         bake = {{ min = [-1.2, -1.2, -1.2], max = [1.2, 1.2, 1.2], resolution = [16, 16, 16] }}\n\
         [volume]\ngrid = \"g\"\n\
         transfer = {{ colormap = \"inferno\", range = [0.0, 1.0], opacity = [[0, 0.001], [1, 0.001]] }}\n"
    )
}

// ---- Crashes ----

#[test]
fn spp_at_the_u32_limit_renders_without_overflow() {
    let d = tmpdir("spp");
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--spp",
            "4294967295",
            "--time-limit",
            "1",
            "-o",
            "o.exr",
        ],
        QUICK,
    );
    assert_no_panic(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = read_exr(&d.join("o.exr")).unwrap();
    let Some(ExrMeta::Int(spp)) = img.attribute("brume/spp") else {
        panic!("no brume/spp")
    };
    assert!(*spp >= 1, "{spp}");
}

#[test]
fn blackbody_lookup_saturates_for_huge_temperatures() {
    let t = brume::medium::BlackbodyTable::new(false);
    let hot = t.get(40_000.0);
    for temp in [1.8e20, 1e21, 1e300, f64::MAX, f64::INFINITY] {
        assert_eq!(t.get(temp), hot, "T = {temp}");
    }
    assert_eq!(t.get(f64::NAN), brume::math::Rgb::ZERO);
}

#[test]
fn closed_stdout_exits_quietly() {
    let d = tmpdir("pipe");
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    // A pipe whose reader is gone before the render starts: the reading end is the stdin of a
    // process that has already exited (dropping the reader after the spawn raced the tiny
    // render's summary, which then went out before the pipe closed).
    let mut reader = brume()
        .arg("--version")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let pipe = reader.stdin.take().unwrap();
    assert!(reader.wait().unwrap().success());
    let child = brume()
        .args(["render", "s.toml", "-o", "o.exr"])
        .current_dir(&d)
        .stdout(Stdio::from(pipe))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = bounded(child, QUICK, "render with a closed stdout");
    assert_no_panic(&o);
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(141));
    assert!(d.join("o.exr").exists(), "the image is still written");
}

// ---- Hangs and unbounded work ----

#[test]
fn time_limit_cuts_a_slow_pass_and_writes_a_valid_image() {
    let d = tmpdir("tl");
    std::fs::write(d.join("slow.toml"), slow_scene()).unwrap();
    let o = run_in(
        &d,
        &["render", "slow.toml", "--time-limit", "1", "-o", "o.exr"],
        120,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("first pass, which was discarded"),
        "{}",
        stderr(&o)
    );
    let img = read_exr(&d.join("o.exr")).unwrap();
    assert_eq!(img.attribute("brume/spp"), Some(&ExrMeta::Int(0)));
    assert!(img.channel("R").unwrap().iter().all(|v| *v == 0.0));
}

#[test]
fn first_ctrl_c_cuts_a_slow_pass() {
    let d = tmpdir("int");
    std::fs::write(d.join("slow.toml"), slow_scene()).unwrap();
    // Loading the scene takes milliseconds; give the handler ample time to be installed.
    let o = run_interrupted(
        &d,
        &["render", "slow.toml", "-o", "o.exr"],
        Duration::from_secs(3),
        120,
        "render after Ctrl-C",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    assert!(read_exr(&d.join("o.exr")).is_ok());
}

#[test]
fn ray_march_step_beyond_the_sample_cap_is_refused() {
    let d = tmpdir("step");
    let s = slow_scene().replace("step = 3e-5", "step = 1e-9");
    std::fs::write(d.join("s.toml"), s).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr"], QUICK);
    assert_error(&o, "key `integrator.step`");
    assert!(stderr(&o).contains("use step ≥"), "{}", stderr(&o));
}

#[test]
fn pbrt_include_fan_out_is_bounded() {
    // 31 files, each including the next twice: within the nesting depth, 2³¹ parses.
    let d = tmpdir("inc");
    for i in 0..31 {
        let body = if i == 30 {
            "# leaf\n".to_string()
        } else {
            format!("Include \"f{}.pbrt\"\nInclude \"f{}.pbrt\"\n", i + 1, i + 1)
        };
        std::fs::write(d.join(format!("f{i}.pbrt")), body).unwrap();
    }
    std::fs::write(
        d.join("s.pbrt"),
        "Film \"rgb\" \"integer xresolution\" [4] \"integer yresolution\" [4]\n\
         Camera \"perspective\"\nWorldBegin\nInclude \"f0.pbrt\"\n",
    )
    .unwrap();
    let o = run_in(&d, &["render", "s.pbrt", "-o", "o.exr"], QUICK);
    assert_error(&o, "includes in one scene");
}

#[test]
fn devices_and_fifos_are_not_read_as_inputs() {
    let d = tmpdir("fifo");
    let made = Command::new("mkfifo").arg(d.join("pipe.raw")).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    std::fs::write(
        d.join("v.nhdr"),
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nendian: little\n\
         data file: pipe.raw\n\n",
    )
    .unwrap();
    let o = run_in(&d, &["info", "v.nhdr"], QUICK);
    assert_error(&o, "not a regular file");
    // A transfer function naming a device.
    let s = slow_scene().replace(
        "transfer = { colormap = \"inferno\", range = [0.0, 1.0], opacity = [[0, 0.001], [1, 0.001]] }",
        "transfer = { file = \"/dev/zero\" }",
    );
    std::fs::write(d.join("tf.toml"), s).unwrap();
    let o = run_in(&d, &["render", "tf.toml", "-o", "o.exr"], QUICK);
    assert_error(&o, "not a regular file");
    // The scene itself.
    let o = run_in(&d, &["render", "/dev/zero", "-o", "o.exr"], QUICK);
    assert_error(&o, "not a regular file");
}

/// `bytes` with `extra` zero bytes appended (a hole where the file system allows).
fn write_with_trailing(path: &Path, bytes: &[u8], extra: u64) {
    std::fs::write(path, bytes).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    f.set_len(bytes.len() as u64 + extra).unwrap();
}

#[test]
fn nrrd_data_is_read_only_as_far_as_the_header_implies() {
    use brume::grid::budget::MemoryBudget;
    use brume::grid::nrrd::load_checked;
    use brume::grid::policy::ValuePolicy;
    use brume::grid::Storage;
    use std::io::Write;
    let d = tmpdir("nrrd-len");
    // 4³ uchar voxels 1..=64, then 64 MiB that no header asks for, under a 4 MiB budget: the
    // budget is checked against what is read, which is only the header and the 64 voxels.
    let extra = 64u64 << 20;
    let values: Vec<u8> = (1..=64).collect();
    let header = |encoding: &str, more: &str| {
        format!("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: {encoding}\n{more}")
    };
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(&values).unwrap();
    let gz = gz.finish().unwrap();
    let ascii: String = values.iter().map(|v| format!("{v}\n")).collect();
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "raw.nrrd",
            [header("raw", "\n").as_bytes(), &values].concat(),
        ),
        ("gzip.nrrd", [header("gzip", "\n").as_bytes(), &gz].concat()),
        (
            "ascii.nrrd",
            [
                header("ascii", "line skip: 1\n\n").as_bytes(),
                b"# a comment line\n",
                ascii.as_bytes(),
            ]
            .concat(),
        ),
    ];
    for (name, bytes) in &mut cases {
        write_with_trailing(&d.join(*name), bytes, extra);
    }
    // Detached: the data file has the trailing bytes.
    std::fs::write(d.join("v.nhdr"), header("raw", "data file: v.raw\n\n")).unwrap();
    write_with_trailing(&d.join("v.raw"), &values, extra);
    // `byte skip: -1`: the data is the file's last bytes, after a long gap that is never read.
    let p = d.join("end.nrrd");
    write_with_trailing(&p, header("raw", "byte skip: -1\n\n").as_bytes(), extra);
    let mut f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
    f.write_all(&values).unwrap();
    drop(f);
    for name in ["raw.nrrd", "gzip.nrrd", "ascii.nrrd", "v.nhdr", "end.nrrd"] {
        let mut budget = MemoryBudget::new(4 << 20);
        let g = load_checked(
            &d.join(name),
            "v",
            Storage::F32,
            ValuePolicy::ANY,
            "data",
            &mut budget,
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .grid;
        // Voxel (1, 2, 3) is sample 1 + 4·(2 + 4·3) = 57, value 58.
        let v = g.sample_index(glam::DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(v, 58.0, "{name}");
        assert_eq!(
            g.sample_index(glam::DVec3::new(3.0, 3.0, 3.0)),
            64.0,
            "{name}"
        );
    }
    // A header that never ends is not read past its limit.
    let mut endless = header("raw", "").into_bytes();
    endless.resize(3 << 20, b'#');
    std::fs::write(d.join("endless.nrrd"), &endless).unwrap();
    let e = match load_checked(
        &d.join("endless.nrrd"),
        "v",
        Storage::F32,
        ValuePolicy::ANY,
        "data",
        &mut MemoryBudget::new(64 << 20),
    ) {
        Ok(_) => panic!("a header without an end is read"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("endless.nrrd") && e.contains("the header does not end"),
        "{e}"
    );
}

#[test]
fn absurd_thread_counts_are_clamped() {
    let d = tmpdir("threads");
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--threads",
            "100000",
            "-o",
            "o.exr",
            "--quiet",
        ],
        QUICK,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("note: --threads 100000: using"),
        "{}",
        stderr(&o)
    );
}

// ---- Silent wrong results ----

#[test]
fn radiance_beyond_the_film_range_is_warned_and_counted() {
    // The film's exact fixed-point sums hold up to ~7e19: a radiance of 1e39 saturates them
    // (counted and warned); the EXR stays finite instead of silently holding +inf.
    let d = tmpdir("inf");
    std::fs::write(d.join("s.toml"), tiny_scene("1e39")).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = read_exr(&d.join("o.exr")).unwrap();
    let r = img.channel("R").unwrap();
    assert!(r.iter().all(|v| v.is_finite()));
    assert!(r.iter().any(|v| *v > 1e19), "nothing near the range's edge");
    assert!(
        stderr(&o).contains("sums saturated the film's range"),
        "{}",
        stderr(&o)
    );
    let e = stderr(&o);
    let count: u64 = e
        .split("warning: ")
        .find(|w| w.contains("sums saturated the film's range"))
        .and_then(|w| w.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no saturation warning: {e}"));
    assert!(count > 0, "{e}");
}

#[test]
fn output_format_must_match_its_extension() {
    let d = tmpdir("ext");
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "x.png"], QUICK);
    assert_error(&o, "must end in .exr");
    let o = run_in(
        &d,
        &["render", "s.toml", "-o", "x.exr", "--preview", "x.exr"],
        QUICK,
    );
    assert_error(&o, "must end in .png");
    assert!(!d.join("x.exr").exists() && !d.join("x.png").exists());
}

// ---- Lost work ----

#[test]
fn an_output_that_is_an_input_is_refused_before_rendering() {
    let d = tmpdir("clobber");
    // An environment map is an EXR input: `-o` naming it would overwrite it.
    let map = brume::film::ExrImage {
        width: 2,
        height: 1,
        channels: ["R", "G", "B"]
            .iter()
            .map(|c| (c.to_string(), vec![0.5f32; 2]))
            .collect(),
        attributes: Vec::new(),
    };
    brume::film::write_exr(&map, &d.join("sky.exr")).unwrap();
    let before = std::fs::read(d.join("sky.exr")).unwrap();
    let scene = format!(
        "{}[[light]]\ntype = \"environment\"\nmap = \"sky.exr\"\n",
        tiny_scene("1.0").replace("\"emission_absorption\"", "\"path\"")
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    for out in ["sky.exr", "./sky.exr", "../$D/sky.exr"] {
        let out = out.replace("$D", d.file_name().unwrap().to_str().unwrap());
        let o = run_in(&d, &["render", "s.toml", "-o", &out], QUICK);
        assert_error(&o, "is an input of the scene");
    }
    assert_eq!(std::fs::read(d.join("sky.exr")).unwrap(), before);
    // The scene file itself, as a PNG-named preview cannot be: its extension is refused first.
    let o = run_in(&d, &["render", "s.toml", "--preview", "s.toml"], QUICK);
    assert_error(&o, "must end in .png");
}

#[test]
fn scene_name_with_a_path_separator_is_refused() {
    let d = tmpdir("name");
    for name in ["../x", "a/b", "/abs"] {
        std::fs::write(
            d.join("s.toml"),
            format!("name = \"{name}\"\n{}", tiny_scene("1.0")),
        )
        .unwrap();
        let o = run_in(&d, &["render", "s.toml"], QUICK);
        assert_error(&o, "key `name`");
    }
}

#[test]
fn unwritable_outputs_are_found_before_rendering() {
    let d = tmpdir("unwritable");
    std::fs::write(d.join("slow.toml"), slow_scene()).unwrap();
    std::fs::create_dir_all(d.join("folder.exr")).unwrap();
    // The slow scene would take minutes: an error at once shows the check comes first.
    let o = run_in(&d, &["render", "slow.toml", "-o", "folder.exr"], QUICK);
    assert_error(&o, "is a folder");
    std::fs::write(d.join("file"), "").unwrap();
    let o = run_in(&d, &["render", "slow.toml", "-o", "file/o.exr"], QUICK);
    assert_error(&o, "is not a folder");
    // A folder nobody may write in. Permissions do not stop root, an immutable folder
    // (`chattr +i`) does; skipped where that cannot be set.
    let ro = d.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    match ImmutableDir::new(&ro) {
        Err(why) => eprintln!("skipped the read-only folder case: {why}"),
        Ok(_guard) => {
            let o = run_in(&d, &["render", "slow.toml", "-o", "ro/o.exr"], QUICK);
            assert_error(&o, "cannot write in ro");
            assert!(!ro.join("o.exr").exists());
        }
    }
}

/// A folder made immutable (`chattr +i`) for as long as the guard lives.
struct ImmutableDir(PathBuf);

impl ImmutableDir {
    /// Why not, when `chattr` is missing or fails, or writing in the folder still works.
    fn new(dir: &Path) -> Result<ImmutableDir, String> {
        let out = Command::new("chattr")
            .arg("+i")
            .arg(dir)
            .output()
            .map_err(|e| format!("chattr: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "chattr +i failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        let guard = ImmutableDir(dir.to_path_buf());
        match std::fs::write(dir.join("probe"), "") {
            Ok(()) => Err("the folder is still writable after chattr +i".into()),
            Err(_) => Ok(guard),
        }
    }
}

impl Drop for ImmutableDir {
    fn drop(&mut self) {
        let _ = Command::new("chattr").arg("-i").arg(&self.0).output();
    }
}

#[test]
fn outputs_are_relative_to_the_current_folder() {
    let d = tmpdir("rel");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let scene = tiny_scene("1.0").replace(
        "[render]\n",
        "[render]\noutput = \"o.exr\"\npreview = \"o.png\"\n",
    );
    std::fs::write(d.join("sub/s.toml"), scene).unwrap();
    let o = run_in(&d, &["render", "sub/s.toml", "--quiet"], QUICK);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("o.exr").exists() && d.join("o.png").exists());
    assert!(!d.join("sub/o.exr").exists());
    // With -o, the scene's preview is not written unless --preview asks.
    std::fs::remove_file(d.join("o.png")).unwrap();
    let o = run_in(
        &d,
        &["render", "sub/s.toml", "-o", "p.exr", "--quiet"],
        QUICK,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("p.exr").exists() && !d.join("o.png").exists());
}

// ---- Valid files refused ----

/// A `.vdb` header with one file-level string metadata entry of `meta_len` bytes and `grids`
/// empty grid descriptors (enough for `VdbFile::open`, which reads no grid data).
fn vdb_bytes(meta_len: usize, grids: usize) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend([0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0]);
    b.extend(224u32.to_le_bytes());
    b.extend(10u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.push(1);
    b.extend([b'0'; 36]);
    let string = |b: &mut Vec<u8>, s: &[u8]| {
        b.extend((s.len() as u32).to_le_bytes());
        b.extend(s);
    };
    b.extend(1u32.to_le_bytes());
    string(&mut b, b"note");
    string(&mut b, b"string");
    string(&mut b, &vec![b'x'; meta_len]);
    b.extend((grids as i32).to_le_bytes());
    for i in 0..grids {
        string(&mut b, format!("g{i}").as_bytes());
        string(&mut b, b"Tree_float_5_4_3");
        string(&mut b, b"");
        let pos = (b.len() + 24) as i64;
        for _ in 0..3 {
            b.extend(pos.to_le_bytes());
        }
    }
    b
}

#[test]
fn large_vdb_metadata_and_many_grids_are_read() {
    let d = tmpdir("vdbmeta");
    let p = d.join("big_meta.vdb");
    std::fs::write(&p, vdb_bytes(100_000, 1)).unwrap();
    let f = brume::vdb::VdbFile::open(&p).unwrap();
    assert_eq!(f.grids().len(), 1);
    let p = d.join("many.vdb");
    std::fs::write(&p, vdb_bytes(4, 5000)).unwrap();
    let f = brume::vdb::VdbFile::open(&p).unwrap();
    assert_eq!(f.grids().len(), 5000);
    // A count that the file cannot hold is still refused.
    let mut b = vdb_bytes(4, 3);
    let at = b.len() - 3 * (4 + 2 + 4 + 16 + 4 + 24) - 4;
    b[at..at + 4].copy_from_slice(&100_000i32.to_le_bytes());
    std::fs::write(&p, b).unwrap();
    let e = match brume::vdb::VdbFile::open(&p) {
        Ok(_) => panic!("an impossible grid count was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("grid count 100000 is impossible"), "{e}");
}

// ---- Friction ----

#[test]
fn slicing_an_empty_grid_names_the_grid() {
    let d = tmpdir("empty");
    // 4³ zeros: every brick is background, so the grid has no active voxels.
    let mut bytes =
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n".to_vec();
    bytes.resize(bytes.len() + 64, 0);
    std::fs::write(d.join("empty.nrrd"), bytes).unwrap();
    // Without --index the middle plane cannot be chosen.
    let o = run_in(
        &d,
        &["slice", "empty.nrrd", "--grid", "flame", "-o", "s.png"],
        QUICK,
    );
    assert_error(
        &o,
        "empty.nrrd: grid `flame` is empty (no active voxels): give --index",
    );
    // With one, the slice itself says which grid is empty.
    let o = run_in(
        &d,
        &[
            "slice",
            "empty.nrrd",
            "--grid",
            "flame",
            "--index",
            "0",
            "-o",
            "s.png",
        ],
        QUICK,
    );
    assert_error(&o, "grid `flame` is empty");
    assert!(!d.join("s.png").exists());
    // The same grid in a scene file, named by its table.
    std::fs::write(
        d.join("s.toml"),
        "[camera]\ntype = \"perspective\"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n\
         [grids.smoke]\ntype = \"nrrd\"\nfile = \"empty.nrrd\"\n",
    )
    .unwrap();
    let o = run_in(&d, &["slice", "s.toml", "-o", "s.png"], QUICK);
    assert_error(
        &o,
        "s.toml: grid `smoke` is empty (no active voxels): give --index",
    );
}

#[test]
fn missing_grid_file_names_the_key_and_line_and_says_the_os_error_once() {
    let d = tmpdir("missing");
    let scene = format!(
        "{CAMERA}[grids.smoke]\ntype = \"vdb\"\nfile = \"nope.vdb\"\n\
         [[medium]]\ntype = \"grid\"\ndensity = \"smoke\"\nsigma_a = 1\nsigma_s = 0\n"
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr"], QUICK);
    assert_error(&o, "s.toml:8: key `grids.smoke.file`");
    assert_eq!(stderr(&o).matches("os error").count(), 1, "{}", stderr(&o));
    let o = run_in(&d, &["render", "absent.toml"], QUICK);
    assert_eq!(stderr(&o).matches("os error").count(), 1, "{}", stderr(&o));
}

#[test]
fn fixed_length_arrays_refuse_extra_elements() {
    let d = tmpdir("res");
    std::fs::write(
        d.join("s.toml"),
        tiny_scene("1.0").replace("[8, 8]", "[480, 320, 3]"),
    )
    .unwrap();
    let o = run_in(&d, &["render", "s.toml"], QUICK);
    assert_error(
        &o,
        "key `film.resolution`: expected an array of 2 elements, got 3",
    );
    // Every other fixed-size array too, in tagged tables and inline tables: file, line and key.
    let scene = tiny_scene("1.0").replace("position = [0, 0, 4]", "position = [0, 0, 4, 9]");
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = run_in(&d, &["render", "s.toml"], QUICK);
    assert_error(
        &o,
        "s.toml:7: key `camera.position`: expected an array of 3 elements, got 4",
    );
    let scene = tiny_scene("1.0").replace("center = [0, 0, 0]", "center = [0, 0]");
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = run_in(&d, &["render", "s.toml"], QUICK);
    assert_error(
        &o,
        "s.toml:14: key `medium[0].shape.center`: expected an array of 3 elements, got 2",
    );
    // And the rows of a transfer-function file.
    std::fs::write(
        d.join("s.toml"),
        slow_scene().replace(
            "transfer = { colormap = \"inferno\", range = [0.0, 1.0], opacity = [[0, 0.001], [1, 0.001]] }",
            "transfer = { file = \"tf.toml\" }",
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("tf.toml"),
        "points = [\n  [0, 0, 0, 0, 0],\n  [1, 1, 1, 1, 1, 7],\n]\n",
    )
    .unwrap();
    let o = run_in(&d, &["render", "s.toml"], QUICK);
    assert_error(
        &o,
        "tf.toml:3: key `points[1]`: expected an array of 5 elements, got 6",
    );
}

/// A whole `.vdb` file with one float grid `g` whose only content is an active root tile
/// (4096³ voxels) of value 1 at `origin`, under the transform map `map` (its type name and its
/// f64 fields in file order).
fn vdb_with_root_tile(origin: [i32; 3], map: (&str, &[f64])) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend([0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0]);
    b.extend(224u32.to_le_bytes());
    b.extend(10u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.push(1);
    b.extend([b'0'; 36]);
    let string = |b: &mut Vec<u8>, s: &[u8]| {
        b.extend((s.len() as u32).to_le_bytes());
        b.extend(s);
    };
    b.extend(0u32.to_le_bytes()); // file metadata count
    b.extend(1i32.to_le_bytes()); // grid count
    string(&mut b, b"g");
    string(&mut b, b"Tree_float_5_4_3");
    string(&mut b, b"");
    let mut record = Vec::new();
    record.extend(0u32.to_le_bytes()); // compression flags
    record.extend(0u32.to_le_bytes()); // grid metadata count
    string(&mut record, map.0.as_bytes());
    for v in map.1 {
        record.extend(v.to_le_bytes());
    }
    record.extend(1i32.to_le_bytes()); // buffer count
    record.extend(0f32.to_le_bytes()); // background
    record.extend(1u32.to_le_bytes()); // root tiles
    record.extend(0u32.to_le_bytes()); // root children
    for o in origin {
        record.extend(o.to_le_bytes());
    }
    record.extend(1f32.to_le_bytes());
    record.push(1);
    let grid_pos = (b.len() + 24) as i64;
    let end = grid_pos + record.len() as i64;
    for p in [grid_pos, end, end] {
        b.extend(p.to_le_bytes());
    }
    b.extend(record);
    b
}

const UNIT_SCALE: (&str, &[f64]) = (
    "UniformScaleMap",
    &[
        1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5,
    ],
);

#[test]
fn vdb_content_beyond_the_addressable_index_range_is_refused() {
    let d = tmpdir("vdbfar");
    let p = d.join("g.vdb");
    // Near the origin the tile loads and reads 1.
    std::fs::write(&p, vdb_with_root_tile([0, 0, 0], UNIT_SCALE)).unwrap();
    let g = brume::vdb::load_grid(&p, "g", brume::grid::Storage::F32).unwrap();
    assert_eq!(g.value(glam::IVec3::new(1, 2, 3)), 1.0);
    // At |i| ≥ 1e9 (OpenVDB allows it) it would read as background: refused, on either side and
    // for a tile that only straddles the limit.
    for origin in [
        [1_000_001_536, 0, 0],
        [0, -1_000_001_536, 0],
        [0, 0, 999_997_440],
    ] {
        std::fs::write(&p, vdb_with_root_tile(origin, UNIT_SCALE)).unwrap();
        let e = brume::vdb::load_grid(&p, "g", brume::grid::Storage::F32)
            .err()
            .unwrap_or_else(|| panic!("{origin:?} was accepted"))
            .to_string();
        assert!(
            e.contains("beyond the index range") && e.contains("grid 'g'"),
            "{e}"
        );
    }
}

#[test]
fn grid_translated_too_far_to_tell_voxels_apart_is_refused() {
    let d = tmpdir("vdbshift");
    let p = d.join("g.vdb");
    let map = |t: f64| ("TranslationMap", vec![t, 0.0, 0.0]);
    // 1e6 voxels of size 1 from the origin: fine.
    let (name, fields) = map(1e6);
    std::fs::write(&p, vdb_with_root_tile([0, 0, 0], (name, &fields))).unwrap();
    let g = brume::vdb::load_grid(&p, "g", brume::grid::Storage::F32).unwrap();
    assert!(g.world_bbox().max.x > g.world_bbox().min.x);
    // 1e17: neighbouring voxels share a world position; the extent would collapse to zero.
    let (name, fields) = map(1e17);
    std::fs::write(&p, vdb_with_root_tile([0, 0, 0], (name, &fields))).unwrap();
    let e = brume::vdb::load_grid(&p, "g", brume::grid::Storage::F32)
        .map(|_| ())
        .map_err(|e| e.to_string())
        .err()
        .unwrap_or_else(|| panic!("a grid translated by 1e17 was accepted"));
    assert!(e.contains("too coarse to tell voxels apart"), "{e}");
}

#[test]
fn an_emission_grid_that_emits_nothing_is_warned_about() {
    let d = tmpdir("nofire");
    let scene = |weight: f64, cutoff: f64| {
        format!(
            "[render]\nspp = 1\n{CAMERA}[film]\nresolution = [4, 4]\n\
             [grids.smoke]\ntype = \"procedural\"\n\
             field = {{ type = \"gaussians\", blobs = [ {{ centre = [0, 0, 0], sigma = 0.3, weight = 1.0 }} ] }}\n\
             bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [8, 8, 8] }}\n\
             [grids.flame]\ntype = \"procedural\"\n\
             field = {{ type = \"gaussians\", blobs = [ {{ centre = [0, 0, 0], sigma = 0.3, weight = {weight} }} ] }}\n\
             bake = {{ min = [-1, -1, -1], max = [1, 1, 1], resolution = [8, 8, 8] }}\n\
             [[medium]]\ntype = \"grid\"\ndensity = \"smoke\"\nsigma_a = 1\nsigma_s = 0\n\
             emission = {{ type = \"blackbody\", temperature = \"flame\", cutoff = {cutoff} }}\n"
        )
    };
    let warned = |o: &Output| {
        stderr(o)
            .contains("key `medium[0].emission.temperature`: grid `flame` has no value that emits")
    };
    // A frame without fire: all zero.
    std::fs::write(d.join("s.toml"), scene(0.0, 0.0)).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
    assert!(o.status.success() && warned(&o), "{}", stderr(&o));
    // Fire, but all of it below the cutoff.
    std::fs::write(d.join("s.toml"), scene(900.0, 1000.0)).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
    assert!(o.status.success() && warned(&o), "{}", stderr(&o));
    // Fire above the cutoff: no warning.
    std::fs::write(d.join("s.toml"), scene(1500.0, 1000.0)).unwrap();
    let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
    assert!(o.status.success() && !warned(&o), "{}", stderr(&o));
    // The same for an emission grid (`emission = { type = "grid" }`): nothing above 0 emits.
    let grid_scene = |weight: f64| {
        scene(weight, 0.0).replace(
            "{ type = \"blackbody\", temperature = \"flame\", cutoff = 0 }",
            "{ type = \"grid\", grid = \"flame\", scale = 2 }",
        )
    };
    assert!(grid_scene(0.0).contains("type = \"grid\", grid = \"flame\""));
    let warned = |o: &Output| {
        stderr(o).contains(
            "key `medium[0].emission.grid`: grid `flame` has no value that emits (none above 0)",
        )
    };
    for (weight, warns) in [(0.0, true), (1.0, false)] {
        std::fs::write(d.join("s.toml"), grid_scene(weight)).unwrap();
        let o = run_in(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"], QUICK);
        assert!(
            o.status.success() && warned(&o) == warns,
            "weight {weight}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn target_error_alone_is_not_capped_by_the_scene_spp() {
    let d = tmpdir("target");
    // The scene asks for 2 spp; the target needs at least 2·BATCHES = 16 before it is judged.
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    let o = run_in(
        &d,
        &[
            "render",
            "s.toml",
            "--target-error",
            "0.05",
            "--time-limit",
            "30",
            "-o",
            "o.exr",
        ],
        QUICK,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = read_exr(&d.join("o.exr")).unwrap();
    let Some(ExrMeta::Int(spp)) = img.attribute("brume/spp") else {
        panic!("no brume/spp")
    };
    assert!(*spp >= 16, "stopped at {spp} spp");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("(target 0.05 reached over those pixels)"),
        "{out}"
    );
}

fn checkpoint_done(path: &Path) -> u32 {
    brume::film::read_checkpoint(path).unwrap().1.done
}

#[test]
fn resuming_keeps_checkpointing_and_a_finished_render_continues_to_more_samples() {
    let d = tmpdir("resume");
    std::fs::write(d.join("s.toml"), tiny_scene("1.0")).unwrap();
    let ckpt = d.join("o.exr.checkpoint");
    // Stopped by the time limit, with a checkpoint.
    let common = [
        "render",
        "s.toml",
        "-o",
        "o.exr",
        "--quiet",
        "--spp",
        "100000000",
    ];
    let o = run_in(
        &d,
        &[&common[..], &["--checkpoint", "1000", "--time-limit", "1"]].concat(),
        QUICK,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let first = checkpoint_done(&ckpt);
    // Resumed without --checkpoint and stopped again: the checkpoint moves on.
    let o = run_in(
        &d,
        &[&common[..], &["--resume", "--time-limit", "1"]].concat(),
        QUICK,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let second = checkpoint_done(&ckpt);
    assert!(second > first, "{first} → {second}");

    // A finished render keeps its checkpoint and continues to a higher --spp.
    let run = |extra: &[&str]| {
        run_in(
            &d,
            &[&["render", "s.toml", "-o", "f.exr"][..], extra].concat(),
            QUICK,
        )
    };
    let o = run(&["--spp", "4", "--checkpoint", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f_ckpt = d.join("f.exr.checkpoint");
    assert_eq!(checkpoint_done(&f_ckpt), 4);
    let o = run(&["--spp", "2", "--resume"]);
    assert_error(&o, "the checkpoint already holds 4 spp, more than --spp 2");
    let o = run(&["--spp", "8", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("continuing a 4-spp render to 8 spp"),
        "{}",
        stderr(&o)
    );
    let img = read_exr(&d.join("f.exr")).unwrap();
    assert_eq!(img.attribute("brume/spp"), Some(&ExrMeta::Int(8)));
    assert_eq!(checkpoint_done(&f_ckpt), 8);
}

/// The box [0, 1]×[0, 2]×[0, 3] as six bilinear patches with outward normals.
fn box_patches() -> String {
    [
        "0 0 0  0 0 3  0 2 0  0 2 3",
        "1 0 0  1 2 0  1 0 3  1 2 3",
        "0 0 0  1 0 0  0 0 3  1 0 3",
        "0 2 0  0 2 3  1 2 0  1 2 3",
        "0 0 0  0 2 0  1 0 0  1 2 0",
        "0 0 3  1 0 3  0 2 3  1 2 3",
    ]
    .iter()
    .map(|p| format!("Shape \"bilinearmesh\" \"point3 P\" [{p}]"))
    .collect::<Vec<_>>()
    .join("\n")
}

fn pbrt_grid_scene(medium: &str, shape: &str) -> String {
    format!(
        "Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4\n\
         LookAt 0.5 1 -6  0.5 1 1.5  0 1 0\nCamera \"perspective\" \"float fov\" 40\nWorldBegin\n\
         {medium}\nAttributeBegin\nMediumInterface \"g\" \"\"\nMaterial \"interface\"\n{shape}\nAttributeEnd\n"
    )
}

#[test]
fn pbrt_grid_media_live_inside_their_interface_shape() {
    let d = tmpdir("pbrtclip");
    let p = d.join("s.pbrt");
    let load = |text: String, lenient: bool| {
        std::fs::write(&p, text).unwrap();
        brume::scene::Scene::load_pbrt(&p, lenient)
    };
    // An rgbgrid padded by a quarter beyond its box shape: clipped to the box, as pbrt-v4 does.
    let rgb =
        "MakeNamedMedium \"g\" \"string type\" \"rgbgrid\" \"integer nx\" 2 \"integer ny\" 2 \
               \"integer nz\" 2 \"point3 p0\" [-0.25 -0.25 -0.25] \"point3 p1\" [1.25 2.25 3.25] \
               \"rgb sigma_a\" [1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1]";
    let loaded = load(pbrt_grid_scene(rgb, &box_patches()), false).unwrap();
    let brume::medium::Medium::RgbGrid(m) = &loaded.scene.media[0] else {
        panic!("not an rgbgrid")
    };
    let sigma = |x: f64, y: f64, z: f64| m.coefficients(glam::DVec3::new(x, y, z)).0.x;
    assert!(sigma(0.5, 1.0, 1.5) > 0.0);
    assert!(sigma(0.02, 1.98, 2.98) > 0.0);
    for outside in [
        (-0.1, 1.0, 1.5),
        (0.5, 2.1, 1.5),
        (0.5, 1.0, 3.1),
        (1.1, -0.1, 3.2),
    ] {
        assert_eq!(sigma(outside.0, outside.1, outside.2), 0.0, "{outside:?}");
    }
    // A uniformgrid beyond its box: clipped to the box too (tests/pbrt_clip.rs has the rest).
    let uni =
        "MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" 2 \"integer ny\" 2 \
               \"integer nz\" 2 \"point3 p0\" [-0.25 -0.25 -0.25] \"point3 p1\" [1.25 2.25 3.25] \
               \"float density\" [1 1 1 1 1 1 1 1]";
    let loaded = load(pbrt_grid_scene(uni, &box_patches()), false).unwrap();
    let m = &loaded.scene.media[0];
    let sigma = |x: f64, y: f64, z: f64| m.properties(glam::DVec3::new(x, y, z)).sigma_s.x;
    assert!(sigma(0.5, 1.0, 1.5) > 0.0);
    assert_eq!(sigma(-0.1, 1.0, 1.5), 0.0);
    // Inside its shape (a sphere around the box) it is accepted as before.
    let sphere = "Translate 0.5 1 1.5\nShape \"sphere\" \"float radius\" 2";
    let inside = uni
        .replace("-0.25 -0.25 -0.25", "0 0 0")
        .replace("1.25 2.25 3.25", "1 2 3");
    load(pbrt_grid_scene(&inside, sphere), false).unwrap();
    // Beyond a sphere: clipped to it.
    load(
        pbrt_grid_scene(&inside, &sphere.replace("radius\" 2", "radius\" 1.5")),
        false,
    )
    .unwrap();
}
