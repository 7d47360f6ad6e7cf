//! Tracking estimators, written once over the medium interface [`Media`]: properties at a
//! point and majorant segments along a ray.
//!
//! - [`free_flight`]: delta (null-collision) tracking with a hero channel; every tentative
//!   collision is handed to the caller, who decides (real or null; the path tracer scatters at
//!   a real one) and keeps the spectral-MIS weights (Miller et al. 2019).
//! - [`transmittance`]: `exp(−τ)` along a shadow ray, by ratio tracking, residual ratio
//!   tracking (control = the segment's lower bound) or delta tracking, with Russian roulette on
//!   low transmittance; closed form when every medium on the ray has one.
//!
//! **Bounded work.** Each walk (one free flight, one transmittance estimate) takes at most
//! [`MAX_TENTATIVE`] tentative collisions. A walk that needs more is cut: it ends as if absorbed
//! (a free flight terminates its path, a transmittance estimate returns 0) and is counted
//! ([`crate::stats::Totals::cut_walks`]); the CLI warns with the count. Only majorants that are
//! absurdly loose for the distance reach the cap, and there delta tracking cannot finish in any
//! useful time, so a bounded, counted, darker estimate replaces a render that never ends. Media
//! so dense that a step of 1/σmaj no longer moves `t` (σ·size beyond
//! [`crate::medium::MAX_OPTICAL_EXTENT`], e.g. σ = [1e299, 0.1, 0.1]) are refused when the scene
//! is built, so the cap is a safety net behind that check.

mod free_flight;
mod transmittance;

pub use free_flight::{free_flight, Collision};
pub use transmittance::{transmittance, Estimator, TransmittanceOptions};

pub use crate::majorant::Depth;

use crate::math::{Ray, Rgb, Vec3};
use crate::medium::{PointProperties, Segment};

/// The most tentative collisions one walk (free flight or transmittance estimate) may take before
/// it is cut (see the module docs). 2¹⁶ is far beyond any useful walk — a flight through a
/// majorant optical depth of 65536 with a real collision probability of < 1/65536 per step —
/// and bounds a stuck walk to a few milliseconds.
pub const MAX_TENTATIVE: u32 = 1 << 16;

/// What the tracking estimators need of the media along a ray.
pub trait Media {
    /// Properties at `p`: the sum over overlapping media. `u` picks the phase function of one
    /// of them in proportion to its σs in channel `hero`.
    fn properties(&self, p: Vec3, u: f64, hero: usize) -> PointProperties;
    /// Extinction only at `p` (no phase, no emission).
    fn sigma_t(&self, p: Vec3) -> Rgb;
    /// Ordered, non-overlapping majorant segments over `[tmin, tmax]`; `out` is cleared first.
    fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>);
    /// The same bounds as [`Media::majorants`], handed to `visit` one segment at a time in ray
    /// order while it returns `true`. Media that can walk lazily (grids) compute a segment only
    /// when it is asked for, so a free flight that scatters early never pays for the rest of the
    /// ray. `depth` is how deep a grid's hierarchy is walked ([`Depth`]: free flights want the
    /// tightest bounds, ratio tracking brick ones); media without levels ignore it. `scratch` is
    /// space for media that build their segments eagerly. Returns `false` when `visit` stopped
    /// the walk.
    fn walk_majorants<F: FnMut(&Segment) -> bool>(
        &self,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        depth: Depth,
        scratch: &mut Vec<Segment>,
        visit: F,
    ) -> bool {
        let _ = depth;
        self.majorants(ray, tmin, tmax, scratch);
        scratch.iter().all(visit)
    }
    /// `Some(τ)` when every medium the ray meets has a closed-form optical depth.
    fn optical_depth(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<Rgb>;
}

/// Exponential distance with rate `sigma` from a uniform `u` ∈ [0, 1).
#[inline]
pub fn sample_exponential(u: f64, sigma: f64) -> f64 {
    -(1.0 - u).ln() / sigma
}

/// A unit-rate exponential optical depth from a uniform `u` ∈ [0, 1). The estimators draw one per
/// tentative collision and spend it across majorant segments (a Poisson process with a
/// piecewise-constant rate is a unit-rate one in optical depth), so crossing a segment costs no
/// logarithm.
#[inline]
pub fn sample_optical_depth(u: f64) -> f64 {
    -(1.0 - u).ln()
}

/// Optical depth `sigma · len` per channel with `0 · ∞ = 0` (an unbounded empty channel stays
/// transparent).
#[inline]
pub fn tau(sigma: Rgb, len: f64) -> Rgb {
    let f = |s: f64| if s == 0.0 { 0.0 } else { s * len };
    Rgb::new(f(sigma.x), f(sigma.y), f(sigma.z))
}
