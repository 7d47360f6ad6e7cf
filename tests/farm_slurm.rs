//! The farm plan on a real Slurm cluster: a 2-frame plan of 2 tiles × 2 sample ranges, submitted
//! with `brume farm plan --format slurm --submit`, waited for, and each merged frame checked
//! bit-identical to a local `brume render` of the same frame.
//!
//! Needs a running Slurm cluster (`scripts/slurm-up.sh` starts a one-node one; `.ci/run` does it
//! through `scripts/ci-slurm.sh`). Without one the test says so and passes, unless
//! `BRUME_REQUIRE_SLURM=1` (set by the CI script), which makes a missing cluster a failure.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

/// Whether a Slurm controller answers (`sinfo` lists a usable node).
fn slurm_up() -> Result<(), String> {
    let o = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .map_err(|e| format!("sinfo: {e}"))?;
    let states = String::from_utf8_lossy(&o.stdout).into_owned();
    if !o.status.success() {
        return Err(format!(
            "sinfo failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    if states
        .lines()
        .any(|s| ["idle", "mixed", "allocated"].contains(&s.trim().trim_end_matches('*')))
    {
        Ok(())
    } else {
        Err(format!(
            "no usable node (sinfo states: {:?})",
            states.trim()
        ))
    }
}

/// The bundled `smoke` scene at 16×12, data paths made absolute, in `dir`.
fn tiny_smoke(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(root.join("smoke.toml")).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("resolution") {
                "resolution = [16, 12]".to_string()
            } else {
                l.replace(
                    "file = \"data/",
                    &format!("file = \"{}/data/", root.display()),
                )
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("smoke.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// An image's channels (name, bits) and attributes (name, value).
type Content = (Vec<(String, Vec<u32>)>, Vec<(String, String)>);

/// Every channel's bits and every attribute but the render time.
fn content(exr: &Path) -> Content {
    let img = brume::film::read_exr(exr).unwrap_or_else(|e| panic!("{}: {e}", exr.display()));
    let channels = img
        .channels
        .iter()
        .map(|(n, v)| (n.clone(), v.iter().map(|x| x.to_bits()).collect()))
        .collect();
    let attrs = img
        .attributes
        .iter()
        .filter(|(k, _)| k != "brume/render_seconds")
        .map(|(k, v)| (k.clone(), format!("{v:?}")))
        .collect();
    (channels, attrs)
}

#[test]
fn a_slurm_farm_render_is_bit_identical_to_local_renders() {
    if let Err(why) = slurm_up() {
        if std::env::var_os("BRUME_REQUIRE_SLURM").is_some() {
            panic!("BRUME_REQUIRE_SLURM is set but Slurm is not available: {why}");
        }
        eprintln!("skipped: no Slurm cluster ({why}); scripts/slurm-up.sh starts a one-node one");
        return;
    }
    let d = std::env::temp_dir().join(format!("brume-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let scene = tiny_smoke(&d);
    let farm = d.join("farm");
    let o = brume()
        .args(["farm", "plan"])
        .arg(&scene)
        .args([
            "--frames", "1-2", "--split", "2", "--tiles", "2x1", "--spp", "6",
        ])
        .args(["--format", "slurm", "--cpus-per-task", "1", "--mem", "500M"])
        .args(["--throttle", "4", "--retries", "1", "--time", "10:00"])
        .arg("--out-dir")
        .arg(&farm)
        .arg("--submit")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "submit failed: {stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // `render array 0: ID (...)` and `merge-smoke.0001: ID`.
    let ids: Vec<String> = stdout
        .lines()
        .filter_map(|l| l.split_once(": ")?.1.split_whitespace().next())
        .map(str::to_string)
        .collect();
    assert_eq!(ids.len(), 3, "one array and two merges: {stdout}");
    assert!(ids.iter().all(|i| i.parse::<u64>().is_ok()), "{stdout}");
    assert!(farm.join("submit-slurm.sh").exists());

    // Wait until none of the jobs is queued or running (a bound, not a timing assertion).
    let start = Instant::now();
    loop {
        let q = Command::new("squeue")
            .args(["-h", "-o", "%i %T", "-j", &ids.join(",")])
            .output()
            .unwrap();
        let listed = String::from_utf8_lossy(&q.stdout).trim().to_string();
        if listed.is_empty() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(900),
            "jobs still queued after 15 minutes: {listed}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let logs: Vec<PathBuf> = std::fs::read_dir(farm.join("logs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let log_text = || {
        logs.iter()
            .map(|p| {
                format!(
                    "== {}\n{}",
                    p.display(),
                    std::fs::read_to_string(p).unwrap_or_default()
                )
            })
            .collect::<String>()
    };
    // A log per render task (2 frames × 2 tiles × 2 sample ranges) and per merge.
    assert_eq!(logs.len(), 10, "logs: {}", log_text());

    for frame in [1, 2] {
        let merged = farm.join("frames").join(format!("smoke.{frame:04}.exr"));
        assert!(
            merged.exists(),
            "{} missing; logs:\n{}",
            merged.display(),
            log_text()
        );
        let local = d.join(format!("local.{frame}.exr"));
        let st = brume()
            .arg("render")
            .arg(&scene)
            .args([
                "--frames",
                &frame.to_string(),
                "--spp",
                "6",
                "--quiet",
                "-o",
            ])
            .arg(&local)
            .status()
            .unwrap();
        assert!(st.success());
        let (a, b) = (content(&merged), content(&local));
        assert_eq!(a.1, b.1, "frame {frame}: attributes");
        assert_eq!(a.0.len(), b.0.len());
        for ((n, x), (m, y)) in a.0.iter().zip(&b.0) {
            assert_eq!(n, m);
            assert!(
                x == y,
                "frame {frame}: channel {n} differs from the local render"
            );
        }
        assert!(a.0.iter().any(|(n, _)| n == "stderr.R"));
    }
    std::fs::remove_dir_all(&d).ok();
}
