//! The film: per-pixel accumulation of radiance and alpha in exact fixed-point sums
//! ([`exact`]: order-independent, so threads, tiles and merged parts give the same bits), and the writers
//! (linear EXR, tone-mapped PNG). Every output is written to a temporary file beside the target
//! and renamed over it, so an interrupted write never leaves a half file or destroys the old one
//! (devices and FIFOs are written in place, symbolic links followed: [`atomic`]).

pub mod atomic;
mod checkpoint;
pub mod exact;
mod exr_out;
pub mod filmfile;
pub mod layers;
mod png_out;
mod tonemap;

pub use atomic::{write_atomically, write_with};
pub use checkpoint::{read_checkpoint, read_checkpoint_bytes, write_checkpoint, CheckpointMeta};
pub use exr_out::{
    read_exr, read_exr_attributes, read_exr_window, write_exr, write_exr_window, ExrImage, ExrMeta,
    ExrWindow,
};
pub use filmfile::{read_film_file, write_film_file, FileKind, FilmHeader};
pub use png_out::write_png;
pub use tonemap::{ToneSettings, Tonemap};

use crate::math::Rgb;

/// One pixel's running sums as f64 (a view of its exact sums, [`ExactPixel`]): radiance, alpha
/// and the sample count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelSum {
    pub rgb: Rgb,
    /// Sum of squared radiance samples (per channel), for the naive standard error.
    pub rgb2: Rgb,
    pub alpha: f64,
    pub n: u32,
}

impl PixelSum {
    /// The unbiased per-sample variance of each channel (`None` below two samples).
    pub fn sample_variance(&self) -> Option<Rgb> {
        if self.n < 2 {
            return None;
        }
        let n = self.n as f64;
        let mean = self.rgb / n;
        Some(((self.rgb2 / n - mean * mean) * (n / (n - 1.0))).max(Rgb::ZERO))
    }
}

/// The row-major indices of pixel `i`'s 3×3 neighbourhood (itself included, clipped at the
/// edges) in a `w × h` image, row by row.
pub fn neighbourhood(w: usize, h: usize, i: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    (y.saturating_sub(1)..(y + 2).min(h))
        .flat_map(move |yy| (x.saturating_sub(1)..(x + 2).min(w)).map(move |xx| yy * w + xx))
}

/// The value of one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleValue {
    /// Radiance along the sample's ray.
    pub rgb: Rgb,
    /// 1 − (mean RGB) transmittance to the background.
    pub alpha: f64,
    /// Compositing data, for integrators that produce it.
    pub aov: Aov,
}

/// Compositing data of one camera sample (path tracer): the first scattering event or surface
/// hit along the camera ray, if any, and the transmittance to the background.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aov {
    /// Distance along the camera ray to the first real event and the single-scattering albedo
    /// there (σs/σt per channel, or a surface's albedo); `None` when the ray met nothing.
    pub first_event: Option<(f64, Rgb)>,
    /// An unbiased estimate of the transmittance to the background along the camera ray.
    pub transmittance: Rgb,
}

/// Per-pixel AOV sums (exact fixed point, [`exact`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AovSum {
    pub depth: i128,
    pub albedo: [i128; 3],
    /// Samples that met an event (the denominator of depth and albedo).
    pub events: u32,
    pub transmittance: [i128; 3],
}

/// One pixel's exact sums (fixed point, [`exact`]): everything the film keeps of its samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactPixel {
    /// Per batch, the RGB sum of that batch's samples (sample `s` goes to batch
    /// `s mod BATCHES`); the pixel's radiance sum is the sum of its batches.
    pub batches: [[i128; 3]; BATCHES],
    /// Sum of squared radiance samples per channel.
    pub rgb2: [i128; 3],
    pub alpha: i128,
    pub n: u32,
    /// The RGB sum over all batches, kept so the per-sample view does not re-read the batches.
    /// Derived: [`ExactPixel::refresh_total`] recomputes it from `batches` (files store only the
    /// batches; [`Film::from_exact`] and merges refresh it).
    pub total: [i128; 3],
}

impl ExactPixel {
    /// Recompute [`ExactPixel::total`] from the batches.
    pub fn refresh_total(&mut self) {
        let mut rgb = [0i128; 3];
        for b in &self.batches {
            for c in 0..3 {
                rgb[c] = exact::add(rgb[c], b[c]).0;
            }
        }
        self.total = rgb;
    }

    /// The f64 view of these sums.
    pub fn view(&self) -> PixelSum {
        let rgb = self.total;
        let v = |a: [i128; 3]| {
            Rgb::new(
                exact::to_f64(a[0]),
                exact::to_f64(a[1]),
                exact::to_f64(a[2]),
            )
        };
        PixelSum {
            rgb: v(rgb),
            rgb2: v(self.rgb2),
            alpha: exact::to_f64(self.alpha),
            n: self.n,
        }
    }
}

/// Number of interleaved sample batches per pixel for the error estimate (sample `s` of a pixel
/// goes to batch `s mod BATCHES`).
pub const BATCHES: usize = 8;

/// The accumulated image.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// The f64 view of `exact`, kept up to date by every change.
    pixels: Vec<PixelSum>,
    /// The exact sums (what checkpoints and part files store).
    exact: Vec<ExactPixel>,
    /// AOV sums, when requested ([`Film::with_aovs`]).
    aovs: Vec<AovSum>,
    /// The global index of each pixel's first sample: pixel samples are
    /// `first_sample .. first_sample + n` (a part of a frame starts past 0).
    first_sample: u32,
    /// Set for a merge of parts: every pixel holds exactly the samples of these disjoint,
    /// sorted ranges (and `first_sample` is unused).
    ranges: Option<Vec<(u32, u32)>>,
    /// Set for a merge of tiles whose pixels hold different sample ranges (a tile's task
    /// died): the distinct range sets and, per pixel, the index of its set (overrides `ranges`).
    pixel_ranges: Option<PixelRanges>,
    /// Additions that saturated the fixed-point range ([`exact`]).
    saturated: u64,
}

/// Distinct sets of sample ranges, and per pixel the index of the set it holds.
type PixelRanges = (Vec<Vec<(u32, u32)>>, Vec<u32>);

/// The image-level error estimate (see [`Film::error_summary`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorSummary {
    /// sqrt(mean over pixels of se²/(L² + ε)), RGB norms, ε = 1e-4.
    pub rel_rmse: f64,
    /// The same over the pixels that see a medium or a surface (mean alpha > 1e-3).
    pub rel_rmse_medium: f64,
    /// How many pixels that is.
    pub medium_pixels: usize,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            pixels: vec![PixelSum::default(); n],
            exact: vec![ExactPixel::default(); n],
            aovs: Vec::new(),
            first_sample: 0,
            ranges: None,
            pixel_ranges: None,
            saturated: 0,
        }
    }

    /// A film from exact sums (row-major, `width × height` of them; AOV sums empty or one per
    /// pixel) whose pixels hold samples from `first_sample` on.
    pub fn from_exact(
        width: u32,
        height: u32,
        mut exact: Vec<ExactPixel>,
        aovs: Vec<AovSum>,
        first_sample: u32,
    ) -> crate::Result<Self> {
        for p in exact.iter_mut() {
            p.refresh_total();
        }
        let n = width as usize * height as usize;
        if exact.len() != n || !(aovs.is_empty() || aovs.len() == n) {
            return Err(crate::Error::Invalid(format!(
                "{} pixel sums and {} AOV sums for a {width}×{height} film",
                exact.len(),
                aovs.len()
            )));
        }
        Ok(Film {
            width,
            height,
            pixels: exact.iter().map(ExactPixel::view).collect(),
            exact,
            aovs,
            first_sample,
            ranges: None,
            pixel_ranges: None,
            saturated: 0,
        })
    }

    /// Start the film's samples at global index `first` (a part of a frame: samples
    /// `first ..`); only on an empty film.
    pub fn starting_at(mut self, first: u32) -> Self {
        debug_assert!(self.pixels.iter().all(|p| p.n == 0));
        self.first_sample = first;
        self
    }

    /// The global index of each pixel's first sample (0 for a whole render).
    pub fn first_sample(&self) -> u32 {
        self.first_sample
    }

    /// The index the next sample of pixel `(x, y)` takes.
    #[inline]
    pub fn next_sample(&self, x: u32, y: u32) -> u32 {
        self.first_sample + self.sum(x, y).n
    }

    /// The exact sums, row-major.
    pub fn exact(&self) -> &[ExactPixel] {
        &self.exact
    }

    /// The exact AOV sums, row-major (empty without AOVs).
    pub fn aov_sums(&self) -> &[AovSum] {
        &self.aovs
    }

    /// How many additions saturated the fixed-point range (radiance beyond ~7·10¹⁹, or a
    /// non-finite value given to [`Film::add`]).
    pub fn saturated(&self) -> u64 {
        self.saturated
    }

    /// For a merge of parts: the sample ranges every pixel holds (`None` otherwise).
    pub fn ranges(&self) -> Option<&[(u32, u32)]> {
        self.ranges.as_deref()
    }

    /// Add `other`'s sums to this film's, exactly (integer addition, so the order parts are
    /// merged in does not matter). The caller records which samples the result holds
    /// ([`Film::set_ranges`]).
    pub fn merge(&mut self, other: &Film) -> crate::Result<()> {
        if (self.width, self.height) != (other.width, other.height)
            || self.has_aovs() != other.has_aovs()
        {
            return Err(crate::Error::Invalid(format!(
                "cannot merge a {}×{} film{} into a {}×{} film{}",
                other.width,
                other.height,
                if other.has_aovs() { " with AOVs" } else { "" },
                self.width,
                self.height,
                if self.has_aovs() { " with AOVs" } else { "" }
            )));
        }
        let mut acc = exact::Acc::default();
        for (i, (a, b)) in self.exact.iter_mut().zip(&other.exact).enumerate() {
            for (ab, bb) in a.batches.iter_mut().zip(&b.batches) {
                for c in 0..3 {
                    acc.add_fixed(&mut ab[c], bb[c]);
                }
            }
            for c in 0..3 {
                acc.add_fixed(&mut a.rgb2[c], b.rgb2[c]);
            }
            acc.add_fixed(&mut a.alpha, b.alpha);
            a.n = a.n.checked_add(b.n).ok_or_else(|| {
                crate::Error::Invalid("merged sample count exceeds 2³² per pixel".into())
            })?;
            a.refresh_total();
            self.pixels[i] = a.view();
        }
        for (a, b) in self.aovs.iter_mut().zip(&other.aovs) {
            acc.add_fixed(&mut a.depth, b.depth);
            for c in 0..3 {
                acc.add_fixed(&mut a.albedo[c], b.albedo[c]);
                acc.add_fixed(&mut a.transmittance[c], b.transmittance[c]);
            }
            a.events = a.events.saturating_add(b.events);
        }
        self.saturated += acc.saturated + other.saturated;
        Ok(())
    }

    /// Record that every pixel holds exactly the samples of `ranges` (disjoint; sorted here).
    pub fn set_ranges(&mut self, mut ranges: Vec<(u32, u32)>) {
        ranges.sort_unstable();
        self.ranges = Some(ranges);
    }

    /// Record, per pixel, which of `sets` (disjoint ranges each) it holds: `index[i]` for pixel
    /// `i` (a merge of tiles that hold different samples).
    pub fn set_pixel_ranges(
        &mut self,
        mut sets: Vec<Vec<(u32, u32)>>,
        index: Vec<u32>,
    ) -> crate::Result<()> {
        if index.len() != self.pixels.len() || index.iter().any(|&k| k as usize >= sets.len()) {
            return Err(crate::Error::Invalid(format!(
                "{} range indices into {} sets for a {}×{} film",
                index.len(),
                sets.len(),
                self.width,
                self.height
            )));
        }
        sets.iter_mut().for_each(|r| r.sort_unstable());
        self.pixel_ranges = Some((sets, index));
        Ok(())
    }

    /// How many of pixel `i`'s samples went to batch `b`.
    fn batch_count(&self, i: usize, b: usize) -> u32 {
        // Samples s < x with s mod BATCHES = b.
        let below = |x: u32| (x as usize).saturating_sub(b).div_ceil(BATCHES) as u32;
        let ranges = match &self.pixel_ranges {
            Some((sets, index)) => Some(&sets[index[i] as usize]),
            None => self.ranges.as_ref(),
        };
        match ranges {
            Some(r) => r.iter().map(|&(a, e)| below(e) - below(a)).sum(),
            None => {
                let a = self.first_sample;
                below(a + self.pixels[i].n) - below(a)
            }
        }
    }

    /// Also accumulate compositing AOVs.
    pub fn with_aovs(mut self) -> Self {
        self.aovs = vec![AovSum::default(); self.pixels.len()];
        self
    }

    /// Whether AOVs are accumulated.
    pub fn has_aovs(&self) -> bool {
        !self.aovs.is_empty()
    }

    /// Per pixel: mean depth and albedo of the first event (over the samples that met one; NaN
    /// depth and zero albedo where none did) and mean transmittance, row-major.
    pub fn aov_means(&self) -> Vec<(f64, Rgb, Rgb)> {
        self.aovs
            .iter()
            .zip(&self.pixels)
            .map(|(a, p)| {
                let e = a.events as f64;
                let n = p.n.max(1) as f64;
                let v = |s: [i128; 3]| {
                    Rgb::new(
                        exact::to_f64(s[0]),
                        exact::to_f64(s[1]),
                        exact::to_f64(s[2]),
                    )
                };
                if a.events == 0 {
                    (f64::NAN, Rgb::ZERO, v(a.transmittance) / n)
                } else {
                    (
                        exact::to_f64(a.depth) / e,
                        v(a.albedo) / e,
                        v(a.transmittance) / n,
                    )
                }
            })
            .collect()
    }

    /// Add a sample to pixel `(x, y)` (it is the pixel's sample [`Film::next_sample`]), each
    /// value rounded to fixed point and summed exactly.
    #[inline]
    pub fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        self.add_run(x, y, &[v]);
    }

    /// Add samples to pixel `(x, y)` in the order given, as that many [`Film::add`] calls would
    /// (the same sums), refreshing the pixel's f64 view once at the end.
    #[inline]
    pub fn add_run(&mut self, x: u32, y: u32, values: &[SampleValue]) {
        let i = (y * self.width + x) as usize;
        let p = &mut self.exact[i];
        self.saturated += add_run_to(p, self.aovs.get_mut(i), self.first_sample, values);
        self.pixels[i] = p.view();
    }

    /// The film cut into bands of `rows` whole rows (the last one may be shorter), each of which
    /// takes samples for its own pixels, so bands can be filled on different threads. Each
    /// pixel's sums are the same as by [`Film::add`] in the same per-pixel order.
    pub fn bands(&mut self, rows: u32) -> Vec<FilmBand<'_>> {
        let w = self.width as usize;
        let n = w * rows.max(1) as usize;
        let mut aovs = self.aovs.chunks_mut(n.max(1));
        self.exact
            .chunks_mut(n.max(1))
            .zip(self.pixels.chunks_mut(n.max(1)))
            .enumerate()
            .map(|(k, (exact, pixels))| FilmBand {
                width: self.width,
                y0: k as u32 * rows.max(1),
                first_sample: self.first_sample,
                exact,
                pixels,
                aovs: aovs.next().unwrap_or_default(),
                saturated: 0,
            })
            .collect()
    }

    /// Count saturated additions made through [`Film::bands`] ([`FilmBand::saturated`]).
    pub fn count_saturated(&mut self, n: u64) {
        self.saturated += n;
    }

    /// The running sums of pixel `(x, y)`.
    pub fn sum(&self, x: u32, y: u32) -> PixelSum {
        self.pixels[(y * self.width + x) as usize]
    }

    /// The sums in row-major order.
    pub fn pixels(&self) -> &[PixelSum] {
        &self.pixels
    }

    /// The mean radiance and alpha of pixel `(x, y)` (zero when it has no samples).
    pub fn mean(&self, x: u32, y: u32) -> (Rgb, f64) {
        let p = self.sum(x, y);
        if p.n == 0 {
            (Rgb::ZERO, 0.0)
        } else {
            let inv = 1.0 / p.n as f64;
            (p.rgb * inv, p.alpha * inv)
        }
    }

    /// Standard error of the mean radiance of pixel `(x, y)` from the sample variance.
    pub fn std_error(&self, x: u32, y: u32) -> Rgb {
        let p = self.sum(x, y);
        match p.sample_variance() {
            Some(var) => {
                let v = var / p.n as f64;
                Rgb::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt())
            }
            None => Rgb::splat(f64::INFINITY),
        }
    }

    /// Standard error of the mean radiance of pixel `(x, y)` from the spread of its
    /// [`BATCHES`] batch means (robust to heavy-tailed samples: one outlier moves one batch);
    /// falls back to [`Film::std_error`] below two samples per batch.
    pub fn batch_std_error(&self, x: u32, y: u32) -> Rgb {
        let i = (y * self.width + x) as usize;
        let n = self.pixels[i].n as usize;
        if n < 2 * BATCHES {
            return self.std_error(x, y);
        }
        let mut means = [Rgb::ZERO; BATCHES];
        for (b, m) in means.iter_mut().enumerate() {
            let nb = self.batch_count(i, b).max(1) as f64;
            let s = self.exact[i].batches[b];
            *m = Rgb::new(
                exact::to_f64(s[0]),
                exact::to_f64(s[1]),
                exact::to_f64(s[2]),
            ) / nb;
        }
        let bar = means.iter().copied().sum::<Rgb>() / BATCHES as f64;
        let var = means.iter().map(|m| (*m - bar) * (*m - bar)).sum::<Rgb>()
            / ((BATCHES * (BATCHES - 1)) as f64);
        Rgb::new(var.x.sqrt(), var.y.sqrt(), var.z.sqrt())
    }

    /// The estimated relative RMSE of the image, √(mean of [`Film::pixel_rel_errors`]) (batch
    /// standard errors over a neighbourhood's trimmed mean brightness); NaN when a pixel has fewer than
    /// 2 samples (no spread to estimate from).
    pub fn error_summary(&self) -> ErrorSummary {
        if self.pixels.iter().any(|p| p.n < 2) {
            return ErrorSummary {
                rel_rmse: f64::NAN,
                rel_rmse_medium: f64::NAN,
                medium_pixels: 0,
            };
        }
        let (mut all, mut med, mut nmed) = (0.0, 0.0, 0usize);
        let rel = self.rel_errors_raw();
        for y in 0..self.height {
            for x in 0..self.width {
                let a = self.mean(x, y).1;
                let r = rel[(y * self.width + x) as usize];
                let r = if r.is_finite() { r } else { 1.0 };
                all += r;
                if a > 1e-3 {
                    med += r;
                    nmed += 1;
                }
            }
        }
        let n = (self.width as usize * self.height as usize).max(1) as f64;
        ErrorSummary {
            rel_rmse: (all / n).sqrt(),
            rel_rmse_medium: if nmed > 0 {
                (med / nmed as f64).sqrt()
            } else {
                0.0
            },
            medium_pixels: nmed,
        }
    }

    /// Per pixel, row-major: the estimated relative error² |se|²/(L̃² + 10⁻⁴) (0 with < 2
    /// samples), where L̃² is the mean of |L|² over the pixel's 3×3 neighbourhood (itself
    /// included) without its largest value.
    ///
    /// Why not the pixel's own |L|²: the numerator and that denominator move together. A pixel
    /// whose samples include a rare bright path has a large |se| *and* a large |L|, so its ratio
    /// stays near 1 however far its mean is from the truth, and the image's estimate reads low
    /// (0.4–0.6× the true relative RMSE on `explosion` at 32–128 spp). The neighbourhood's trimmed mean is
    /// what such a pixel's mean would be without its outlier; it brings the estimate within
    /// 0.85–1.05× of the truth on the bundled scenes (docs/scene-format.md).
    pub fn pixel_rel_errors(&self) -> Vec<f64> {
        self.rel_errors_raw()
            .into_iter()
            .map(|r| if r.is_finite() { r } else { 0.0 })
            .collect()
    }

    /// [`Film::pixel_rel_errors`] before non-finite values are replaced.
    fn rel_errors_raw(&self) -> Vec<f64> {
        self.neighbourhood_brightness()
            .into_iter()
            .enumerate()
            .map(|(i, l2)| {
                let (x, y) = (i as u32 % self.width, i as u32 / self.width);
                self.batch_std_error(x, y).length_squared() / (l2 + 1e-4)
            })
            .collect()
    }

    /// Per pixel, row-major: the mean of |L|² over its 3×3 neighbourhood (itself included)
    /// without the largest value, so one outlier pixel cannot set it — the brightness that
    /// estimated relative errors are measured against ([`Film::pixel_rel_errors`]).
    pub fn neighbourhood_brightness(&self) -> Vec<f64> {
        let (w, h) = (self.width as usize, self.height as usize);
        let l2: Vec<f64> = (0..w * h)
            .map(|i| (self.pixels[i].rgb / self.pixels[i].n.max(1) as f64).length_squared())
            .collect();
        (0..w * h)
            .map(|i| {
                let (mut sum, mut largest, mut count) = (0.0, 0.0f64, 0usize);
                for j in neighbourhood(w, h, i) {
                    sum += l2[j];
                    largest = largest.max(l2[j]);
                    count += 1;
                }
                if count > 1 {
                    (sum - largest) / (count - 1) as f64
                } else {
                    sum
                }
            })
            .collect()
    }

    /// Per-channel batch standard errors as f32 planes (R, G, B), row-major.
    pub fn std_error_planes(&self) -> [Vec<f32>; 3] {
        let mut out = [Vec::new(), Vec::new(), Vec::new()];
        for y in 0..self.height {
            for x in 0..self.width {
                let se = self.batch_std_error(x, y);
                out[0].push(se.x as f32);
                out[1].push(se.y as f32);
                out[2].push(se.z as f32);
            }
        }
        out
    }

    /// Mean RGBA as f32, row-major, top row first.
    pub fn rgba_f32(&self) -> Vec<[f32; 4]> {
        let mut out = Vec::with_capacity(self.pixels.len());
        for y in 0..self.height {
            for x in 0..self.width {
                let (c, a) = self.mean(x, y);
                out.push([c.x as f32, c.y as f32, c.z as f32, a as f32]);
            }
        }
        out
    }
}

/// Add one sample to a pixel's exact sums and its AOV sums (not to its f64 view); returns how
/// many of the additions saturated. [`add_run_to`]'s path for a run of one.
#[inline]
fn add_to(p: &mut ExactPixel, aov: Option<&mut AovSum>, first_sample: u32, v: SampleValue) -> u64 {
    let mut acc = exact::Acc::default();
    if let Some(a) = aov {
        add_aov(&mut acc, a, &v);
    }
    let b = (first_sample as usize + p.n as usize) % BATCHES;
    for c in 0..3 {
        let (x, clamped) = exact::to_fixed(v.rgb[c]);
        acc.saturated += clamped as u64;
        acc.add_fixed(&mut p.batches[b][c], x);
        p.total[c] = exact::add(p.total[c], x).0;
        acc.add_f64(&mut p.rgb2[c], v.rgb[c] * v.rgb[c]);
    }
    acc.add_f64(&mut p.alpha, v.alpha);
    p.n += 1;
    acc.saturated
}

/// Add one sample's AOVs to a pixel's AOV sums.
#[inline]
fn add_aov(acc: &mut exact::Acc, a: &mut AovSum, v: &SampleValue) {
    if let Some((d, al)) = v.aov.first_event {
        acc.add_f64(&mut a.depth, d);
        for c in 0..3 {
            acc.add_f64(&mut a.albedo[c], al[c]);
        }
        a.events += 1;
    }
    for c in 0..3 {
        acc.add_f64(&mut a.transmittance[c], v.aov.transmittance[c]);
    }
}

/// Add a run of samples, in the order given, to a pixel's exact sums and its AOV sums (not to
/// its f64 view: the caller refreshes that); returns how many of the additions saturated.
///
/// The run's radiance, squares and alpha are summed apart first (per batch), without range
/// checks for the values below 2³ that nearly every sample is ([`exact::Acc::add_to_run`]),
/// then folded into the pixel: the same integers as adding sample by sample, so the image does
/// not depend on how samples are grouped into runs (unless a pixel's sum reaches the range's
/// edge, where it saturates either way).
#[inline]
fn add_run_to(
    p: &mut ExactPixel,
    mut aov: Option<&mut AovSum>,
    first_sample: u32,
    values: &[SampleValue],
) -> u64 {
    if let [v] = values {
        return add_to(p, aov, first_sample, *v);
    }
    let mut acc = exact::Acc::default();
    let mut batches = [[0i128; 3]; BATCHES];
    let mut rgb2 = [0i128; 3];
    let mut alpha = 0i128;
    let b0 = (first_sample as usize + p.n as usize) % BATCHES;
    let mut n = 0u32;
    for v in values {
        if let Some(a) = aov.as_deref_mut() {
            add_aov(&mut acc, a, v);
        }
        let b = &mut batches[(b0 + n as usize) % BATCHES];
        for c in 0..3 {
            acc.add_to_run(&mut b[c], v.rgb[c]);
            acc.add_to_run(&mut rgb2[c], v.rgb[c] * v.rgb[c]);
        }
        acc.add_to_run(&mut alpha, v.alpha);
        n += 1;
    }
    // `batches` is indexed like the pixel's; only the batches the run reached are folded in.
    for k in 0..(n as usize).min(BATCHES) {
        let b = (b0 + k) % BATCHES;
        for (c, &run) in batches[b].iter().enumerate() {
            acc.add_fixed(&mut p.batches[b][c], run);
            p.total[c] = exact::add(p.total[c], run).0;
        }
    }
    for (sum, run) in p.rgb2.iter_mut().zip(rgb2) {
        acc.add_fixed(sum, run);
    }
    acc.add_fixed(&mut p.alpha, alpha);
    p.n += n;
    acc.saturated
}

/// Whole rows of a film that take samples on their own ([`Film::bands`]).
pub struct FilmBand<'a> {
    width: u32,
    /// The first row.
    y0: u32,
    first_sample: u32,
    exact: &'a mut [ExactPixel],
    pixels: &'a mut [PixelSum],
    aovs: &'a mut [AovSum],
    saturated: u64,
}

impl FilmBand<'_> {
    /// The band's first row.
    pub fn y0(&self) -> u32 {
        self.y0
    }

    /// Add a sample to film pixel `(x, y)` (`y` counted over the whole film; it must be one
    /// of the band's rows), as [`Film::add`] does.
    #[inline]
    pub fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        self.add_run(x, y, &[v]);
    }

    /// Add samples to film pixel `(x, y)` in the order given, as that many [`FilmBand::add`]
    /// calls would (the same sums), refreshing the pixel's f64 view once at the end.
    #[inline]
    pub fn add_run(&mut self, x: u32, y: u32, values: &[SampleValue]) {
        let i = ((y - self.y0) * self.width + x) as usize;
        let p = &mut self.exact[i];
        self.saturated += add_run_to(p, self.aovs.get_mut(i), self.first_sample, values);
        self.pixels[i] = p.view();
    }

    /// Additions that saturated in this band (give them to [`Film::count_saturated`]).
    pub fn saturated(&self) -> u64 {
        self.saturated
    }
}

#[cfg(test)]
mod run_tests {
    use super::*;

    /// Samples with small, wide (beyond 2³, their squares too) and negative values, with AOVs.
    fn samples() -> Vec<SampleValue> {
        let vals = [
            0.25, 3.0, 1e-19, 17.5, -2.0, 2e9, 0.0, 7.999, 0.5, 2.9, 1e6, 0.125,
        ];
        vals.iter()
            .enumerate()
            .map(|(i, &v)| SampleValue {
                rgb: Rgb::new(v, v * 0.5 + i as f64, -v * 0.25),
                alpha: (i % 3) as f64 * 0.5,
                aov: Aov {
                    first_event: (i % 2 == 0).then_some((v.abs() + 1.0, Rgb::splat(0.7))),
                    transmittance: Rgb::splat(0.1 * i as f64),
                },
            })
            .collect()
    }

    #[test]
    fn a_run_of_samples_sums_to_the_bits_of_adding_them_one_by_one() {
        let s = samples();
        for split in [
            vec![12],
            vec![1; 12],
            vec![5, 7],
            vec![3, 1, 8],
            vec![9, 2, 1],
        ] {
            let mut one = Film::new(2, 1).with_aovs().starting_at(5);
            let mut run = Film::new(2, 1).with_aovs().starting_at(5);
            // A sample already in the pixel, so runs start part-way through the batches.
            one.add(1, 0, s[3]);
            run.add(1, 0, s[3]);
            for v in &s {
                one.add(1, 0, *v);
            }
            let mut at = 0;
            for k in split.iter().copied() {
                run.add_run(1, 0, &s[at..at + k]);
                at += k;
            }
            assert_eq!(one.exact(), run.exact(), "split {split:?}");
            assert_eq!(one.aov_sums(), run.aov_sums(), "split {split:?}");
            assert_eq!(one.pixels()[1], run.pixels()[1], "split {split:?}");
            assert_eq!(one.saturated(), 0);
            assert_eq!(run.pixels()[1].n, 13);
            // The view is the exact sums' (refreshed at the end of the run).
            assert_eq!(run.pixels()[1], run.exact()[1].view());
        }
    }

    #[test]
    fn a_run_beyond_the_range_saturates_and_is_counted() {
        let mut f = Film::new(1, 1);
        let big = SampleValue {
            rgb: Rgb::splat(1e30),
            ..Default::default()
        };
        f.add_run(0, 0, &[big, big]);
        assert!(f.saturated() > 0);
        let s = f.pixels()[0];
        assert!(s.rgb[0] > 1e19 && s.rgb[0].is_finite(), "{:?}", s.rgb);
    }
}
