//! The render loop: whole-image passes of the same number of samples in every pixel (one at
//! first, then as many as take about 0.1 s), tiles on rayon, deterministic per-pixel seeding, a
//! time limit and a stop flag checked between passes and inside them (per tile; a pass cut short
//! is discarded, so the image holds whole passes only).
//!
//! Determinism: the sample `s` of pixel `(x, y)` depends only on `(seed, x, y, s)`, and each
//! pixel's samples are summed exactly (fixed-point integers), so the image is bit-identical
//! whatever the thread count, the tile schedule or the samples per pass.
//!
//! This module holds the options, the output and what one camera sample is (sub-pixel strata,
//! shutter time); `pass` runs one uniform pass, `adaptive` the adaptive passes, and `run` the
//! loop that drives them (plan, starting film, checkpoints, limits, the two phases).

mod adaptive;
mod pass;
mod run;

use pass::{finite_or_zero, Pass};

use crate::film::{Film, SampleValue};
use crate::sampler::{mix64, permute, Sampler};
pub use crate::scene::motion::SampleScene;
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, AtomicU32};
use std::sync::Arc;

/// Most worker threads a render starts (`threads` above it is clamped; the CLI clamps to the
/// cores available).
pub const MAX_THREADS: usize = 256;

/// Edge length of a square tile, pixels.
pub const TILE: u32 = 8;

/// How to render.
/// What a progress display hears while a render runs: the samples per pixel it is heading for,
/// after every pass the samples per pixel done (the mean, for adaptive passes) with a status
/// line (speed, estimated error and time to the target), and the end. The library draws
/// nothing itself; the CLI draws a bar on stderr.
pub trait Progress: Send + Sync {
    /// The render starts; it will take `total_spp` samples per pixel at most.
    fn start(&self, total_spp: u32);
    /// After a pass: `spp` samples per pixel done, and a status line.
    fn update(&self, spp: u64, status: &str);
    /// The render's passes are over (the display may clear itself).
    fn finish(&self);
}

/// A shared [`Progress`] display (in [`RenderOptions::progress`]).
#[derive(Clone)]
pub struct ProgressSink(pub Arc<dyn Progress>);

impl std::fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("ProgressSink")
    }
}

#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Samples per pixel to reach.
    pub spp: u32,
    pub seed: u64,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Stop before a pass that would end after this many seconds; a pass still running when
    /// they have passed is cut (within one tile) and discarded, so the image may have 0 spp.
    pub time_limit: Option<f64>,
    /// Told the samples per pixel done and a status line after every pass (the CLI draws a
    /// progress bar from it; `None`: nothing is shown).
    pub progress: Option<ProgressSink>,
    /// Set from outside (Ctrl-C) to stop within one tile; the pass it cuts is discarded.
    pub stop: Option<Arc<AtomicBool>>,
    /// Stop once the estimated relative RMSE over the pixels that see something
    /// ([`target_estimate`]) is at most this (checked after every pass from 2·BATCHES spp on);
    /// `spp` and `time_limit` still bound it.
    pub target_error: Option<f64>,
    /// Write the accumulated state here every `checkpoint_interval` seconds (at pass boundaries)
    /// and when the render ends early.
    pub checkpoint: Option<std::path::PathBuf>,
    pub checkpoint_interval: f64,
    /// Hash of the scene, recorded in checkpoints and checked on resume.
    pub scene_hash: u64,
    /// Continue from a checkpoint: its film, the passes done, and (adaptive renders) its
    /// per-pixel medium lookups (same scene, seed and spp).
    pub resume: Option<(Film, u32, Option<Vec<u64>>)>,
    /// Accumulate compositing AOVs (depth, albedo, transmittance).
    pub aovs: bool,
    /// Spend passes after a uniform floor on the pixels with the highest estimated relative
    /// error (same total budget spp × pixels). Per-pixel stopping decisions depend on each
    /// pixel's own samples, which biases the result slightly (documented in scene-format.md).
    pub adaptive: bool,
    /// Render only the pixels `[x0, x1) × [y0, y1)` of the image (`--crop`): the film is the
    /// window's size, and each pixel gets exactly the samples it gets in the full render.
    pub crop: Option<[u32; 4]>,
    /// Set after every pass to the samples per pixel done (the mean, for adaptive passes), for
    /// a progress display in another thread (the Python API's callback).
    pub progress_spp: Option<Arc<AtomicU32>>,
    /// Render only samples `[A, B)` of every pixel (a part of a frame, `B ≤ spp`; uniform
    /// renders only). `None`: samples `[0, spp)`.
    pub samples: Option<(u32, u32)>,
    /// The sample count the sub-pixel strata are laid out for (default `spp`); a render
    /// resumed to a higher `spp` keeps its checkpoint's layout.
    pub strata_spp: Option<u32>,
    /// The files the scene read, with content hashes (recorded in checkpoints).
    pub inputs: Vec<crate::input::InputFile>,
}

/// The pixel window `[x0, x1) × [y0, y1)` that `crop` asks of a `width × height` image.
pub fn crop_window(crop: Option<[u32; 4]>, width: u32, height: u32) -> crate::Result<[u32; 4]> {
    match crop {
        None => Ok([0, 0, width, height]),
        Some([x0, y0, x1, y1]) if x0 < x1 && y0 < y1 && x1 <= width && y1 <= height => {
            Ok([x0, y0, x1, y1])
        }
        Some(c) => Err(crate::Error::Invalid(format!(
            "crop window {c:?} (x0, y0, x1, y1) is empty or not inside the {width}×{height} image"
        ))),
    }
}

/// What a render produced.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    pub film: Film,
    /// Samples per pixel actually reached.
    pub spp: u32,
    pub seconds: f64,
    /// Camera samples taken.
    pub samples: u64,
    /// Samples whose value was NaN or infinite (discarded: they add zero).
    pub nonfinite: u64,
    /// Whether the render stopped before reaching `spp` (time limit or stop flag).
    pub interrupted: bool,
    /// Work counters (medium lookups, tentative collisions, majorant tightness).
    pub stats: crate::stats::Totals,
    /// Whether `target_error` was reached.
    pub reached_target: bool,
    /// When a stop or the time limit came while the path guide was training: the training
    /// paths traced by then (of [`crate::guide::TRAINING_PATHS`]). No pass ran (`interrupted`
    /// is set; the film is the starting one).
    pub guide_cut: Option<u32>,
}

/// The sub-pixel position of sample `s` of `total` in pixel `(x, y)`: a jittered stratum of an
/// `nx × ny ≥ total` grid, strata assigned by a per-pixel permutation so every sample is
/// uniformly distributed over the pixel on its own (the box filter stays unbiased whatever
/// sample count a time limit stops at).
#[inline]
pub fn subpixel(
    seed: u64,
    x: u32,
    y: u32,
    s: u32,
    total: u32,
    sampler: &mut Sampler,
) -> (f64, f64) {
    // The strata grid has at most 65535² cells (so `nx·ny` fits in u32 whatever `total` is);
    // beyond that, samples start new permuted cycles as adaptive ones do.
    let total = total.clamp(1, 65535 * 65535);
    let nx = (total as f64).sqrt().ceil() as u32;
    let ny = total.div_ceil(nx);
    let key = seed ^ ((y as u64) << 32 | x as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    // Samples past the grid (adaptive sampling) start a new cycle with its own permutation, so
    // a partial cycle is spread over the pixel rather than filling its first rows.
    let cells = nx * ny;
    let cycle = (s / cells) as u64;
    let cell = permute(
        s % cells,
        cells,
        key ^ cycle.wrapping_mul(0xd6e8_feb8_6659_fd93),
    );
    let (cx, cy) = (cell % nx, cell / nx);
    let (u, v) = (
        sampler.next_f64_unstratified(),
        sampler.next_f64_unstratified(),
    );
    ((cx as f64 + u) / nx as f64, (cy as f64 + v) / ny as f64)
}

/// The shutter position in `[0, 1)` of sample `s` of `total` in pixel `(x, y)`: a jittered
/// stratum, strata permuted per pixel, from a stream of its own (the other numbers of the
/// sample do not change with a shutter).
#[inline]
fn shutter_u(seed: u64, x: u32, y: u32, s: u32, total: u32) -> f64 {
    let total = total.max(1);
    let key = mix64(seed ^ 0x5851_f42d_4c95_7f2d) ^ ((y as u64) << 32 | x as u64);
    let cycle = (s / total) as u64;
    let cell = permute(
        s % total,
        total,
        key ^ cycle.wrapping_mul(0x9e37_79b9_7f4a_7c15),
    );
    let jitter = Sampler::for_pixel(seed ^ 0x2545_f491_4f6c_dd1d, x, y, s).next_f64();
    (cell as f64 + jitter) / total as f64
}

/// One camera sample of pixel `(x, y)`. `scratch` is the worker's copy of the scene for values
/// keyframed within the shutter (untouched unless the scene has some).
#[inline]
pub fn pixel_sample(
    scene: &Scene,
    scratch: &mut SampleScene,
    seed: u64,
    x: u32,
    y: u32,
    s: u32,
    total: u32,
) -> SampleValue {
    let mut sampler = Sampler::for_pixel_sample(seed, x, y, s, total);
    if let crate::camera::Camera::IrradianceMeter { position, normal } = scene.camera {
        return scene
            .integrator
            .irradiance(scene, position, normal, &mut sampler);
    }
    let (u, v) = subpixel(seed, x, y, s, total, &mut sampler);
    let (fx, fy) = (x as f64 + u, y as f64 + v);
    let (ray, scene) = film_ray(scene, scratch, fx, fy, || shutter_u(seed, x, y, s, total));
    scene.integrator.radiance(scene, &ray, &mut sampler)
}

/// The camera ray through film position `(fx, fy)` (pixels) and the scene it sees: `scene`
/// itself without a shutter; with one, the shutter time at `shutter()` ∈ [0, 1) (called only
/// then) is set for moving grids and the worker's `scratch` copy holds the keyframed values.
#[inline]
pub fn film_ray<'a>(
    scene: &'a Scene,
    scratch: &'a mut SampleScene,
    fx: f64,
    fy: f64,
    shutter: impl FnOnce() -> f64,
) -> (crate::math::Ray, &'a Scene) {
    match &scene.shutter {
        None => (scene.camera.ray(fx, fy, scene.width, scene.height), scene),
        Some(sh) => {
            let t = sh.time(shutter());
            crate::grid::velocity::set_time(t);
            let ray = sh.ray(t, fx, fy, scene.width, scene.height);
            (ray, scratch.at(scene, t))
        }
    }
}

/// Towards `--target-error`: with the estimate `est` after `count` samples (or passes), the
/// error taken to fall as 1/√count, the further samples (passes) needed to reach `target`.
fn still_needed(est: f64, target: f64, count: f64) -> f64 {
    (count * (est / target).powi(2) - count).max(0.0)
}

/// The estimate `target_error` is judged by: the relative RMSE over the pixels that see a medium
/// or a surface (background pixels have no error and would dilute it), or over the whole image
/// when no pixel sees anything.
pub fn target_estimate(film: &Film) -> f64 {
    let e = film.error_summary();
    if e.medium_pixels > 0 {
        e.rel_rmse_medium
    } else {
        e.rel_rmse
    }
}

/// Render `scene` under `opts` (the loop is in module `run`).
pub fn render(scene: &Scene, opts: &RenderOptions) -> crate::Result<RenderOutput> {
    run::render(scene, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_bijection() {
        for n in [1u32, 2, 3, 7, 16, 17, 100, 1000] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let p = permute(i, n, 12345 + n as u64);
                assert!(p < n);
                assert!(!seen[p as usize], "n={n} i={i}");
                seen[p as usize] = true;
            }
        }
    }

    #[test]
    fn subpixel_samples_cover_strata() {
        // 16 samples → 4×4 strata, each hit exactly once.
        let mut hit = [0; 16];
        for s in 0..16 {
            let mut smp = Sampler::for_pixel(3, 5, 7, s);
            let (u, v) = subpixel(3, 5, 7, s, 16, &mut smp);
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            hit[(u * 4.0) as usize + 4 * (v * 4.0) as usize] += 1;
        }
        assert!(hit.iter().all(|&h| h == 1), "{hit:?}");
    }

    #[test]
    fn samples_past_the_grid_start_new_permuted_cycles() {
        // 16 strata; samples 16..32 cover them again, in another order; a partial third cycle
        // (samples 32..36) is not confined to the first row of strata.
        let cell = |s: u32| {
            let mut smp = Sampler::for_pixel(3, 5, 7, s);
            let (u, v) = subpixel(3, 5, 7, s, 16, &mut smp);
            (u * 4.0) as usize + 4 * (v * 4.0) as usize
        };
        let first: Vec<usize> = (0..16).map(cell).collect();
        let second: Vec<usize> = (16..32).map(cell).collect();
        let mut sorted = second.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..16).collect::<Vec<_>>());
        assert_ne!(first, second);
        let rows_of_partial: Vec<usize> = (32..36).map(|s| cell(s) / 4).collect();
        assert!(
            rows_of_partial.iter().any(|&r| r > 0),
            "{rows_of_partial:?}"
        );
    }
}
