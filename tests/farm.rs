//! The render farm: parts of a frame (`brume render --samples A..B --part`) merged with
//! `brume merge` give the single render's EXR bit for bit — every channel, the error layer, the
//! AOVs and `brume/spp` — for any split and any order; parts that do not belong together are
//! refused with a clear error and nothing is overwritten.

use brume::film::{read_exr, ExrMeta};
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
