//! The film: per-pixel accumulation of radiance and alpha in double precision, and the writers
//! (linear EXR, tone-mapped PNG). Every output is written to a temporary file beside the target
//! and renamed over it, so an interrupted write never leaves a half file or destroys the old one.

mod exr_out;
mod png_out;
mod tonemap;

pub use exr_out::{read_exr, write_exr, ExrImage, ExrMeta};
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

/// The value of one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleValue {
    /// Radiance along the sample's ray.
    pub rgb: Rgb,
    /// 1 − (mean RGB) transmittance to the background.
    pub alpha: f64,
}

/// The accumulated image.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pixels: Vec<PixelSum>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Film {
            width,
            height,
            pixels: vec![PixelSum::default(); width as usize * height as usize],
        }
    }

    /// Add a sample to pixel `(x, y)`.
    #[inline]
    pub fn add(&mut self, x: u32, y: u32, v: SampleValue) {
        let p = &mut self.pixels[(y * self.width + x) as usize];
        p.rgb += v.rgb;
        p.rgb2 += v.rgb * v.rgb;
        p.alpha += v.alpha;
        p.n += 1;
    }

    /// The running sums of pixel `(x, y)`.
    pub fn sum(&self, x: u32, y: u32) -> PixelSum {
        self.pixels[(y * self.width + x) as usize]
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
        if p.n < 2 {
            return Rgb::splat(f64::INFINITY);
        }
        let n = p.n as f64;
        let mean = p.rgb / n;
        let var = ((p.rgb2 / n - mean * mean) * (n / (n - 1.0))).max(Rgb::ZERO);
        let v = var / n;
        Rgb::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt())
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
