//! The render farm: parts of a frame (`brume render --samples A..B --part`) merged with
//! `brume merge` give the single render's EXR bit for bit — every channel, the error layer, the
//! AOVs and `brume/spp` — for any split and any order; parts that do not belong together are
//! refused with a clear error and nothing is overwritten. Tiles of a frame (`--crop` parts)
//! merge the same way, each tile possibly split into sample ranges.

use brume::film::{read_exr, read_exr_window, ExrMeta};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-farm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Bundled scene `src` at `width × height`, written into `dir` (data paths made absolute).
fn tiny_scene(dir: &Path, src: &str, width: u32, height: u32) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(root.join(format!("{src}.toml"))).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("resolution") {
                format!("resolution = [{width}, {height}]")
            } else {
                l.replace(
                    "file = \"data/",
                    &format!("file = \"{}/data/", root.display()),
                )
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join(format!("{src}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn run(cmd: &mut Command) -> Output {
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{:?} failed: {}",
        cmd,
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn render(scene: &Path, spp: u32, extra: &[&str], out: &Path) {
    run(brume()
        .arg("render")
        .arg(scene)
        .args(["--spp", &spp.to_string(), "--seed", "11", "--quiet"])
        .args(extra)
        .arg("-o")
        .arg(out));
}

fn part(scene: &Path, spp: u32, (a, b): (u32, u32), extra: &[&str], out: &Path) {
    run(brume()
        .arg("render")
        .arg(scene)
        .args(["--spp", &spp.to_string(), "--seed", "11", "--quiet"])
        .args(["--samples", &format!("{a}..{b}")])
        .args(extra)
        .arg("--part")
        .arg(out));
}

fn merge(parts: &[PathBuf], out: &Path) -> Output {
    brume()
        .arg("merge")
        .args(parts)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

/// An image's channels (name, bits) and attributes (name, value).
type Content = (Vec<(String, Vec<u32>)>, Vec<(String, String)>);

/// Every channel's bits and every attribute but the render time.
fn content(exr: &Path) -> Content {
    let img = read_exr(exr).unwrap();
    let channels = img
        .channels
        .iter()
        .map(|(n, v)| (n.clone(), v.iter().map(|x| x.to_bits()).collect()))
        .collect();
    let attrs = img
        .attributes
        .iter()
        .filter(|(k, _)| k != "brume/render_seconds")
        .map(|(k, v)| {
            let v = match v {
                ExrMeta::Int(i) => i.to_string(),
                ExrMeta::Float(f) => f.to_bits().to_string(),
                ExrMeta::Text(t) => t.clone(),
            };
            (k.clone(), v)
        })
        .collect();
    (channels, attrs)
}

fn spp_of(exr: &Path) -> i32 {
    match read_exr(exr).unwrap().attribute("brume/spp") {
        Some(ExrMeta::Int(i)) => *i,
        other => panic!("brume/spp: {other:?}"),
    }
}

/// Splits of `spp` samples: ranges, listed in a scrambled order.
fn splits(spp: u32) -> Vec<Vec<(u32, u32)>> {
    assert_eq!(spp, 21);
    vec![
        vec![(10, 21), (0, 10)],
        vec![(14, 21), (0, 7), (7, 14)],
        // 7 uneven parts, out of order.
        vec![(13, 20), (0, 1), (6, 13), (2, 5), (20, 21), (1, 2), (5, 6)],
    ]
}

fn check_splits(name: &str, src: &str, extra: &[&str]) {
    let d = tmpdir(name);
    let scene = tiny_scene(&d, src, 14, 11);
    let full = d.join("full.exr");
    render(&scene, 21, extra, &full);
    let reference = content(&full);
    assert!(reference.0.iter().any(|(n, _)| n == "stderr.R"));
    for (k, split) in splits(21).into_iter().enumerate() {
        let parts: Vec<PathBuf> = split
            .iter()
            .enumerate()
            .map(|(j, &(a, b))| {
                let p = d.join(format!("s{k}-{a}-{b}.brpart"));
                // Parts on nodes with different core counts.
                let threads = ["--threads", if j % 2 == 0 { "1" } else { "2" }];
                let args: Vec<&str> = extra.iter().copied().chain(threads).collect();
                part(&scene, 21, (a, b), &args, &p);
                p
            })
            .collect();
        let merged = d.join(format!("merged{k}.exr"));
        let o = merge(&parts, &merged);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let got = content(&merged);
        assert_eq!(got.1, reference.1, "attributes, split {split:?}");
        for ((n, a), (m, b)) in got.0.iter().zip(&reference.0) {
            assert_eq!(n, m);
            let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
            assert_eq!(
                differ, 0,
                "channel {n}: {differ} samples differ, split {split:?}"
            );
        }
        assert_eq!(got.0.len(), reference.0.len());
    }
    assert_eq!(spp_of(&full), 21);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn merged_parts_of_a_path_traced_vdb_scene_are_bit_identical() {
    check_splits("smoke", "smoke", &[]);
}

#[test]
fn merged_parts_keep_aovs_bit_identical() {
    check_splits(
        "smoke-aov",
        "smoke",
        &["--aov", "depth,albedo,transmittance"],
    );
}

#[test]
fn merged_parts_of_a_visualisation_scene_are_bit_identical() {
    check_splits("viz", "viz_phantom_ea", &[]);
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn parts_that_do_not_belong_together_are_refused_and_gaps_reported() {
    let d = tmpdir("errors");
    let scene = tiny_scene(&d, "smoke", 6, 5);
    let other = tiny_scene(&d, "glow", 6, 5);
    let p = |name: &str| d.join(name);
    part(&scene, 16, (0, 8), &[], &p("a.brpart"));
    part(&scene, 16, (8, 16), &[], &p("b.brpart"));
    part(&scene, 16, (4, 12), &[], &p("mid.brpart"));
    part(&scene, 16, (12, 16), &[], &p("tail.brpart"));
    part(&other, 16, (8, 16), &[], &p("glow.brpart"));
    part(&scene, 12, (8, 12), &[], &p("spp12.brpart"));
    run(brume()
        .arg("render")
        .arg(&scene)
        .args([
            "--spp",
            "16",
            "--seed",
            "12",
            "--quiet",
            "--samples",
            "8..16",
            "--part",
        ])
        .arg(p("seed12.brpart")));
    let out = p("m.exr");
    std::fs::write(&out, b"keep me").unwrap();
    let refused = |parts: &[&str], expect: &str| {
        let list: Vec<PathBuf> = parts.iter().map(|n| p(n)).collect();
        let o = merge(&list, &out);
        assert!(!o.status.success(), "{parts:?} merged");
        assert!(stderr(&o).contains(expect), "{parts:?}: {}", stderr(&o));
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"keep me",
            "output overwritten"
        );
    };
    refused(&["a.brpart", "mid.brpart"], "overlap samples 0..8");
    refused(&["a.brpart", "a.brpart"], "duplicates");
    refused(&["a.brpart", "glow.brpart"], "different scene");
    refused(&["a.brpart", "seed12.brpart"], "different seed");
    refused(&["a.brpart", "spp12.brpart"], "different --spp");
    // A corrupt part: one flipped bit in the middle.
    let mut bytes = std::fs::read(p("b.brpart")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(p("bad.brpart"), &bytes).unwrap();
    refused(&["a.brpart", "bad.brpart"], "checksum");
    // A truncated part.
    std::fs::write(p("short.brpart"), &bytes[..mid]).unwrap();
    refused(&["short.brpart"], "short.brpart");
    // A gap: a valid, lower-spp image and a warning naming the missing samples.
    let o = merge(&[p("a.brpart"), p("tail.brpart")], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("samples 8..12 of 16 unrendered"),
        "{}",
        stderr(&o)
    );
    assert_eq!(spp_of(&out), 12);
    let img = read_exr(&out).unwrap();
    assert!(img.channel("R").unwrap().iter().all(|v| v.is_finite()));
    // The same gap merged through its complement gives the full render.
    let full = p("full.exr");
    render(&scene, 16, &[], &full);
    let o = merge(&[p("b.brpart"), p("a.brpart")], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(content(&out), content(&full));
    // An output that is one of the parts is refused.
    let o = merge(&[p("a.brpart"), p("b.brpart")], &p("b.brpart"));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("one of the parts"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn part_renders_refuse_what_a_part_cannot_hold() {
    let d = tmpdir("flags");
    let scene = tiny_scene(&d, "glow", 4, 3);
    for (args, expect) in [
        (vec!["--samples", "0..4"], "--part"),
        (vec!["--samples", "4..2", "--part", "x.brpart"], "empty"),
        (vec!["--samples", "0..40", "--part", "x.brpart"], "≤ spp"),
        (
            vec!["--samples", "0..4", "--part", "x.brpart", "--adaptive"],
            "--adaptive",
        ),
    ] {
        let o = brume()
            .arg("render")
            .arg(&scene)
            .args(["--spp", "8", "--quiet"])
            .args(&args)
            .current_dir(&d)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains(expect), "{args:?}: {}", stderr(&o));
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn shell_and_json_plans_render_frames_bit_identical_to_local_renders() {
    let d = tmpdir("plans");
    let scene = tiny_scene(&d, "smoke", 9, 7);
    let farm = d.join("farm");
    let plan = |format: &str| {
        run(brume()
            .args(["farm", "plan"])
            .arg(&scene)
            .args(["--frames", "3-5:2", "--split", "3", "--spp", "7"])
            .args(["--seed", "11", "--format", format, "--out-dir"])
            .arg(&farm))
        .stdout
    };
    // JSON: 2 frames × 3 renders and 2 merges, each merge depending on its frame's renders.
    let json: serde_json::Value = serde_json::from_slice(&plan("json")).unwrap();
    let tasks = json["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 8);
    assert_eq!(json["frames"], serde_json::json!([3, 5]));
    assert!(!json["assumptions"].as_array().unwrap().is_empty());
    for t in tasks.iter().filter(|t| t["kind"] == "merge") {
        let deps = t["depends_on"].as_array().unwrap();
        assert_eq!(deps.len(), 3);
        for dep in deps {
            let r = tasks.iter().find(|r| &r["id"] == dep).unwrap();
            assert_eq!(r["frame"], t["frame"]);
            assert_eq!(
                r["outputs"][0],
                t["inputs"][deps.iter().position(|x| x == dep).unwrap()]
            );
        }
        assert!(
            t["command"][0].as_str().unwrap().starts_with('/'),
            "absolute"
        );
    }
    // Shell: run it, then compare each frame with a local render.
    let script = d.join("plan.sh");
    std::fs::write(&script, plan("shell")).unwrap();
    run(Command::new("bash").arg(&script));
    for f in [3, 5] {
        let local = d.join(format!("local{f}.exr"));
        render(&scene, 7, &["--frames", &f.to_string()], &local);
        let merged = farm.join("frames").join(format!("smoke.{f:04}.exr"));
        assert_eq!(content(&merged), content(&local), "frame {f}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// `--crop x0,y0,x1,y1` for a tile.
fn crop_arg(w: [u32; 4]) -> String {
    format!("{},{},{},{}", w[0], w[1], w[2], w[3])
}

/// A tile's window and the sample ranges its parts hold.
type Tile = ([u32; 4], Vec<(u32, u32)>);

/// Parts of `tiles` (window, sample ranges), rendered into `dir` and listed in a scrambled order.
fn tile_parts(
    scene: &Path,
    dir: &Path,
    tag: &str,
    spp: u32,
    tiles: &[Tile],
    extra: &[&str],
) -> Vec<PathBuf> {
    let mut parts = Vec::new();
    for (k, (w, ranges)) in tiles.iter().enumerate() {
        for &(a, b) in ranges {
            let p = dir.join(format!("{tag}-t{k}-{a}-{b}.brpart"));
            let crop = crop_arg(*w);
            let mut args: Vec<&str> = extra.to_vec();
            args.extend([
                "--crop",
                &crop,
                "--threads",
                if k % 2 == 0 { "1" } else { "2" },
            ]);
            part(scene, spp, (a, b), &args, &p);
            parts.push(p);
        }
    }
    // Any order on the command line.
    let n = parts.len();
    (0..n).map(|i| parts[(i * 5 + 3) % n].clone()).collect()
}

/// Every channel's bits and attribute equal, channel by channel (a readable failure).
fn assert_same(got: &Content, want: &Content, what: &str) {
    assert_eq!(got.1, want.1, "attributes, {what}");
    assert_eq!(got.0.len(), want.0.len(), "channels, {what}");
    for ((n, a), (m, b)) in got.0.iter().zip(&want.0) {
        assert_eq!(n, m);
        let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 0, "channel {n}: {differ} samples differ, {what}");
    }
}

#[test]
fn tiles_of_a_frame_merge_bit_identical_to_one_render() {
    let d = tmpdir("tiles");
    let scene = tiny_scene(&d, "smoke", 14, 11);
    let spp = 6;
    let all = vec![(0, spp)];
    // 2×2 uneven tiles, one split into 2 sample ranges and one into 3.
    let grid = vec![
        ([0, 0, 5, 7], vec![(2, 6), (0, 2)]),
        ([5, 0, 14, 7], all.clone()),
        ([0, 7, 5, 11], vec![(0, 1), (4, 6), (1, 4)]),
        ([5, 7, 14, 11], all.clone()),
    ];
    // Not a grid: a full-width strip above two uneven tiles (one of them split).
    let strips = vec![
        ([0, 0, 14, 3], all.clone()),
        ([0, 3, 9, 11], vec![(0, 3), (3, 6)]),
        ([9, 3, 14, 11], all.clone()),
    ];
    for (tag, tiles, extra) in [
        ("grid", &grid, &[][..]),
        ("strips", &strips, &[][..]),
        ("aov", &grid, &["--aov", "depth,albedo,transmittance"][..]),
    ] {
        let full = d.join(format!("full-{tag}.exr"));
        render(&scene, spp, extra, &full);
        let parts = tile_parts(&scene, &d, tag, spp, tiles, extra);
        let merged = d.join(format!("merged-{tag}.exr"));
        let o = merge(&parts, &merged);
        assert!(o.status.success(), "{tag}: {}", stderr(&o));
        assert!(!stderr(&o).contains("warning"), "{tag}: {}", stderr(&o));
        assert_same(&content(&merged), &content(&full), tag);
        let (_, w) = read_exr_window(&merged).unwrap();
        assert_eq!((w.origin, w.display), ((0, 0), (14, 11)), "{tag}");
    }
    // The parts of one tile alone merge into that tile's crop render, data window included.
    let tile = [5, 7, 14, 11];
    let crop = d.join("crop.exr");
    render(&scene, spp, &["--crop", &crop_arg(tile)], &crop);
    let parts = tile_parts(&scene, &d, "one", spp, &[(tile, vec![(0, 4), (4, 6)])], &[]);
    let merged = d.join("merged-one.exr");
    let o = merge(&parts, &merged);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("uncovered"), "{}", stderr(&o));
    assert_same(&content(&merged), &content(&crop), "one tile");
    assert_eq!(
        read_exr_window(&merged).unwrap().1,
        read_exr_window(&crop).unwrap().1
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn overlapping_tiles_are_refused_and_missing_tiles_reported() {
    let d = tmpdir("tile-errors");
    let scene = tiny_scene(&d, "smoke", 8, 6);
    let spp = 32;
    let p = |name: &str| d.join(name);
    let tile = |w: [u32; 4], (a, b): (u32, u32), name: &str| {
        part(&scene, spp, (a, b), &["--crop", &crop_arg(w)], &p(name));
        p(name)
    };
    let left = tile([0, 0, 3, 6], (0, 32), "left.brpart");
    let right = tile([3, 0, 8, 6], (0, 32), "right.brpart");
    let wide = tile([2, 0, 8, 6], (0, 32), "wide.brpart");
    let top = tile([0, 0, 8, 3], (16, 32), "top.brpart");
    let right_half = tile([3, 0, 8, 6], (0, 16), "right-half.brpart");
    let out = p("m.exr");
    std::fs::write(&out, b"keep me").unwrap();
    for (parts, expect) in [
        (vec![&left, &wide], "overlap samples 0..32 of tile 0,0..3,6"),
        (vec![&left, &right, &top], "pixels 0,0..3,3"),
        (vec![&left, &right, &left], "duplicates"),
    ] {
        let list: Vec<PathBuf> = parts.into_iter().cloned().collect();
        let o = merge(&list, &out);
        assert!(!o.status.success(), "{list:?} merged");
        assert!(stderr(&o).contains(expect), "{list:?}: {}", stderr(&o));
        assert_eq!(std::fs::read(&out).unwrap(), b"keep me", "overwritten");
    }
    // A tile whose second half died: a valid image, that tile at 16 spp, and a warning naming
    // its pixels; its error layer is the one 16 samples give (per-pixel batch counts).
    let o = merge(&[right_half.clone(), left.clone()], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("samples 16..32 of 32 unrendered in pixels 3,0..8,6"),
        "{}",
        stderr(&o)
    );
    assert_eq!(spp_of(&out), 16);
    let img = read_exr(&out).unwrap();
    let alone = p("right-half.exr");
    let o = merge(std::slice::from_ref(&right_half), &alone);
    assert!(o.status.success(), "{}", stderr(&o));
    let half = read_exr(&alone).unwrap();
    let left_exr = p("left.exr");
    render(&scene, spp, &["--crop", "0,0,3,6"], &left_exr);
    let left_img = read_exr(&left_exr).unwrap();
    for ch in ["R", "A", "stderr.R", "stderr.B"] {
        let (m, h, l) = (
            img.channel(ch).unwrap(),
            half.channel(ch).unwrap(),
            left_img.channel(ch).unwrap(),
        );
        for y in 0..6 {
            for x in 0..8 {
                let got = m[y * 8 + x].to_bits();
                let want = if x < 3 {
                    l[y * 3 + x]
                } else {
                    h[y * 5 + x - 3]
                };
                assert_eq!(got, want.to_bits(), "{ch} at {x},{y}");
            }
        }
    }
    // A missing corner: the full frame with transparent black there, and a warning.
    let corner = tile([0, 0, 3, 3], (0, 32), "corner.brpart");
    let below = tile([0, 3, 3, 6], (0, 32), "below.brpart");
    let o = merge(&[below.clone(), right.clone()], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("leave 9 of the 8×6 frame's pixels uncovered (0,0..3,3)"),
        "{}",
        stderr(&o)
    );
    let (img, w) = read_exr_window(&out).unwrap();
    assert_eq!((img.width, img.height, w.origin), (8, 6, (0, 0)));
    assert!(img.channel("A").unwrap()[..3].iter().all(|&a| a == 0.0));
    // With the corner, the tiles cover the frame: the single render, bit for bit.
    let full = p("full.exr");
    render(&scene, spp, &[], &full);
    let o = merge(&[below, right, corner], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same(&content(&out), &content(&full), "three tiles");
    // Tiles of another resolution are refused.
    let sub = d.join("small");
    std::fs::create_dir_all(&sub).unwrap();
    let small = tiny_scene(&sub, "smoke", 8, 5);
    let other = p("other.brpart");
    part(&small, spp, (0, 32), &["--crop", "3,0,8,5"], &other);
    let o = merge(&[left, other], &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("different scene"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_shell_plan_with_tiles_renders_frames_bit_identical_to_local_renders() {
    let d = tmpdir("plan-tiles");
    let scene = tiny_scene(&d, "smoke", 9, 7);
    let farm = d.join("farm");
    let plan = |format: &str| {
        run(brume()
            .args(["farm", "plan"])
            .arg(&scene)
            .args([
                "--frames", "2", "--tiles", "2x2", "--split", "2", "--spp", "5",
            ])
            .args(["--seed", "11", "--format", format, "--out-dir"])
            .arg(&farm))
        .stdout
    };
    // JSON: 4 tiles × 2 parts, the tiles cover the frame, the merge depends on all 8.
    let json: serde_json::Value = serde_json::from_slice(&plan("json")).unwrap();
    let tasks = json["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 9);
    let mut covered = vec![0u32; 9 * 7];
    for t in tasks.iter().filter(|t| t["kind"] == "render") {
        let w: Vec<u32> = t["tile"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as u32)
            .collect();
        let cmd: Vec<&str> = t["command"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let crop = cmd.iter().position(|&a| a == "--crop").unwrap();
        assert_eq!(
            cmd[crop + 1],
            format!("{},{},{},{}", w[0], w[1], w[2], w[3])
        );
        for y in w[1]..w[3] {
            for x in w[0]..w[2] {
                covered[(y * 9 + x) as usize] += 1;
            }
        }
    }
    // Every pixel in one tile, rendered by its tile's 2 parts.
    assert!(covered.iter().all(|&c| c == 2), "{covered:?}");
    let merge_task = tasks.iter().find(|t| t["kind"] == "merge").unwrap();
    assert_eq!(merge_task["depends_on"].as_array().unwrap().len(), 8);
    // Shell: run it; the frame equals a local render.
    let script = d.join("plan.sh");
    std::fs::write(&script, plan("shell")).unwrap();
    run(Command::new("bash").arg(&script));
    let local = d.join("local.exr");
    render(&scene, 5, &["--frames", "2"], &local);
    let merged = farm.join("frames").join("smoke.0002.exr");
    assert_same(&content(&merged), &content(&local), "tiled plan");
    // Too many tiles for the frame.
    let o = brume()
        .args(["farm", "plan"])
        .arg(&scene)
        .args(["--tiles", "10x1", "--format", "json"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--tiles 10x1"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_part_whose_window_leaves_its_frame_is_refused() {
    let d = tmpdir("window-edit");
    let scene = tiny_scene(&d, "glow", 8, 6);
    let good = d.join("good.brpart");
    part(&scene, 4, (0, 4), &["--crop", "3,0,8,6"], &good);
    let bytes = std::fs::read(&good).unwrap();
    let hlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[16..16 + hlen]).unwrap();
    assert_eq!(header["window"], serde_json::json!([3, 0, 8, 6]));
    assert_eq!(header["frame_size"], serde_json::json!([8, 6]));
    // The same 5×6 film moved past the frame's right edge, sealed again (a deliberate edit).
    header["window"] = serde_json::json!([5, 0, 10, 6]);
    let json = serde_json::to_vec(&header).unwrap();
    let mut out = bytes[..12].to_vec();
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&bytes[16 + hlen..]);
    brume::film::filmfile::reseal(&mut out);
    let bad = d.join("bad.brpart");
    std::fs::write(&bad, &out).unwrap();
    let o = merge(&[bad], &d.join("m.exr"));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("bad.brpart") && stderr(&o).contains("inconsistent header"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("m.exr").exists());
    std::fs::remove_dir_all(&d).ok();
}
