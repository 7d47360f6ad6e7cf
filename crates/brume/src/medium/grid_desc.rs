//! The scene file's description of a density-grid medium (`[[medium]] type = "grid"`), its
//! emission (`emission = { type = "constant" | "grid" | "blackbody", ... }`) and its velocity
//! (motion blur), with their checks. The runtime medium is [`super::GridMedium`] (`grid.rs`);
//! `docs/scene-format.md` documents every key (type, default, range, units).
//!
//! ```toml
//! [[medium]]
//! type = "grid"
//! density = "density"                 # a [grids.NAME] table
//! sigma_s = [0.9, 0.9, 0.9]           # per unit density and length (default 1)
//! sigma_a = 0.05                      # (default 0)
//! scale = 2.0                         # multiplies both (≥ 0, default 1)
//! phase = { type = "hg", g = 0.6 }
//! emission = { type = "blackbody", temperature = "temperature", scale = 1.0 }
//! velocity = "vel"                    # or ["vx", "vy", "vz"]: motion blur with [camera] shutter
//! ```

use crate::param::{default_true, exact_array, keyed, non_negative_rgb, one, one_rgb, problem};
use crate::param::{zero_rgb, GridNames, Problem, RgbDesc};
use crate::phase::PhaseDesc;
use serde::de::Deserializer;
use serde::Deserialize;

/// `[[medium]] type = "grid"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridDesc {
    pub density: String,
    #[serde(default = "zero_rgb")]
    pub sigma_a: RgbDesc,
    #[serde(default = "one_rgb")]
    pub sigma_s: RgbDesc,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub phase: PhaseDesc,
    pub emission: Option<EmissionDesc>,
    #[serde(default)]
    pub majorant: crate::majorant::RangeParams,
    /// Velocity for motion blur (see `scene::motion`).
    pub velocity: Option<VelocityDesc>,
    #[serde(default = "one")]
    pub velocity_scale: f64,
    #[serde(default)]
    pub velocity_units: VelocityUnits,
}

impl GridDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`); `grid` checks that a grid of
    /// that name exists (`grid(key, name)`).
    pub fn check(&self, key: &str, grid: GridNames) -> Result<(), Problem> {
        let k = key;
        grid(&format!("{k}.density"), &self.density)?;
        match &self.velocity {
            None => {}
            Some(VelocityDesc::One(v)) => grid(&format!("{k}.velocity"), v)?,
            Some(VelocityDesc::Split(vs)) => {
                for (c, v) in vs.iter().enumerate() {
                    grid(&format!("{k}.velocity[{c}]"), v)?;
                }
            }
        }
        let velocity_scale = self.velocity_scale;
        if !velocity_scale.is_finite() {
            return Err(problem(
                format!("{k}.velocity_scale"),
                format!("must be finite, got {velocity_scale}"),
            ));
        }
        non_negative_rgb(&format!("{k}.sigma_a"), &self.sigma_a)?;
        non_negative_rgb(&format!("{k}.sigma_s"), &self.sigma_s)?;
        let scale = self.scale;
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(problem(
                format!("{k}.scale"),
                format!("must be finite and ≥ 0, got {scale}"),
            ));
        }
        self.phase.check(&format!("{k}.phase"))?;
        self.majorant.check(&format!("{k}.majorant"))?;
        match &self.emission {
            None => Ok(()),
            Some(e) => e.check(&format!("{k}.emission"), grid),
        }
    }
}

/// Emission of a grid medium.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum EmissionDesc {
    Constant {
        radiance: RgbDesc,
    },
    Grid {
        grid: String,
        #[serde(default = "one_rgb")]
        scale: RgbDesc,
    },
    Blackbody {
        temperature: String,
        #[serde(default = "one")]
        scale: f64,
        #[serde(default)]
        offset: f64,
        #[serde(default = "one")]
        temperature_scale: f64,
        #[serde(default)]
        cutoff: f64,
        #[serde(default = "default_true")]
        normalized: bool,
    },
}

impl EmissionDesc {
    /// Ranges, with `key` the emission's key path (`medium[0].emission`).
    pub fn check(&self, key: &str, grid: GridNames) -> Result<(), Problem> {
        match self {
            EmissionDesc::Constant { radiance } => {
                non_negative_rgb(&format!("{key}.radiance"), radiance)
            }
            EmissionDesc::Grid { grid: g, scale } => {
                grid(&format!("{key}.grid"), g)?;
                non_negative_rgb(&format!("{key}.scale"), scale)
            }
            EmissionDesc::Blackbody {
                temperature,
                scale,
                offset,
                temperature_scale,
                cutoff,
                ..
            } => {
                grid(&format!("{key}.temperature"), temperature)?;
                for (name, v) in [
                    ("scale", scale),
                    ("offset", offset),
                    ("temperature_scale", temperature_scale),
                    ("cutoff", cutoff),
                ] {
                    if !v.is_finite() {
                        return Err(problem(format!("{key}.{name}"), "must be finite"));
                    }
                }
                if *scale < 0.0 {
                    return Err(problem(format!("{key}.scale"), "must be ≥ 0"));
                }
                Ok(())
            }
        }
    }
}

/// A grid medium's velocity: one vector grid table, or three scalar component tables.
#[derive(Clone, Debug, PartialEq)]
pub enum VelocityDesc {
    One(String),
    Split([String; 3]),
}

/// A string or exactly three strings; anything else is an error naming the key and saying what
/// `velocity` takes (a vector such as `[1, 0, 0]` is the likely mistake).
impl<'de> Deserialize<'de> for VelocityDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        const WHAT: &str = "expected the name of a grid table holding the velocity (\"vel\") or \
                            the names of three scalar grid tables, one per component \
                            ([\"vx\", \"vy\", \"vz\"]); velocity names grids, not a vector";
        let bad = |found: &str| {
            D::Error::custom(keyed::message(
                "velocity",
                &format!("{WHAT}; found {found}"),
            ))
        };
        match toml::Value::deserialize(d)? {
            toml::Value::String(s) => Ok(VelocityDesc::One(s)),
            toml::Value::Array(a) => {
                if let Some(x) = a.iter().find(|x| !x.is_str()) {
                    return Err(bad(&format!("an array holding {} {x}", x.type_str())));
                }
                let names: Vec<String> = a
                    .into_iter()
                    .filter_map(|x| x.as_str().map(str::to_owned))
                    .collect();
                let n = names.len();
                names
                    .try_into()
                    .map(VelocityDesc::Split)
                    .map_err(|_| D::Error::custom(exact_array::message("velocity", 3, n)))
            }
            other => Err(bad(&format!("{} {other}", other.type_str()))),
        }
    }
}

/// Units of a velocity grid's values.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VelocityUnits {
    /// World units per second (Houdini, Blender, EmberGen); needs `[camera] fps`.
    #[default]
    Second,
    /// World units per frame.
    Frame,
}
