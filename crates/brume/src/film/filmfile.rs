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
use crate::input::InputFile;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"BRUMEFLM";
/// The format version this brume writes and reads (2: the header records the build,
/// [`FilmHeader::build_id`]; version 1 files did not, and are refused naming their version).
pub const FORMAT: u32 = 2;

/// This build's identity (16 hex digits, computed by `build.rs`): a hash of brume's sources,
/// `Cargo.lock` and the compiler, target, profile and flags it was built with. Images are
/// bit-identical only within one build: parts of two builds are not merged, a checkpoint of
/// another build is not resumed.
pub const BUILD_ID: &str = env!("BRUME_BUILD_ID");
/// The git commit this build was made from (`-dirty` when the sources differed from it), or
/// empty: a label for messages, not part of [`BUILD_ID`].
pub const BUILD_COMMIT: &str = env!("BRUME_BUILD_COMMIT");

/// `id` with its commit label, for messages: `0123456789abcdef (git 7de7299a1b2c)`.
pub fn describe_build(id: &str, commit: &str) -> String {
    if commit.is_empty() {
        id.to_string()
    } else {
        format!("{id} (git {commit})")
    }
}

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
    /// The build that wrote it ([`BUILD_ID`]; filled in when written): parts merge only with
    /// parts of the same build, a checkpoint resumes only in the build that wrote it.
    pub build_id: String,
    /// That build's git commit ([`BUILD_COMMIT`], for messages; empty when unknown).
    #[serde(default)]
    pub build_commit: String,
    /// The film's resolution (the frame's, or its crop window's size with `--crop`).
    pub width: u32,
    pub height: u32,
    /// The pixels this film holds, `[x0, y0, x1, y1)` in frame pixels (the full frame unless
    /// cropped).
    pub window: [u32; 4],
    /// The full frame's resolution, which `window` lies in (`None` in files of earlier builds:
    /// then the window is taken to be the frame).
    #[serde(default)]
    pub frame_size: Option<[u32; 2]>,
    pub seed: u64,
    /// The sample count the sub-pixel strata are laid out for (the render's `--spp`).
    pub strata_spp: u32,
    /// Samples `[first, end)` of every pixel (a uniform render); an adaptive checkpoint has
    /// `[0, passes]` and its own count per pixel.
    pub samples: [u32; 2],
    /// Passes done (a checkpoint's progress; the mean spp of an adaptive render).
    pub done: u32,
    /// The render's identity: input contents and image-changing options
    /// ([`crate::input::scene_hash`]).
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
    /// The full frame's resolution ([`FilmHeader::frame_size`], else the window's extent).
    pub fn frame(&self) -> [u32; 2] {
        self.frame_size.unwrap_or([self.window[2], self.window[3]])
    }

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

    /// [`FilmHeader::build_id`] with its commit, for messages.
    pub fn build(&self) -> String {
        describe_build(&self.build_id, &self.build_commit)
    }

    /// An error unless this file was written by this build ([`BUILD_ID`]), naming both builds.
    pub fn check_build(&self, path: &Path) -> Result<()> {
        if self.build_id == BUILD_ID {
            return Ok(());
        }
        Err(Error::format(
            path,
            format!(
                "written by another build of brume: build {}, this is build {}: images are \
                 bit-identical only within one build (the same sources, dependencies, compiler \
                 and flags)",
                self.build(),
                describe_build(BUILD_ID, BUILD_COMMIT)
            ),
        ))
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
    (h.build_id, h.build_commit) = (BUILD_ID.into(), BUILD_COMMIT.into());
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

/// Receives a film file's sums as [`stream_film_file`] reads them, one pixel at a time (what
/// lets `brume merge` add a part into its output without holding the part).
///
/// When the stream ends in an error, what the sink received is not to be used: the file's
/// seal is checked after its payload has been read.
pub trait FilmSink {
    /// The header, once read (before any sums); an error stops the stream.
    fn begin(&mut self, header: &FilmHeader) -> Result<()>;
    /// Pixel `i`'s sums (row-major; [`ExactPixel::total`] not filled in).
    fn pixel(&mut self, i: usize, p: &ExactPixel);
    /// Pixel `i`'s AOV sums (files with AOVs, after every pixel).
    fn aov(&mut self, i: usize, a: &AovSum);
    /// Pixel `i`'s medium lookups (adaptive checkpoints, after the AOVs).
    fn lookups(&mut self, _i: usize, _v: u64) {}
}

/// The header of a film file, without reading its sums (cheap: a merge checks every part's
/// identity before it reads any payload). The seal is not checked here; [`stream_film_file`]
/// checks it.
pub fn read_film_header(path: &Path) -> Result<FilmHeader> {
    let io = |e: std::io::Error| Error::io(path, e);
    let bad = |m: String| Error::format(path, m);
    let mut f = std::fs::File::open(path).map_err(io)?;
    let size = f.metadata().map_err(io)?.len();
    let mut head = [0u8; 16];
    if size < 40 || f.read_exact(&mut head).is_err() || &head[..8] != MAGIC {
        return Err(bad(
            "not a brume checkpoint or part file (bad magic or too short)".into(),
        ));
    }
    let format = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    let hlen = u32::from_le_bytes([head[12], head[13], head[14], head[15]]) as u64;
    if format != FORMAT || 16 + hlen + 8 > size - 16 {
        // A damaged file or another format: the full read says which.
        return stream_film_file(path, &mut HeaderOnly);
    }
    let mut json = vec![0u8; hlen as usize];
    f.read_exact(&mut json).map_err(io)?;
    match serde_json::from_slice(&json) {
        Ok(h) => Ok(h),
        Err(_) => stream_film_file(path, &mut HeaderOnly),
    }
}

/// The most bytes one byte of a zlib stream inflates to (deflate's best ratio is 1032:1), with
/// slack: what bounds the film a payload of a given size can hold.
const MAX_INFLATE: u64 = 1040;

/// Check a film file without decoding its sums (cheap: one read of its compressed bytes, no
/// allocation from the header): the magic, the seal over every byte, the format version, the
/// header, the payload length against the file size, and that the payload is big enough to
/// inflate to the film the header claims. `brume merge` runs this on every part before it
/// allocates the merged film; the full read ([`stream_film_file`]) checks the rest.
pub fn check_film_file(path: &Path) -> Result<FilmHeader> {
    let io = |e: std::io::Error| Error::io(path, e);
    let bad = |m: String| Error::format(path, m);
    let file = std::fs::File::open(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    let mut r = Hashing {
        inner: std::io::BufReader::with_capacity(1 << 20, file).take(size.saturating_sub(16)),
        hash: crate::hash::Hasher::default(),
    };
    let mut head = [0u8; 16];
    if size < 40 || r.read_exact(&mut head).is_err() || &head[..8] != MAGIC {
        return Err(bad(
            "not a brume checkpoint or part file (bad magic or too short)".into(),
        ));
    }
    let format = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    let hlen = u32::from_le_bytes([head[12], head[13], head[14], head[15]]) as u64;
    // The header (bounded by the file's size) and the payload's length, then the rest.
    let mut json = Vec::new();
    let fits = 16 + hlen + 8 <= size - 16;
    if fits {
        (&mut r).take(hlen).read_to_end(&mut json).map_err(io)?;
    }
    let mut plen = [0u8; 8];
    if fits {
        r.read_exact(&mut plen).map_err(io)?;
    }
    std::io::copy(&mut r, &mut std::io::sink()).map_err(io)?;
    let mut seal = [0u8; 16];
    r.inner.get_mut().read_exact(&mut seal).map_err(io)?;
    if r.hash.finish() != u128::from_le_bytes(seal) {
        return Err(bad(
            "corrupt: its checksum does not match its contents (a damaged or truncated file)"
                .into(),
        ));
    }
    let h: FilmHeader = match serde_json::from_slice(&json) {
        Ok(h) if format == FORMAT && fits => h,
        // Another format or a header that does not parse: the full read says which.
        _ => return stream_film_file(path, &mut HeaderOnly),
    };
    let plen = u64::from_le_bytes(plen);
    if (16 + hlen + 8).checked_add(plen) != Some(size - 16) {
        return Err(bad("payload length does not match the file size".into()));
    }
    let per_pixel = PIXEL_BYTES as u64
        + if h.aovs { AOV_BYTES as u64 } else { 0 }
        + if h.adaptive { 8 } else { 0 };
    let expected = (h.width as u64)
        .checked_mul(h.height as u64)
        .and_then(|n| n.checked_mul(per_pixel));
    if expected.map_or(true, |e| {
        e > plen.saturating_mul(MAX_INFLATE).saturating_add(1 << 16)
    }) {
        return Err(bad(format!(
            "its header claims a {}×{} film, which its {plen}-byte payload cannot hold: corrupt or \
             edited",
            h.width, h.height
        )));
    }
    Ok(h)
}

/// A sink that stops after the header (to find out why a header does not parse).
struct HeaderOnly;

impl FilmSink for HeaderOnly {
    fn begin(&mut self, _: &FilmHeader) -> Result<()> {
        Err(Error::Invalid("header only".into()))
    }
    fn pixel(&mut self, _: usize, _: &ExactPixel) {}
    fn aov(&mut self, _: usize, _: &AovSum) {}
}

/// A reader that hashes every byte it hands out.
struct Hashing<R> {
    inner: R,
    hash: crate::hash::Hasher,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
}

/// Read and check a file written by [`write_film_file`], handing its sums to `sink` as they are
/// decoded (memory: a read buffer, whatever the film's size).
///
/// Checks, in order: the magic; then the seal (any flipped bit or a truncation is reported as
/// corruption, whatever else it broke); the format version; that the payload is exactly the size
/// the header implies; that every sum lies in the fixed-point range; that the sample counts
/// agree with the header; that AOV event counts do not exceed the sample counts.
pub fn stream_film_file(path: &Path, sink: &mut impl FilmSink) -> Result<FilmHeader> {
    let io = |e: std::io::Error| Error::io(path, e);
    let file = std::fs::File::open(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    stream_film_reader(
        path,
        std::io::BufReader::with_capacity(1 << 20, file),
        size,
        sink,
    )
}

/// [`stream_film_file`] on a file's bytes already in memory (`path` names it in errors).
pub fn stream_film_bytes(
    path: &Path,
    bytes: &[u8],
    sink: &mut impl FilmSink,
) -> Result<FilmHeader> {
    stream_film_reader(path, bytes, bytes.len() as u64, sink)
}

/// [`stream_film_file`] on a reader of a film file of `size` bytes.
fn stream_film_reader<R: Read>(
    path: &Path,
    file: R,
    size: u64,
    sink: &mut impl FilmSink,
) -> Result<FilmHeader> {
    let io = |e: std::io::Error| Error::io(path, e);
    let bad = |m: String| Error::format(path, m);
    let mut inner = file.take(size.saturating_sub(16));
    let mut magic = [0u8; 8];
    if size < 40 || inner.read_exact(&mut magic).is_err() || &magic != MAGIC {
        return Err(bad(
            "not a brume checkpoint or part file (bad magic or too short)".into(),
        ));
    }
    let mut hash = crate::hash::Hasher::default();
    hash.update(&magic);
    let mut r = Hashing { inner, hash };
    let result = stream_body(path, &mut r, size - 16, sink);
    // The seal over every byte before it: read what the body left, then compare.
    let drained = std::io::copy(&mut r, &mut std::io::sink());
    let mut seal = [0u8; 16];
    let sealed = drained.is_ok()
        && r.inner.get_mut().read_exact(&mut seal).is_ok()
        && r.hash.finish() == u128::from_le_bytes(seal);
    if !sealed {
        return Err(drained.err().map(io).unwrap_or_else(|| {
            bad(
                "corrupt: its checksum does not match its contents (a damaged or truncated file)"
                    .into(),
            )
        }));
    }
    result
}

/// [`stream_film_file`] after the magic: header, payload, and the checks behind the seal.
fn stream_body<R: Read>(
    path: &Path,
    r: &mut R,
    body: u64,
    sink: &mut impl FilmSink,
) -> Result<FilmHeader> {
    let io = |e: std::io::Error| Error::io(path, e);
    let bad = |m: String| Error::format(path, m);
    let mut head = [0u8; 8];
    r.read_exact(&mut head).map_err(io)?;
    let format = u32::from_le_bytes([head[0], head[1], head[2], head[3]]);
    if format != FORMAT {
        return Err(bad(if format < FORMAT {
            format!(
                "format version {format}, written by an earlier brume that did not record its \
                 build; this brume reads version {FORMAT}: render it again"
            )
        } else {
            format!("format version {format}, this brume reads version {FORMAT}")
        }));
    }
    let hlen = u32::from_le_bytes([head[4], head[5], head[6], head[7]]) as u64;
    let hend = 16 + hlen;
    if hend + 8 > body {
        return Err(bad("header length beyond the file".into()));
    }
    let mut json = vec![0u8; hlen as usize];
    r.read_exact(&mut json).map_err(io)?;
    let h: FilmHeader =
        serde_json::from_slice(&json).map_err(|e| bad(format!("bad header: {e}")))?;
    let mut plen = [0u8; 8];
    r.read_exact(&mut plen).map_err(io)?;
    let plen = u64::from_le_bytes(plen);
    if hend.checked_add(8).and_then(|x| x.checked_add(plen)) != Some(body) {
        return Err(bad("payload length does not match the file size".into()));
    }
    let per_pixel = PIXEL_BYTES as u64
        + if h.aovs { AOV_BYTES as u64 } else { 0 }
        + if h.adaptive { 8 } else { 0 };
    // Checked: a corrupt resolution must not wrap into a plausible size.
    let expected = (h.width as u64)
        .checked_mul(h.height as u64)
        .and_then(|n| n.checked_mul(per_pixel))
        .filter(|&e| usize::try_from(e).is_ok())
        .ok_or_else(|| {
            bad(format!(
                "a {}×{} film cannot be held (corrupt header)",
                h.width, h.height
            ))
        })?;
    let n = h.width as usize * h.height as usize;
    sink.begin(&h)?;
    let mut z = flate2::read::ZlibDecoder::new((&mut *r).take(plen));
    let short = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            bad(format!(
                "the payload holds fewer than the {expected} bytes a {}×{} film needs",
                h.width, h.height
            ))
        } else {
            bad(format!("corrupt payload: {e}"))
        }
    };
    const CHUNK: usize = 1024;
    let mut buf = vec![0u8; PIXEL_BYTES * CHUNK];
    let mut out_of_range = 0u64;
    let mut counts_ok = true;
    let mut total = 0u64;
    let mut counts: Vec<u32> = Vec::new();
    let uniform_n = h.samples[1].checked_sub(h.samples[0]);
    let i128_at = |b: &[u8], o: &mut usize, bad: &mut u64| {
        let v = i128::from_le_bytes(b[*o..*o + 16].try_into().unwrap_or([0; 16]));
        *o += 16;
        *bad += !exact::in_range(v) as u64;
        v
    };
    let mut p = ExactPixel::default();
    let mut i = 0;
    while i < n {
        let k = (n - i).min(CHUNK);
        let b = &mut buf[..k * PIXEL_BYTES];
        z.read_exact(b).map_err(short)?;
        let mut o = 0usize;
        for j in i..i + k {
            p.n = u32::from_le_bytes(b[o..o + 4].try_into().unwrap_or([0; 4]));
            o += 4;
            p.alpha = i128_at(b, &mut o, &mut out_of_range);
            for c in p.rgb2.iter_mut() {
                *c = i128_at(b, &mut o, &mut out_of_range);
            }
            for c in p.batches.iter_mut().flatten() {
                *c = i128_at(b, &mut o, &mut out_of_range);
            }
            counts_ok &= h.adaptive || Some(p.n) == uniform_n;
            total += p.n as u64;
            if h.aovs && h.adaptive {
                counts.push(p.n);
            }
            sink.pixel(j, &p);
        }
        i += k;
    }
    let mut events_ok = true;
    if h.aovs {
        let mut a = AovSum::default();
        let mut i = 0;
        while i < n {
            let k = (n - i).min(CHUNK);
            let b = &mut buf[..k * AOV_BYTES];
            z.read_exact(b).map_err(short)?;
            let mut o = 0usize;
            for j in i..i + k {
                a.events = u32::from_le_bytes(b[o..o + 4].try_into().unwrap_or([0; 4]));
                o += 4;
                a.depth = i128_at(b, &mut o, &mut out_of_range);
                for c in a.albedo.iter_mut().chain(a.transmittance.iter_mut()) {
                    *c = i128_at(b, &mut o, &mut out_of_range);
                }
                // A uniform film's pixels all hold the header's count.
                let samples = if h.adaptive {
                    counts.get(j).copied().unwrap_or(0)
                } else {
                    uniform_n.unwrap_or(0)
                };
                events_ok &= a.events <= samples;
                sink.aov(j, &a);
            }
            i += k;
        }
    }
    if h.adaptive {
        let mut i = 0;
        while i < n {
            let k = (n - i).min(CHUNK);
            let b = &mut buf[..k * 8];
            z.read_exact(b).map_err(short)?;
            for (j, v) in b.chunks_exact(8).enumerate() {
                sink.lookups(i + j, u64::from_le_bytes(v.try_into().unwrap_or([0; 8])));
            }
            i += k;
        }
    }
    let mut extra = [0u8; 1];
    if z.read(&mut extra).map_err(short)? != 0 {
        return Err(bad(format!(
            "the payload holds more than the {expected} bytes a {}×{} film needs",
            h.width, h.height
        )));
    }
    if out_of_range > 0 {
        return Err(bad(format!(
            "{out_of_range} sums lie outside the fixed-point range (corrupt)"
        )));
    }
    if !counts_ok || total != h.total_samples {
        return Err(bad(format!(
            "the per-pixel sample counts do not match the header (samples {}..{}, {} in all; \
             the pixels hold {total}): corrupt or edited",
            h.samples[0], h.samples[1], h.total_samples
        )));
    }
    if !events_ok {
        return Err(bad(
            "AOV event counts exceed the sample counts (corrupt)".into()
        ));
    }
    Ok(h)
}

/// Collects a film file's sums into a [`Film`].
#[derive(Default)]
struct Collect {
    pixels: Vec<ExactPixel>,
    aovs: Vec<AovSum>,
    lookups: Vec<u64>,
}

impl FilmSink for Collect {
    // Sums arrive in pixel order; they are pushed, not preallocated from the header, so a
    // corrupt resolution costs only the bytes its payload really holds.
    fn begin(&mut self, _: &FilmHeader) -> Result<()> {
        self.pixels.clear();
        self.aovs.clear();
        self.lookups.clear();
        Ok(())
    }
    fn pixel(&mut self, i: usize, p: &ExactPixel) {
        debug_assert_eq!(i, self.pixels.len());
        self.pixels.push(*p);
    }
    fn aov(&mut self, i: usize, a: &AovSum) {
        debug_assert_eq!(i, self.aovs.len());
        self.aovs.push(*a);
    }
    fn lookups(&mut self, i: usize, v: u64) {
        debug_assert_eq!(i, self.lookups.len());
        self.lookups.push(v);
    }
}

/// Read and check a file written by [`write_film_file`] (the checks of [`stream_film_file`]).
pub fn read_film_file(path: &Path) -> Result<(FilmHeader, Film, Option<Vec<u64>>)> {
    let mut c = Collect::default();
    let h = stream_film_file(path, &mut c)?;
    collected(h, c)
}

/// [`read_film_file`] on a file's bytes already in memory (`path` names it in errors).
pub fn read_film_bytes(path: &Path, bytes: &[u8]) -> Result<(FilmHeader, Film, Option<Vec<u64>>)> {
    let mut c = Collect::default();
    let h = stream_film_bytes(path, bytes, &mut c)?;
    collected(h, c)
}

/// The film a [`Collect`] sink received.
fn collected(h: FilmHeader, c: Collect) -> Result<(FilmHeader, Film, Option<Vec<u64>>)> {
    let first = if h.adaptive { 0 } else { h.samples[0] };
    let lookups = h.adaptive.then_some(c.lookups);
    let film = Film::from_exact(h.width, h.height, c.pixels, c.aovs, first)?;
    Ok((h, film, lookups))
}
