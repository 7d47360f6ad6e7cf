//! Adaptive sampling: after a uniform floor, each pass decides how many more samples every
//! pixel gets, from the samples it already has, and renders them as one flat, balanced list.
//!
//! **Objective.** The film's error measure is the mean over pixels of the relative error²
//! vᵢ/nᵢ, with vᵢ = |Var L|ᵢ/(|L|²ᵢ + 10⁻⁴) the per-sample relative variance of pixel i (the
//! measure `--target-error` estimates). Minimising Σᵢ vᵢ/nᵢ at a fixed cost Σᵢ cᵢnᵢ gives
//! Neyman's allocation nᵢ ∝ √(vᵢ/cᵢ); the budget is spp × pixels samples.
//!
//! **Cost.** cᵢ is modelled as [`BASE_COST`] plus the pixel's mean medium lookups per sample
//! (deterministic, so an adaptive render is reproducible; the allocation's efficiency barely
//! depends on the base, measured for 0.5–8 on the bundled scenes).
//!
//! **Variance.** vᵢ comes from all nᵢ samples (n − 1 degrees of freedom: the 8 batch means
//! the error estimate uses are too few to steer by), shrunk towards its 3×3 neighbourhood with
//! a prior worth [`PRIOR_SAMPLES`] samples: w²ᵢ = (nᵢ·ownᵢ + k·meanₙ₃ₓ₃)/(nᵢ + k) for
//! w² = v/c. Early on, a pixel whose first samples missed its rare bright paths borrows its
//! neighbours' variance instead of being stuck at the floor; later its own samples dominate.
//!
//! **Schedule.** Each pass gives every pixel below its share ⌈budget·wᵢ/Σw⌉ up to
//! ⌈[`GROWTH`]·nᵢ⌉ more samples (so the allocation is re-estimated as the samples come in, and
//! the number of passes grows only logarithmically), until the budget is spent. A pass that
//! may take fewer samples than those steps ask for (the end of the budget, or what a target
//! error still needs) shrinks every step by the same factor.
//!
//! **Bias.** How many samples a pixel gets depends on its own values, so the mean of a pixel
//! is not exactly unbiased (docs/scene-format.md, “Adaptive sampling”).

use super::{pixel_sample, SampleScene};
use crate::film::{Film, SampleValue};
use crate::scene::Scene;
use rayon::prelude::*;

/// The modelled cost of a camera sample that looks nothing up, in medium lookups (a rough
/// measured ratio: fitting per-pixel time against lookups gives 0.3–4 on the bundled scenes).
pub const BASE_COST: f64 = 4.0;

/// The weight, in samples, of the neighbourhood's variance in a pixel's estimate.
pub const PRIOR_SAMPLES: f64 = 16.0;

/// How much one pass may grow a pixel's sample count, as a fraction of the samples it has.
pub const GROWTH: f64 = 0.25;

/// The modelled cost of `k` samples that made `lookups` medium lookups.
pub fn cost_units(k: u64, lookups: u64) -> f64 {
    BASE_COST * k as f64 + lookups as f64
}

/// How many samples each pixel (row-major) gets in the next pass: at most `left` in all, the
/// shares being of `budget` samples for the whole render (the spp cap, or with a target error
/// the samples the render is predicted to take). `lookups[i]` is pixel i's medium lookups so
/// far. All zero when no pixel shows variance.
pub fn allocation(film: &Film, lookups: &[u64], budget: u64, left: u64) -> Vec<u32> {
    let pixels = film.pixels();
    // w² = v/c per pixel, from its own samples.
    let own: Vec<f64> = pixels
        .iter()
        .zip(lookups)
        .map(|(p, &l)| {
            let Some(var) = p.sample_variance() else {
                return 0.0;
            };
            let n = p.n as f64;
            // The pixel's own mean, not the film's neighbourhood brightness the error estimate
            // divides by: steering by the latter measured worse (cloud 0.86 against 0.82 RMSE
            // at equal time).
            let v = (var.x + var.y + var.z) / ((p.rgb / n).length_squared() + 1e-4);
            let w2 = v / (BASE_COST + l as f64 / n);
            if w2.is_finite() {
                w2
            } else {
                0.0
            }
        })
        .collect();
    let (w, h) = (film.width as usize, film.height as usize);
    let weights: Vec<f64> = (0..w * h)
        .map(|i| {
            let (mut sum, mut count) = (0.0, 0.0);
            for j in crate::film::neighbourhood(w, h, i) {
                sum += own[j];
                count += 1.0;
            }
            let n = pixels[i].n as f64;
            ((n * own[i] + PRIOR_SAMPLES * sum / count) / (n + PRIOR_SAMPLES)).sqrt()
        })
        .collect();
    let total: f64 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return vec![0; weights.len()];
    }
    // Each pixel's step towards its share, at most a growth of GROWTH per pass.
    let steps: Vec<u64> = weights
        .iter()
        .zip(pixels)
        .map(|(&wi, p)| {
            let deficit = (budget as f64 * wi / total).ceil() - p.n as f64;
            if !(wi > 0.0 && deficit >= 1.0) {
                return 0;
            }
            deficit.min((p.n as f64 * GROWTH).ceil().max(1.0)) as u64
        })
        .collect();
    // When the steps ask for more than `left`, every step shrinks by the same factor
    // left/asked, rounded on the running sum (in integers, so the pass takes exactly `left`),
    // which spreads the pass over the whole image. Handing the samples out first come, first
    // served gave the first rows the pass: with a target error (`left` = the samples still
    // predicted to be needed), one silhouette pixel of a 32×32 sphere took 72 % of a render's
    // samples.
    let asked: u64 = steps.iter().sum();
    if asked <= left {
        return steps.into_iter().map(|k| k as u32).collect();
    }
    let (mut prefix, mut given) = (0u128, 0u64);
    steps
        .iter()
        .map(|&step| {
            prefix += step as u128;
            let upto = (prefix * left as u128 / asked as u128) as u64;
            let k = upto - given;
            given = upto;
            k as u32
        })
        .collect()
}

/// The predicted share of the time spent so far that a pass of `counts` takes: its modelled
/// cost over `spent`, the modelled cost of the samples taken so far ([`cost_units`]);
/// `lookups` per pixel.
pub fn predicted_fraction(film: &Film, counts: &[u32], lookups: &[u64], spent: f64) -> f64 {
    let next: f64 = counts
        .iter()
        .zip(film.pixels())
        .zip(lookups)
        .filter(|((&k, _), _)| k > 0)
        .map(|((&k, p), &l)| k as f64 * (BASE_COST + l as f64 / p.n.max(1) as f64))
        .sum();
    next / spent.max(1.0)
}

/// One pass: `counts[i]` more samples in pixel i (row-major), their medium lookups added to
/// `lookups[i]`. The work is a flat list of pixels, one pixel per rayon job, so it is balanced
/// however few and however clustered the chosen pixels are (a tile schedule would leave a core
/// idle behind the one tile that still has work; so did rayon's default split of the list:
/// `smoke` at 60×80, 2 threads, 1.73–1.78 CPUs busy, one pixel per job 1.94). Samples are added in sample order, so the image is the same for every
/// thread count. Returns the number of non-finite samples (added as zero), or `None` when `cut`
/// said stop before a pixel's samples (the pass is then discarded: film and lookups untouched).
/// Film pixel `(x, y)` is image pixel `(x, y) + origin` (a crop).
#[allow(clippy::too_many_arguments)]
pub fn run_pass(
    scene: &Scene,
    seed: u64,
    total: u32,
    film: &mut Film,
    counts: &[u32],
    lookups: &mut [u64],
    origin: (u32, u32),
    cut: &(dyn Fn() -> bool + Sync),
) -> Option<u64> {
    let w = film.width;
    let work: Vec<(u32, u32, u32)> = counts
        .iter()
        .enumerate()
        .filter(|(_, &k)| k > 0)
        .map(|(i, &k)| (i as u32, film.pixels()[i].n, k))
        .collect();
    let results: Option<Vec<(Vec<SampleValue>, u64)>> = work
        .par_iter()
        .with_max_len(1)
        .map_init(SampleScene::default, |scratch, &(i, n, k)| {
            if cut() {
                return None;
            }
            let (x, y) = (i % w, i / w);
            let before = crate::stats::thread_lookups();
            let values = (n..n + k)
                .map(|s| pixel_sample(scene, scratch, seed, x + origin.0, y + origin.1, s, total))
                .collect();
            Some((values, crate::stats::thread_lookups() - before))
        })
        .collect();
    rayon::broadcast(|_| crate::stats::flush());
    let results = results?;
    let mut nonfinite = 0;
    for (&(i, _, _), (mut values, l)) in work.iter().zip(results) {
        lookups[i as usize] += l;
        for v in &mut values {
            let bad;
            (*v, bad) = super::finite_or_zero(*v);
            nonfinite += bad;
        }
        film.add_run(i % w, i / w, &values);
    }
    Some(nonfinite)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    /// Add `k[i]` samples to pixel i, alternating between `lo[i]` and `hi[i]` (grey) by
    /// sample index.
    fn add(f: &mut Film, k: &[u32], lo: &[f64], hi: &[f64]) {
        let width = f.width;
        for (i, &k) in k.iter().enumerate() {
            let (x, y) = (i as u32 % width, i as u32 / width);
            for _ in 0..k {
                let v = if f.sum(x, y).n % 2 == 0 { lo[i] } else { hi[i] };
                let value = SampleValue {
                    rgb: Rgb::splat(v),
                    ..Default::default()
                };
                f.add(x, y, value);
            }
        }
    }

    /// Run passes over a film with a 16-sample floor until the budget (`spp` × pixels) is
    /// spent; the final sample counts.
    fn converge(
        width: u32,
        lo: &[f64],
        hi: &[f64],
        lookups_per_sample: &[u64],
        spp: u64,
    ) -> Vec<u32> {
        let n = lo.len();
        let mut f = Film::new(width, n as u32 / width);
        add(&mut f, &vec![16; n], lo, hi);
        let budget = spp * n as u64;
        let mut taken = 16 * n as u64;
        let mut passes = 0;
        loop {
            let lookups: Vec<u64> = f
                .pixels()
                .iter()
                .zip(lookups_per_sample)
                .map(|(p, &l)| p.n as u64 * l)
                .collect();
            let counts = allocation(&f, &lookups, budget, budget - taken);
            let k: u64 = counts.iter().map(|&k| k as u64).sum();
            if k == 0 {
                break;
            }
            // Growth is limited to a quarter of the samples a pixel has.
            for (c, p) in counts.iter().zip(f.pixels()) {
                assert!(*c as f64 <= (p.n as f64 * GROWTH).ceil(), "{counts:?}");
            }
            taken += k;
            assert!(taken <= budget);
            add(&mut f, &counts, lo, hi);
            passes += 1;
            assert!(passes < 200);
        }
        f.pixels().iter().map(|p| p.n).collect()
    }

    #[test]
    fn noisy_pixels_get_more_and_budget_is_kept() {
        // Four pixels in a row: constant, mildly noisy, very noisy, constant.
        let (lo, hi) = ([1.0, 0.9, 0.0, 1.0], [1.0, 1.1, 2.0, 1.0]);
        let n = converge(4, &lo, &hi, &[0; 4], 64);
        assert!(n[2] > n[1] && n[1] >= 16, "{n:?}");
        assert!(n.iter().map(|&k| k as u64).sum::<u64>() <= 4 * 64, "{n:?}");
        // The budget is nearly all spent (shares are rounded up, the last pass trimmed).
        assert!(n.iter().map(|&k| k as u64).sum::<u64>() >= 4 * 60, "{n:?}");
        // Never more than `left` in one pass.
        let mut f = Film::new(4, 1);
        add(&mut f, &[16; 4], &lo, &hi);
        let few = allocation(&f, &[0; 4], 4 * 64, 3);
        assert!(few.iter().map(|&k| k as u64).sum::<u64>() <= 3, "{few:?}");
    }

    #[test]
    fn expensive_pixels_get_fewer_at_equal_variance() {
        // Pixel 1 costs 100 lookups per sample, pixel 0 none: Neyman gives
        // n₀/n₁ = √(c₁/c₀) = √(104/4) ≈ 5.1 (the neighbour prior pulls it towards 1 a little).
        let n = converge(2, &[0.0, 0.0], &[2.0, 2.0], &[0, 100], 256);
        assert!(n[0] > 3 * n[1], "{n:?}");
    }

    #[test]
    fn a_quiet_pixel_borrows_its_neighbours_variance() {
        // A 3×1 strip: noisy pixels either side of one whose samples so far are all equal.
        let (lo, hi) = ([0.0, 1.0, 0.0], [2.0, 1.0, 2.0]);
        let mut f = Film::new(3, 1);
        add(&mut f, &[16; 3], &lo, &hi);
        let counts = allocation(&f, &[0; 3], 3 * 1000, 3 * 1000);
        assert!(counts[1] > 0, "{counts:?}");
        // A uniform film (no variance anywhere) gets nothing: the floor is final.
        let mut flat = Film::new(3, 1);
        add(&mut flat, &[16; 3], &[1.0; 3], &[1.0; 3]);
        assert_eq!(allocation(&flat, &[0; 3], 3000, 3000), vec![0; 3]);
    }

    #[test]
    fn a_short_pass_is_spread_over_the_image_not_given_to_its_first_rows() {
        // 8×8 pixels of equal variance, and a pass that may take only 32 samples when every
        // pixel asks for 4 (a quarter of its 16): each pixel's step shrinks by the same factor,
        // so the last row gets as many as the first (handed out first come, first served, the
        // first row took all 32).
        let lo = vec![0.0; 64];
        let hi = vec![2.0; 64];
        let mut f = Film::new(8, 8);
        add(&mut f, &[16; 64], &lo, &hi);
        let counts = allocation(&f, &[0; 64], 64 * 1000, 32);
        assert_eq!(
            counts.iter().map(|&k| k as u64).sum::<u64>(),
            32,
            "{counts:?}"
        );
        let first: u32 = counts[..8].iter().sum();
        let last: u32 = counts[56..].iter().sum();
        assert_eq!((first, last), (4, 4), "{counts:?}");
        assert!(counts.iter().all(|&k| k <= 1), "{counts:?}");
        // The pass takes exactly `left` however the factor rounds (a budget that ended one
        // sample short stopped an adaptive render short of it).
        for left in [1, 37, 63, 255] {
            let counts = allocation(&f, &[0; 64], 64 * 1000, left);
            assert_eq!(counts.iter().map(|&k| k as u64).sum::<u64>(), left);
        }
    }
}
