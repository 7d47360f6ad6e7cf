//! One uniform pass of the render loop: `count` more samples in every pixel, tiles rendered in
//! parallel into buffers kept from pass to pass, then added into the film in parallel, one band
//! of tile rows per task (each pixel still takes its samples in sample order, so the sums are
//! those of a serial add).

use super::{pixel_sample, SampleScene, TILE};
use crate::film::{Film, SampleValue};
use crate::math;
use crate::scene::Scene;
use rayon::prelude::*;

/// What every uniform pass of a render shares.
pub(super) struct Pass<'a> {
    pub scene: &'a Scene,
    pub seed: u64,
    /// The sample count the strata are laid out for.
    pub strata: u32,
    /// Film pixel `(x, y)` is image pixel `(x, y) + origin`.
    pub origin: (u32, u32),
    /// Asked before every tile (time limit, Ctrl-C).
    pub cut: &'a (dyn Fn() -> bool + Sync),
}

/// One tile's samples of a pass, pixel-major (each pixel's samples in sample order, a
/// non-finite one already replaced by zero), its pixels' medium lookups, and how many samples
/// were non-finite. Kept from pass to pass, so a pass allocates nothing once the buffers have
/// grown to its size.
#[derive(Default)]
pub(super) struct TileBuffer {
    values: Vec<SampleValue>,
    lookups: Vec<u64>,
    nonfinite: u64,
}

impl Pass<'_> {
    /// One uniform pass: `count` more samples in every pixel, tiles in parallel. A pixel's next
    /// sample index is the number of samples it already has, so uniform passes of counts
    /// `k₀, k₁, …` take samples `[0, k₀)`, `[k₀, k₀ + k₁)`, … of every pixel; the image does
    /// not depend on how the samples are cut into passes. With `cost`, each pixel's medium
    /// lookups are added to it (the adaptive allocation's cost per sample).
    ///
    /// Once `cut` says stop, the remaining tiles are skipped and the whole pass is discarded
    /// (`None`, the film untouched), so a stop takes effect within one tile's time and the
    /// image keeps whole passes only. Returns the non-finite samples (added as zero).
    pub(super) fn run(
        &self,
        film: &mut Film,
        cost: Option<&mut [u64]>,
        count: u32,
        buffers: &mut Vec<TileBuffer>,
    ) -> Option<u64> {
        let (w, h) = (film.width, film.height);
        let tiles_x = w.div_ceil(TILE);
        let tiles_y = h.div_ceil(TILE);
        buffers.resize_with((tiles_x * tiles_y) as usize, TileBuffer::default);
        let current: &Film = film;
        let (scene, seed, strata, origin) = (self.scene, self.seed, self.strata, self.origin);
        let complete = buffers
            .par_iter_mut()
            .enumerate()
            // One tile per job: tiles differ in cost by orders of magnitude (empty sky beside
            // dense smoke), and rayon's default split left one worker idle at the end of every
            // pass (`smoke`, 2 threads: 1.76x the 1-thread speed; one tile per job, 1.91x).
            .with_max_len(1)
            .map_init(SampleScene::default, |scratch, (t, buf)| {
                if (self.cut)() {
                    return false;
                }
                let t = t as u32;
                let (x0, y0) = ((t % tiles_x) * TILE, (t / tiles_x) * TILE);
                buf.values.clear();
                buf.lookups.clear();
                buf.nonfinite = 0;
                for y in y0..(y0 + TILE).min(h) {
                    for x in x0..(x0 + TILE).min(w) {
                        let first = current.next_sample(x, y);
                        let before = crate::stats::thread_lookups();
                        for s in first..first + count {
                            let (ix, iy) = (x + origin.0, y + origin.1);
                            let v = pixel_sample(scene, scratch, seed, ix, iy, s, strata);
                            let (v, bad) = finite_or_zero(v);
                            buf.values.push(v);
                            buf.nonfinite += bad;
                        }
                        buf.lookups.push(crate::stats::thread_lookups() - before);
                    }
                }
                crate::stats::flush();
                true
            })
            .all(|done| done);
        if !complete {
            return None;
        }
        // The samples go into the film on the workers too, one band of tile rows per task
        // (each pixel still takes its samples in sample order, so the sums do not change).
        let mut costs: Vec<Option<&mut [u64]>> = match cost {
            Some(c) => c.chunks_mut((w * TILE) as usize).map(Some).collect(),
            None => Vec::new(),
        };
        costs.resize_with(tiles_y as usize, || None);
        let mut bands = film.bands(TILE);
        let (nonfinite, saturated) = bands
            .par_iter_mut()
            .zip(buffers.par_chunks(tiles_x as usize))
            .zip(costs.par_iter_mut())
            .enumerate()
            .map(|(ty, ((band, row), cost))| {
                let mut nonfinite = 0;
                for (tx, buf) in row.iter().enumerate() {
                    nonfinite += buf.nonfinite;
                    let (x0, y0) = (tx as u32 * TILE, ty as u32 * TILE);
                    let mut runs = buf.values.chunks_exact(count as usize);
                    let mut lookups = buf.lookups.iter();
                    for y in y0..(y0 + TILE).min(h) {
                        for x in x0..(x0 + TILE).min(w) {
                            let run = runs.next().unwrap_or_default();
                            if let Some(c) = cost.as_deref_mut() {
                                c[((y - y0) * w + x) as usize] += lookups.next().unwrap_or(&0);
                            }
                            band.add_run(x, y, run);
                        }
                    }
                }
                (nonfinite, band.saturated())
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        drop(bands);
        film.count_saturated(saturated);
        Some(nonfinite)
    }
}

/// A sample as the film takes it: a non-finite one becomes zero, flagged by 1 (the count
/// [`super::RenderOutput::nonfinite`] reports).
pub(super) fn finite_or_zero(v: SampleValue) -> (SampleValue, u64) {
    if math::is_finite(v.rgb) && v.alpha.is_finite() {
        (v, 0)
    } else {
        (SampleValue::default(), 1)
    }
}
