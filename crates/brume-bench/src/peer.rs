//! The peer section of the benchmark report: brume against Mitsuba 3 (when Python imports it)
//! and against a `pbrt` binary (when one is on PATH), on scenes both renderers express.
//!
//! Method ([`efficiency`], also printed in the section): both renderers in one run, each
//! against its own high-spp reference; the references' agreement (per-channel mean difference
//! over its standard error, z of the squared pixel difference); efficiency 1/(MSE·seconds) along
//! an spp ladder and the ratio brume ÷ peer, unbiased settings, brume `--adaptive` apart.
//! Seconds are render time only (no process start, scene load or image write; for pbrt, which
//! does not report it, its measured start-up is subtracted, see [`pbrt`]) and both use the
//! same thread count. pbrt-v4 renders `scenes/pbrt/{fog_box,cloud,smoke}.pbrt` (read by both);
//! Mitsuba 3 the twins `scenes/bench/mitsuba_*.toml`.
//!
//! Parameters: [`PeerOptions`] (`out_dir`: working files; `quick`: 32×24 pixels and shorter
//! ladders, about a minute; `threads`: default all cores; `peers`: which peers).

pub mod efficiency;
mod image;
mod mitsuba;
pub mod pbrt;
mod pbrt_grid;
mod pbrt_section;

pub use efficiency::{measure, Measurement, Plan, Rung};
pub use image::{agreement, mse_against, Agreement, Image};
pub use mitsuba::{
    driver_script, find_mitsuba, job_with, run as run_mitsuba, twin, MitsubaRun, Twin,
};
pub use pbrt_grid::{
    nonzero_bbox, smoke_density_text, twin_text, uniformgrid_text, GridTwin, SMOKE_TWIN,
};
pub use pbrt_section::{prepare_pbrt_scene, PbrtBenchScene, PBRT_SCENES};

use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of the peer section.
pub struct PeerOptions {
    pub out_dir: std::path::PathBuf,
    pub quick: bool,
    pub threads: Option<usize>,
    /// Which peers to run (default all available).
    pub peers: Peers,
}

/// The section's Markdown.
pub struct PeerSection {
    pub markdown: String,
}

/// The twin scenes, relative to the source tree.
pub const MITSUBA_SCENES: [&str; 2] = [
    "scenes/bench/mitsuba_cube.toml",
    "scenes/bench/mitsuba_grid.toml",
];

/// Translate `file` at `resolution` and write its job (`NAME.job.json`, without render
/// settings) and, for a grid medium, `NAME.vol` into `dir`.
pub fn write_twin(file: &Path, resolution: Option<[u32; 2]>, dir: &Path) -> Result<Twin> {
    let t = twin(file, resolution)?;
    let name = t.job["name"].as_str().unwrap_or("scene").to_string();
    let p = dir.join(format!("{name}.job.json"));
    let text = serde_json::to_string_pretty(&t.job)
        .map_err(|e| Error::Invalid(format!("cannot encode the Mitsuba job: {e}")))?;
    std::fs::write(&p, text + "\n").map_err(|e| Error::io(&p, e))?;
    if let Some(bytes) = &t.vol {
        let p = dir.join(format!("{name}.vol"));
        std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))?;
    }
    Ok(t)
}

/// A brume render: mean image, per-pixel variance of the mean, render seconds.
#[derive(Clone, Debug)]
pub struct BrumeRun {
    pub mean: Image,
    pub var: Image,
    pub seconds: f64,
}

/// Render `scene` with brume (uniform sampling) and collect mean and variance images.
pub fn render_brume(
    scene: &Scene,
    spp: u32,
    seed: u64,
    threads: Option<usize>,
) -> Result<BrumeRun> {
    render_brume_with(scene, spp, seed, threads, false)
}

/// [`render_brume`], with adaptive sampling when `adaptive` (same spp budget).
pub fn render_brume_with(
    scene: &Scene,
    spp: u32,
    seed: u64,
    threads: Option<usize>,
    adaptive: bool,
) -> Result<BrumeRun> {
    let out = render(
        scene,
        &RenderOptions {
            spp,
            seed,
            threads,
            adaptive,
            ..Default::default()
        },
    )?;
    let (w, h) = (scene.width, scene.height);
    let mut mean = Image::new(w, h);
    let mut var = Image::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            mean.rgb[i] = out.film.mean(x, y).0.to_array();
            let se = out.film.std_error(x, y);
            var.rgb[i] = (se * se).to_array();
        }
    }
    Ok(BrumeRun {
        mean,
        var,
        seconds: out.seconds,
    })
}

/// Load a brume scene file at another resolution (same aspect ratio keeps the picture).
pub fn load_at(file: &Path, resolution: Option<[u32; 2]>) -> Result<Scene> {
    let mut s = Scene::load(file)?;
    if let Some([w, h]) = resolution {
        s.width = w;
        s.height = h;
    }
    Ok(s)
}

fn source_path(rel: &str) -> PathBuf {
    crate::source_root().join(rel)
}

/// The Mitsuba twins' resolution divisor and sample counts.
fn mitsuba_plan(quick: bool) -> (u32, Plan) {
    if quick {
        (
            2,
            Plan {
                reference_spp: 512,
                ladder: vec![4, 16, 64],
                adaptive: true,
                top_repeats: 1,
            },
        )
    } else {
        (
            1,
            Plan {
                reference_spp: 2048,
                ladder: vec![4, 16, 64, 256],
                adaptive: true,
                top_repeats: 3,
            },
        )
    }
}

/// Compare brume with Mitsuba 3 on every twin scene.
fn mitsuba_part(opts: &PeerOptions, threads: usize, md: &mut String) -> Result<()> {
    let _ = writeln!(md, "### Mitsuba 3\n");
    let python = match find_mitsuba() {
        Ok(p) => p,
        Err(why) => {
            let _ = writeln!(md, "Skipped: {why}.\n");
            return Ok(());
        }
    };
    if !driver_script().is_file() {
        let _ = writeln!(
            md,
            "Skipped: the driver `bench/peers/mitsuba_render.py` is missing.\n"
        );
        return Ok(());
    }
    let (div, plan) = mitsuba_plan(opts.quick);
    let dir = opts.out_dir.join("peer_mitsuba");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut ms = Vec::new();
    let mut version = String::new();
    for rel in MITSUBA_SCENES {
        let file = source_path(rel);
        let base = twin(&file, None)?;
        let res = base.resolution.map(|v| (v / div).max(1));
        let t = twin(&file, Some(res))?;
        if let Some(bytes) = &t.vol {
            let name = t.job["medium"]["vol"].as_str().unwrap_or("grid.vol");
            let p = dir.join(name);
            std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))?;
        }
        let scene = load_at(&file, Some(res))?;
        let stem = t.job["name"].as_str().unwrap_or("scene").to_string();
        let mut loads = Vec::new();
        let mut m = measure(
            &stem,
            &plan,
            |spp, seed, adaptive| render_brume_with(&scene, spp, seed, Some(threads), adaptive),
            |spp, seed| {
                let out = format!("{stem}_{spp}_{seed}.exr");
                let job = job_with(&t.job, spp, seed, Some(threads), &out);
                let run = run_mitsuba(&python, &dir, &format!("{stem}_{spp}_{seed}"), &job)?;
                loads.push(run.load_seconds);
                version.clone_from(&run.version);
                Ok((Image::read_exr(&dir.join(&out))?, run.render_seconds))
            },
        )?;
        let max_load = loads.iter().copied().fold(0.0, f64::max);
        m.note = format!(
            "Mitsuba's scene load (excluded from its seconds) took at most {max_load:.3} s."
        );
        ms.push(m);
    }
    let _ = writeln!(
        md,
        "Mitsuba {version}, `scalar_rgb`, `volpath` (max_depth = brume's + 1: Mitsuba counts the \
         camera vertex), independent sampler, box filter; brume's `path` integrator. Both on \
         {threads} thread(s) (Mitsuba via `drjit.set_thread_count`); Mitsuba's seconds are \
         `mi.render` only. The twins are translated from `scenes/bench/mitsuba_*.toml` (grid: \
         the density exported as a zero-padded `.vol` placed so the two trilinear fields \
         coincide).\n"
    );
    md.push_str(&efficiency::method("Mitsuba", opts.quick));
    md.push('\n');
    efficiency::tables("Mitsuba", &ms, md);
    Ok(())
}

/// Which peers the section runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Peers {
    /// Every peer that is available.
    #[default]
    All,
    /// pbrt-v4 only.
    Pbrt,
    /// Mitsuba 3 only.
    Mitsuba,
}

/// The peer section.
pub fn peer_section(opts: &PeerOptions) -> brume::Result<PeerSection> {
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut md = String::from("## Peer renderers\n\n");
    if opts.peers != Peers::Pbrt {
        mitsuba_part(opts, threads, &mut md)?;
    }
    if opts.peers != Peers::Mitsuba {
        pbrt_section::pbrt_part(opts, threads, &mut md)?;
    }
    Ok(PeerSection { markdown: md })
}
