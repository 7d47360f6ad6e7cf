//! One uniform pass of the render loop: one more sample in every pixel, tiles rendered in
//! parallel, then their samples added into the film in parallel, one band of tile rows per task
//! (each pixel still takes its samples in sample order, so the sums are those of a serial add).

use super::{pixel_sample, SampleScene, TileSamples, TILE};
use crate::film::{Film, SampleValue};
use crate::math;
use crate::scene::Scene;
use rayon::prelude::*;

/// One uniform pass: one more sample in every pixel, tiles in parallel. A pixel's next sample
/// index is the number of samples it already has, so uniform passes use index = pass. With
/// `cost`, each pixel's medium lookups are added to it (the adaptive allocation's cost per
/// sample). Film pixel `(x, y)` is image pixel `(x, y) + origin`.
///
/// `cut` is asked before every tile (time limit, Ctrl-C): once it says stop, the remaining tiles
/// are skipped and the whole pass is discarded (`None`, the film untouched), so a stop takes
/// effect within one tile's time and the image keeps whole passes only.
pub(super) fn run_pass(
    scene: &Scene,
    seed: u64,
    total: u32,
    film: &mut Film,
    cost: Option<&mut [u64]>,
    origin: (u32, u32),
    cut: &(dyn Fn() -> bool + Sync),
) -> Option<u64> {
    let (w, h) = (film.width, film.height);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let current: &Film = film;
    let results: Option<Vec<TileSamples>> = (0..tiles_x * tiles_y)
        .into_par_iter()
        .map_init(SampleScene::default, |scratch, t| {
            if cut() {
                return None;
            }
            let (x0, y0) = ((t % tiles_x) * TILE, (t / tiles_x) * TILE);
            let mut v = Vec::with_capacity((TILE * TILE) as usize);
            for y in y0..(y0 + TILE).min(h) {
                for x in x0..(x0 + TILE).min(w) {
                    let s = current.next_sample(x, y);
                    let before = crate::stats::thread_lookups();
                    let value =
                        pixel_sample(scene, scratch, seed, x + origin.0, y + origin.1, s, total);
                    v.push((value, crate::stats::thread_lookups() - before));
                }
            }
            crate::stats::flush();
            Some((t, v))
        })
        .collect();
    let results = results?;
    // The samples go into the film on the workers too, one band of tile rows per task (each
    // pixel still takes its samples in sample order, so the sums do not change).
    let mut costs: Vec<Option<&mut [u64]>> = match cost {
        Some(c) => c.chunks_mut((w * TILE) as usize).map(Some).collect(),
        None => Vec::new(),
    };
    costs.resize_with(tiles_y as usize, || None);
    let mut bands = film.bands(TILE);
    let (nonfinite, saturated) = bands
        .par_iter_mut()
        .zip(results.par_chunks(tiles_x as usize))
        .zip(costs.par_iter_mut())
        .map(|((band, row), cost)| {
            let mut nonfinite = 0;
            for (t, values) in row {
                let (x0, y0) = ((t % tiles_x) * TILE, (t / tiles_x) * TILE);
                let mut it = values.iter();
                for y in y0..(y0 + TILE).min(h) {
                    for x in x0..(x0 + TILE).min(w) {
                        let (v, lookups) = it.next().copied().unwrap_or_default();
                        if let Some(c) = cost.as_deref_mut() {
                            c[((y - y0) * w + x) as usize] += lookups;
                        }
                        nonfinite += add_sample(band, x, y, v);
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

/// Add one sample to pixel `(x, y)`; a non-finite one is added as zero. Returns 1 for a
/// non-finite sample, else 0 (the count [`RenderOutput::nonfinite`] reports).
pub(super) fn add_sample(film: &mut impl AddSample, x: u32, y: u32, v: SampleValue) -> u64 {
    if math::is_finite(v.rgb) && v.alpha.is_finite() {
        film.add(x, y, v);
        0
    } else {
        film.add(x, y, SampleValue::default());
        1
    }
}

/// What takes samples: a whole film, or one band of it.
pub(super) trait AddSample {
    fn add(&mut self, x: u32, y: u32, v: SampleValue);
}

impl AddSample for Film {
    fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        Film::add(self, x, y, v)
    }
}

impl AddSample for crate::film::FilmBand<'_> {
    fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        crate::film::FilmBand::add(self, x, y, v)
    }
}
