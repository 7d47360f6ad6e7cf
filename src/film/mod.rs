//! The film: per-pixel accumulation of radiance and alpha in double precision, and the writers
//! (linear EXR, tone-mapped PNG). Every output is written to a temporary file beside the target
//! and renamed over it, so an interrupted write never leaves a half file or destroys the old one.

mod checkpoint;
mod exr_out;
mod png_out;
mod tonemap;

pub use checkpoint::{read_checkpoint, write_checkpoint, CheckpointMeta};
pub use exr_out::{
    read_exr, read_exr_window, write_exr, write_exr_window, ExrImage, ExrMeta, ExrWindow,
};
pub use png_out::write_png;
pub use tonemap::{ToneSettings, Tonemap};

use crate::math::Rgb;

/// One pixel's running sums (f64): radiance, alpha and the sample count.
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

/// Per-pixel AOV sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AovSum {
    pub depth: f64,
    pub albedo: Rgb,
    /// Samples that met an event (the denominator of depth and albedo).
    pub events: u32,
    pub transmittance: Rgb,
}

/// Number of interleaved sample batches per pixel for the error estimate (sample `s` of a pixel
/// goes to batch `s mod BATCHES`).
pub const BATCHES: usize = 8;

/// The accumulated image.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pixels: Vec<PixelSum>,
    /// Per pixel, per batch, the RGB sum of that batch's samples (f32 to keep memory at 96 bytes
    /// per pixel; each batch sum is small relative to f32 precision needs of an error estimate).
    batches: Vec<[[f32; 3]; BATCHES]>,
    /// AOV sums, when requested ([`Film::with_aovs`]).
    aovs: Vec<AovSum>,
}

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
            batches: vec![[[0.0; 3]; BATCHES]; n],
            aovs: Vec::new(),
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
                if a.events == 0 {
                    (f64::NAN, Rgb::ZERO, a.transmittance / n)
                } else {
                    (a.depth / e, a.albedo / e, a.transmittance / n)
                }
            })
            .collect()
    }

    /// Add a sample to pixel `(x, y)`.
    #[inline]
    pub fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        let i = (y * self.width + x) as usize;
        if let Some(a) = self.aovs.get_mut(i) {
            if let Some((d, al)) = v.aov.first_event {
                a.depth += d;
                a.albedo += al;
                a.events += 1;
            }
            a.transmittance += v.aov.transmittance;
        }
        let p = &mut self.pixels[i];
        let b = &mut self.batches[i][p.n as usize % BATCHES];
        b[0] += v.rgb.x as f32;
        b[1] += v.rgb.y as f32;
        b[2] += v.rgb.z as f32;
        p.rgb += v.rgb;
        p.rgb2 += v.rgb * v.rgb;
        p.alpha += v.alpha;
        p.n += 1;
    }

    /// The running sums of pixel `(x, y)`.
    pub fn sum(&self, x: u32, y: u32) -> PixelSum {
        self.pixels[(y * self.width + x) as usize]
    }

    /// The sums in row-major order.
    pub fn pixels(&self) -> &[PixelSum] {
        &self.pixels
    }

    /// Mutable access to the sums in row-major order (used when merging tiles).
    pub fn pixels_mut(&mut self) -> &mut [PixelSum] {
        &mut self.pixels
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
            let nb = (n - b).div_ceil(BATCHES) as f64;
            let s = self.batches[i][b];
            *m = Rgb::new(s[0] as f64, s[1] as f64, s[2] as f64) / nb;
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

/// Write `bytes` to `path` through a temporary file in the same folder and an atomic rename.
pub fn write_atomically(
    path: &std::path::Path,
    write: impl FnOnce(&std::path::Path) -> crate::Result<()>,
) -> crate::Result<()> {
    let file_name = path
        .file_name()
        .ok_or_else(|| crate::Error::Invalid(format!("{}: not a file name", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() && !dir.exists() {
            std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir, e))?;
        }
    }
    let result = write(&tmp)
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| crate::Error::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
