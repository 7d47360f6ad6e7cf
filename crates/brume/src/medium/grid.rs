//! A grid medium: σa and σs (RGB, per unit length at density 1) scaled by a density grid, with
//! optional emission — constant, driven by an emission grid, or blackbody from a temperature grid.
//!
//! Data, optics and acceleration stay apart: the [`Grid`] stores and interpolates values
//! (trilinear), this medium maps them to coefficients, and the [`RangeGrid`] derived once at build
//! time gives exact per-brick majorants for delta tracking and empty-space skipping; it is
//! verified once against the grid (`RangeGrid::verify`), widening any range too narrow, and the
//! count is kept in `ranges_widened`.
//! Negative densities are treated as 0 (the majorant uses max(min, 0), max(max, 0)).
//!
//! Clip region (optional, [`GridMedium::with_clip`]; the pbrt front end's interface shapes): the
//! medium is the grid restricted to a [`Shape`]. Each ray's interval is clipped to the shape
//! before the majorants are walked, so tracking never samples outside it and the clip costs one
//! interval per ray, nothing per lookup. A lookup also reads 0 outside the shape, except on the
//! path that promises the point lies in this medium's own majorant segments
//! ([`GridMedium::properties_within`], the single-medium case): needed where media overlap, as
//! another medium's segments may bring a lookup outside this one's shape. Without a clip the
//! walk, the lookups and the image are what they were.
//!
//! Parameters (`[[medium]] type = "grid"`):
//! - `density` (string, required): the name of a grid in `[grids]`.
//! - `sigma_a` (RGB ≥ 0, default 0), `sigma_s` (RGB ≥ 0, default 1): per unit length at density 1.
//! - `scale` (f64 ≥ 0, default 1): multiplies the density.
//! - `phase` (table, default isotropic).
//! - `emission` (table, default none):
//!   - `{ type = "constant", radiance = [r, g, b] }`: Le everywhere (source σa·Le);
//!   - `{ type = "grid", grid = "NAME", scale = RGB }`: Le = scale · value;
//!   - `{ type = "blackbody", temperature = "NAME", scale = 1, offset = 0, temperature_scale = 1,
//!     cutoff = 0, normalized = true }`: T = (value − offset)·temperature_scale; below `cutoff`
//!     nothing; otherwise Le = scale · B(T) in linear sRGB — `normalized = true` is pbrt-v4's
//!     normalised blackbody (its `Lescale` is `scale`), `false` is physical Planck radiance
//!     (W·sr⁻¹·m⁻², luminance-weighted).
//!
//! Scene snippet:
//! ```toml
//! [grids.density]
//! type = "procedural"
//! field = { cloud = { centre = [0, 1, 0], radii = [1.5, 0.8, 1.0] } }
//! bake = { min = [-2, 0, -1.5], max = [2, 2, 1.5], resolution = [96, 48, 72] }
//!
//! [[medium]]
//! type = "grid"
//! density = "density"
//! sigma_s = 8.0
//! sigma_a = 0.1
//! phase = { type = "hg", g = 0.8 }
//! ```

use super::{PointProperties, Segment};
use crate::grid::Grid;
use crate::majorant::{Depth, RangeGrid, RangeParams};
use crate::math::{Aabb, Ray, Rgb, Vec3};
use crate::phase::Phase;
use crate::shape::Shape;
use std::sync::Arc;

/// Tabulated blackbody colour, linear in temperature between entries.
#[derive(Clone, Debug, PartialEq)]
pub struct BlackbodyTable {
    step: f64,
    values: Vec<Rgb>,
}

impl BlackbodyTable {
    /// 0 to 40 000 K every 10 K.
    pub fn new(normalized: bool) -> Self {
        let step = 10.0;
        let values = (0..=4000)
            .map(|i| {
                let t = i as f64 * step;
                if normalized {
                    crate::spectrum::blackbody_rgb_normalized(t)
                } else {
                    crate::spectrum::blackbody_rgb(t)
                }
            })
            .collect();
        BlackbodyTable { step, values }
    }

    /// The process-wide table (built on first use, so scenes without blackbody never pay).
    pub fn shared(normalized: bool) -> Arc<BlackbodyTable> {
        static TABLES: [std::sync::OnceLock<Arc<BlackbodyTable>>; 2] =
            [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
        TABLES[usize::from(normalized)]
            .get_or_init(|| Arc::new(BlackbodyTable::new(normalized)))
            .clone()
    }

    #[inline]
    pub fn get(&self, t: f64) -> Rgb {
        if t.is_nan() || t <= 0.0 {
            return Rgb::ZERO;
        }
        let x = t / self.step;
        // Compare in f64 before any cast: a huge (or infinite) temperature saturates the cast.
        let last = self.values.len().saturating_sub(1);
        // (NaN is not below it either.)
        if x.partial_cmp(&(last as f64)) != Some(std::cmp::Ordering::Less) {
            return *self.values.last().unwrap_or(&Rgb::ZERO);
        }
        let i = x as usize;
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Emission of a grid medium.
#[derive(Clone, Debug)]
pub enum GridEmission {
    None,
    Constant(Rgb),
    Grid {
        grid: Arc<Grid>,
        scale: Rgb,
    },
    Blackbody {
        grid: Arc<Grid>,
        scale: f64,
        offset: f64,
        temperature_scale: f64,
        cutoff: f64,
        table: Arc<BlackbodyTable>,
        /// An optional per-point weight (pbrt-v4's `Lescale` grid): Le = scale · weight(p) · B(T),
        /// zero where the weight is ≤ 0.
        weight: Option<Arc<Grid>>,
    },
}

/// A density-grid medium.
#[derive(Clone, Debug)]
pub struct GridMedium {
    pub density: Arc<Grid>,
    pub ranges: Arc<RangeGrid>,
    /// σa and σs at density 1, already multiplied by `scale`.
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    pub emission: GridEmission,
    pub phase: Phase,
    /// Ranges the build-time check had to widen (0 for a correct majorant build; see
    /// [`RangeGrid::verify`]).
    pub ranges_widened: usize,
    /// Bricks whose majorant is loose even at the finest level (see
    /// [`RangeGrid::loose_bricks`]; threshold [`LOOSE_COLLISIONS`]); the CLI warns.
    pub loose: Option<crate::majorant::LooseBricks>,
    bounds: Aabb,
    /// Motion blur (velocity, keyframed placement) within the shutter; `None` for a still medium.
    pub motion: Option<Arc<crate::grid::velocity::Motion>>,
    /// The region the medium is clipped to (see the module docs); `None`: the grid's support.
    clip: Option<Shape>,
}

/// The box where `a` and `b` meet (a point of `a` when they do not, which no ray's interval
/// inside the clip shape reaches).
fn meet(a: Aabb, b: Aabb) -> Aabb {
    let (lo, hi) = (a.min.max(b.min), a.max.min(b.max));
    if lo.cmple(hi).all() {
        Aabb { min: lo, max: hi }
    } else {
        Aabb { min: lo, max: lo }
    }
}

/// Expected extra null collisions per crossing of one 2³-voxel cell above which a brick's
/// majorant counts as loose (a build-time warning).
pub const LOOSE_COLLISIONS: f32 = 1000.0;

impl GridMedium {
    pub fn new(
        density: Arc<Grid>,
        range_params: RangeParams,
        sigma_a: Rgb,
        sigma_s: Rgb,
        emission: GridEmission,
        phase: Phase,
    ) -> Self {
        // The slack rule and the sub-brick levels need σt per voxel length (see `majorant`).
        let mut range_params = range_params;
        let voxel = density.transform().voxel_size().max_element();
        let opacity = crate::math::max_component(sigma_a + sigma_s) * voxel;
        range_params.opacity = if opacity.is_finite() {
            opacity as f32
        } else {
            0.0
        };
        let mut ranges = RangeGrid::build(&density, range_params);
        let ranges_widened = ranges.verify(&density);
        let loose = ranges.loose_bricks(LOOSE_COLLISIONS);
        let bounds = density.world_bbox();
        GridMedium {
            density,
            ranges: Arc::new(ranges),
            ranges_widened,
            loose,
            sigma_a,
            sigma_s,
            emission,
            phase,
            bounds,
            motion: None,
            clip: None,
        }
    }

    /// Clip the medium to `shape` (see the module docs): nothing of it outside the shape.
    pub fn with_clip(mut self, shape: Shape) -> Self {
        self.bounds = meet(self.bounds, shape.bounds());
        self.clip = Some(shape);
        self
    }

    /// The region the medium is clipped to, if any.
    pub fn clip(&self) -> Option<&Shape> {
        self.clip.as_ref()
    }

    /// Make the medium move within the shutter: lookups read the data at
    /// [`Motion::source_point`](crate::grid::velocity::Motion::source_point), the majorants come
    /// from `dilated` (a bound on the displaced density, [`crate::grid::velocity::dilate`]), and
    /// their minima are dropped.
    pub fn with_motion(
        mut self,
        motion: crate::grid::velocity::Motion,
        dilated: &Grid,
        range_params: RangeParams,
    ) -> Self {
        // The same σt per voxel length as the still medium's ranges (see `new`).
        let mut range_params = range_params;
        let voxel = dilated.transform().voxel_size().max_element();
        let opacity = crate::math::max_component(self.sigma_a + self.sigma_s) * voxel;
        range_params.opacity = if opacity.is_finite() {
            opacity as f32
        } else {
            0.0
        };
        let mut ranges = RangeGrid::build(dilated, range_params);
        self.ranges_widened += ranges.verify(dilated);
        self.loose = ranges.loose_bricks(LOOSE_COLLISIONS);
        self.ranges = Arc::new(ranges);
        self.bounds = self.bounds.union(&dilated.world_bbox());
        if let Some(c) = &self.clip {
            self.bounds = meet(self.bounds, c.bounds());
        }
        self.motion = Some(Arc::new(motion));
        self
    }

    /// Where the data are read for a lookup at `p` (`p` itself unless the medium moves).
    #[inline(always)]
    fn source(&self, p: Vec3) -> Vec3 {
        match &self.motion {
            None => p,
            Some(m) => m.source_point(p),
        }
    }

    /// Whether this medium emits.
    pub fn emits(&self) -> bool {
        !matches!(self.emission, GridEmission::None) && self.sigma_a != Rgb::ZERO
    }

    #[inline]
    fn le(&self, p: Vec3) -> Rgb {
        match &self.emission {
            GridEmission::None => Rgb::ZERO,
            GridEmission::Constant(c) => *c,
            GridEmission::Grid { grid, scale } => *scale * (grid.sample_world(p).max(0.0) as f64),
            GridEmission::Blackbody {
                grid,
                scale,
                offset,
                temperature_scale,
                cutoff,
                table,
                weight,
            } => {
                let w = weight.as_ref().map_or(1.0, |g| g.sample_world(p) as f64);
                let t = (grid.sample_world(p) as f64 - offset) * temperature_scale;
                if t <= *cutoff || w <= 0.0 {
                    Rgb::ZERO
                } else {
                    table.get(t) * (*scale * w)
                }
            }
        }
    }

    /// Properties at `p`: zero outside the clip region.
    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        if let Some(c) = &self.clip {
            if !c.contains(p) {
                return PointProperties {
                    sigma_a: Rgb::ZERO,
                    sigma_s: Rgb::ZERO,
                    source: Rgb::ZERO,
                    phase: self.phase,
                };
            }
        }
        self.properties_within(p)
    }

    /// Properties at a point `p` of one of this medium's own majorant segments (so inside the
    /// clip region, which is not tested again).
    #[inline]
    pub fn properties_within(&self, p: Vec3) -> PointProperties {
        let p = self.source(p);
        let d = (self.density.sample_world(p) as f64).max(0.0);
        let sigma_a = self.sigma_a * d;
        let source = if d > 0.0 && self.emits() {
            sigma_a * self.le(p)
        } else {
            Rgb::ZERO
        };
        PointProperties {
            sigma_a,
            sigma_s: self.sigma_s * d,
            source,
            phase: self.phase,
        }
    }

    /// The world gradient of the density a lookup at `p` sees: for a moving medium, the data's
    /// gradient at the advected source point, pulled back through the keyframed placement
    /// ([`Motion::gradient_at`](crate::grid::velocity::Motion::gradient_at)); for gradient shading.
    pub fn density_gradient(&self, p: Vec3) -> Vec3 {
        if self.clip.as_ref().is_some_and(|c| !c.contains(p)) {
            return Vec3::ZERO;
        }
        match &self.motion {
            None => self.density.gradient_world(p),
            Some(m) => {
                let t = crate::grid::velocity::time();
                m.gradient_at(self.density.gradient_world(m.source_point_at(p, t)), t)
            }
        }
    }

    /// Mean over channels of σt at density 1 (turns density gradients into σt gradients).
    pub fn sigma_t_scale(&self) -> f64 {
        crate::math::average(self.sigma_a + self.sigma_s)
    }

    /// σt at `p` (no emission lookup): zero outside the clip region.
    #[inline]
    pub fn sigma_t(&self, p: Vec3) -> Rgb {
        if self.clip.as_ref().is_some_and(|c| !c.contains(p)) {
            return Rgb::ZERO;
        }
        self.sigma_t_within(p)
    }

    /// σt at a point of one of this medium's own majorant segments (see
    /// [`GridMedium::properties_within`]).
    #[inline]
    pub fn sigma_t_within(&self, p: Vec3) -> Rgb {
        let p = self.source(p);
        let d = (self.density.sample_world(p) as f64).max(0.0);
        (self.sigma_a + self.sigma_s) * d
    }

    /// Majorant segments over `[tmin, tmax]`, runs of empty space fused into one segment.
    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        let mut last: Option<Segment> = None;
        self.walk_majorants(ray, tmin, tmax, Depth::Cells, |seg| {
            match &mut last {
                Some(l)
                    if seg.sigma_maj == Rgb::ZERO && l.sigma_maj == Rgb::ZERO && l.t1 == seg.t0 =>
                {
                    l.t1 = seg.t1
                }
                _ => {
                    if let Some(l) = last.take() {
                        out.push(l);
                    }
                    last = Some(*seg);
                }
            }
            true
        });
        if let Some(l) = last {
            out.push(l);
        }
    }

    /// The majorant segments over `[tmin, tmax]`, computed one at a time as `visit` asks for
    /// them (the hierarchy's DDA is itself lazy), down to `depth`; returns `false` when `visit`
    /// stopped the walk.
    #[inline]
    pub fn walk_majorants<F: FnMut(&Segment) -> bool>(
        &self,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        depth: Depth,
        mut visit: F,
    ) -> bool {
        let Some((t0, t1)) = self.bounds.intersect(ray, tmin, tmax) else {
            return true;
        };
        let (t0, t1) = match &self.clip {
            None => (t0, t1),
            Some(c) => match c.interval(ray, t0, t1) {
                Some(i) => i,
                None => return true,
            },
        };
        let (iray, _) = self.density.transform().world_ray_to_index(ray);
        let st = self.sigma_a + self.sigma_s;
        // A moving medium's ranges bound the displaced density from above only.
        let min_scale = if self.motion.is_some() { 0.0 } else { 1.0 };
        let convert = move |s: crate::majorant::Segment| Segment {
            t0: s.t0,
            t1: s.t1,
            sigma_maj: st * (s.max as f64).max(0.0),
            sigma_min: st * ((s.min as f64).max(0.0) * min_scale),
        };
        let segments = self.ranges.segments_to(iray.o, iray.d, t0, t1, depth);
        if self.loose.is_none() || self.motion.is_some() {
            // The common case, a loop of its own: nothing in it takes the visitor's address.
            return segments.walk(|s| visit(&convert(s)));
        }
        let k = crate::math::max_component(st) * ray.d.length();
        self.walk_loose(segments, &iray, k, |s| visit(&convert(s)))
    }

    /// [`GridMedium::walk_majorants`] where some cells are loose (a spike): bounds there come
    /// from the field along the ray (`majorant::loose`). Out of line, so the common walk's loop
    /// stays as small as it was.
    #[inline(never)]
    fn walk_loose(
        &self,
        segments: crate::majorant::Segments<'_>,
        iray: &Ray,
        k: f64,
        mut emit: impl FnMut(crate::majorant::Segment) -> bool,
    ) -> bool {
        segments.walk(|s| {
            if crate::majorant::loose::needs_refinement(&s, k) {
                crate::majorant::loose::refine(&self.density, iray.o, iray.d, s, k, &mut emit)
            } else {
                emit(s)
            }
        })
    }
}
