//! Linear RGB images for the peer comparison, read from EXR, and the statistics the comparison
//! reports: RMSE against the expected noise, mean-image ratios, and MSE against a reference.

use brume::{Error, Result};
use std::path::Path;

/// A linear RGB image, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<[f64; 3]>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            rgb: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    /// Read channels `R`, `G`, `B` of an EXR file.
    pub fn read_exr(path: &Path) -> Result<Image> {
        let img = brume::film::read_exr(path)?;
        let (Some(r), Some(g), Some(b)) = (img.channel("R"), img.channel("G"), img.channel("B"))
        else {
            return Err(Error::format(path, "expected channels R, G and B"));
        };
        let n = img.width * img.height;
        if r.len() != n || g.len() != n || b.len() != n {
            return Err(Error::format(
                path,
                "channel sizes differ from the image size",
            ));
        }
        let (Ok(width), Ok(height)) = (u32::try_from(img.width), u32::try_from(img.height)) else {
            return Err(Error::format(path, "image too large"));
        };
        Ok(Image {
            width,
            height,
            rgb: (0..n)
                .map(|i| [r[i] as f64, g[i] as f64, b[i] as f64])
                .collect(),
        })
    }

    /// An error unless `other` has the same size.
    pub fn check_size(&self, other: &Image, what: &str) -> Result<()> {
        if (self.width, self.height) == (other.width, other.height) {
            Ok(())
        } else {
            Err(Error::Invalid(format!(
                "{what}: images of {}×{} and {}×{} cannot be compared",
                self.width, self.height, other.width, other.height
            )))
        }
    }

    /// Per-channel mean over the image.
    pub fn mean(&self) -> [f64; 3] {
        let n = self.rgb.len().max(1) as f64;
        let mut m = [0.0; 3];
        for p in &self.rgb {
            for c in 0..3 {
                m[c] += p[c] / n;
            }
        }
        m
    }

    /// Pixel-wise `f(a, b)` of two images of the same size.
    pub fn zip(&self, other: &Image, f: impl Fn(f64, f64) -> f64) -> Image {
        Image {
            width: self.width,
            height: self.height,
            rgb: self
                .rgb
                .iter()
                .zip(&other.rgb)
                .map(|(a, b)| std::array::from_fn(|c| f(a[c], b[c])))
                .collect(),
        }
    }

    /// Mean over pixels and channels of the values.
    pub fn mean_all(&self) -> f64 {
        self.mean().iter().sum::<f64>() / 3.0
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.rgb.iter().all(|p| p.iter().all(|v| v.is_finite()))
    }
}

/// How two converged images of the same scene agree.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// sqrt(mean over pixels and channels of (a − b)²).
    pub rmse: f64,
    /// sqrt(mean of σa² + σb²): the RMSE two unbiased renders would show from noise alone.
    pub expected: f64,
    /// Standard deviation of the estimate of rmse² under that hypothesis (Gaussian pixel
    /// errors): sqrt(2·mean((σa² + σb²)²)/N) for N values.
    pub sd_mse: f64,
    /// mean(a)/mean(b) per channel.
    pub mean_ratio: [f64; 3],
    /// (mean(a) − mean(b)) / its standard error, per channel.
    pub mean_z: [f64; 3],
}

impl Agreement {
    /// (rmse² − expected²) in units of its standard deviation: |z| ≤ 5 is agreement.
    pub fn z(&self) -> f64 {
        (self.rmse * self.rmse - self.expected * self.expected) / self.sd_mse.max(1e-300)
    }
}

/// Compare `a` (per-pixel variance of its mean `var_a`) with `b` (`var_b`).
pub fn agreement(a: &Image, var_a: &Image, b: &Image, var_b: &Image) -> Agreement {
    let n = (a.rgb.len() * 3).max(1) as f64;
    let (mut d2, mut v, mut v2) = (0.0, 0.0, 0.0);
    let mut mean_var = [0.0; 3];
    for i in 0..a.rgb.len() {
        for (c, mv) in mean_var.iter_mut().enumerate() {
            let d = a.rgb[i][c] - b.rgb[i][c];
            let s = var_a.rgb[i][c] + var_b.rgb[i][c];
            d2 += d * d / n;
            v += s / n;
            v2 += s * s / n;
            *mv += s;
        }
    }
    let (ma, mb) = (a.mean(), b.mean());
    let px = a.rgb.len().max(1) as f64;
    Agreement {
        rmse: d2.sqrt(),
        expected: v.sqrt(),
        sd_mse: (2.0 * v2 / n).sqrt(),
        mean_ratio: std::array::from_fn(|c| ma[c] / mb[c]),
        mean_z: std::array::from_fn(|c| (ma[c] - mb[c]) / (mean_var[c].sqrt() / px).max(1e-300)),
    }
}

/// Mean over pixels and channels of (x − reference)², less the reference's own mean variance
/// (so the result estimates the MSE against the true image), floored at a tiny positive value.
pub fn mse_against(x: &Image, reference: &Image, var_reference: &Image) -> f64 {
    let d = x.zip(reference, |a, b| (a - b) * (a - b)).mean_all();
    (d - var_reference.mean_all()).max(1e-300)
}
