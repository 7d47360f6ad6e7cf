//! Render checkpoints: the film's accumulated state (per-pixel sums and batch sums, exactly as
//! accumulated) plus what is needed to continue bit-identically — the image size, the seed, the
//! total spp the strata were laid out for, the passes done and a hash of the scene.
//!
//! Format (little-endian): `b"BRUMECK1"`, u32 width, u32 height, u32 total_spp, u32 done,
//! u64 seed, u64 scene_hash, then per pixel 7 × f64 (rgb, rgb², alpha) and u32 n, then per pixel
//! BATCHES × 3 × f32. An adaptive render appends `b"BRADAPT1"` and per pixel u64 medium lookups
//! (the cost its allocation steers by). The size must match one of the two exactly; anything
//! else is an error naming the file.

use super::{Film, PixelSum, BATCHES};
use crate::math::Rgb;
use crate::{Error, Result};
use std::path::Path;

const MAGIC: &[u8; 8] = b"BRUMECK1";
const ADAPTIVE_MAGIC: &[u8; 8] = b"BRADAPT1";

/// What a checkpoint records besides the film.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CheckpointMeta {
    pub total_spp: u32,
    pub done: u32,
    pub seed: u64,
    pub scene_hash: u64,
}

const PIXEL_BYTES: usize = 7 * 8 + 4 + BATCHES * 3 * 4;

/// Write `film`, `meta` and (adaptive renders) the per-pixel lookup counts to `path`
/// atomically.
pub fn write_checkpoint(
    path: &Path,
    film: &Film,
    meta: &CheckpointMeta,
    lookups: Option<&[u64]>,
) -> Result<()> {
    let mut out = Vec::with_capacity(40 + film.pixels.len() * PIXEL_BYTES);
    out.extend_from_slice(MAGIC);
    for v in [film.width, film.height, meta.total_spp, meta.done] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&meta.seed.to_le_bytes());
    out.extend_from_slice(&meta.scene_hash.to_le_bytes());
    for p in &film.pixels {
        for v in [
            p.rgb.x, p.rgb.y, p.rgb.z, p.rgb2.x, p.rgb2.y, p.rgb2.z, p.alpha,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&p.n.to_le_bytes());
    }
    for b in &film.batches {
        for c in b.iter().flatten() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    if let Some(l) = lookups {
        out.extend_from_slice(ADAPTIVE_MAGIC);
        for v in l {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    super::write_atomically(path, |tmp| {
        std::fs::write(tmp, &out).map_err(|e| Error::io(tmp, e))
    })
}

/// Read a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint(path: &Path) -> Result<(Film, CheckpointMeta, Option<Vec<u64>>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::format(path, m);
    if bytes.len() < 40 || &bytes[..8] != MAGIC {
        return Err(bad("not a brume checkpoint (bad magic or too short)".into()));
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap_or([0; 4]));
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap_or([0; 8]));
    let (width, height) = (u32_at(8), u32_at(12));
    let meta = CheckpointMeta {
        total_spp: u32_at(16),
        done: u32_at(20),
        seed: u64_at(24),
        scene_hash: u64_at(32),
    };
    let n = (width as u64) * (height as u64);
    let expected = (n as u128) * (PIXEL_BYTES as u128) + 40;
    let with_lookups = expected + 8 + 8 * n as u128;
    let adaptive = if bytes.len() as u128 == expected {
        false
    } else if bytes.len() as u128 == with_lookups {
        let o = expected as usize;
        if &bytes[o..o + 8] != ADAPTIVE_MAGIC {
            return Err(bad("bad adaptive-sampling section (magic)".into()));
        }
        true
    } else {
        return Err(bad(format!(
            "size {} bytes does not match a {width}×{height} film ({expected} bytes expected, \
             {with_lookups} for an adaptive render)",
            bytes.len()
        )));
    };
    if meta.done > meta.total_spp {
        return Err(bad(format!(
            "{} passes done of {} (corrupt header)",
            meta.done, meta.total_spp
        )));
    }
    let n = n as usize;
    let mut film = Film::new(width, height);
    let f64_at = |o: usize| f64::from_le_bytes(bytes[o..o + 8].try_into().unwrap_or([0; 8]));
    let mut o = 40;
    for p in film.pixels.iter_mut() {
        let v: Vec<f64> = (0..7).map(|k| f64_at(o + 8 * k)).collect();
        *p = PixelSum {
            rgb: Rgb::new(v[0], v[1], v[2]),
            rgb2: Rgb::new(v[3], v[4], v[5]),
            alpha: v[6],
            n: u32_at(o + 56),
        };
        o += 60;
    }
    for b in film.batches.iter_mut().take(n) {
        for c in b.iter_mut().flatten() {
            *c = f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap_or([0; 4]));
            o += 4;
        }
    }
    let lookups = adaptive.then(|| (0..n).map(|i| u64_at(o + 8 + 8 * i)).collect());
    Ok((film, meta, lookups))
}
