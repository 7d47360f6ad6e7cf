//! The memory budget: a grid (or film) whose estimated size does not fit is refused before it is
//! allocated, with an error naming it, the estimate and the budget; a budget equal to the
//! estimate succeeds and one byte less fails; grids of a scene share one budget; the CLI's
//! `--max-memory` exits non-zero with the message.

mod common;
use common::files::temp_dir;

use brume::grid::budget::{parse_size, MemoryBudget};
use brume::grid::policy::ValuePolicy;
use brume::grid::raw::{RawDesc, ScalarKind};
use brume::grid::Storage;
use brume::scene::{load_str_with, LoadOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

fn policy_data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/policy")
        .join(name)
}

fn scene_with(source: &str, resolution: [u32; 2]) -> String {
    format!(
        r#"
[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 30
[film]
resolution = [{}, {}]
[grids.density]
{source}
[[medium]]
type = "grid"
density = "density"
sigma_s = 1
"#,
        resolution[0], resolution[1]
    )
}

fn load_err(dir: &Path, text: &str, budget: &str) -> String {
    let opts = LoadOptions {
        max_memory: Some(parse_size(budget).unwrap()),
        sanitize: false,
    };
    match load_str_with(text, &dir.join("scene.toml"), &opts) {
        Ok(_) => panic!("loaded within {budget}"),
        Err(e) => e.to_string(),
    }
}

/// `brume render SCENE --spp 1 --max-memory BUDGET -o OUT`, quietly.
fn render_within(scene: &Path, out: &Path, budget: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_brume"))
        .args([
            "render",
            "--quiet",
            "--spp",
            "1",
            "--max-memory",
            budget,
            "-o",
        ])
        .arg(out)
        .arg(scene)
        .output()
        .unwrap()
}

fn raw(path: &Path, dims: [usize; 3]) -> RawDesc {
    RawDesc {
        path: path.to_path_buf(),
        dims,
        kind: ScalarKind::U8,
        endian: Default::default(),
        spacing: [1.0; 3],
        origin: [0.0; 3],
        header_bytes: 0,
    }
}

#[test]
fn raw_claiming_more_than_the_budget_fails_before_reading() {
    let dir = temp_dir("raw-claim");
    std::fs::write(dir.join("tiny.raw"), [1u8; 8]).unwrap();
    // 1 GiB of u8 claimed by a file of 8 bytes: the budget refuses it before the size check.
    let src = "type = \"raw\"\nfile = \"tiny.raw\"\ndims = [1024, 1024, 1024]\nkind = \"u8\"";
    let e = load_err(&dir, &scene_with(src, [4, 4]), "64M");
    for want in [
        "grid `density`",
        "tiny.raw",
        "needs an estimated 1.00 GiB",
        "more than the memory budget of 64.00 MiB",
    ] {
        assert!(e.contains(want), "missing `{want}` in: {e}");
    }
}

#[test]
fn nrrd_header_claiming_more_than_the_budget_fails_before_decoding() {
    let dir = temp_dir("nrrd-claim");
    std::fs::write(
        dir.join("big.nrrd"),
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 1024 1024 1024\nencoding: gzip\n\ngarbage",
    )
    .unwrap();
    let e = load_err(
        &dir,
        &scene_with("type = \"nrrd\"\nfile = \"big.nrrd\"", [4, 4]),
        "1G",
    );
    assert!(
        e.contains("big.nrrd") && e.contains("needs an estimated 4.00 GiB"),
        "{e}"
    );
}

#[test]
fn raw_budget_equal_to_the_estimate_succeeds_one_byte_less_fails_and_is_shared() {
    let dir = temp_dir("raw-exact");
    let p = dir.join("d.raw");
    let data: Vec<u8> = (0..32 * 32 * 32).map(|i| (i % 251) as u8 + 1).collect();
    std::fs::write(&p, &data).unwrap();
    let d = raw(&p, [32, 32, 32]);
    let load = |budget: &mut MemoryBudget| {
        d.load_checked("d", Storage::F32, ValuePolicy::ANY, "data", budget)
    };
    let estimate = load(&mut MemoryBudget::unlimited()).unwrap().estimate;
    // File bytes + 64 leaves of f32 + overheads.
    assert!(estimate >= 32768 + 64 * 2048, "{estimate}");
    let mut exact = MemoryBudget::new(estimate);
    let g = load(&mut exact).unwrap().grid;
    assert_eq!(exact.used(), g.memory_bytes() as u64);
    assert!(g.memory_bytes() as u64 <= estimate);
    let e = load(&mut MemoryBudget::new(estimate - 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("({estimate} bytes)")), "{e}");
    // Two grids in one budget: the second must fit in what the first left.
    let first = g.memory_bytes() as u64;
    let mut shared = MemoryBudget::new(first + estimate);
    load(&mut shared).unwrap();
    load(&mut shared).unwrap();
    let mut short = MemoryBudget::new(first + estimate - 1);
    load(&mut short).unwrap();
    let e = load(&mut short).unwrap_err().to_string();
    assert!(e.contains("already used by other grids"), "{e}");
}

#[test]
fn vdb_with_more_leaves_than_the_budget_fails_and_exact_budget_succeeds() {
    let p = policy_data("leaves.vdb");
    let load = |budget: &mut MemoryBudget| {
        brume::vdb::load_grid_checked(
            &p,
            "density",
            Storage::F32,
            ValuePolicy::ANY,
            "data",
            budget,
        )
    };
    let l = load(&mut MemoryBudget::unlimited()).unwrap();
    assert_eq!(l.grid.brick_count(), 64);
    load(&mut MemoryBudget::new(l.estimate)).unwrap();
    let e = load(&mut MemoryBudget::new(l.estimate - 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("leaves.vdb") && e.contains("memory budget"),
        "{e}"
    );
    // A budget below the decoded leaves alone: the reader refuses from the topology, before
    // the first internal node's 32³ values are allocated (they alone take 256 KiB with their
    // child indices).
    let e = load(&mut MemoryBudget::new(64 * 512 * 4 - 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("leaves.vdb")
            && e.contains("0 internal nodes of 32³ and 0 of 16³ read so far and one more")
            && e.contains("more than the memory budget"),
        "{e}"
    );
}

#[test]
fn procedural_bake_at_4096_cubed_is_refused_before_allocation() {
    let dir = temp_dir("bake");
    let src = r#"type = "procedural"
field = { type = "sdf_fog", shapes = [{ type = "sphere", centre = [0, 0, 0], radius = 1 }], edge = 0.1 }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [4096, 4096, 4096] }"#;
    let e = load_err(&dir, &scene_with(src, [4, 4]), "2G");
    assert!(
        e.contains("procedural grid `density` at [4096, 4096, 4096]")
            && e.contains("needs an estimated 5")
            && e.contains("memory budget of 2.00 GiB"),
        "{e}"
    );
}

#[test]
fn film_is_budgeted_with_the_grids() {
    let dir = temp_dir("film");
    let src = r#"type = "procedural"
field = { type = "sdf_fog", shapes = [{ type = "sphere", centre = [0, 0, 0], radius = 1 }], edge = 0.1 }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [16, 16, 16] }"#;
    let e = load_err(&dir, &scene_with(src, [8192, 8192]), "1G");
    assert!(
        e.contains("film.resolution") && e.contains("the 8192×8192 film"),
        "{e}"
    );
    let opts = LoadOptions {
        max_memory: Some(1 << 30),
        sanitize: false,
    };
    let (_, report) =
        load_str_with(&scene_with(src, [64, 64]), &dir.join("scene.toml"), &opts).unwrap();
    assert_eq!(report.budget_limit, 1 << 30);
    assert!(report.budget_used >= report.grids[0].bytes + 64 * 64 * 56);
}

#[test]
fn cli_max_memory_exit_code_and_message() {
    let dir = temp_dir("cli");
    let src = r#"type = "procedural"
field = { type = "sdf_fog", shapes = [{ type = "sphere", centre = [0, 0, 0], radius = 1 }], edge = 0.1 }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [64, 64, 64] }"#;
    let scene = dir.join("s.toml");
    std::fs::write(&scene, scene_with(src, [4, 4])).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_brume"))
        .args(["render", "--quiet", "--max-memory", "512K", "-o"])
        .arg(dir.join("o.exr"))
        .arg(&scene)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("grids.density")
            && err.contains("procedural grid `density`")
            && err.contains("memory budget of 512.00 KiB"),
        "{err}"
    );
    assert!(!dir.join("o.exr").exists());
    let out = Command::new(env!("CARGO_BIN_EXE_brume"))
        .args(["render", "--max-memory", "lots"])
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown unit `lots`"));
    let out = Command::new(env!("CARGO_BIN_EXE_brume"))
        .args(["render", "--quiet", "--max-memory", "64M", "-o"])
        .arg(dir.join("o.exr"))
        .arg(&scene)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn scene_max_memory_key_is_used_and_validated() {
    let dir = temp_dir("scene-key");
    let src = r#"type = "procedural"
field = { type = "sdf_fog", shapes = [{ type = "sphere", centre = [0, 0, 0], radius = 1 }], edge = 0.1 }
bake = { min = [-1, -1, -1], max = [1, 1, 1], resolution = [64, 64, 64] }"#;
    let opts = LoadOptions::default();
    let path = dir.join("scene.toml");
    for (value, want) in [
        ("\"512K\"", "memory budget of 512.00 KiB"),
        ("524288", "memory budget of 512.00 KiB"),
        ("\"lots\"", "key `render.max_memory`: `lots`: unknown unit"),
        (
            "0",
            "key `render.max_memory`: the budget must be more than 0 bytes",
        ),
    ] {
        let text = format!(
            "[render]\nmax_memory = {value}\n{}",
            scene_with(src, [4, 4])
        );
        let e = load_str_with(&text, &path, &opts).unwrap_err().to_string();
        assert!(e.contains(want), "{value}: {e}");
    }
    // --max-memory overrides the scene's key.
    let text = format!(
        "[render]\nmax_memory = \"512K\"\n{}",
        scene_with(src, [4, 4])
    );
    let opts = LoadOptions {
        max_memory: Some(64 << 20),
        sanitize: false,
    };
    load_str_with(&text, &path, &opts).unwrap();
}

#[test]
fn pbrt_scenes_are_held_to_the_budget_too() {
    // A pbrt-v4 file holds its grids inline: 32³ density samples (64 KiB of text, a grid of
    // 128 KiB and more) under 100 KiB or 16 KiB budgets are refused before parsing; the same
    // file fits in 64M.
    let dir = temp_dir("pbrt");
    let n = 32usize;
    // Alternating values, so no brick is constant (constant bricks are stored as one value);
    // two bytes of text per sample against four of grid storage.
    let values: Vec<&str> = (0..n * n * n).map(|i| ["1", "2"][i % 2]).collect();
    let values = values.join(" ");
    let text = format!(
        "Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
         Camera \"perspective\" \"float fov\" 40\nWorldBegin\n\
         MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" {n} \"integer ny\" {n} \
         \"integer nz\" {n} \"float density\" [{values}]\n\
         AttributeBegin\nMediumInterface \"g\" \"\"\nShape \"sphere\" \"float radius\" 10\nAttributeEnd\n"
    );
    let scene = dir.join("s.pbrt");
    std::fs::write(&scene, text).unwrap();
    let run = |budget: &str| render_within(&scene, &dir.join("o.exr"), budget);
    // Parsing holds about 60 bytes per byte of text (tokens and parameter lists), far more than
    // the grids it makes: 64 KiB of text is refused under 100 KiB before parsing.
    let out = run("100K");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("s.pbrt: the scene text") && err.contains("memory budget of 100.00 KiB"),
        "{err}"
    );
    // Smaller than the text itself: refused before parsing.
    let out = run("16K");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("s.pbrt: the scene text"), "{err}");
    let out = run("64M");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn pbrt_included_text_counts_towards_the_budget() {
    // The grid's 64 KiB of text lives in an `Include`d file; the top file is a few hundred
    // bytes. Parsing holds ~60 bytes per byte of text, so 1 MiB cannot hold it: refused before
    // the included file is read, naming it and the `Include` line. 64M renders it.
    let dir = temp_dir("pbrt-include");
    let n = 32usize;
    let values: Vec<&str> = (0..n * n * n).map(|i| ["1", "2"][i % 2]).collect();
    std::fs::write(
        dir.join("grid.pbrt"),
        format!(
            "MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"integer nx\" {n} \
             \"integer ny\" {n} \"integer nz\" {n} \"float density\" [{}]\n",
            values.join(" ")
        ),
    )
    .unwrap();
    let top = "Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
               Camera \"perspective\" \"float fov\" 40\nWorldBegin\nInclude \"grid.pbrt\"\n\
               AttributeBegin\nMediumInterface \"g\" \"\"\nShape \"sphere\" \"float radius\" 10\n\
               AttributeEnd\n";
    let scene = dir.join("s.pbrt");
    std::fs::write(&scene, top).unwrap();
    let budget = MemoryBudget::new(1 << 20);
    let err = brume::scene::pbrt::load_within(&scene, false, Some(&budget))
        .map(|_| ())
        .expect_err("64 KiB of included text fits in 1 MiB")
        .to_string();
    assert!(
        err.contains("s.pbrt:4")
            && err.contains("grid.pbrt: the scene text with its Includes")
            && err.contains("memory budget of 1.00 MiB"),
        "{err}"
    );
    // Without a budget, and under a large one, it loads.
    brume::scene::pbrt::load_within(&scene, false, None).unwrap();
    brume::scene::pbrt::load_within(&scene, false, Some(&MemoryBudget::new(64 << 20))).unwrap();

    // Many small inclusions add up: 2 KiB included 40 times is 80 KiB of text (~4.7 MiB to
    // parse), though every file alone is tiny.
    std::fs::write(dir.join("small.pbrt"), format!("# {}\n", "x".repeat(2046))).unwrap();
    let fan = dir.join("fan.pbrt");
    std::fs::write(
        &fan,
        top.replace(
            "Include \"grid.pbrt\"\n",
            &format!(
                "MakeNamedMedium \"g\" \"string type\" \"homogeneous\"\n{}",
                "Include \"small.pbrt\"\n".repeat(40)
            ),
        ),
    )
    .unwrap();
    let err = brume::scene::pbrt::load_within(&fan, false, Some(&MemoryBudget::new(4 << 20)))
        .map(|_| ())
        .expect_err("80 KiB of included text fits in 4 MiB")
        .to_string();
    assert!(
        err.contains("small.pbrt: the scene text with its Includes"),
        "{err}"
    );
    brume::scene::pbrt::load_within(&fan, false, Some(&MemoryBudget::new(8 << 20))).unwrap();

    // The CLI's --max-memory holds included text too.
    let run = |budget: &str| render_within(&scene, &dir.join("o.exr"), budget);
    let out = run("1M");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("grid.pbrt: the scene text with its Includes"),
        "{err}"
    );
    let out = run("64M");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
