//! Converged reference images, rendered once and cached on disk.
//!
//! The cache key is a 64-bit FNV-1a hash of everything that changes the expected image or the
//! reference's own noise: the scene text (after the settings that change the expected image,
//! such as a ray-marching step), the resolution, the sample count and the seed. Settings that
//! leave the expected image alone (estimator, majorant, storage, threads) are not part of it,
//! so they share one reference.
//!
//! File format (`DIR/refs/KEY.ref`, little endian): the 8 bytes `BRUMERF1`, width, height and
//! spp (u32), render seconds (f64), then per pixel the mean R, G, B and the mean over channels
//! of the squared standard error of that mean (4 × f64). A file whose length does not match its
//! header is rejected and re-rendered.

use brume::film::Film;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume::{Error, Result};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"BRUMERF1";
/// The references' seed (distinct from every ladder run's seed, so their noise is independent).
pub const REFERENCE_SEED: u64 = 0x5eed_0f2e_f00d;

/// A reference image.
#[derive(Clone, Debug)]
pub struct Reference {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Seconds the render took (when it was made).
    pub seconds: f64,
    /// Per pixel mean RGB, row-major.
    pub mean: Vec<[f64; 3]>,
    /// Per pixel, the mean over channels of the squared standard error of the mean.
    pub variance: Vec<f64>,
    /// Whether it was read from the cache rather than rendered now.
    pub cached: bool,
    pub key: u64,
}

/// 64-bit FNV-1a.
pub fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        // Separate the parts so ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The cache key of a reference.
pub fn key(text: &str, width: u32, height: u32, spp: u32) -> u64 {
    fnv1a(&[
        text.as_bytes(),
        &width.to_le_bytes(),
        &height.to_le_bytes(),
        &spp.to_le_bytes(),
        &REFERENCE_SEED.to_le_bytes(),
    ])
}

fn path_of(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("{key:016x}.ref"))
}

impl Reference {
    fn from_film(film: &Film, spp: u32, seconds: f64, key: u64) -> Reference {
        let mut mean = Vec::with_capacity(film.width as usize * film.height as usize);
        let mut variance = Vec::with_capacity(mean.capacity());
        for y in 0..film.height {
            for x in 0..film.width {
                let (m, _) = film.mean(x, y);
                let se = film.batch_std_error(x, y);
                mean.push([m.x, m.y, m.z]);
                let v = se.length_squared() / 3.0;
                variance.push(if v.is_finite() { v } else { 0.0 });
            }
        }
        Reference {
            width: film.width,
            height: film.height,
            spp,
            seconds,
            mean,
            variance,
            cached: false,
            key,
        }
    }

    fn write(&self, path: &Path) -> Result<()> {
        let mut bytes = Vec::with_capacity(28 + self.mean.len() * 32);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&self.width.to_le_bytes());
        bytes.extend_from_slice(&self.height.to_le_bytes());
        bytes.extend_from_slice(&self.spp.to_le_bytes());
        bytes.extend_from_slice(&self.seconds.to_le_bytes());
        for (m, v) in self.mean.iter().zip(&self.variance) {
            for c in m {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        brume::film::write_atomically(path, |tmp| {
            std::fs::write(tmp, &bytes).map_err(|e| Error::io(tmp, e))
        })
    }

    /// Read a cached reference; `None` when the file is missing or does not match `expect`
    /// (width, height, spp).
    fn read(path: &Path, expect: (u32, u32, u32), key: u64) -> Option<Reference> {
        let bytes = std::fs::read(path).ok()?;
        if bytes.len() < 28 || &bytes[..8] != MAGIC {
            return None;
        }
        let u32_at = |o: usize| -> u32 {
            let mut b = [0u8; 4];
            b.copy_from_slice(&bytes[o..o + 4]);
            u32::from_le_bytes(b)
        };
        let f64_at = |o: usize| -> f64 {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[o..o + 8]);
            f64::from_le_bytes(b)
        };
        let (w, h, spp) = (u32_at(8), u32_at(12), u32_at(16));
        if (w, h, spp) != expect {
            return None;
        }
        let n = w as usize * h as usize;
        // The header is checked against the expected size before anything is allocated.
        if bytes.len() != 28 + n * 32 {
            return None;
        }
        let mut mean = Vec::with_capacity(n);
        let mut variance = Vec::with_capacity(n);
        for i in 0..n {
            let o = 28 + i * 32;
            mean.push([f64_at(o), f64_at(o + 8), f64_at(o + 16)]);
            variance.push(f64_at(o + 24));
        }
        Some(Reference {
            width: w,
            height: h,
            spp,
            seconds: f64_at(20),
            mean,
            variance,
            cached: true,
            key,
        })
    }
}

/// The reference for `text` (built as if it were the file `source`) at `width × height` and
/// `spp`: read from `dir` when cached, else rendered and stored there.
pub fn reference(
    dir: &Path,
    text: &str,
    source: &Path,
    (width, height): (u32, u32),
    spp: u32,
    threads: Option<usize>,
) -> Result<Reference> {
    let key = key(text, width, height, spp);
    let path = path_of(dir, key);
    if let Some(r) = Reference::read(&path, (width, height, spp), key) {
        return Ok(r);
    }
    let mut scene = Scene::from_str(text, source)?;
    scene.width = width;
    scene.height = height;
    let out = render(
        &scene,
        &RenderOptions {
            spp,
            seed: REFERENCE_SEED,
            threads,
            ..Default::default()
        },
    )?;
    let r = Reference::from_film(&out.film, out.spp, out.seconds, key);
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    r.write(&path)?;
    Ok(r)
}

/// Errors of `film` against `r`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageError {
    /// Mean over pixels and channels of (x − ref)², minus the reference's own variance
    /// (floored at 1% of the raw value).
    pub mse: f64,
    /// The raw mean squared difference.
    pub mse_raw: f64,
    /// √mse.
    pub rmse: f64,
    /// √(mse / mean over pixels and channels of ref²).
    pub rel_rmse: f64,
    /// The film's own error measure made exact: √(mean over pixels of
    /// (|x − ref|² − the reference's variance) / (|ref|² + 10⁻⁴)) — the per-pixel relative RMSE
    /// that `--target-error` and `--adaptive` work on.
    pub pixel_rel_rmse: f64,
}

/// Compare a film with a reference of the same size.
pub fn compare(film: &Film, r: &Reference) -> Result<ImageError> {
    if film.width != r.width || film.height != r.height {
        return Err(Error::Invalid(format!(
            "benchmark: image {}×{} against a {}×{} reference",
            film.width, film.height, r.width, r.height
        )));
    }
    let (mut d2, mut r2, mut rv) = (0.0, 0.0, 0.0);
    let (mut rel, mut rel_raw) = (0.0, 0.0);
    for y in 0..film.height {
        for x in 0..film.width {
            let i = (y * film.width + x) as usize;
            let (m, _) = film.mean(x, y);
            let q = r.mean[i];
            let (mut pd2, mut pr2) = (0.0, 0.0);
            for (a, b) in [m.x, m.y, m.z].into_iter().zip(q) {
                pd2 += (a - b) * (a - b);
                pr2 += b * b;
            }
            d2 += pd2;
            r2 += pr2;
            rv += r.variance[i];
            rel += (pd2 - 3.0 * r.variance[i]) / (pr2 + 1e-4);
            rel_raw += pd2 / (pr2 + 1e-4);
        }
    }
    let n = (film.width as usize * film.height as usize).max(1) as f64;
    let mse_raw = d2 / (3.0 * n);
    let mse = (mse_raw - rv / n).max(0.01 * mse_raw);
    let mean_r2 = r2 / (3.0 * n);
    Ok(ImageError {
        mse,
        mse_raw,
        rmse: mse.sqrt(),
        rel_rmse: if mean_r2 > 0.0 {
            (mse / mean_r2).sqrt()
        } else {
            f64::NAN
        },
        pixel_rel_rmse: (rel.max(0.01 * rel_raw) / n).sqrt(),
    })
}
