//! Raw volume files as CT/MRI scans come: a bare array of samples, x fastest.
//!
//! Parameters ([`RawDesc`]): `path`; `dims: [usize; 3]` (samples per axis, each ≥ 1, total
//! ≤ 2³²); `kind` (`u8`, `i8`, `u16`, `i16`, `u32`, `i32`, `f32`, `f64`); `endian` (`little`
//! default, or `big`); `spacing: [f64; 3]` (world units between samples, > 0, default 1);
//! `origin: [f64; 3]` (world position of sample (0,0,0), default 0); `header_bytes: u64` (bytes
//! skipped at the start, default 0). The file length must equal
//! `header_bytes + dims product × sample size` exactly. Values are converted to `f32` unscaled
//! (Hounsfield units stay Hounsfield units); the grid background is 0. f64 samples beyond the f32
//! range become ±Inf and are then caught by the value policy ([`super::policy`]).
//!
//! Loading ([`RawDesc::load_checked`]) decodes the samples straight into bricks, checking each
//! value against a [`ValuePolicy`] on the way; the memory budget is checked against the file's
//! size before reading it and against the grid's exact size before allocating it.

use super::budget::{MemoryBudget, GRID_FIXED_BYTES};
use super::builder::Dense;
use super::policy::{Loaded, ValueCheck, ValuePolicy};
use super::{Grid, Storage, Transform};
use crate::{Error, Result};
use glam::{DAffine3, DMat3, DVec3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Sample type of a raw array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScalarKind {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl ScalarKind {
    /// Bytes per sample.
    pub fn size(self) -> usize {
        match self {
            ScalarKind::U8 | ScalarKind::I8 => 1,
            ScalarKind::U16 | ScalarKind::I16 => 2,
            ScalarKind::U32 | ScalarKind::I32 | ScalarKind::F32 => 4,
            ScalarKind::F64 => 8,
        }
    }
}

/// Byte order of multi-byte samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Endian {
    #[default]
    Little,
    Big,
}

fn ones() -> [f64; 3] {
    [1.0; 3]
}

/// Description of a raw volume (see the module docs).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDesc {
    pub path: PathBuf,
    pub dims: [usize; 3],
    pub kind: ScalarKind,
    #[serde(default)]
    pub endian: Endian,
    #[serde(default = "ones")]
    pub spacing: [f64; 3],
    #[serde(default)]
    pub origin: [f64; 3],
    #[serde(default)]
    pub header_bytes: u64,
}

/// Number of samples and bytes for `dims` of `kind`, or a message when out of range.
pub(crate) fn payload_size(
    dims: [usize; 3],
    kind: ScalarKind,
) -> std::result::Result<(usize, u64), String> {
    if dims.iter().any(|&d| d == 0 || d > 1 << 30) {
        return Err(format!("dimensions {dims:?} out of range"));
    }
    let n = dims[0] as u64 * dims[1] as u64;
    let n = n
        .checked_mul(dims[2] as u64)
        .filter(|&n| n <= 1 << 32)
        .ok_or_else(|| format!("dimensions {dims:?} hold too many samples"))?;
    Ok((n as usize, n * kind.size() as u64))
}

impl RawDesc {
    /// Reads the file into a grid named `name` with f32 storage.
    pub fn load(&self, name: &str) -> Result<Grid> {
        self.load_storage(name, Storage::F32)
    }

    /// Reads the file into a grid with the chosen storage. Relative paths are used as given.
    /// Every value is accepted and no budget applies beyond the machine's RAM.
    pub fn load_storage(&self, name: &str, storage: Storage) -> Result<Grid> {
        let mut budget = MemoryBudget::system_default();
        Ok(self
            .load_checked(name, storage, ValuePolicy::ANY, "data", &mut budget)?
            .grid)
    }

    /// Reads the file into a grid, checking each value against `policy` as it is decoded
    /// (`purpose` names the use in messages, e.g. "medium density") and the memory against
    /// `budget`: first the file's bytes (before reading it), then the grid's exact estimate
    /// (before allocating its storage). The grid's bytes are committed to `budget`.
    pub fn load_checked(
        &self,
        name: &str,
        storage: Storage,
        policy: ValuePolicy,
        purpose: &str,
        budget: &mut MemoryBudget,
    ) -> Result<Loaded> {
        let path = &self.path;
        let ferr = |m: String| Error::format(path, m);
        let (_, bytes) = payload_size(self.dims, self.kind).map_err(ferr)?;
        let transform = spacing_transform(path, self.spacing, self.origin)?;
        let expected = self
            .header_bytes
            .checked_add(bytes)
            .ok_or_else(|| ferr("size overflow".into()))?;
        let what = format!("grid `{name}` ({})", path.display());
        budget.check(&what, expected.saturating_add(GRID_FIXED_BYTES))?;
        let actual = std::fs::metadata(path)
            .map_err(|e| Error::io(path, e))?
            .len();
        if actual != expected {
            return Err(ferr(format!(
                "raw volume {:?} of {:?} needs {expected} bytes ({} header + {bytes} data), file has {actual}",
                self.dims, self.kind, self.header_bytes
            )));
        }
        crate::input::note(path);
        let data = crate::input::read_regular(path, expected)?;
        let payload = data
            .get(self.header_bytes as usize..)
            .filter(|p| p.len() as u64 == bytes)
            .ok_or_else(|| {
                ferr(format!(
                    "file changed while reading (now {} bytes)",
                    data.len()
                ))
            })?;
        let dense = Dense {
            name,
            dims: self.dims,
            transform,
            background: 0.0,
            storage,
            held: data.len() as u64,
        };
        dense_checked(
            &dense,
            payload,
            self.kind,
            self.endian,
            policy,
            purpose,
            path,
            budget,
        )
    }
}

/// Builds a grid from packed samples (`bytes` holds exactly the dims' samples), checking and
/// budgeting as [`RawDesc::load_checked`] describes.
#[allow(clippy::too_many_arguments)]
pub(crate) fn dense_checked(
    dense: &Dense<'_>,
    bytes: &[u8],
    kind: ScalarKind,
    endian: Endian,
    policy: ValuePolicy,
    purpose: &str,
    path: &Path,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let mut check = ValueCheck::new(policy, dense.storage);
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            dense.build(
                |i| {
                    let a: [u8; $n] = bytes
                        .get(i * $n..i * $n + $n)
                        .and_then(|c| c.try_into().ok())
                        .unwrap_or([0; $n]);
                    (match endian {
                        Endian::Little => <$t>::from_le_bytes(a),
                        Endian::Big => <$t>::from_be_bytes(a),
                    }) as f32
                },
                &mut check,
                budget,
            )
        };
    }
    let built = match kind {
        ScalarKind::U8 => conv!(u8, 1),
        ScalarKind::I8 => conv!(i8, 1),
        ScalarKind::U16 => conv!(u16, 2),
        ScalarKind::I16 => conv!(i16, 2),
        ScalarKind::U32 => conv!(u32, 4),
        ScalarKind::I32 => conv!(i32, 4),
        ScalarKind::F32 => conv!(f32, 4),
        ScalarKind::F64 => conv!(f64, 8),
    }?;
    finish(built, &check, path, dense, purpose, budget)
}

/// The verdict of a dense build: the check's error, or the grid committed to the budget.
pub(crate) fn finish(
    built: Option<(Grid, u64)>,
    check: &ValueCheck,
    path: &Path,
    dense: &Dense<'_>,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let sanitized = check.finish(path, dense.name, purpose, &dense.transform)?;
    let Some((grid, estimate)) = built else {
        return Err(Error::format(
            path,
            format!("grid `{}`: values refused", dense.name),
        ));
    };
    budget.commit(grid.memory_bytes() as u64);
    Ok(Loaded {
        grid,
        sanitized,
        estimate,
    })
}

/// Axis-aligned index→world map from spacing and origin, validated.
pub(crate) fn spacing_transform(
    path: &Path,
    spacing: [f64; 3],
    origin: [f64; 3],
) -> Result<Transform> {
    if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) || origin.iter().any(|o| !o.is_finite())
    {
        return Err(Error::format(
            path,
            format!("spacing {spacing:?} must be positive and origin {origin:?} finite"),
        ));
    }
    Transform::from_affine(DAffine3::from_mat3_translation(
        DMat3::from_diagonal(DVec3::from(spacing)),
        DVec3::from(origin),
    ))
    .map_err(|e| Error::format(path, e.to_string()))
}
