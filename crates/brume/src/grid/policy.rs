//! Which voxel values a grid may hold, checked while a source converts its data (one pass over
//! the values as they are decoded, no extra copy).
//!
//! Parameters ([`ValuePolicy`]):
//! - `requirement` ([`Requirement`], default `Any`): `Finite` for `[volume]` data (CT values in
//!   Hounsfield units are negative), `NonNegative` (finite and ≥ 0) for grids a medium uses as
//!   density, emission or temperature (Kelvin).
//! - `sanitize` (bool, default false): replace every violating value by 0 and report how many of
//!   each kind were changed, instead of failing. ±Inf becomes 0, not the largest finite value:
//!   a density of 3.4·10³⁸ would put that majorant over its whole brick, so delta tracking would
//!   take ~10³⁸ null collisions per unit length through the brick's finite neighbours (a hang),
//!   and a temperature that large overflows Planck's law.
//!
//! Tiles (one value standing for many voxels) and the background are checked too and count once
//! each. With f16 storage a finite value beyond the half-float range (|v| ≥ 65520 rounds to ±Inf)
//! is always an error: it would silently become infinite.

use super::{Grid, Storage, Transform};
use crate::{Error, Result};
use glam::IVec3;
use std::path::Path;

/// What the values of a grid must satisfy (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Requirement {
    /// Anything (the plain loaders' behaviour).
    #[default]
    Any,
    /// No NaN or ±Inf.
    Finite,
    /// Finite and ≥ 0.
    NonNegative,
}

/// A requirement and whether violations are replaced by 0 (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ValuePolicy {
    pub requirement: Requirement,
    pub sanitize: bool,
}

impl ValuePolicy {
    /// Accept every value.
    pub const ANY: ValuePolicy = ValuePolicy {
        requirement: Requirement::Any,
        sanitize: false,
    };

    pub fn new(requirement: Requirement, sanitize: bool) -> Self {
        ValuePolicy {
            requirement,
            sanitize,
        }
    }
}

/// How many values violated the policy, by kind. A tile or the background counts once.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BadValues {
    pub nan: u64,
    pub pos_inf: u64,
    pub neg_inf: u64,
    /// Finite values below 0 (only under [`Requirement::NonNegative`]).
    pub negative: u64,
    /// How many of the values above were tile values (not single voxels).
    pub tiles: u64,
    /// Whether the background was one of them.
    pub background: bool,
    /// Finite values that f16 storage would turn into ±Inf (never sanitised).
    pub half_overflow: u64,
}

impl BadValues {
    /// NaN + ±Inf + negative values.
    pub fn total(&self) -> u64 {
        self.nan + self.pos_inf + self.neg_inf + self.negative
    }

    /// "2 NaN, 1 +Inf, 3 negative (1 of them tile values; the background is one)".
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        for (n, what) in [
            (self.nan, "NaN"),
            (self.pos_inf, "+Inf"),
            (self.neg_inf, "-Inf"),
            (self.negative, "negative"),
        ] {
            if n > 0 {
                parts.push(format!("{n} {what}"));
            }
        }
        let mut s = parts.join(", ");
        let mut extra = Vec::new();
        if self.tiles > 0 {
            extra.push(format!("{} of them tile values", self.tiles));
        }
        if self.background {
            extra.push("the background is one".to_string());
        }
        if !extra.is_empty() {
            s.push_str(&format!(" ({})", extra.join("; ")));
        }
        s
    }
}

/// Kind of a violation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bad {
    Nan,
    PosInf,
    NegInf,
    Negative,
}

/// Where the first violation was met: a voxel (or a tile's first voxel) index, or the background.
#[derive(Clone, Copy, Debug, PartialEq)]
enum First {
    Voxel(IVec3, f32),
    Tile(IVec3, f32),
    Background(f32),
}

/// The running check of one grid's values (see the module docs).
#[derive(Clone, Debug)]
pub struct ValueCheck {
    policy: ValuePolicy,
    storage: Storage,
    bad: BadValues,
    first: Option<First>,
    first_half: Option<(IVec3, f32)>,
}

impl ValueCheck {
    pub fn new(policy: ValuePolicy, storage: Storage) -> Self {
        ValueCheck {
            policy,
            storage,
            bad: BadValues::default(),
            first: None,
            first_half: None,
        }
    }

    /// Whether nothing needs to be looked at (`Any` with f32 storage).
    #[inline(always)]
    fn trivial(&self) -> bool {
        self.policy.requirement == Requirement::Any && self.storage == Storage::F32
    }

    #[inline(always)]
    fn classify(req: Requirement, v: f32) -> Option<Bad> {
        match req {
            Requirement::Any => None,
            Requirement::Finite if v.is_finite() => None,
            Requirement::NonNegative if (0.0..=f32::MAX).contains(&v) => None,
            _ if v.is_nan() => Some(Bad::Nan),
            _ if v == f32::INFINITY => Some(Bad::PosInf),
            _ if v == f32::NEG_INFINITY => Some(Bad::NegInf),
            _ => Some(Bad::Negative),
        }
    }

    /// The value stored for `v`: `v` itself, or 0 for a violation under `sanitize`. Counts nothing.
    #[inline(always)]
    pub fn replace(&self, v: f32) -> f32 {
        if self.policy.sanitize && Self::classify(self.policy.requirement, v).is_some() {
            0.0
        } else {
            v
        }
    }

    #[inline]
    fn visit(&mut self, v: f32, first: impl FnOnce(f32) -> First, ijk: IVec3) -> (f32, bool) {
        if self.trivial() {
            return (v, false);
        }
        let mut out = v;
        let mut hit = false;
        if let Some(b) = Self::classify(self.policy.requirement, v) {
            match b {
                Bad::Nan => self.bad.nan += 1,
                Bad::PosInf => self.bad.pos_inf += 1,
                Bad::NegInf => self.bad.neg_inf += 1,
                Bad::Negative => self.bad.negative += 1,
            }
            if self.first.is_none() {
                self.first = Some(first(v));
            }
            hit = true;
            if self.policy.sanitize {
                out = 0.0;
            }
        }
        if self.storage == Storage::F16
            && out.is_finite()
            && out.abs() > 65504.0
            && half::f16::from_f32(out).is_infinite()
        {
            self.bad.half_overflow += 1;
            self.first_half.get_or_insert((ijk, out));
        }
        (out, hit)
    }

    /// Checks the value of voxel `ijk`; returns the value to store.
    #[inline(always)]
    pub fn voxel(&mut self, ijk: IVec3, v: f32) -> f32 {
        if self.trivial() {
            return v;
        }
        self.visit(v, |v| First::Voxel(ijk, v), ijk).0
    }

    /// Checks a tile's value (`origin`: its first voxel); returns the value to store.
    pub fn tile(&mut self, origin: IVec3, v: f32) -> f32 {
        let (out, hit) = self.visit(v, |v| First::Tile(origin, v), origin);
        if hit {
            self.bad.tiles += 1;
        }
        out
    }

    /// Checks the background; returns the value to store.
    pub fn background(&mut self, v: f32) -> f32 {
        let (out, hit) = self.visit(v, First::Background, IVec3::ZERO);
        if hit {
            self.bad.background = true;
        }
        out
    }

    /// The counts so far.
    pub fn counts(&self) -> BadValues {
        self.bad
    }

    /// Whether the grid will be refused by [`ValueCheck::finish`].
    pub fn failed(&self) -> bool {
        (self.bad.total() > 0 && !self.policy.sanitize) || self.bad.half_overflow > 0
    }

    /// The verdict: the counts of sanitised values, or an error naming `path`, the grid, what it
    /// is used for (`purpose`, e.g. "medium density"), how many values are bad and the first
    /// bad voxel's index and world position (through `transform`).
    pub fn finish(
        &self,
        path: &Path,
        grid: &str,
        purpose: &str,
        transform: &Transform,
    ) -> Result<BadValues> {
        let at = |ijk: IVec3| {
            let w = transform.index_to_world_point(ijk.as_dvec3());
            format!(
                "[{}, {}, {}] (world [{:.4}, {:.4}, {:.4}])",
                ijk.x, ijk.y, ijk.z, w.x, w.y, w.z
            )
        };
        if self.bad.half_overflow > 0 {
            let (ijk, v) = self.first_half.unwrap_or((IVec3::ZERO, 0.0));
            return Err(Error::format(
                path,
                format!(
                    "grid `{grid}`: {} values exceed the half-float range (±65504), first {v} at \
                     voxel {}; use storage = \"f32\"",
                    self.bad.half_overflow,
                    at(ijk)
                ),
            ));
        }
        if self.bad.total() == 0 || self.policy.sanitize {
            return Ok(self.bad);
        }
        let rule = match self.policy.requirement {
            Requirement::NonNegative => "finite and ≥ 0",
            _ => "finite",
        };
        let first = match self.first {
            Some(First::Voxel(ijk, v)) => format!("first {v} at voxel {}", at(ijk)),
            Some(First::Tile(ijk, v)) => {
                format!("first {v} in the tile starting at voxel {}", at(ijk))
            }
            Some(First::Background(v)) => format!("first the background, {v}"),
            None => String::new(),
        };
        Err(Error::format(
            path,
            format!(
                "grid `{grid}`: {} values are not {rule} as {purpose} needs: {}; {first}; set \
                 `sanitize = true` on the grid source or pass --sanitize to replace them with 0",
                self.bad.total(),
                self.bad.describe()
            ),
        ))
    }
}

/// A grid with what its loading did: values replaced by the policy and the memory estimate that
/// was checked against the budget.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub grid: Grid,
    /// Values replaced by 0 (all zero unless the policy sanitises).
    pub sanitized: BadValues,
    /// The estimated peak bytes while loading, as checked against the budget.
    pub estimate: u64,
}
