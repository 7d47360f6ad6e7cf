//! Long renders: a render killed part-way (SIGKILL, a child process) and resumed from its
//! checkpoint gives the uninterrupted image bit for bit.

use brume::film::{read_checkpoint, read_exr};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn brume() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brume"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-ckpt-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SCENE: &str = r#"
[integrator]
type = "path"
[camera]
type = "perspective"
position = [0, 0, 4]
look_at = [0, 0, 0]
[film]
resolution = [24, 16]
[[light]]
type = "directional"
direction = [-1, -1, -1]
irradiance = 2.0
[[medium]]
type = "homogeneous"
shape = { type = "sphere", center = [0, 0, 0], radius = 1 }
sigma_s = [1.0, 2.0, 3.0]
sigma_a = 0.3
emission = 0.5
"#;

#[test]
fn a_killed_render_resumes_to_the_uninterrupted_image() {
    let d = tmpdir("kill");
    let scene = d.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let spp = "3000";
    let full = d.join("full.exr");
    let st = brume()
        .arg("render")
        .arg(&scene)
        .args(["--spp", spp, "--seed", "4", "--quiet", "-o"])
        .arg(&full)
        .status()
        .unwrap();
    assert!(st.success());

    let part = d.join("part.exr");
    let ckpt = Path::new(&format!("{}.checkpoint", part.display())).to_path_buf();
    let mut child = brume()
        .arg("render")
        .arg(&scene)
        .args([
            "--spp",
            spp,
            "--seed",
            "4",
            "--quiet",
            "--checkpoint",
            "0",
            "-o",
        ])
        .arg(&part)
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !ckpt.exists() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(50));
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    let _ = child.wait();
    let (_, meta, lookups) = read_checkpoint(&ckpt).expect("a checkpoint survives the kill");
    assert!(
        lookups.is_none(),
        "a uniform render's checkpoint holds no lookup counts"
    );
    assert!(
        meta.done >= 1 && meta.done < 3000,
        "killed after {} passes",
        meta.done
    );
    assert!(!part.exists(), "no output was written before the end");

    let st = brume()
        .arg("render")
        .arg(&scene)
        .args(["--spp", spp, "--seed", "4", "--quiet", "--resume", "-o"])
        .arg(&part)
        .status()
        .unwrap();
    assert!(st.success());
    let (a, b) = (read_exr(&full).unwrap(), read_exr(&part).unwrap());
    for (name, data) in &a.channels {
        let other = b.channel(name).unwrap();
        assert!(
            data.iter()
                .zip(other)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "channel {name} differs"
        );
    }
    assert_eq!(a.attribute("brume/spp"), b.attribute("brume/spp"));
    // The checkpoint is kept, complete, so the render can be continued.
    let (_, meta, _) = read_checkpoint(&ckpt).unwrap();
    assert_eq!(meta.done, 3000);
}

#[test]
fn resume_refuses_a_checkpoint_of_another_render() {
    let d = tmpdir("mismatch");
    let scene = d.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = d.join("o.exr");
    let st = brume()
        .arg("render")
        .arg(&scene)
        .args([
            "--spp",
            "50",
            "--time-limit",
            "0.000001",
            "--checkpoint",
            "1000",
            "--quiet",
            "-o",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let o = brume()
        .arg("render")
        .arg(&scene)
        .args(["--spp", "60", "--seed", "7", "--resume", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("not --seed 7"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::write(format!("{}.checkpoint", out.display()), b"garbage").unwrap();
    let o = brume()
        .arg("render")
        .arg(&scene)
        .args(["--spp", "50", "--resume", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("not a brume checkpoint"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Adaptive renders checkpoint their per-pixel lookup counts too, so one stopped anywhere —
/// in its uniform floor or in its adaptive passes — resumes to the uninterrupted image bit for
/// bit. Where it stops depends on the clock; what is asserted does not.
#[test]
fn an_adaptive_render_resumes_bit_identically_wherever_it_stopped() {
    use brume::render::{render, RenderOptions};
    let mut scene =
        brume::scene::Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/smoke.toml"))
            .unwrap();
    (scene.width, scene.height) = (19, 23);
    let base = RenderOptions {
        spp: 48,
        seed: 3,
        adaptive: true,
        ..Default::default()
    };
    let full = render(&scene, &base).unwrap();
    let bits = |f: &brume::film::Film| -> Vec<u32> {
        f.rgba_f32().iter().flatten().map(|v| v.to_bits()).collect()
    };
    let dir = tmpdir("adaptive");
    let mut stopped_adaptive = 0;
    for (k, fraction) in [0.2, 0.5, 0.8, 0.95].into_iter().enumerate() {
        let ckpt = dir.join(format!("a{k}.exr.checkpoint"));
        let part = render(
            &scene,
            &RenderOptions {
                time_limit: Some(fraction * full.seconds),
                checkpoint: Some(ckpt.clone()),
                checkpoint_interval: f64::INFINITY,
                ..base.clone()
            },
        )
        .unwrap();
        if !part.interrupted {
            assert_eq!(bits(&part.film), bits(&full.film));
            continue;
        }
        let (film, meta, lookups) = read_checkpoint(&ckpt).unwrap();
        assert!(
            lookups.is_some(),
            "an adaptive checkpoint holds lookup counts"
        );
        stopped_adaptive += usize::from(meta.done >= 16);
        // Resuming without --adaptive is refused.
        let wrong = RenderOptions {
            resume: Some((film.clone(), meta.done, None)),
            ..base.clone()
        };
        assert!(render(&scene, &wrong).is_err());
        let resumed = render(
            &scene,
            &RenderOptions {
                resume: Some((film, meta.done, lookups)),
                ..base.clone()
            },
        )
        .unwrap();
        assert_eq!(
            bits(&resumed.film),
            bits(&full.film),
            "stopped at {fraction} of the time ({} passes)",
            meta.done
        );
    }
    eprintln!("{stopped_adaptive} of 4 runs stopped in the adaptive passes");
    std::fs::remove_dir_all(&dir).ok();
}
