//! Scaling: time and memory as the grid resolution doubles (a procedural cloud baked at
//! 64³ … 512³), as the image size doubles, and from one thread to all cores.
//!
//! Grid and image rows run as jobs: in a child process (`brume bench-child`, so each row's peak
//! resident set is its own) when the caller gives the executable, else in this process (the peak
//! then is the process's peak so far, reported as such).

use super::memory::{data_bytes, peak_rss_kib};
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The procedural cloud of the grid-resolution study; `RES` is replaced by the bake resolution.
const CLOUD: &str = r#"# Scaling study: a procedural cloud baked at RES³.
name = "scaling_cloud"

[integrator]
type = "path"
max_depth = 32

[camera]
type = "perspective"
position = [0.0, 1.0, 6.0]
look_at = [0.0, 1.0, 0.0]
fov = 38

[film]
resolution = [320, 200]

[grids.density]
type = "procedural"
field = { type = "cloud", centre = [0.0, 1.0, 0.0], radii = [1.8, 0.9, 1.2], edge = 0.35, amplitude = 0.7, noise = { seed = 7, frequency = 0.8, octaves = 3 } }
bake = { min = [-2.2, -0.1, -1.6], max = [2.2, 2.1, 1.6], resolution = [RES, RES, RES] }

[[medium]]
type = "grid"
density = "density"
sigma_s = 6.0
sigma_a = 0.05
phase = { type = "hg", g = 0.6 }

[[light]]
type = "directional"
direction = [-0.8, -0.35, -0.4]
irradiance = [3.2, 2.9, 2.5]

[[light]]
type = "environment"
radiance = [0.18, 0.26, 0.42]
"#;

/// The scaling cloud's scene text at `res³`.
pub fn cloud_scene(res: usize) -> String {
    CLOUD.replace("RES", &res.to_string())
}

/// One measured configuration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JobResult {
    /// Parse, validate and build (grid baked, majorants built), seconds.
    pub build_seconds: f64,
    pub render_seconds: f64,
    pub samples: u64,
    pub lookups: u64,
    /// [`super::memory::data_bytes`].
    pub data_bytes: usize,
    /// Peak resident set of the process that ran the job, KiB.
    pub peak_rss_kib: Option<u64>,
}

/// What a job renders.
#[derive(Clone, Debug)]
pub struct Job {
    pub scene: PathBuf,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub threads: Option<usize>,
}

/// Run a job in this process.
pub fn run_here(job: &Job) -> Result<JobResult> {
    let t0 = Instant::now();
    let mut scene = Scene::load(&job.scene)?;
    let build_seconds = t0.elapsed().as_secs_f64();
    scene.width = job.width;
    scene.height = job.height;
    let out = render(
        &scene,
        &RenderOptions {
            spp: job.spp,
            seed: 1,
            threads: job.threads,
            ..Default::default()
        },
    )?;
    Ok(JobResult {
        build_seconds,
        render_seconds: out.seconds,
        samples: out.samples,
        lookups: out.stats.lookups,
        data_bytes: data_bytes(&scene),
        peak_rss_kib: peak_rss_kib(),
    })
}

/// Run a job in a child process `exe bench-child …` when `exe` is given, else here.
pub fn run_job(job: &Job, exe: Option<&Path>) -> Result<JobResult> {
    let Some(exe) = exe else {
        return run_here(job);
    };
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("bench-child")
        .arg(&job.scene)
        .args(["--width", &job.width.to_string()])
        .args(["--height", &job.height.to_string()])
        .args(["--spp", &job.spp.to_string()]);
    if let Some(t) = job.threads {
        cmd.args(["--threads", &t.to_string()]);
    }
    let out = cmd.output().map_err(|e| Error::io(exe, e))?;
    if !out.status.success() {
        return Err(Error::Invalid(format!(
            "benchmark child for {} failed: {}",
            job.scene.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    serde_json::from_str(line).map_err(|e| {
        Error::Invalid(format!(
            "benchmark child for {}: unreadable result {line:?}: {e}",
            job.scene.display()
        ))
    })
}

/// A row of a scaling table.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalingRow {
    /// "grid resolution", "image size" or "threads: SCENE".
    pub study: String,
    /// The varied quantity as text (`128³`, `160×100`, `2`).
    pub parameter: String,
    /// The varied quantity as a number (voxels, pixels, threads), for plots and ratios.
    pub x: f64,
    pub result: JobResult,
    pub spp: u32,
}

impl ScalingRow {
    pub fn samples_per_second(&self) -> f64 {
        self.result.samples as f64 / self.result.render_seconds.max(1e-9)
    }
}

/// The grid-resolution and image-size studies; scene files are written under `dir`.
pub fn run(
    dir: &Path,
    quick: bool,
    threads: Option<usize>,
    exe: Option<&Path>,
    log: &dyn Fn(&str),
) -> Result<Vec<ScalingRow>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut rows = Vec::new();
    let (resolutions, image_res, sizes, spp): (&[usize], usize, &[(u32, u32)], u32) = if quick {
        (&[32, 64, 128], 64, &[(40, 25), (80, 50), (160, 100)], 1)
    } else {
        (
            &[64, 128, 256, 512],
            128,
            &[(40, 25), (80, 50), (160, 100), (320, 200)],
            2,
        )
    };
    let write = |res: usize| -> Result<PathBuf> {
        let path = dir.join(format!("scaling_cloud_{res}.toml"));
        std::fs::write(&path, cloud_scene(res)).map_err(|e| Error::io(&path, e))?;
        Ok(path)
    };
    for &res in resolutions {
        let job = Job {
            scene: write(res)?,
            width: 80,
            height: 50,
            spp,
            threads,
        };
        let r = run_job(&job, exe)?;
        log(&format!(
            "grid {res}³: build {:.2} s, render {:.2} s, {:.1} MB",
            r.build_seconds,
            r.render_seconds,
            r.data_bytes as f64 / 1e6
        ));
        rows.push(ScalingRow {
            study: "grid resolution".into(),
            parameter: format!("{res}³"),
            x: (res * res * res) as f64,
            result: r,
            spp,
        });
    }
    let scene = write(image_res)?;
    for &(w, h) in sizes {
        let job = Job {
            scene: scene.clone(),
            width: w,
            height: h,
            spp,
            threads,
        };
        let r = run_job(&job, exe)?;
        log(&format!("image {w}×{h}: render {:.2} s", r.render_seconds));
        rows.push(ScalingRow {
            study: "image size".into(),
            parameter: format!("{w}×{h}"),
            x: (w * h) as f64,
            result: r,
            spp,
        });
    }
    Ok(rows)
}

/// Render `text` at `size` and `spp` with 1, 2, 4, … up to `max` threads (and `max` itself).
pub fn threads(
    name: &str,
    text: &str,
    source: &Path,
    size: (u32, u32),
    spp: u32,
    max: usize,
) -> Result<Vec<ScalingRow>> {
    let mut scene = Scene::from_str(text, source)?;
    scene.width = size.0;
    scene.height = size.1;
    let bytes = data_bytes(&scene);
    let mut counts = Vec::new();
    let mut n = 1;
    while n < max {
        counts.push(n);
        n *= 2;
    }
    counts.push(max.max(1));
    let mut rows = Vec::new();
    for t in counts {
        let out = render(
            &scene,
            &RenderOptions {
                spp,
                seed: 1,
                threads: Some(t),
                ..Default::default()
            },
        )?;
        rows.push(ScalingRow {
            study: format!("threads: {name}"),
            parameter: t.to_string(),
            x: t as f64,
            result: JobResult {
                build_seconds: 0.0,
                render_seconds: out.seconds,
                samples: out.samples,
                lookups: out.stats.lookups,
                data_bytes: bytes,
                peak_rss_kib: None,
            },
            spp,
        });
    }
    Ok(rows)
}
