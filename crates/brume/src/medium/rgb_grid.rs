//! An RGB grid medium: per-voxel RGB absorption σa and scattering σs, each channel its own scalar
//! [`Grid`] (trilinear), with optional per-voxel RGB emission — pbrt-v4's `rgbgrid`.
//!
//! Coefficients at a point: `σa = scale · (a_r, a_g, a_b)(p)`, `σs = scale · (s_r, s_g, s_b)(p)`
//! where each component is either a grid lookup or a constant; negative values count as 0.
//! Emission: `Le = le_scale ⊙ (e_r, e_g, e_b)(p)`, source term σa·Le.
//!
//! Region: either the channel grids' support (the TOML medium) or a clip box in the index space
//! of a [`Transform`] (the pbrt translation: `[−½, n − ½]³`, i.e. exactly pbrt's `[p0, p1]`);
//! outside it every coefficient is 0. Constant channels need a clip box. A region [`Shape`]
//! ([`RgbGridMedium::with_region`], the pbrt front end's interface shape) clips it further, as
//! [`super::GridMedium::with_clip`] does: each ray's interval is clipped to the shape, and
//! lookups off the single-medium path read 0 outside it.
//!
//! Majorants: every channel grid has its own [`RangeGrid`] (exact trilinear ranges); along a ray
//! each grid's segments contribute `scale · max` to its colour channel of σmaj (and
//! `scale · min` to σmin), constants contribute over the whole clipped interval, and
//! [`super::merge_segments`] sums them into one ordered, contiguous list. A grid whose
//! background is not 0 also contributes its background over the whole interval (a safe bound).
//!
//! Parameters (`[[medium]] type = "rgb_grid"`):
//! - `sigma_a`, `sigma_s` (each three grid names `[r, g, b]` from `[grids]`, optional, at least
//!   one given; an absent one is 0): per unit length at `scale` 1;
//! - `scale` (f64 ≥ 0, default 1): multiplies σa and σs;
//! - `emission` (table, optional): `{ grids = [r, g, b], scale = RGB ≥ 0 (default 1) }`;
//! - `phase` (table, default isotropic); `majorant` (range parameters, as for `grid`).
//!
//! Scene snippet:
//! ```toml
//! [[medium]]
//! type = "rgb_grid"
//! sigma_s = ["ss_r", "ss_g", "ss_b"]
//! sigma_a = ["sa_r", "sa_g", "sa_b"]
//! scale = 4.0
//! ```

use super::{merge_segments, PointProperties, Segment};
use crate::grid::{Grid, Transform};
use crate::majorant::{RangeGrid, RangeParams};
use crate::math::{Aabb, Ray, Rgb, Vec3};
use crate::param::{exact_array, non_negative_rgb, one, one_rgb, problem};
use crate::param::{GridNames, Problem, RgbDesc};
use crate::phase::Phase;
use crate::phase::PhaseDesc;
use crate::shape::Shape;
use serde::Deserialize;
use std::sync::Arc;

/// One colour channel of a coefficient.
#[derive(Clone, Debug)]
pub enum Channel {
    Constant(f64),
    Grid {
        grid: Arc<Grid>,
        ranges: Arc<RangeGrid>,
    },
}

impl Channel {
    /// A grid channel with its range hierarchy.
    pub fn grid(grid: Arc<Grid>, params: RangeParams) -> Channel {
        let ranges = Arc::new(RangeGrid::build(&grid, params));
        Channel::Grid { grid, ranges }
    }

    #[inline]
    fn value(&self, p: Vec3) -> f64 {
        match self {
            Channel::Constant(c) => *c,
            Channel::Grid { grid, .. } => (grid.sample_world(p) as f64).max(0.0),
        }
    }
}

/// Per-voxel emission: three grids and a per-channel scale.
#[derive(Clone, Debug)]
pub struct RgbEmission {
    pub grids: [Arc<Grid>; 3],
    pub scale: Rgb,
}

/// The region of the medium: a box in the index space of `transform`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipBox {
    pub transform: Transform,
    pub lo: Vec3,
    pub hi: Vec3,
}

impl ClipBox {
    #[inline]
    fn contains(&self, p: Vec3) -> bool {
        let q = self.transform.world_to_index_point(p);
        q.cmpge(self.lo).all() && q.cmple(self.hi).all()
    }

    fn interval(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        let (iray, _) = self.transform.world_ray_to_index(ray);
        Aabb {
            min: self.lo,
            max: self.hi,
        }
        .intersect(&iray, tmin, tmax)
        .filter(|(a, b)| a < b)
    }
}

/// The RGB grid medium (see the module docs).
#[derive(Clone, Debug)]
pub struct RgbGridMedium {
    pub sigma_a: [Channel; 3],
    pub sigma_s: [Channel; 3],
    pub scale: f64,
    pub emission: Option<RgbEmission>,
    pub phase: Phase,
    clip: Option<ClipBox>,
    /// A region the medium is further clipped to (see the module docs).
    region: Option<Shape>,
    /// World box outside which nothing is non-zero.
    bounds: Aabb,
}

fn unit(c: usize) -> Rgb {
    let mut e = Rgb::ZERO;
    e[c] = 1.0;
    e
}

impl RgbGridMedium {
    /// Errors when a constant channel is non-zero without a clip box (it would fill all space),
    /// or when a constant or the scale is negative or not finite.
    pub fn new(
        sigma_a: [Channel; 3],
        sigma_s: [Channel; 3],
        scale: f64,
        emission: Option<RgbEmission>,
        phase: Phase,
        clip: Option<ClipBox>,
    ) -> crate::Result<Self> {
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(crate::Error::Invalid(format!(
                "rgb grid medium: scale must be finite and >= 0, found {scale}"
            )));
        }
        let mut bounds = Aabb::EMPTY;
        for ch in sigma_a.iter().chain(sigma_s.iter()) {
            match ch {
                Channel::Constant(c) => {
                    if !(c.is_finite() && *c >= 0.0) {
                        return Err(crate::Error::Invalid(format!(
                            "rgb grid medium: constant coefficients must be finite and >= 0, found {c}"
                        )));
                    }
                    if *c > 0.0 && clip.is_none() {
                        return Err(crate::Error::Invalid(
                            "rgb grid medium: a constant channel needs a clip box".into(),
                        ));
                    }
                }
                Channel::Grid { grid, .. } => {
                    if grid.background() != 0.0 {
                        // The background reaches everywhere.
                        bounds = Aabb::new(Vec3::splat(-f64::MAX), Vec3::splat(f64::MAX));
                    } else {
                        bounds = bounds.union(&grid.world_bbox());
                    }
                }
            }
        }
        if let Some(c) = &clip {
            let m = c.transform.index_to_world();
            let mut b = Aabb::EMPTY;
            for i in 0..8 {
                let q = Vec3::new(
                    if i & 4 != 0 { c.hi.x } else { c.lo.x },
                    if i & 2 != 0 { c.hi.y } else { c.lo.y },
                    if i & 1 != 0 { c.hi.z } else { c.lo.z },
                );
                let w = m.transform_point3(q);
                b = b.union(&Aabb { min: w, max: w });
            }
            bounds = b;
        }
        Ok(RgbGridMedium {
            sigma_a,
            sigma_s,
            scale,
            emission,
            phase,
            clip,
            region: None,
            bounds,
        })
    }

    /// Clip the medium to `shape` too (see the module docs).
    pub fn with_region(mut self, shape: Shape) -> Self {
        let b = shape.bounds();
        let (lo, hi) = (self.bounds.min.max(b.min), self.bounds.max.min(b.max));
        self.bounds = if lo.cmple(hi).all() {
            Aabb { min: lo, max: hi }
        } else {
            Aabb { min: lo, max: lo }
        };
        self.region = Some(shape);
        self
    }

    /// The world box outside which nothing is non-zero.
    pub fn world_bounds(&self) -> Aabb {
        self.bounds
    }

    /// Whether the medium emits.
    pub fn emits(&self) -> bool {
        self.emission
            .as_ref()
            .is_some_and(|e| e.scale.max_element() > 0.0)
            && self.scale > 0.0
            && self
                .sigma_a
                .iter()
                .any(|c| !matches!(c, Channel::Constant(v) if *v == 0.0))
    }

    #[inline]
    fn inside(&self, p: Vec3) -> bool {
        match &self.clip {
            Some(c) => c.contains(p),
            None => true,
        }
    }

    /// σa and σs at `p` (zero outside the region).
    #[inline]
    pub fn coefficients(&self, p: Vec3) -> (Rgb, Rgb) {
        if self.region.as_ref().is_some_and(|r| !r.contains(p)) {
            return (Rgb::ZERO, Rgb::ZERO);
        }
        self.coefficients_within(p)
    }

    /// [`RgbGridMedium::coefficients`] at a point of this medium's own majorant segments (the
    /// region shape is not tested again).
    #[inline]
    fn coefficients_within(&self, p: Vec3) -> (Rgb, Rgb) {
        if !self.inside(p) {
            return (Rgb::ZERO, Rgb::ZERO);
        }
        let a = Rgb::new(
            self.sigma_a[0].value(p),
            self.sigma_a[1].value(p),
            self.sigma_a[2].value(p),
        );
        let s = Rgb::new(
            self.sigma_s[0].value(p),
            self.sigma_s[1].value(p),
            self.sigma_s[2].value(p),
        );
        (a * self.scale, s * self.scale)
    }

    /// Emitted radiance Le at `p` (zero without emission).
    #[inline]
    pub fn le(&self, p: Vec3) -> Rgb {
        match &self.emission {
            None => Rgb::ZERO,
            Some(e) => {
                let v = |g: &Grid| (g.sample_world(p) as f64).max(0.0);
                e.scale * Rgb::new(v(&e.grids[0]), v(&e.grids[1]), v(&e.grids[2]))
            }
        }
    }

    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        if self.region.as_ref().is_some_and(|r| !r.contains(p)) {
            return PointProperties {
                sigma_a: Rgb::ZERO,
                sigma_s: Rgb::ZERO,
                source: Rgb::ZERO,
                phase: self.phase,
            };
        }
        self.properties_within(p)
    }

    /// Properties at a point of this medium's own majorant segments (see
    /// [`super::Medium::properties_within`]).
    #[inline]
    pub fn properties_within(&self, p: Vec3) -> PointProperties {
        let (sigma_a, sigma_s) = self.coefficients_within(p);
        let source = if sigma_a != Rgb::ZERO && self.emission.is_some() {
            sigma_a * self.le(p)
        } else {
            Rgb::ZERO
        };
        PointProperties {
            sigma_a,
            sigma_s,
            source,
            phase: self.phase,
        }
    }

    /// Append ordered majorant segments over `[tmin, tmax]` (see the module docs).
    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        let Some((t0, t1)) = self.bounds.intersect(ray, tmin, tmax) else {
            return;
        };
        let (t0, t1) = match &self.clip {
            Some(c) => match c.interval(ray, t0, t1) {
                Some(i) => i,
                None => return,
            },
            None => (t0, t1),
        };
        let (t0, t1) = match &self.region {
            Some(r) => match r.interval(ray, t0, t1) {
                Some(i) => i,
                None => return,
            },
            None => (t0, t1),
        };
        if t0 >= t1 {
            return;
        }
        let mut lists: Vec<Vec<Segment>> = Vec::with_capacity(7);
        let mut constant = Rgb::ZERO;
        for (c, ch) in self
            .sigma_a
            .iter()
            .enumerate()
            .chain(self.sigma_s.iter().enumerate())
        {
            match ch {
                Channel::Constant(v) => constant[c] += v * self.scale,
                Channel::Grid { grid, ranges } => {
                    let e = unit(c) * self.scale;
                    let bg = (grid.background() as f64).max(0.0);
                    constant[c] += bg * self.scale;
                    let (iray, _) = grid.transform().world_ray_to_index(ray);
                    let list: Vec<Segment> = ranges
                        .segments(iray.o, iray.d, t0, t1)
                        .map(|s| Segment {
                            t0: s.t0,
                            t1: s.t1,
                            sigma_maj: e * (s.max as f64).max(0.0),
                            sigma_min: e * (s.min as f64).max(0.0),
                        })
                        .collect();
                    if !list.is_empty() {
                        lists.push(list);
                    }
                }
            }
        }
        if constant != Rgb::ZERO {
            lists.push(vec![Segment {
                t0,
                t1,
                sigma_maj: constant,
                sigma_min: constant,
            }]);
        }
        match lists.as_slice() {
            [] => {}
            [one] => out.extend_from_slice(one),
            many => {
                let refs: Vec<&[Segment]> = many.iter().map(|l| l.as_slice()).collect();
                merge_segments(&refs, out);
            }
        }
    }
}

/// Emission of an `rgb_grid` medium: Le = scale ⊙ (r, g, b) grids.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RgbEmissionDesc {
    #[serde(deserialize_with = "exact_array::grids::deserialize")]
    pub grids: [String; 3],
    #[serde(default = "one_rgb")]
    pub scale: RgbDesc,
}

/// Per-voxel RGB σa, σs (three grids each, `[r, g, b]`), optional RGB emission grids.
/// `[[medium]] type = "rgb_grid"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RgbGridDesc {
    #[serde(default, deserialize_with = "exact_array::sigma_a::option")]
    pub sigma_a: Option<[String; 3]>,
    #[serde(default, deserialize_with = "exact_array::sigma_s::option")]
    pub sigma_s: Option<[String; 3]>,
    #[serde(default = "one")]
    pub scale: f64,
    pub emission: Option<RgbEmissionDesc>,
    #[serde(default)]
    pub phase: PhaseDesc,
    #[serde(default)]
    pub majorant: crate::majorant::RangeParams,
}

impl RgbGridDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`); `grid` checks that a grid of
    /// that name exists (`grid(key, name)`).
    pub fn check(&self, key: &str, grid: GridNames) -> Result<(), Problem> {
        if self.sigma_a.is_none() && self.sigma_s.is_none() {
            return Err(problem(
                format!("{key}.type"),
                "rgb_grid needs sigma_a and/or sigma_s (three grid names each)",
            ));
        }
        for (k, names) in [("sigma_a", &self.sigma_a), ("sigma_s", &self.sigma_s)] {
            for n in names.iter().flatten() {
                grid(&format!("{key}.{k}"), n)?;
            }
        }
        let scale = self.scale;
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(problem(
                format!("{key}.scale"),
                format!("must be finite and ≥ 0, got {scale}"),
            ));
        }
        if let Some(e) = &self.emission {
            for n in &e.grids {
                grid(&format!("{key}.emission.grids"), n)?;
            }
            non_negative_rgb(&format!("{key}.emission.scale"), &e.scale)?;
        }
        self.phase.check(&format!("{key}.phase"))?;
        self.majorant.check(&format!("{key}.majorant"))
    }
}
