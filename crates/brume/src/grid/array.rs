//! In-memory arrays as grid sources: data that is already in the program (a numpy array handed
//! over by the Python API, or a `Vec<f32>` of a Rust caller) instead of a file.
//!
//! A scene names an array by a key; the arrays themselves travel beside the scene text in an
//! [`Arrays`] table and are attached after parsing ([`crate::scene::load_str_with_arrays`]), so
//! the scene still goes through the one parse → validate → build path.
//!
//! Parameters (`grids.NAME = { type = "array", ... }`):
//! - `data` (string, required): the key of the array in the [`Arrays`] table;
//! - `origin` (`[f64; 3]`, default `[0, 0, 0]`): world position of sample `(0, 0, 0)`;
//! - `spacing` (`[f64; 3]`, default `[1, 1, 1]`, each > 0): world units between samples;
//! - `storage` (`"f32"` default, or `"f16"`) and `sanitize` (bool, default false), as for every
//!   source.
//!
//! Sample `(x, y, z)` sits at `origin + spacing ⊙ (x, y, z)` (the raw-scan convention); the
//! background is 0. In Python, `data[i, j, k]` is sample `(i, j, k)`.
//!
//! ```toml
//! [grids.density]
//! type = "array"
//! data = "grids.density"   # the Python API uses the key path as the key
//! origin = [-1, -1, -1]
//! spacing = [0.0625, 0.0625, 0.0625]
//! ```

use super::budget::MemoryBudget;
use super::builder::Dense;
use super::policy::{Loaded, ValueCheck, ValuePolicy};
use super::raw::{finish, spacing_transform};
use super::Storage;
use crate::{Error, Result};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// A dense array of samples, **x fastest**: sample `(x, y, z)` is
/// `values[x + dims[0]·(y + dims[1]·z)]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayData {
    pub dims: [usize; 3],
    pub values: Vec<f32>,
}

impl ArrayData {
    /// An array of `dims` samples, or an error when `values` does not hold exactly that many.
    pub fn new(dims: [usize; 3], values: Vec<f32>) -> Result<ArrayData> {
        let n = dims[0]
            .checked_mul(dims[1])
            .and_then(|v| v.checked_mul(dims[2]));
        if n != Some(values.len()) || dims.contains(&0) {
            return Err(Error::Invalid(format!(
                "an array of shape {dims:?} needs {} values, got {}",
                n.map_or("too many".to_string(), |n| n.to_string()),
                values.len()
            )));
        }
        Ok(ArrayData { dims, values })
    }
}

/// In-memory arrays by key, handed to a scene load beside its text.
#[derive(Clone, Debug, Default)]
pub struct Arrays(BTreeMap<String, Arc<ArrayData>>);

impl Arrays {
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers `data` under `key` (replacing an earlier array of that key).
    pub fn insert(&mut self, key: impl Into<String>, data: ArrayData) {
        self.0.insert(key.into(), Arc::new(data));
    }

    pub fn get(&self, key: &str) -> Option<&Arc<ArrayData>> {
        self.0.get(key)
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// The `data` key of an array source: the key as written, and the array once attached.
#[derive(Clone)]
pub struct ArrayRef {
    pub key: String,
    pub array: Option<Arc<ArrayData>>,
}

/// The key, shape and identity of the attached array, not its values (the debug text keys the
/// scene's grid cache, so it stays short; equal text means the same array).
impl std::fmt::Debug for ArrayRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let array = self
            .array
            .as_ref()
            .map(|a| format!("{:?} at {:p}", a.dims, Arc::as_ptr(a)));
        f.debug_struct("ArrayRef")
            .field("key", &self.key)
            .field("array", &array)
            .finish()
    }
}

impl PartialEq for ArrayRef {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
            && match (&self.array, &other.array) {
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                (None, None) => true,
                _ => false,
            }
    }
}

impl<'de> Deserialize<'de> for ArrayRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Ok(ArrayRef {
            key: String::deserialize(d)?,
            array: None,
        })
    }
}

/// Builds grid `name` from an attached array, checking each value against `policy` and the
/// memory against `budget` (as the raw loader does). `scene_file` names the scene in messages.
#[allow(clippy::too_many_arguments)]
pub fn load_checked(
    name: &str,
    data: &ArrayRef,
    origin: [f64; 3],
    spacing: [f64; 3],
    storage: Storage,
    policy: ValuePolicy,
    purpose: &str,
    scene_file: &Path,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let array = data.array.as_ref().ok_or_else(|| {
        Error::Invalid(format!(
            "no in-memory array `{}` was given (array sources come from the Python API's \
             load_dict or from scene::load_str_with_arrays)",
            data.key
        ))
    })?;
    // Named by the key path of the source (`grids.NAME`) in scene errors, not by a file.
    let transform = spacing_transform(scene_file, spacing, origin).map_err(|e| match e {
        Error::Format { message, .. } => Error::Invalid(message),
        e => e,
    })?;
    let dense = Dense {
        name,
        dims: array.dims,
        transform,
        background: 0.0,
        storage,
        // The array is held while its grid is built.
        held: (array.values.len() as u64).saturating_mul(4),
    };
    let mut check = ValueCheck::new(policy, storage);
    let values = &array.values;
    let built = dense.build(|i| values[i], &mut check, budget)?;
    // Refused values are about the source's key, not about a file (the scene may be a dict).
    finish(built, &check, scene_file, &dense, purpose, budget).map_err(|e| match e {
        Error::Format { message, .. } => Error::Invalid(message),
        e => e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::IVec3;

    fn attached(dims: [usize; 3], values: Vec<f32>) -> ArrayRef {
        ArrayRef {
            key: "a".into(),
            array: Some(Arc::new(ArrayData::new(dims, values).unwrap())),
        }
    }

    #[test]
    fn samples_land_at_their_index_and_world_position() {
        let dims = [3, 4, 5];
        let values: Vec<f32> = (0..60).map(|i| i as f32 + 1.0).collect();
        let r = attached(dims, values);
        let mut budget = MemoryBudget::unlimited();
        let g = load_checked(
            "g",
            &r,
            [1.0, 2.0, 3.0],
            [0.5, 0.5, 2.0],
            Storage::F32,
            ValuePolicy::ANY,
            "data",
            Path::new("t.toml"),
            &mut budget,
        )
        .unwrap()
        .grid;
        assert_eq!(g.value(IVec3::new(2, 3, 4)), 60.0);
        assert_eq!(g.value(IVec3::new(1, 0, 0)), 2.0);
        assert_eq!(g.value(IVec3::new(0, 1, 0)), 4.0);
        assert_eq!(g.value(IVec3::new(3, 0, 0)), 0.0);
        let p = g
            .transform()
            .index_to_world_point(glam::DVec3::new(2.0, 3.0, 4.0));
        assert_eq!(p.to_array(), [2.0, 3.5, 11.0]);
    }

    #[test]
    fn missing_arrays_and_bad_shapes_are_errors() {
        assert!(ArrayData::new([2, 2, 2], vec![0.0; 7]).is_err());
        assert!(ArrayData::new([0, 2, 2], vec![]).is_err());
        let r = ArrayRef {
            key: "nope".into(),
            array: None,
        };
        let e = load_checked(
            "g",
            &r,
            [0.0; 3],
            [1.0; 3],
            Storage::F32,
            ValuePolicy::ANY,
            "data",
            Path::new("t.toml"),
            &mut MemoryBudget::unlimited(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("`nope`"), "{e}");
    }

    #[test]
    fn refused_values_name_the_grid_not_a_file() {
        // A dict scene has no file: the error is about the source (the build names its key).
        let r = attached([2, 1, 1], vec![1.0, f32::NAN]);
        let e = load_checked(
            "density",
            &r,
            [0.0; 3],
            [1.0; 3],
            Storage::F32,
            ValuePolicy::new(super::super::policy::Requirement::NonNegative, false),
            "medium density",
            Path::new("./dict.toml"),
            &mut MemoryBudget::unlimited(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::Invalid(_)), "{e:?}");
        assert!(!e.to_string().contains("dict.toml"), "{e}");
        assert!(e.to_string().contains("[1, 0, 0]"), "{e}");
    }

    #[test]
    fn the_budget_counts_the_array_held_while_building() {
        // 64 Ki samples: 256 KiB held, on top of the grid's own estimate.
        let r = attached([64, 32, 32], vec![1.0; 64 * 32 * 32]);
        let load = |limit: u64| {
            load_checked(
                "g",
                &r,
                [0.0; 3],
                [1.0; 3],
                Storage::F32,
                ValuePolicy::ANY,
                "data",
                Path::new("t.toml"),
                &mut MemoryBudget::new(limit),
            )
        };
        let estimate = load(u64::MAX).unwrap().estimate;
        let held = 64 * 32 * 32 * 4;
        assert!(
            estimate >= held + crate::grid::budget::GRID_FIXED_BYTES,
            "{estimate}"
        );
        assert!(load(estimate).is_ok());
        assert!(load(estimate - 1).is_err());
    }

    #[test]
    fn the_value_policy_applies() {
        let r = attached([2, 1, 1], vec![1.0, -1.0]);
        let policy = ValuePolicy::new(super::super::policy::Requirement::NonNegative, false);
        let e = load_checked(
            "g",
            &r,
            [0.0; 3],
            [1.0; 3],
            Storage::F32,
            policy,
            "medium density",
            Path::new("t.toml"),
            &mut MemoryBudget::unlimited(),
        );
        assert!(e.is_err());
    }
}
