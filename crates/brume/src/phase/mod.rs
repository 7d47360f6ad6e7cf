//! Phase functions: the angular distribution of light scattered at a point in a medium.
//!
//! # Direction convention
//!
//! As everywhere in brume (see the crate docs), both directions point *away* from the
//! scattering point:
//!
//! - `wo` points towards where the scattered light goes (for a camera path: towards the
//!   previous vertex, so a ray travelling along `d` has `wo = -d`);
//! - `wi` points towards where the light comes from (for a camera path: the direction in which
//!   the path continues).
//!
//! Light therefore *travels* along `-wi` before the event and along `wo` after it. The
//! scattering angle θ is the angle between those two directions of travel:
//!
//! ```text
//! cos θ = dot(-wi, wo) = -dot(wo, wi)
//! ```
//!
//! Forward scattering (θ ≈ 0, Henyey–Greenstein `g > 0`) leaves the light's direction of travel
//! unchanged: `-wi ≈ wo`, i.e. `wi ≈ -wo`.
//!
//! Worked example: a camera ray travels along `d = +z` and scatters at `x`. Then `wo = -d = -z`
//! (towards the camera). With `g = 0.9` the sampled `wi` is concentrated around `-wo = +z = d`:
//! the path keeps going the way it was going, exactly as light arriving at `x` from further along
//! `+z` and continuing towards the camera keeps going (it travels along `-z` both before and after).
//! The path's new ray is `Ray::new(x, wi)`; its mean `dot(wi, d)` is the mean cosine `g`.
//!
//! # Densities
//!
//! `p(wo, wi)` is a probability density over `wi` in solid angle (per steradian):
//! `∫ p(wo, wi) dwi = 1` for every `wo`. For the phase functions here the value returned by
//! [`Phase::eval`] equals the pdf of [`Phase::sample`] (perfect importance sampling), so the
//! sample weight `value / pdf` is 1. They are reciprocal (`p(wo, wi) = p(wi, wo)`) and depend only
//! on `cos θ`.

mod hg;
mod isotropic;
mod two_lobe;

pub use hg::Hg;
pub use isotropic::Isotropic;
pub use two_lobe::TwoLobe;

use crate::math::{Frame, Vec3};
use crate::param::{problem, Problem};
use serde::Deserialize;

/// A sampled incident direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseSample {
    /// Unit direction towards where light comes from (the path's continuation direction).
    pub wi: Vec3,
    /// `p(wo, wi)` (per steradian).
    pub value: f64,
    /// Pdf of having sampled `wi` (per steradian); equal to `value` for these phase functions.
    pub pdf: f64,
}

/// The closed set of phase functions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    Isotropic(Isotropic),
    HenyeyGreenstein(Hg),
    TwoLobeHg(TwoLobe),
}

impl Default for Phase {
    fn default() -> Self {
        Phase::Isotropic(Isotropic)
    }
}

impl Phase {
    /// `p(wo, wi)` per steradian. Both arguments are unit vectors pointing away from the point.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> f64 {
        match self {
            Phase::Isotropic(p) => p.eval(wo, wi),
            Phase::HenyeyGreenstein(p) => p.eval(wo, wi),
            Phase::TwoLobeHg(p) => p.eval(wo, wi),
        }
    }

    /// Pdf (per steradian) with which [`Phase::sample`] returns `wi` given `wo`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f64 {
        match self {
            Phase::Isotropic(p) => p.eval(wo, wi),
            Phase::HenyeyGreenstein(p) => p.eval(wo, wi),
            Phase::TwoLobeHg(p) => p.eval(wo, wi),
        }
    }

    /// Samples `wi` given `wo` from two uniform numbers in `[0, 1)`. `None` only when `wo` is not
    /// a finite non-zero vector.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: (f64, f64)) -> Option<PhaseSample> {
        match self {
            Phase::Isotropic(p) => p.sample(wo, u),
            Phase::HenyeyGreenstein(p) => p.sample(wo, u),
            Phase::TwoLobeHg(p) => p.sample(wo, u),
        }
    }

    /// Mean cosine of the scattering angle, `E[cos θ] = E[-dot(wo, wi)]` (the asymmetry `g`).
    pub fn mean_cosine(&self) -> f64 {
        match self {
            Phase::Isotropic(_) => 0.0,
            Phase::HenyeyGreenstein(p) => p.g(),
            Phase::TwoLobeHg(p) => p.mean_cosine(),
        }
    }
}

/// Builds `wi` from the scattering angle: `cos θ = dot(wi, -wo)`, azimuth `phi`, with
/// `sin_theta = sqrt(1 - cos²θ)` supplied by the caller (computed without cancellation).
/// `None` when `wo` is not finite and non-zero.
#[inline]
pub(crate) fn direction_from_scattering_angle(
    wo: Vec3,
    cos_theta: f64,
    sin_theta: f64,
    phi: f64,
) -> Option<Vec3> {
    let forward = -wo;
    if !forward.is_finite() || forward == Vec3::ZERO {
        return None;
    }
    let frame = Frame::from_z(forward.normalize());
    let local = Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta);
    let wi = frame.to_world(local);
    wi.is_finite().then_some(wi)
}

/// `phase = { type = ... }` of a medium: the scene file's description of a phase function.
/// Its checks ([`PhaseDesc::check`]) and its build ([`PhaseDesc::build`]) live here with it.
///
/// ```toml
/// phase = { type = "isotropic" }                      # the default
/// phase = { type = "hg", g = 0.6 }                    # g in (−1, 1)
/// phase = { type = "two_lobe_hg", g1 = 0.8, g2 = -0.3, w = 0.7 }   # w in [0, 1]
/// ```
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PhaseDesc {
    #[default]
    Isotropic,
    Hg {
        g: f64,
    },
    TwoLobeHg {
        g1: f64,
        g2: f64,
        w: f64,
    },
}

impl PhaseDesc {
    /// Ranges: every `g` in (−1, 1), `w` in [0, 1]; `key` is the table's key path
    /// (`medium[0].phase`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        let inside = |k: &str, g: f64| {
            if g.is_finite() && g > -1.0 && g < 1.0 {
                Ok(())
            } else {
                Err(problem(
                    format!("{key}.{k}"),
                    format!("must be in (−1, 1), got {g}"),
                ))
            }
        };
        match self {
            PhaseDesc::Isotropic => Ok(()),
            PhaseDesc::Hg { g } => inside("g", *g),
            PhaseDesc::TwoLobeHg { g1, g2, w } => {
                inside("g1", *g1)?;
                inside("g2", *g2)?;
                if !(w.is_finite() && (0.0..=1.0).contains(w)) {
                    return Err(problem(
                        format!("{key}.w"),
                        format!("must be in [0, 1], got {w}"),
                    ));
                }
                Ok(())
            }
        }
    }

    /// The runtime phase function.
    pub fn build(&self) -> crate::Result<Phase> {
        Ok(match self {
            PhaseDesc::Isotropic => Phase::Isotropic(Isotropic),
            PhaseDesc::Hg { g } => Phase::HenyeyGreenstein(Hg::new(*g)?),
            PhaseDesc::TwoLobeHg { g1, g2, w } => Phase::TwoLobeHg(TwoLobe::new(*g1, *g2, *w)?),
        })
    }
}
