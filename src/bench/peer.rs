//! The peer section of the benchmark report: brume against Mitsuba 3 (when Python imports it)
//! and against a `pbrt` binary (when one is on PATH), on scenes both renderers express.
//!
//! Method (also printed in the section). Agreement: converged images of both renderers at a low
//! resolution; brume's per-pixel variance of the mean is its sample variance / n, the peer's is
//! estimated from two independent seeds, (a₁ − a₂)²/4 for the mean of the two; the section
//! reports RMSE(brume − peer) against sqrt(mean(σ_b² + σ_p²)), the z-score of the squared
//! difference under "both unbiased" and the ratio of the mean images per channel.
//! Efficiency: both renderers at the same spp ladder with fresh seeds; MSE against the average
//! of the two converged images (unbiased for both once agreement holds, with half the variance
//! of either), less that reference's own variance; efficiency 1/(MSE·seconds) and the ratio
//! brume/peer. Seconds are render time only (no process start, scene load or image write) and
//! both use the same thread count.
//!
//! Parameters: [`PeerOptions`] (`out_dir`: working files; `quick`: 32×24 pixels and shorter
//! ladders, about a minute; `threads`: default all cores).

mod image;
mod mitsuba;
mod pbrt;

pub use image::{agreement, mse_against, Agreement, Image};
pub use mitsuba::{
    driver_script, find_mitsuba, job_with, run as run_mitsuba, twin, MitsubaRun, Twin,
};

use crate::render::{render, RenderOptions};
use crate::scene::Scene;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of the peer section.
pub struct PeerOptions {
    pub out_dir: std::path::PathBuf,
    pub quick: bool,
    pub threads: Option<usize>,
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
    let out = render(
        scene,
        &RenderOptions {
            spp,
            seed,
            threads,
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

/// One renderer's image at some spp and its render seconds.
pub(crate) struct Shot {
    pub image: Image,
    pub seconds: f64,
}

/// A finished comparison of brume with one peer on one scene.
pub(crate) struct Comparison {
    pub scene: String,
    pub resolution: [u32; 2],
    pub converged_spp: (u32, u32),
    pub agreement: Agreement,
    /// (spp, brume shot, peer shot, brume MSE, peer MSE).
    pub ladder: Vec<(u32, f64, f64, f64, f64)>,
    pub note: String,
}

/// Compare: converged renders, then the ladder. `brume(spp, seed)` and `peer(spp, seed)`.
pub(crate) fn compare(
    scene: &str,
    resolution: [u32; 2],
    converged: (u32, u32),
    ladder: &[u32],
    mut brume: impl FnMut(u32, u64) -> Result<BrumeRun>,
    mut peer: impl FnMut(u32, u64) -> Result<Shot>,
) -> Result<Comparison> {
    let b = brume(converged.0, 1)?;
    let p1 = peer(converged.1, 1)?;
    let p2 = peer(converged.1, 2)?;
    p1.image.check_size(&b.mean, scene)?;
    p2.image.check_size(&b.mean, scene)?;
    if !(b.mean.is_finite() && p1.image.is_finite() && p2.image.is_finite()) {
        return Err(Error::Invalid(format!("{scene}: non-finite pixels")));
    }
    let pm = p1.image.zip(&p2.image, |a, c| 0.5 * (a + c));
    let pv = p1.image.zip(&p2.image, |a, c| 0.25 * (a - c) * (a - c));
    let agreement = image::agreement(&b.mean, &b.var, &pm, &pv);
    let reference = b.mean.zip(&pm, |a, c| 0.5 * (a + c));
    let ref_var = b.var.zip(&pv, |a, c| 0.25 * (a + c));
    let mut rows = Vec::new();
    for (k, &spp) in ladder.iter().enumerate() {
        let seed = 100 + k as u64;
        let bs = brume(spp, seed)?;
        let ps = peer(spp, seed)?;
        let mb = mse_against(&bs.mean, &reference, &ref_var);
        let mp = mse_against(&ps.image, &reference, &ref_var);
        rows.push((spp, bs.seconds, ps.seconds, mb, mp));
    }
    Ok(Comparison {
        scene: scene.to_string(),
        resolution,
        converged_spp: converged,
        agreement,
        ladder: rows,
        note: String::new(),
    })
}

/// The Markdown tables of comparisons with `peer`.
pub(crate) fn tables(peer: &str, cs: &[Comparison], md: &mut String) {
    let _ = writeln!(
        md,
        "| scene | pixels | spp brume / {peer} (×2 seeds) | RMSE | expected (noise) | z | mean ratio R, G, B |"
    );
    let _ = writeln!(md, "| --- | --- | --- | --- | --- | --- | --- |");
    for c in cs {
        let a = &c.agreement;
        let _ = writeln!(
            md,
            "| {} | {}×{} | {} / {} | {:.3e} | {:.3e} | {:+.1} | {:.4}, {:.4}, {:.4} |",
            c.scene,
            c.resolution[0],
            c.resolution[1],
            c.converged_spp.0,
            c.converged_spp.1,
            a.rmse,
            a.expected,
            a.z(),
            a.mean_ratio[0],
            a.mean_ratio[1],
            a.mean_ratio[2]
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "| scene | spp | brume s | brume MSE | {peer} s | {peer} MSE | brume 1/(MSE·s) | {peer} 1/(MSE·s) | ratio brume/{peer} |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for c in cs {
        for &(spp, tb, tp, mb, mp) in &c.ladder {
            let (eb, ep) = (1.0 / (mb * tb), 1.0 / (mp * tp));
            let _ = writeln!(
                md,
                "| {} | {spp} | {tb:.3} | {mb:.3e} | {tp:.3} | {mp:.3e} | {eb:.3e} | {ep:.3e} | {:.2} |",
                c.scene,
                eb / ep
            );
        }
    }
    for c in cs {
        if !c.note.is_empty() {
            let _ = writeln!(md, "\n{}: {}", c.scene, c.note);
        }
    }
    let _ = writeln!(md);
}

fn source_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Settings for one run of the section.
struct Plan {
    resolution_div: u32,
    converged: (u32, u32),
    ladder: Vec<u32>,
}

fn plan(quick: bool) -> Plan {
    if quick {
        Plan {
            resolution_div: 2,
            converged: (512, 256),
            ladder: vec![4, 16, 64],
        }
    } else {
        Plan {
            resolution_div: 1,
            converged: (2048, 1024),
            ladder: vec![4, 16, 64, 256],
        }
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
    let plan = plan(opts.quick);
    let dir = opts.out_dir.join("peer_mitsuba");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut cs = Vec::new();
    let mut version = String::new();
    for rel in MITSUBA_SCENES {
        let file = source_path(rel);
        let base = twin(&file, None)?;
        let res = base.resolution.map(|v| (v / plan.resolution_div).max(1));
        let t = twin(&file, Some(res))?;
        if let Some(bytes) = &t.vol {
            let name = t.job["medium"]["vol"].as_str().unwrap_or("grid.vol");
            let p = dir.join(name);
            std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))?;
        }
        let scene = load_at(&file, Some(res))?;
        let stem = t.job["name"].as_str().unwrap_or("scene").to_string();
        let mut loads = Vec::new();
        let mut c = compare(
            &stem,
            res,
            plan.converged,
            &plan.ladder,
            |spp, seed| render_brume(&scene, spp, seed, Some(threads)),
            |spp, seed| {
                let out = format!("{stem}_{spp}_{seed}.exr");
                let job = job_with(&t.job, spp, seed, Some(threads), &out);
                let run = run_mitsuba(&python, &dir, &format!("{stem}_{spp}_{seed}"), &job)?;
                loads.push(run.load_seconds);
                version.clone_from(&run.version);
                Ok(Shot {
                    image: Image::read_exr(&dir.join(&out))?,
                    seconds: run.render_seconds,
                })
            },
        )?;
        let max_load = loads.iter().copied().fold(0.0, f64::max);
        c.note = format!("Mitsuba scene load (excluded from its seconds) at most {max_load:.3} s.");
        cs.push(c);
    }
    let _ = writeln!(
        md,
        "Mitsuba {version}, `scalar_rgb`, `volpath` (max_depth = brume's + 1: Mitsuba counts the \
         camera vertex), independent sampler, box filter; brume's `path` integrator. Both on \
         {threads} thread(s) (Mitsuba via `drjit.set_thread_count`). The twins are translated \
         from `scenes/bench/mitsuba_*.toml` (grid: the density exported as a zero-padded `.vol` \
         placed so the two trilinear fields coincide).\n"
    );
    let _ = writeln!(
        md,
        "Agreement: converged images; brume's per-pixel variance from its samples, Mitsuba's \
         from two seeds ((a₁ − a₂)²/4 for their mean); z = (RMSE² − expected²)/sd, |z| ≤ 5 \
         means agreement within noise. Efficiency: the same spp ladder with fresh seeds, MSE \
         against the average of the two converged images (unbiased for both when they agree) \
         less that reference's own variance; seconds are render time only.\n"
    );
    tables("Mitsuba", &cs, md);
    Ok(())
}

/// The peer section.
pub fn peer_section(opts: &PeerOptions) -> crate::Result<PeerSection> {
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut md = String::from("## Peer renderers\n\n");
    mitsuba_part(opts, threads, &mut md)?;
    pbrt::pbrt_part(opts, threads, &mut md)?;
    Ok(PeerSection { markdown: md })
}
