//! The exact-sum film file, one format for checkpoints (`--checkpoint`, `--resume`) and part
//! files (`--samples A..B --part`, `brume merge`): a film's exact sums ([`super::exact`]) with
//! everything needed to continue it or merge it bit-identically.
//!
//! Layout (little-endian): `b"BRUMEFLM"`, u32 format version ([`FORMAT`]), u32 header length,
//! the header as JSON ([`FilmHeader`]), u64 payload length, the payload compressed with zlib,
//! and a 128-bit [`crate::hash`] of every byte before it. The payload holds per pixel u32 n,
//! i128 alpha, 3 × i128 Σrgb², 8 × 3 × i128 batch sums; then, with AOVs, per pixel u32 events,
//! i128 depth, 3 × i128 albedo, 3 × i128 transmittance; then, for an adaptive render, per pixel
//! u64 medium lookups.
//!
//! Reading checks the seal (any flipped bit is refused), then that the payload is exactly the
//! size the header implies, that every sum lies in the fixed-point range, and that the sample
//! counts agree with the header (every pixel holds `samples[1] − samples[0]` samples in a
//! uniform render; the counts add up to `total_samples`). Each failure is an error naming the
//! file.

use super::{exact, AovSum, ExactPixel, Film, BATCHES};
use crate::inputs::InputFile;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"BRUMEFLM";
/// The format version this brume writes and reads.
pub const FORMAT: u32 = 1;

const PIXEL_BYTES: usize = 4 + 16 * (1 + 3 + 3 * BATCHES);
const AOV_BYTES: usize = 4 + 16 * 7;

/// What a film file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FileKind {
    Checkpoint,
    Part,
}

/// Everything a film file records besides the sums.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmHeader {
    pub kind: FileKind,
    /// The brume version that wrote it (`CARGO_PKG_VERSION`); merges and resumes need the same.
    pub brume_version: String,
    /// The film's resolution (the frame's, or its crop window's size with `--crop`).
    pub width: u32,
    pub height: u32,
    /// The pixels this film holds, `[x0, y0, x1, y1)` in frame pixels (the full frame unless
    /// cropped).
    pub window: [u32; 4],
    pub seed: u64,
    /// The sample count the sub-pixel strata are laid out for (the render's `--spp`).
    pub strata_spp: u32,
    /// Samples `[first, end)` of every pixel (a uniform render); an adaptive checkpoint has
    /// `[0, passes]` and its own count per pixel.
    pub samples: [u32; 2],
    /// Passes done (a checkpoint's progress; the mean spp of an adaptive render).
    pub done: u32,
    /// The render's identity: input contents and image-changing options
    /// ([`crate::inputs::scene_hash`]).
    pub scene_hash: u64,
    /// Every file the scene read, with content hashes.
    pub inputs: Vec<InputFile>,
    /// The frame number (farm renders of animations; `None` for a single image).
    #[serde(default)]
    pub frame: Option<i64>,
    /// The scene file's name (the EXR's `brume/scene`) and its preview tone settings, so a
    /// merge writes what the render would have.
    #[serde(default)]
    pub scene_file: String,
    #[serde(default)]
    pub tone: Option<super::ToneSettings>,
    /// The AOV layers asked for (`--aov`), in order.
    #[serde(default)]
    pub aov_layers: Vec<String>,
    /// Seconds the render took (a merge reports the sum).
    #[serde(default)]
    pub seconds: f64,
    /// Filled in when written: samples in all pixels, AOVs, adaptive.
    pub total_samples: u64,
    pub aovs: bool,
    pub adaptive: bool,
}

impl FilmHeader {
    /// An error unless this file was written by this brume version.
    pub fn check_version(&self, path: &Path) -> Result<()> {
        let mine = env!("CARGO_PKG_VERSION");
        if self.brume_version == mine {
            Ok(())
        } else {
            Err(Error::format(
                path,
                format!(
                    "written by brume {}, this is brume {mine}: images are bit-identical only \
                     within one version",
                    self.brume_version
                ),
            ))
        }
    }
}

fn put_i128(out: &mut Vec<u8>, v: i128) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Write `film` (with `lookups` for an adaptive render) and `header` to `path` atomically; the
/// header's size, count and flag fields are filled in from the film.
pub fn write_film_file(
    path: &Path,
    header: &FilmHeader,
    film: &Film,
    lookups: Option<&[u64]>,
) -> Result<()> {
    let mut h = header.clone();
    (h.width, h.height) = (film.width, film.height);
    h.total_samples = film.exact.iter().map(|p| p.n as u64).sum();
    h.aovs = film.has_aovs();
    h.adaptive = lookups.is_some();
    let json = serde_json::to_vec(&h).map_err(|e| Error::Invalid(format!("header: {e}")))?;
    let io = |e: std::io::Error| Error::io(path, e);
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    let mut buf = Vec::with_capacity(PIXEL_BYTES * 256);
    let flush = |buf: &mut Vec<u8>, z: &mut flate2::write::ZlibEncoder<Vec<u8>>| {
        let r = z.write_all(buf);
        buf.clear();
        r
    };
    for p in &film.exact {
        buf.extend_from_slice(&p.n.to_le_bytes());
        put_i128(&mut buf, p.alpha);
        p.rgb2.iter().for_each(|&v| put_i128(&mut buf, v));
        p.batches
            .iter()
            .flatten()
            .for_each(|&v| put_i128(&mut buf, v));
        if buf.len() >= PIXEL_BYTES * 255 {
            flush(&mut buf, &mut z).map_err(io)?;
        }
    }
    for a in &film.aovs {
        buf.extend_from_slice(&a.events.to_le_bytes());
        put_i128(&mut buf, a.depth);
        a.albedo.iter().for_each(|&v| put_i128(&mut buf, v));
        a.transmittance.iter().for_each(|&v| put_i128(&mut buf, v));
        if buf.len() >= PIXEL_BYTES * 255 {
            flush(&mut buf, &mut z).map_err(io)?;
        }
    }
    for v in lookups.unwrap_or(&[]) {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    flush(&mut buf, &mut z).map_err(io)?;
    let payload = z.finish().map_err(io)?;
    let mut out = Vec::with_capacity(payload.len() + json.len() + 48);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let seal = crate::hash::hash_bytes(&out);
    out.extend_from_slice(&seal.to_le_bytes());
    super::write_atomically(path, |tmp| {
        std::fs::write(tmp, &out).map_err(|e| Error::io(tmp, e))
    })
}

/// Recompute the seal of a film file's bytes (for tools and tests that edit a file on purpose,
/// to reach the checks behind the seal).
pub fn reseal(bytes: &mut [u8]) {
    if bytes.len() >= 16 {
        let n = bytes.len() - 16;
        let seal = crate::hash::hash_bytes(&bytes[..n]);
        bytes[n..].copy_from_slice(&seal.to_le_bytes());
    }
}

/// Read and check a file written by [`write_film_file`].
pub fn read_film_file(path: &Path) -> Result<(FilmHeader, Film, Option<Vec<u64>>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_film_bytes(path, &bytes)
}

/// [`read_film_file`] on a file's bytes already in memory (`path` names it in errors).
pub fn read_film_bytes(path: &Path, bytes: &[u8]) -> Result<(FilmHeader, Film, Option<Vec<u64>>)> {
    let bad = |m: String| Error::format(path, m);
    if bytes.len() < 40 || &bytes[..8] != MAGIC {
        return Err(bad(
            "not a brume checkpoint or part file (bad magic or too short)".into(),
        ));
    }
    let body = bytes.len() - 16;
    let seal = u128::from_le_bytes(bytes[body..].try_into().unwrap_or([0; 16]));
    if crate::hash::hash_bytes(&bytes[..body]) != seal {
        return Err(bad(
            "corrupt: its checksum does not match its contents (a damaged or truncated file)"
                .into(),
        ));
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap_or([0; 4]));
    let format = u32_at(8);
    if format != FORMAT {
        return Err(bad(format!(
            "format version {format}, this brume reads version {FORMAT}"
        )));
    }
    let hlen = u32_at(12) as usize;
    let hend = 16usize.saturating_add(hlen);
    if hend + 8 > body {
        return Err(bad("header length beyond the file".into()));
    }
    let h: FilmHeader =
        serde_json::from_slice(&bytes[16..hend]).map_err(|e| bad(format!("bad header: {e}")))?;
    let plen = u64::from_le_bytes(bytes[hend..hend + 8].try_into().unwrap_or([0; 8]));
    // Checked: a corrupt length or resolution must not wrap into a plausible size.
    if (hend as u64 + 8).checked_add(plen) != Some(body as u64) {
        return Err(bad("payload length does not match the file size".into()));
    }
    let n = h.width as usize * h.height as usize;
    let per_pixel = PIXEL_BYTES as u64
        + if h.aovs { AOV_BYTES as u64 } else { 0 }
        + if h.adaptive { 8 } else { 0 };
    let expected = (n as u64).checked_mul(per_pixel).ok_or_else(|| {
        bad(format!(
            "a {}×{} film cannot be held (corrupt header)",
            h.width, h.height
        ))
    })?;
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[hend + 8..body])
        .take(expected.saturating_add(1))
        .read_to_end(&mut raw)
        .map_err(|e| bad(format!("corrupt payload: {e}")))?;
    if raw.len() as u64 != expected {
        return Err(bad(format!(
            "payload holds {} bytes, a {}×{} film needs {expected}",
            raw.len(),
            h.width,
            h.height
        )));
    }
    let mut o = 0usize;
    let mut out_of_range = 0u64;
    let mut i128_at = |o: &mut usize| {
        let v = i128::from_le_bytes(raw[*o..*o + 16].try_into().unwrap_or([0; 16]));
        *o += 16;
        out_of_range += !exact::in_range(v) as u64;
        v
    };
    let mut pixels = vec![ExactPixel::default(); n];
    let mut counts_ok = true;
    let uniform_n = h.samples[1].checked_sub(h.samples[0]);
    for p in pixels.iter_mut() {
        p.n = u32::from_le_bytes(raw[o..o + 4].try_into().unwrap_or([0; 4]));
        o += 4;
        p.alpha = i128_at(&mut o);
        for c in p.rgb2.iter_mut() {
            *c = i128_at(&mut o);
        }
        for c in p.batches.iter_mut().flatten() {
            *c = i128_at(&mut o);
        }
        counts_ok &= h.adaptive || Some(p.n) == uniform_n;
    }
    let mut aovs = Vec::new();
    if h.aovs {
        aovs = vec![AovSum::default(); n];
        for a in aovs.iter_mut() {
            a.events = u32::from_le_bytes(raw[o..o + 4].try_into().unwrap_or([0; 4]));
            o += 4;
            a.depth = i128_at(&mut o);
            for c in a.albedo.iter_mut().chain(a.transmittance.iter_mut()) {
                *c = i128_at(&mut o);
            }
        }
    }
    if out_of_range > 0 {
        return Err(bad(format!(
            "{out_of_range} sums lie outside the fixed-point range (corrupt)"
        )));
    }
    let total: u64 = pixels.iter().map(|p| p.n as u64).sum();
    if !counts_ok || total != h.total_samples {
        return Err(bad(format!(
            "the per-pixel sample counts do not match the header (samples {}..{}, {} in all; \
             the pixels hold {total}): corrupt or edited",
            h.samples[0], h.samples[1], h.total_samples
        )));
    }
    if h.aovs && aovs.iter().zip(&pixels).any(|(a, p)| a.events > p.n) {
        return Err(bad(
            "AOV event counts exceed the sample counts (corrupt)".into()
        ));
    }
    let lookups = h.adaptive.then(|| {
        (0..n)
            .map(|i| u64::from_le_bytes(raw[o + 8 * i..o + 8 * i + 8].try_into().unwrap_or([0; 8])))
            .collect()
    });
    let first = if h.adaptive { 0 } else { h.samples[0] };
    let film = Film::from_exact(h.width, h.height, pixels, aovs, first)?;
    Ok((h, film, lookups))
}
