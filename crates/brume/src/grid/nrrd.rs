//! NRRD volumes: `.nrrd` (attached header) and `.nhdr` (detached header, `data file:` relative to
//! the header's directory).
//!
//! Supported fields: `type` (uchar, signed char, short, ushort, int, uint, float, double and their
//! aliases), `dimension` (1–3; missing axes have size 1), `sizes`, `endian` (default little),
//! `encoding` (raw, gzip/gz, ascii/text/txt), `spacings` (nan = 1), `space directions` (+
//! `space origin`, 3-D spaces only; takes precedence over `spacings`), `data file`,
//! `byte skip` (−1 = data at the end, raw only), `line skip`. Other fields, comments and
//! `key:=value` pairs are ignored. Errors name the file, and the header line for field errors.
//! Data length is checked against `sizes` before anything sized by the header is allocated
//! (decompressed data grows only with the actual stream). Grid background 0.
//!
//! Loading ([`load_checked`]) checks the memory budget against the header's size before reading
//! it and against the decoded size before reading the data, then decodes straight into bricks,
//! checking each value against a value policy on the way ([`super::policy`]). Only regular files
//! are read, and no more of them than the header implies (trailing bytes are never read).

use super::budget::{MemoryBudget, GRID_FIXED_BYTES};
use super::builder::Dense;
use super::policy::{Loaded, ValueCheck, ValuePolicy};
use super::raw::{dense_checked, finish, payload_size, Endian, ScalarKind};
use super::{Grid, Storage, Transform};
use crate::{Error, Result};
use glam::{DAffine3, DMat3, DVec3};
use std::io::{BufRead, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    Raw,
    Gzip,
    Ascii,
}

struct Header {
    kind: Option<ScalarKind>,
    dimension: Option<usize>,
    sizes: Option<Vec<usize>>,
    endian: Endian,
    encoding: Encoding,
    spacings: Option<Vec<f64>>,
    directions: Option<Vec<Option<DVec3>>>,
    origin: Option<DVec3>,
    data_file: Option<PathBuf>,
    byte_skip: i64,
    line_skip: usize,
    /// Byte offset just past the header (attached data).
    data_start: usize,
}

fn parse_kind(v: &str) -> Option<ScalarKind> {
    Some(match v {
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => ScalarKind::U8,
        "signed char" | "int8" | "int8_t" | "char" => ScalarKind::I8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            ScalarKind::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            ScalarKind::U16
        }
        "int" | "signed int" | "int32" | "int32_t" => ScalarKind::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => ScalarKind::U32,
        "float" => ScalarKind::F32,
        "double" => ScalarKind::F64,
        _ => return None,
    })
}

fn parse_vector(s: &str) -> std::result::Result<Option<DVec3>, String> {
    let s = s.trim();
    if s == "none" {
        return Ok(None);
    }
    let inner = s
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("`{s}` is not a vector `(x,y,z)`"))?;
    let c: Vec<f64> = inner
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("`{s}` has a non-numeric component"))?;
    if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{s}` is not a finite 3-vector"));
    }
    Ok(Some(DVec3::new(c[0], c[1], c[2])))
}

fn parse_vectors(s: &str) -> std::result::Result<Vec<Option<DVec3>>, String> {
    let mut out = Vec::new();
    let mut rest = s.trim();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("none") {
            out.push(None);
            rest = r.trim_start();
        } else {
            let end = rest
                .find(')')
                .ok_or_else(|| format!("unclosed vector in `{s}`"))?;
            out.push(parse_vector(&rest[..=end])?);
            rest = rest[end + 1..].trim_start();
        }
        if out.len() > 16 {
            return Err("too many vectors".into());
        }
    }
    Ok(out)
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut h = Header {
        kind: None,
        dimension: None,
        sizes: None,
        endian: Endian::Little,
        encoding: Encoding::Raw,
        spacings: None,
        directions: None,
        origin: None,
        data_file: None,
        byte_skip: 0,
        line_skip: 0,
        data_start: bytes.len(),
    };
    let mut pos = 0usize;
    let mut line_no = 0usize;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| pos + e);
        let raw_line = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let line = std::str::from_utf8(raw_line)
            .map_err(|_| Error::format(path, format!("line {line_no}: header is not text")))?
            .trim_end_matches('\r');
        let lerr = |m: String| Error::format(path, format!("line {line_no}: {m}"));
        if line_no == 1 {
            if !line.starts_with("NRRD") {
                return Err(lerr("not a NRRD file (missing `NRRD000x` magic)".into()));
            }
            continue;
        }
        if line.is_empty() {
            h.data_start = pos;
            break;
        }
        if line.starts_with('#') || line.contains(":=") {
            continue;
        }
        let Some((key, value)) = line.split_once(": ") else {
            return Err(lerr(format!("`{line}` is not a `field: value` line")));
        };
        let (key, value) = (key.trim(), value.trim());
        let ferr = |m: String| lerr(format!("field `{key}`: {m}"));
        let ints = |v: &str| -> Result<Vec<usize>> {
            v.split_whitespace()
                .map(|x| x.parse::<usize>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| ferr(format!("`{v}` is not a list of sizes")))
        };
        match key {
            "type" => {
                h.kind = Some(
                    parse_kind(value).ok_or_else(|| ferr(format!("unsupported type `{value}`")))?,
                )
            }
            "dimension" => {
                let d = value.parse::<usize>().ok().filter(|d| (1..=3).contains(d));
                h.dimension =
                    Some(d.ok_or_else(|| ferr(format!("unsupported dimension `{value}`")))?);
            }
            "sizes" => h.sizes = Some(ints(value)?),
            "endian" => {
                h.endian = match value {
                    "little" => Endian::Little,
                    "big" => Endian::Big,
                    _ => return Err(ferr(format!("unknown endian `{value}`"))),
                }
            }
            "encoding" => {
                h.encoding = match value {
                    "raw" => Encoding::Raw,
                    "gzip" | "gz" => Encoding::Gzip,
                    "ascii" | "text" | "txt" => Encoding::Ascii,
                    _ => return Err(ferr(format!("unsupported encoding `{value}`"))),
                }
            }
            "spacings" => {
                let s: Vec<f64> = value
                    .split_whitespace()
                    .map(|x| x.parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| ferr(format!("`{value}` is not a list of numbers")))?;
                h.spacings = Some(s);
            }
            "space directions" => h.directions = Some(parse_vectors(value).map_err(ferr)?),
            "space origin" => {
                h.origin = Some(
                    parse_vector(value)
                        .map_err(ferr)?
                        .ok_or_else(|| ferr("origin cannot be `none`".into()))?,
                )
            }
            "data file" | "datafile" => {
                if value.starts_with("LIST") || value.split_whitespace().count() > 1 {
                    return Err(ferr("multi-file data is not supported".into()));
                }
                h.data_file = Some(PathBuf::from(value));
            }
            "byte skip" => {
                h.byte_skip = value
                    .parse::<i64>()
                    .ok()
                    .filter(|&b| b >= -1)
                    .ok_or_else(|| ferr(format!("bad byte skip `{value}`")))?
            }
            "line skip" => {
                h.line_skip = value
                    .parse::<usize>()
                    .map_err(|_| ferr(format!("bad line skip `{value}`")))?
            }
            "space" | "space dimension" => {
                let three = matches!(
                    value,
                    "3" | "right-anterior-superior"
                        | "RAS"
                        | "left-anterior-superior"
                        | "LAS"
                        | "left-posterior-superior"
                        | "LPS"
                        | "scanner-xyz"
                        | "3D-right-handed"
                        | "3D-left-handed"
                );
                if !three {
                    return Err(ferr(format!(
                        "only 3-D spaces are supported, not `{value}`"
                    )));
                }
            }
            _ => {}
        }
    }
    Ok(h)
}

/// Reads a `.nrrd` or `.nhdr` file into a grid named `name` (f32 storage).
pub fn load(path: &Path, name: &str) -> Result<Grid> {
    load_storage(path, name, Storage::F32)
}

/// [`load`] with a chosen storage precision: every value accepted, no budget beyond the
/// machine's RAM.
pub fn load_storage(path: &Path, name: &str, storage: Storage) -> Result<Grid> {
    let mut budget = MemoryBudget::system_default();
    Ok(load_checked(path, name, storage, ValuePolicy::ANY, "data", &mut budget)?.grid)
}

fn file_len(path: &Path) -> Result<u64> {
    crate::input::regular_len(path)
}

/// Longest header read: an attached header must end (a blank line) within this many bytes.
pub const MAX_HEADER_BYTES: u64 = 1 << 20;

/// Longest token of ascii data (a number with any digits a writer would print).
const MAX_ASCII_TOKEN: usize = 256;

/// Whether `bytes` hold a blank line after the magic line (the end of an attached header).
fn header_ends(bytes: &[u8]) -> bool {
    let mut lines = bytes.split(|&b| b == b'\n');
    // What follows the last newline is not a line (yet).
    lines.next_back();
    lines.skip(1).any(|l| l.is_empty() || l == b"\r")
}

/// Reads a `.nrrd`/`.nhdr` file, checking each value against `policy` as it is decoded
/// (`purpose` names the use in messages) and memory against `budget`: the header's size before
/// reading it, what decoding holds (the data, the decompressed stream or the parsed ascii
/// values) before reading the data, and the grid's exact size before allocating it. The grid's
/// bytes are committed to `budget`.
///
/// No more of a file is read than the header implies (issue 17): the header (at most
/// [`MAX_HEADER_BYTES`]), the lines of `line skip`, then for raw data exactly `byte skip` +
/// the payload bytes (with `byte skip: -1` only the file's last payload bytes), for gzip data
/// what the decompressor consumes to produce them, and for ascii data the tokens up to the last
/// value `sizes` needs. Anything after that (trailing bytes, a second volume) is not read.
pub fn load_checked(
    path: &Path,
    name: &str,
    storage: Storage,
    policy: ValuePolicy,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let what = format!("grid `{name}` ({})", path.display());
    let len = file_len(path)?;
    let head_len = len.min(MAX_HEADER_BYTES);
    budget.check(&what, head_len.saturating_add(GRID_FIXED_BYTES))?;
    crate::input::note(path);
    let head = read_prefix(path, head_len)?;
    if len > head_len && !header_ends(&head) {
        return Err(Error::format(
            path,
            format!(
                "the header does not end (with a blank line) within its first {MAX_HEADER_BYTES} \
                 bytes"
            ),
        ));
    }
    let h = parse_header(path, &head)?;
    let err = |m: String| Error::format(path, m);
    let kind = h.kind.ok_or_else(|| err("missing field `type`".into()))?;
    let dim = h
        .dimension
        .ok_or_else(|| err("missing field `dimension`".into()))?;
    let sizes = h
        .sizes
        .as_ref()
        .ok_or_else(|| err("missing field `sizes`".into()))?;
    if sizes.len() != dim {
        return Err(err(format!(
            "`sizes` has {} entries for dimension {dim}",
            sizes.len()
        )));
    }
    let mut dims = [1usize; 3];
    dims[..dim].copy_from_slice(sizes);
    let (count, bytes) = payload_size(dims, kind).map_err(err)?;
    let transform = header_transform(path, &h, dim)?;
    // What decoding holds besides the header: the payload, the decompressed stream (with its
    // byte skip), or the parsed ascii values.
    let decoded = match h.encoding {
        Encoding::Raw => bytes,
        Encoding::Gzip => (h.byte_skip.max(0) as u64).saturating_add(bytes),
        Encoding::Ascii => (count as u64).saturating_mul(4),
    };
    let held = (head.len() as u64).saturating_add(decoded);
    budget.check(&what, held.saturating_add(GRID_FIXED_BYTES))?;

    // The data: in the file after the header, or in the `data file`, from `start` to `end`.
    let (data_path, start, end) = match &h.data_file {
        Some(f) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(f);
            let end = file_len(&p)?;
            crate::input::note(&p);
            (p, 0, end)
        }
        None => (path.to_path_buf(), h.data_start as u64, len),
    };
    let derr = |m: String| Error::format(&data_path, m);
    let ioerr = |e: std::io::Error| Error::io(&data_path, e);
    let file = std::fs::File::open(&data_path).map_err(ioerr)?;
    let mut r = std::io::BufReader::new(file);
    r.seek(SeekFrom::Start(start)).map_err(ioerr)?;
    // Bytes left before `end` (the length at `stat` time: a growing file is not followed).
    let mut left = end.saturating_sub(start);
    for _ in 0..h.line_skip {
        left = skip_line(&mut r, left)
            .map_err(ioerr)?
            .ok_or_else(|| derr("fewer lines than `line skip`".into()))?;
    }
    let dense = Dense {
        name,
        dims,
        transform,
        background: 0.0,
        storage,
        held,
    };
    match h.encoding {
        Encoding::Ascii => {
            let v = ascii_values(&mut (&mut r).take(left), count).map_err(derr)?;
            if v.len() < count {
                return Err(derr(format!(
                    "ascii data has {} values, `sizes` needs {count}",
                    v.len()
                )));
            }
            let mut check = ValueCheck::new(policy, storage);
            let built = dense.build(|i| v.get(i).copied().unwrap_or(0.0), &mut check, budget)?;
            finish(built, &check, &data_path, &dense, purpose, budget)
        }
        Encoding::Raw => {
            let skip = if h.byte_skip == -1 {
                left.saturating_sub(bytes)
            } else {
                h.byte_skip as u64
            };
            if left < skip.saturating_add(bytes) {
                return Err(derr(format!(
                    "data needs {bytes} bytes after skipping {skip}, {left} available"
                )));
            }
            r.seek_relative(skip as i64).map_err(ioerr)?;
            let mut data = Vec::with_capacity(bytes as usize);
            (&mut r).take(bytes).read_to_end(&mut data).map_err(ioerr)?;
            if (data.len() as u64) < bytes {
                return Err(derr(format!(
                    "data needs {bytes} bytes after skipping {skip}, {} could be read",
                    data.len()
                )));
            }
            dense_checked(
                &dense, &data, kind, h.endian, policy, purpose, &data_path, budget,
            )
        }
        Encoding::Gzip => {
            if h.byte_skip < 0 {
                return Err(derr("`byte skip: -1` is only valid for raw data".into()));
            }
            let skip = h.byte_skip as u64;
            let want = skip.saturating_add(bytes);
            let mut out = Vec::new();
            flate2::bufread::MultiGzDecoder::new((&mut r).take(left))
                .take(want)
                .read_to_end(&mut out)
                .map_err(|e| derr(format!("gzip data: {e}")))?;
            if (out.len() as u64) < want {
                return Err(derr(format!(
                    "gzip data decompresses to {} bytes, needs {want}",
                    out.len()
                )));
            }
            let data = out.get(skip as usize..).unwrap_or(&[]);
            dense_checked(
                &dense, data, kind, h.endian, policy, purpose, &data_path, budget,
            )
        }
    }
}

/// The first `n` bytes of the regular file `path` (`n` at most its length).
fn read_prefix(path: &Path, n: u64) -> Result<Vec<u8>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::with_capacity(n as usize);
    f.take(n)
        .read_to_end(&mut out)
        .map_err(|e| Error::io(path, e))?;
    Ok(out)
}

/// Skips one line (through its `\n`) of the at most `left` bytes ahead of `r`, holding none of
/// it: the bytes then left, or `None` when they end first.
fn skip_line(r: &mut impl BufRead, mut left: u64) -> std::io::Result<Option<u64>> {
    while left > 0 {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            break;
        }
        let avail = &buf[..buf.len().min(left as usize)];
        if let Some(i) = avail.iter().position(|&b| b == b'\n') {
            r.consume(i + 1);
            return Ok(Some(left - i as u64 - 1));
        }
        let n = avail.len();
        r.consume(n);
        left -= n as u64;
    }
    Ok(None)
}

/// The first `count` numbers (separated by white space or commas) of ascii data: fewer when the
/// data ends first; nothing after the last is read beyond the reader's buffer.
fn ascii_values(r: &mut impl BufRead, count: usize) -> std::result::Result<Vec<f32>, String> {
    let mut out = Vec::new();
    let mut token = Vec::new();
    let push = |token: &mut Vec<u8>, out: &mut Vec<f32>| -> std::result::Result<(), String> {
        if token.is_empty() {
            return Ok(());
        }
        let t = std::str::from_utf8(token).map_err(|_| "ascii data is not text".to_string())?;
        let x = t
            .parse::<f64>()
            .map_err(|_| "ascii data has a non-numeric token".to_string())?;
        out.push(x as f32);
        token.clear();
        Ok(())
    };
    while out.len() < count {
        let buf = r
            .fill_buf()
            .map_err(|e| format!("reading ascii data: {e}"))?;
        if buf.is_empty() {
            break;
        }
        let mut used = 0;
        for &b in buf {
            used += 1;
            if b.is_ascii_whitespace() || b == b',' {
                push(&mut token, &mut out)?;
                if out.len() == count {
                    break;
                }
            } else if token.len() == MAX_ASCII_TOKEN {
                return Err(format!(
                    "ascii data has a token longer than {MAX_ASCII_TOKEN} bytes"
                ));
            } else {
                token.push(b);
            }
        }
        r.consume(used);
    }
    if out.len() < count {
        push(&mut token, &mut out)?;
    }
    Ok(out)
}

fn header_transform(path: &Path, h: &Header, dim: usize) -> Result<Transform> {
    let err = |m: String| Error::format(path, m);
    if let Some(dirs) = &h.directions {
        if dirs.len() != dim {
            return Err(err(format!(
                "`space directions` has {} entries for dimension {dim}",
                dirs.len()
            )));
        }
        let mut cols = [DVec3::X, DVec3::Y, DVec3::Z];
        for (c, d) in cols.iter_mut().zip(dirs) {
            *c = d.ok_or_else(|| err("`space directions` has `none` for a spatial axis".into()))?;
        }
        let m = DMat3::from_cols(cols[0], cols[1], cols[2]);
        return Transform::from_affine(DAffine3::from_mat3_translation(
            m,
            h.origin.unwrap_or(DVec3::ZERO),
        ))
        .map_err(|e| err(e.to_string()));
    }
    let mut sp = [1.0f64; 3];
    if let Some(s) = &h.spacings {
        if s.len() != dim {
            return Err(err(format!(
                "`spacings` has {} entries for dimension {dim}",
                s.len()
            )));
        }
        for (a, &v) in sp.iter_mut().zip(s) {
            *a = if v.is_nan() { 1.0 } else { v };
        }
    }
    super::raw::spacing_transform(path, sp, h.origin.map_or([0.0; 3], |o| o.to_array()))
}
