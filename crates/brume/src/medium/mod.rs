//! Media: the optics of participating media — where they are, their absorption σa, scattering σs
//! (RGB, per unit length), emission Le and phase function. The emission source term is σa·Le, so
//! a thick purely absorbing medium looks like Le.
//!
//! The medium interface is small (pbrt-v4's): properties at a point, and majorant segments along
//! a ray. Every tracking estimator (`crate::tracking`) is written once over it. Where media
//! overlap, their coefficients add.

mod cloud;
mod grid;
mod grid_desc;
mod height_fog;
mod homogeneous;
mod opacity;
mod rgb_grid;

pub use cloud::{
    noise as cloud_noise, CloudMedium, PbrtCloudDesc, NOISE_BOUND as CLOUD_NOISE_BOUND,
};
pub use grid::{BlackbodyTable, GridEmission, GridMedium};
pub use grid_desc::{EmissionDesc, GridDesc, VelocityDesc, VelocityUnits};
pub use height_fog::{HeightFog, HeightFogDesc};
pub use homogeneous::{Homogeneous, HomogeneousDesc};
pub use opacity::{unresolvable, MAX_OPTICAL_EXTENT};
pub use rgb_grid::{Channel, ClipBox, RgbEmission, RgbEmissionDesc, RgbGridDesc, RgbGridMedium};

use crate::majorant::Depth;
use crate::math::{Ray, Rgb, Vec3};
use crate::param::{GridNames, Problem};
use crate::phase::{Phase, PhaseDesc};
use serde::Deserialize;

/// Coefficients at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coefficients {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Emitted radiance Le (the source term is `sigma_a · emission`).
    pub emission: Rgb,
}

impl Coefficients {
    /// Extinction σt = σa + σs.
    #[inline]
    pub fn sigma_t(&self) -> Rgb {
        self.sigma_a + self.sigma_s
    }
}

/// A constant-coefficient piece of a ray: `[t0, t1]` with fixed coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantSpan {
    pub t0: f64,
    pub t1: f64,
    pub coeffs: Coefficients,
}

/// A ray interval `[t0, t1]` with bounds on extinction: `sigma_min ≤ σt(t) ≤ sigma_maj` per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub sigma_maj: Rgb,
    /// A lower bound (the control for residual ratio tracking); zero when unknown.
    pub sigma_min: Rgb,
}

/// Everything the transport needs at a point of one medium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointProperties {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Source term σa·Le.
    pub source: Rgb,
    pub phase: Phase,
}

/// The closed set of media.
#[derive(Clone, Debug)]
pub enum Medium {
    Homogeneous(Homogeneous),
    HeightFog(HeightFog),
    Grid(GridMedium),
    RgbGrid(RgbGridMedium),
    Cloud(CloudMedium),
}

impl Medium {
    /// For media whose coefficients are constant along the ray inside their region: that span.
    #[inline]
    pub fn constant_span(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<ConstantSpan> {
        match self {
            Medium::Homogeneous(m) => m.span(ray, tmin, tmax),
            Medium::HeightFog(_) | Medium::Grid(_) => None,
            Medium::RgbGrid(_) | Medium::Cloud(_) => None,
        }
    }

    /// Properties at `p` (zero coefficients outside the medium).
    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        match self {
            Medium::Homogeneous(m) => m.properties(p),
            Medium::HeightFog(m) => m.properties(p),
            Medium::Grid(m) => m.properties(p),
            Medium::RgbGrid(m) => m.properties(p),
            Medium::Cloud(m) => m.properties(p),
        }
    }

    /// Properties at a point `p` that lies in one of this medium's own majorant segments: as
    /// [`Medium::properties`], but a clip region (the pbrt front end's interface shapes, which
    /// the segments are already clipped to) is not tested again.
    #[inline]
    pub fn properties_within(&self, p: Vec3) -> PointProperties {
        match self {
            Medium::Grid(m) => m.properties_within(p),
            Medium::RgbGrid(m) => m.properties_within(p),
            other => other.properties(p),
        }
    }

    /// Append this medium's majorant segments over `[tmin, tmax]` of `ray`, in ray order.
    #[inline]
    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        match self {
            Medium::Homogeneous(m) => m.majorants(ray, tmin, tmax, out),
            Medium::HeightFog(m) => m.majorants(ray, tmin, tmax, out),
            Medium::Grid(m) => m.majorants(ray, tmin, tmax, out),
            Medium::RgbGrid(m) => m.majorants(ray, tmin, tmax, out),
            Medium::Cloud(m) => m.majorants(ray, tmin, tmax, out),
        }
    }

    /// Walk this medium's majorant segments over `[tmin, tmax]` lazily (see
    /// [`crate::tracking::Media::walk_majorants`]): dispatched once per ray, then the concrete
    /// medium's walk runs with `visit` inlined. Returns `false` when `visit` stopped it.
    #[inline]
    pub fn walk_majorants<F: FnMut(&Segment) -> bool>(
        &self,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        depth: Depth,
        scratch: &mut Vec<Segment>,
        visit: F,
    ) -> bool {
        match self {
            Medium::Grid(m) => m.walk_majorants(ray, tmin, tmax, depth, visit),
            other => {
                scratch.clear();
                other.majorants(ray, tmin, tmax, scratch);
                scratch.iter().all(visit)
            }
        }
    }

    /// Extinction σt at `p` (no emission or phase lookups).
    #[inline]
    pub fn sigma_t(&self, p: Vec3) -> Rgb {
        match self {
            Medium::Grid(m) => m.sigma_t(p),
            other => {
                let q = other.properties(p);
                q.sigma_a + q.sigma_s
            }
        }
    }

    /// σt at a point of one of this medium's own majorant segments (see
    /// [`Medium::properties_within`]).
    #[inline]
    pub fn sigma_t_within(&self, p: Vec3) -> Rgb {
        match self {
            Medium::Grid(m) => m.sigma_t_within(p),
            Medium::RgbGrid(m) => {
                let q = m.properties_within(p);
                q.sigma_a + q.sigma_s
            }
            other => other.sigma_t(p),
        }
    }

    /// Closed-form optical depth over `[t0, t1]`, for media that have one.
    #[inline]
    pub fn optical_depth(&self, ray: &Ray, t0: f64, t1: f64) -> Option<Rgb> {
        match self {
            Medium::Homogeneous(m) => Some(m.optical_depth(ray, t0, t1)),
            Medium::HeightFog(m) => Some(m.optical_depth(ray, t0, t1)),
            Medium::Grid(_) => None,
            Medium::RgbGrid(_) | Medium::Cloud(_) => None,
        }
    }

    /// The gradient of σt's density in world space (zero for media without a grid).
    #[inline]
    pub fn density_gradient(&self, p: Vec3) -> Vec3 {
        match self {
            Medium::Grid(m) => m.density_gradient(p) * m.sigma_t_scale(),
            Medium::Homogeneous(_) | Medium::HeightFog(_) => Vec3::ZERO,
            Medium::RgbGrid(_) | Medium::Cloud(_) => Vec3::ZERO,
        }
    }

    /// Whether the medium emits at all (so a scene without emission never looks it up).
    pub fn emits(&self) -> bool {
        match self {
            Medium::Homogeneous(m) => {
                m.coeffs.emission != Rgb::ZERO && m.coeffs.sigma_a != Rgb::ZERO
            }
            Medium::HeightFog(_) => false,
            Medium::Grid(m) => m.emits(),
            Medium::RgbGrid(m) => m.emits(),
            Medium::Cloud(_) => false,
        }
    }
}

/// Sum several ordered segment lists into one ordered list of piecewise-constant bounds.
pub fn merge_segments(lists: &[&[Segment]], out: &mut Vec<Segment>) {
    let mut cuts: Vec<f64> = lists
        .iter()
        .flat_map(|l| l.iter().flat_map(|s| [s.t0, s.t1]))
        .collect();
    cuts.sort_by(|a, b| a.total_cmp(b));
    cuts.dedup();
    let mut idx = vec![0usize; lists.len()];
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        let mut seg = Segment {
            t0: a,
            t1: b,
            sigma_maj: Rgb::ZERO,
            sigma_min: Rgb::ZERO,
        };
        let mut any = false;
        for (li, l) in lists.iter().enumerate() {
            while idx[li] < l.len() && l[idx[li]].t1 < mid {
                idx[li] += 1;
            }
            if let Some(s) = l.get(idx[li]) {
                if s.t0 <= mid && mid <= s.t1 {
                    seg.sigma_maj += s.sigma_maj;
                    seg.sigma_min += s.sigma_min;
                    any = true;
                }
            }
        }
        if any {
            out.push(seg);
        }
    }
}

impl crate::tracking::Media for [Medium] {
    #[inline]
    fn properties(&self, p: Vec3, u: f64, hero: usize) -> PointProperties {
        crate::stats::count_lookup();
        // One medium: `p` lies in its own majorant segments (the estimators look up nowhere
        // else), so a clip region needs no test; several: another's segments may bring `p`.
        if let [one] = self {
            return one.properties_within(p);
        }
        let mut sum = PointProperties {
            sigma_a: Rgb::ZERO,
            sigma_s: Rgb::ZERO,
            source: Rgb::ZERO,
            phase: Phase::default(),
        };
        // Pick the phase function of one medium in proportion to its σs (hero channel).
        let mut total_s = 0.0;
        for m in self {
            let q = m.properties(p);
            sum.sigma_a += q.sigma_a;
            sum.sigma_s += q.sigma_s;
            sum.source += q.source;
            let s = q.sigma_s[hero];
            if s > 0.0 {
                total_s += s;
            }
        }
        if total_s > 0.0 {
            let mut target = u * total_s;
            for m in self {
                let q = m.properties(p);
                let s = q.sigma_s[hero];
                if s > 0.0 {
                    if target < s {
                        sum.phase = q.phase;
                        break;
                    }
                    target -= s;
                    sum.phase = q.phase;
                }
            }
        }
        sum
    }

    #[inline]
    fn sigma_t(&self, p: Vec3) -> Rgb {
        crate::stats::count_lookup();
        if let [one] = self {
            return one.sigma_t_within(p);
        }
        self.iter()
            .map(|m| m.sigma_t(p))
            .fold(Rgb::ZERO, |a, b| a + b)
    }

    #[inline]
    fn walk_majorants<F: FnMut(&Segment) -> bool>(
        &self,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        depth: Depth,
        scratch: &mut Vec<Segment>,
        visit: F,
    ) -> bool {
        match self {
            [] => true,
            [one] => one.walk_majorants(ray, tmin, tmax, depth, scratch, visit),
            _ => {
                self.majorants(ray, tmin, tmax, scratch);
                scratch.iter().all(visit)
            }
        }
    }

    fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        out.clear();
        match self {
            [] => {}
            [one] => one.majorants(ray, tmin, tmax, out),
            many => {
                let lists: Vec<Vec<Segment>> = many
                    .iter()
                    .map(|m| {
                        let mut v = Vec::new();
                        m.majorants(ray, tmin, tmax, &mut v);
                        v
                    })
                    .collect();
                let nonempty: Vec<&[Segment]> = lists
                    .iter()
                    .filter(|l| !l.is_empty())
                    .map(|l| l.as_slice())
                    .collect();
                match nonempty.as_slice() {
                    [] => {}
                    [one] => out.extend_from_slice(one),
                    several => merge_segments(several, out),
                }
            }
        }
    }

    fn optical_depth(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<Rgb> {
        let mut tau = Rgb::ZERO;
        for m in self {
            tau += m.optical_depth(ray, tmin, tmax)?;
        }
        Some(tau)
    }
}

/// `[[medium]]`: the scene file's description of a medium, one variant per medium type; each
/// variant's file holds its parameters and checks (`homogeneous.rs`, `grid_desc.rs`,
/// `height_fog.rs`, `rgb_grid.rs`, `cloud.rs`).
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum MediumDesc {
    Homogeneous(HomogeneousDesc),
    Grid(GridDesc),
    HeightFog(HeightFogDesc),
    RgbGrid(RgbGridDesc),
    PbrtCloud(PbrtCloudDesc),
}

impl MediumDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`); `grid` checks that a grid of
    /// that name exists.
    pub fn check(&self, key: &str, grid: GridNames) -> Result<(), Problem> {
        match self {
            MediumDesc::Homogeneous(m) => m.check(key),
            MediumDesc::Grid(m) => m.check(key, grid),
            MediumDesc::HeightFog(m) => m.check(key),
            MediumDesc::RgbGrid(m) => m.check(key, grid),
            MediumDesc::PbrtCloud(m) => m.check(key),
        }
    }

    /// The medium's phase function.
    pub fn phase(&self) -> &PhaseDesc {
        match self {
            MediumDesc::Homogeneous(m) => &m.phase,
            MediumDesc::Grid(m) => &m.phase,
            MediumDesc::HeightFog(m) => &m.phase,
            MediumDesc::RgbGrid(m) => &m.phase,
            MediumDesc::PbrtCloud(m) => &m.phase,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(t0: f64, t1: f64, m: f64) -> Segment {
        Segment {
            t0,
            t1,
            sigma_maj: Rgb::splat(m),
            sigma_min: Rgb::splat(m * 0.5),
        }
    }

    #[test]
    fn merged_segments_sum_overlaps() {
        let a = [seg(0.0, 2.0, 1.0), seg(2.0, 3.0, 4.0)];
        let b = [seg(1.0, 5.0, 10.0)];
        let mut out = Vec::new();
        merge_segments(&[&a, &b], &mut out);
        let got: Vec<(f64, f64, f64)> = out.iter().map(|s| (s.t0, s.t1, s.sigma_maj.x)).collect();
        assert_eq!(
            got,
            vec![
                (0.0, 1.0, 1.0),
                (1.0, 2.0, 11.0),
                (2.0, 3.0, 14.0),
                (3.0, 5.0, 10.0)
            ]
        );
        assert_eq!(out[1].sigma_min.x, 5.5);
    }
}
