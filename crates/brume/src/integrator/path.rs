//! The volumetric path tracer (`integrator = "path"`): delta tracking with a hero channel and
//! spectral MIS over the RGB channels (the null-scattering path integral of Miller et al. 2019),
//! emission estimated at every tentative collision, next-event estimation by ratio tracking
//! (residual ratio or delta tracking on request) combined with phase / BSDF sampling by MIS
//! wherever both can reach a light, Lambert surfaces, and Russian roulette on throughput.
//!
//! Weights. A camera sample picks a hero channel `h` uniformly. Tentative collisions are
//! sampled with the hero's majorant and events with the hero's probabilities
//! (σa/σmaj, σs/σmaj, σn/σmaj). `beta` holds f/p_h per channel, `r_u` holds p_c/p_h; the
//! one-sample MIS estimate over hero choices is `beta / mean(r_u)`, which removes chromatic
//! noise without bias. Light directions are combined by the balance heuristic on solid-angle
//! pdfs (`w = p_a / (p_a + p_b)`); the two weights of a direction sum to one, so the result is
//! unbiased whatever the transmittance estimator.
//!
//! Absorption. A real collision (chosen with probability σt/σmaj, against a null one) always
//! scatters, and `beta` takes the single-scattering albedo σs/σt as weight; absorption is left
//! to the Russian roulette that follows the vertex's next-event estimate. Choosing absorb /
//! scatter / null by σa, σs, σn instead (pbrt-v4's way) ends a path at its first absorption
//! before it has estimated the light there: on `smoke` (albedo 0.9) that cost 1.35× in
//! efficiency, on `mitsuba_grid` 1.5× (MSE at 64 spp over 6 seeds, times per-sample CPU time).
//!
//! Majorant violations (σt > σmaj at a tentative collision, counted in `crate::stats`): events
//! are picked in proportion to σt and |σn| with σn = σmaj − σt signed — the usual
//! σx/σmaj when the bound holds — and a null event multiplies `beta` by the signed σn, so the
//! estimate stays unbiased (weighted delta tracking, Kutz et al. 2017); `beta` may then turn
//! negative, and Russian roulette uses its magnitude.
//!
//! Parameters (`[integrator]`):
//! - `max_depth` (u32, default 128): scattering/bounce events per path.
//! - `rr_depth` (u32, default 3): Russian roulette on throughput after this many events.
//!   (`rr_threshold` below says which paths it applies to.)
//!   Beyond [`DEEP_DEPTH`] events roulette is forced whatever the throughput (survival at most
//!   [`DEEP_SURVIVE`], unbiased), so a path in an unbounded albedo-1 medium ends even with
//!   `max_depth = 4294967295`: about 1/(1 − DEEP_SURVIVE) = 1000 more events on average. The
//!   survival is that close to 1 because each survivor's weight grows by 1/DEEP_SURVIVE per
//!   event: the variance stays finite only while that growth is slower than the rate at which
//!   paths leave the medium by themselves (deep inside an albedo-1 medium, barely below 1).
//! - `rr_threshold` (f64, default 0.25, finite and > 0): after `rr_depth` events, a path whose
//!   throughput β (largest channel, MIS-weighted) is below this value survives with probability
//!   β / `rr_threshold`; at or above it, roulette leaves the path alone. 1 is the classic rule
//!   (pbrt-v4's), which roulettes every path right after a bounce off a dark surface (β = its
//!   albedo) although what that path gathers next is a large part of the surface's own
//!   radiance. Measured at 64 spp over 8 seeds against 4096-spp references (MSE) and in
//!   instructions (16 spp), 0.25 against 1: `smoke` (floor albedo 0.35) 1.32× more
//!   efficient, the pbrt twins of smoke and cloud (roulette after depth 1) 1.62× and 1.49×;
//!   media-only scenes and `fog` within ±2 %, since a high albedo keeps β above 0.25 for many
//!   events either way. 0.5 and 0.1 were measured too (0.1 as good, 0.5 worse).
//! - `transmittance` (`"ratio"` default, `"residual_ratio"`, `"delta"`): shadow-ray estimator.
//! - `closed_form` (bool, default true): closed-form transmittance when every medium on a shadow
//!   ray has one (homogeneous, height fog).
//! - `environment_nee` (bool, default false): sample a constant environment by next-event
//!   estimation too. Off, such a light is reached only by the path's own phase- or
//!   BSDF-sampled rays that escape, with full weight. Those directions already follow the
//!   lobe times a constant radiance, which uniform sphere sampling cannot beat; only the
//!   transmittance is left for an estimator to resolve, so the extra shadow ray rarely pays.
//!   Measured at 64 spp over 8 seeds, MSE times CPU time, on `smoke`, `cloud`, `fog`,
//!   `explosion`, `mitsuba_grid` and the pbrt twins: leaving it out was 1.2–1.6× more
//!   efficient, and the MSE itself fell as well. pbrt-v4 drops uniform infinite lights from
//!   light sampling in the same way. An environment map stays light-sampled.
//! - `guiding` (bool, default false): volume path guiding (`crate::guide`). A render first
//!   traces training paths, then at medium scattering events (not Lambert-mixed ones) samples
//!   the direction from the learned histogram with probability `GUIDE_FRACTION` (1/8) and from
//!   the phase function otherwise; the weight is phase / (mixture pdf), at most 8/7, and light
//!   sampling's MIS takes the mixture pdf. A training path reports each event with `Recorder`
//!   (a no-op `()` when rendering). Measured, guided ÷ unguided (MSE against 1024-spp
//!   references at half resolution and default spp, 6 seeds, 2 threads; MSE, time,
//!   efficiency): `fog` 0.72, 1.16, 1.20; `cloud` 0.96, 1.17, 0.89; `smoke` 0.99, 1.16, 0.87;
//!   `explosion` 1.02, 1.13, 0.87. Of the extra time, the training's 65 536 paths are 5–13 %
//!   more samples there; the rest is the guide's lookup at every medium event. Sampling the
//!   histogram half the time instead made dense,
//!   forward-scattering media worse (`cloud` ~3× the error): the weights of many guided events
//!   multiply along a path, and where the light is nearly isotropic the histogram has nothing
//!   to add to the phase function.
//!
//! Scene snippet: `[integrator] type = "path", max_depth = 128, transmittance = "ratio"`.

use crate::film::SampleValue;
use crate::guide::{DirHist, Recorder, GUIDE_FRACTION};

/// Events after which Russian roulette is forced (see the module docs).
pub const DEEP_DEPTH: u32 = 1024;
/// The largest survival probability of forced roulette.
pub const DEEP_SURVIVE: f64 = 0.999;
use crate::math::{average, max_component, Frame, Ray, Rgb, Vec3};
use crate::medium::Segment;
use crate::sampler::warp::cosine_hemisphere;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::surface;
use crate::tracking::{free_flight, transmittance, TransmittanceOptions};
use std::cell::RefCell;

thread_local! {
    /// Each thread's segment lists for [`PathTracer::trace`] (flights, shadow rays), kept from
    /// sample to sample: a fresh pair per sample grew by reallocation and was freed at its end,
    /// and with two threads the allocator's locks took an eighth of a fog render.
    static SCRATCH: RefCell<(Vec<Segment>, Vec<Segment>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Gradient-normal shading (as OSPRay's): at a scattering event the phase function is mixed with
/// a Lambert lobe around n = −∇σt/|∇σt| (turned towards `wo`), with the Lambert weight
/// `weight · (1 − e^(−scale·|∇σt|))`. Both lobes are normalised, so energy is conserved; it changes
/// the look (surface-like smoke), not the convergence of the estimator. Off by default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientShading {
    pub weight: f64,
    pub scale: f64,
}

/// The path tracer's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PathTracer {
    pub max_depth: u32,
    pub rr_depth: u32,
    /// Roulette applies only below this throughput (see the module docs).
    pub rr_threshold: f64,
    pub transmittance: TransmittanceOptions,
    pub gradient_shading: Option<GradientShading>,
    /// Whether next-event estimation also samples a constant environment (see the module docs).
    pub environment_nee: bool,
    /// Whether a render trains a guide before its first pass and samples medium scattering
    /// directions from it (one in eight; see `crate::guide`).
    pub guiding: bool,
    /// The trained guide (set by [`crate::guide::train`] for a render; `None` before, and
    /// always `None` without `guiding`).
    pub guide: Option<std::sync::Arc<crate::guide::Guide>>,
}

/// The directional lobe at a scattering event: the phase function, optionally mixed with a
/// Lambert lobe around a normal.
#[derive(Clone, Copy, Debug)]
struct Lobe {
    phase: crate::phase::Phase,
    /// (normal facing wo, probability of the Lambert lobe)
    lambert: Option<(Vec3, f64)>,
}

impl Lobe {
    fn eval(&self, wo: Vec3, wi: Vec3) -> f64 {
        let p = self.phase.eval(wo, wi);
        match self.lambert {
            None => p,
            Some((n, w)) => (1.0 - w) * p + w * (wi.dot(n).max(0.0) / std::f64::consts::PI),
        }
    }

    fn sample(&self, wo: Vec3, u: (f64, f64), u_lobe: f64) -> Option<(Vec3, f64, f64)> {
        match self.lambert {
            None => {
                let s = self.phase.sample(wo, u)?;
                Some((s.wi, s.value, s.pdf))
            }
            Some((n, w)) => {
                let wi = if u_lobe < w {
                    Frame::from_z(n)
                        .to_world(cosine_hemisphere(u.0, u.1))
                        .normalize()
                } else {
                    self.phase.sample(wo, u)?.wi
                };
                let v = self.eval(wo, wi);
                Some((wi, v, v))
            }
        }
    }
}

impl Default for PathTracer {
    fn default() -> Self {
        PathTracer {
            max_depth: 128,
            rr_depth: 3,
            rr_threshold: 0.25,
            transmittance: TransmittanceOptions::default(),
            gradient_shading: None,
            environment_nee: false,
            guiding: false,
            guide: None,
        }
    }
}

/// Offset for rays leaving a surface, relative to the scene's scale.
const EPS: f64 = 1e-7;

/// What the last vertex sampled its direction with: its solid-angle pdf, or none (camera).
#[derive(Clone, Copy, Debug)]
enum Prev {
    Camera,
    Sampled(f64),
}

impl PathTracer {
    /// Whether next-event estimation samples `light` (every light but a constant environment,
    /// unless `environment_nee`); escaping rays see the others with full weight.
    #[inline]
    fn light_sampled(&self, light: &crate::light::Light) -> bool {
        self.environment_nee || !light.is_constant_environment()
    }

    /// Transmittance from `p` towards a light sample (zero when a surface blocks it).
    fn shadow(
        &self,
        scene: &Scene,
        p: Vec3,
        wi: Vec3,
        dist: f64,
        sampler: &mut Sampler,
        segs: &mut Vec<Segment>,
    ) -> Rgb {
        let ray = Ray { o: p, d: wi };
        if surface::occluded(&scene.surfaces, &scene.surface_groups, &ray, EPS, dist) {
            return Rgb::ZERO;
        }
        if scene.media.is_empty() {
            return Rgb::ONE;
        }
        transmittance(
            scene.media.as_slice(),
            &ray,
            dist,
            &self.transmittance,
            sampler,
            segs,
        )
    }

    /// Next-event estimation at a vertex: Σ over lights of f · Li · T / pdf, MIS-weighted
    /// against the vertex's own direction sampling (`own_pdf`); `f` returns (value, pdf).
    fn next_event(
        &self,
        scene: &Scene,
        p: Vec3,
        sampler: &mut Sampler,
        segs: &mut Vec<Segment>,
        f: impl Fn(Vec3) -> (Rgb, f64),
    ) -> Rgb {
        let mut sum = Rgb::ZERO;
        for light in scene.lights.iter().filter(|l| self.light_sampled(l)) {
            // A delta light has nothing to sample: it takes no numbers (so the stratified ones
            // go to the phase sample, see `crate::sampler`).
            let u = if light.is_delta() {
                (0.5, 0.5)
            } else {
                sampler.next_2d()
            };
            let Some(ls) = light.sample(p, u) else {
                continue;
            };
            if ls.pdf <= 0.0 || ls.li == Rgb::ZERO {
                continue;
            }
            let (fv, own_pdf) = f(ls.wi);
            if fv == Rgb::ZERO {
                continue;
            }
            let tr = self.shadow(scene, p, ls.wi, ls.dist, sampler, segs);
            if tr == Rgb::ZERO {
                continue;
            }
            let w = if ls.delta {
                1.0
            } else {
                ls.pdf / (ls.pdf + own_pdf)
            };
            sum += fv * ls.li * tr * (w / ls.pdf);
        }
        sum
    }

    /// Radiance of lights seen by a ray escaping along `d`, MIS-weighted against light sampling,
    /// and the part of it from lights that next-event estimation samples.
    fn escaped(&self, scene: &Scene, d: Vec3, prev: Prev) -> (Rgb, Rgb) {
        let mut l = scene.background;
        let mut sampled = Rgb::ZERO;
        for light in scene.lights.iter().filter(|l| l.at_infinity()) {
            let le = light.le(d);
            if le == Rgb::ZERO {
                continue;
            }
            let w = match prev {
                Prev::Camera => 1.0,
                Prev::Sampled(_) if !self.light_sampled(light) => 1.0,
                Prev::Sampled(p) => {
                    let pl = light.pdf(d);
                    let w = if p + pl > 0.0 { p / (p + pl) } else { 0.0 };
                    sampled += le * w;
                    w
                }
            };
            l += le * w;
        }
        (l, sampled)
    }

    /// The Lambert part of the lobe at `p`, if gradient shading is on and the gradient is usable.
    fn gradient_lobe(&self, scene: &Scene, p: Vec3, wo: Vec3) -> Option<(Vec3, f64)> {
        let gs = self.gradient_shading?;
        let g: Vec3 = scene.media.iter().map(|m| m.density_gradient(p)).sum();
        let mag = g.length();
        if !(mag.is_finite() && mag > 0.0) {
            return None;
        }
        let mut n = -g / mag;
        if n.dot(wo) < 0.0 {
            n = -n;
        }
        let w = (gs.weight * -(-gs.scale * mag).exp_m1()).clamp(0.0, 1.0);
        (w > 0.0).then_some((n, w))
    }

    /// Radiance and alpha along a camera ray.
    pub fn radiance(&self, scene: &Scene, camera_ray: &Ray, sampler: &mut Sampler) -> SampleValue {
        self.trace(scene, camera_ray, Prev::Camera, sampler, &mut ())
    }

    /// [`PathTracer::radiance`], reporting the path's scattering events to `rec` (guide
    /// training).
    pub fn trace_recorded(
        &self,
        scene: &Scene,
        camera_ray: &Ray,
        sampler: &mut Sampler,
        rec: &mut impl Recorder,
    ) -> SampleValue {
        self.trace(scene, camera_ray, Prev::Camera, sampler, rec)
    }

    /// One sample of the irradiance at `p` on a surface facing `n`: next-event estimation of
    /// every light plus a cosine-weighted direction traced by the path tracer (MIS-combined).
    /// `alpha` is unused (0).
    pub fn irradiance(
        &self,
        scene: &Scene,
        p: Vec3,
        n: Vec3,
        sampler: &mut Sampler,
    ) -> SampleValue {
        let mut segs = Vec::new();
        let direct = self.next_event(scene, p, sampler, &mut segs, |wi| {
            let c = wi.dot(n);
            if c <= 0.0 {
                (Rgb::ZERO, 0.0)
            } else {
                (Rgb::splat(c), c / std::f64::consts::PI)
            }
        });
        let (u1, u2) = sampler.next_2d();
        let local = cosine_hemisphere(u1, u2);
        let pdf = local.z / std::f64::consts::PI;
        let mut rgb = direct;
        if pdf > 0.0 {
            let wi = Frame::from_z(n).to_world(local).normalize();
            let l = self
                .trace(
                    scene,
                    &Ray { o: p, d: wi },
                    Prev::Sampled(pdf),
                    sampler,
                    &mut (),
                )
                .rgb;
            rgb += l * std::f64::consts::PI; // cos/pdf = π
        }
        SampleValue {
            rgb,
            alpha: 0.0,
            ..Default::default()
        }
    }

    fn trace(
        &self,
        scene: &Scene,
        camera_ray: &Ray,
        first: Prev,
        sampler: &mut Sampler,
        rec: &mut impl Recorder,
    ) -> SampleValue {
        let hero = ((sampler.next_f64() * 3.0) as usize).min(2);
        // Taken, not borrowed, so a nested trace (none today) would just start empty lists.
        let (mut segs, mut shadow_segs) = SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut()));
        segs.clear();
        shadow_segs.clear();
        let mut ray = *camera_ray;
        let mut l = Rgb::ZERO;
        let mut beta = Rgb::ONE;
        let mut r_u = Rgb::ONE;
        let mut depth = 0u32;
        let mut prev = first;
        let mut alpha_t: Option<Rgb> = None; // transmittance estimate of the camera ray
        let mut first_event: Option<(f64, Rgb)> = None;
        let media = scene.media.as_slice();
        loop {
            let hit = surface::nearest(
                &scene.surfaces,
                &scene.surface_groups,
                &ray,
                EPS,
                f64::INFINITY,
            );
            let tmax = hit.map_or(f64::INFINITY, |h| h.t);
            let mut scattered: Option<(Vec3, crate::phase::Phase, f64, Rgb)> = None;
            let mut terminated = false;
            if !media.is_empty() {
                let max_depth = self.max_depth;
                let t_maj_end =
                    free_flight(media, &ray, tmax, hero, sampler, &mut segs, |c, smp| {
                        let pdf_h = c.t_maj[hero] * c.sigma_maj[hero];
                        if pdf_h <= 0.0 {
                            terminated = true;
                            return false;
                        }
                        // Emission at every tentative collision.
                        if depth < max_depth && c.props.source != Rgb::ZERO {
                            let beta_e = beta * c.t_maj / pdf_h;
                            let r_e = r_u * c.t_maj * c.sigma_maj / pdf_h;
                            let m = average(r_e);
                            if m > 0.0 {
                                l += beta_e * c.props.source / m;
                            }
                        }
                        // A real collision (probability ∝ σt) or a null one (∝ |σn|), with the
                        // signed null coefficient σn = σmaj − σt: the usual σt/σmaj when
                        // σt ≤ σmaj, and still unbiased (a weighted, negative null step) when the
                        // majorant is violated. `k` = σmaj/(σt + |σn|) per channel (1 without a
                        // violation). A real collision always scatters, with the albedo σs/σt
                        // as weight: absorption is left to Russian roulette after this vertex's
                        // next-event estimate (see the module docs).
                        let st = c.props.sigma_a + c.props.sigma_s;
                        let sigma_n = c.sigma_maj - st;
                        let norm = Rgb::select(sigma_n.cmpge(Rgb::ZERO), c.sigma_maj, st - sigma_n);
                        let k = Rgb::select(norm.cmpgt(Rgb::ZERO), c.sigma_maj / norm, Rgb::ONE);
                        let p_real = st[hero] / norm[hero];
                        if smp.next_f64() < p_real {
                            let pdf = c.t_maj[hero] * st[hero] * k[hero];
                            beta *= c.t_maj * c.props.sigma_s / pdf;
                            r_u *= c.t_maj * st * k / pdf;
                            if beta == Rgb::ZERO {
                                // Nothing scatters here (σs = 0): the path is absorbed.
                                terminated = true;
                                return false;
                            }
                            let albedo =
                                Rgb::select(st.cmpgt(Rgb::ZERO), c.props.sigma_s / st, Rgb::ZERO);
                            scattered = Some((ray.at(c.t), c.props.phase, c.t, albedo));
                            false
                        } else {
                            let pdf = c.t_maj[hero] * sigma_n[hero].abs() * k[hero];
                            if pdf <= 0.0 {
                                beta = Rgb::ZERO;
                                return false;
                            }
                            beta *= c.t_maj * sigma_n / pdf;
                            r_u *= c.t_maj * sigma_n.abs() * k / pdf;
                            beta != Rgb::ZERO && r_u != Rgb::ZERO
                        }
                    });
                if terminated || beta == Rgb::ZERO || r_u == Rgb::ZERO {
                    alpha_t.get_or_insert(Rgb::ZERO);
                    break;
                }
                if scattered.is_none() {
                    let th = t_maj_end[hero];
                    if th <= 0.0 {
                        alpha_t.get_or_insert(Rgb::ZERO);
                        break;
                    }
                    beta *= t_maj_end / th;
                    r_u *= t_maj_end / th;
                }
            }
            if let Some((p, phase, t_event, albedo)) = scattered {
                if depth == 0 && matches!(first, Prev::Camera) {
                    first_event = Some((t_event, albedo));
                }
                alpha_t.get_or_insert(Rgb::ZERO);
                if depth >= self.max_depth {
                    break;
                }
                depth += 1;
                crate::stats::count_scattering();
                let wo = -ray.d;
                let lobe = Lobe {
                    phase,
                    lambert: self.gradient_lobe(scene, p, wo),
                };
                // The guide's distribution here (medium events without a Lambert part).
                let guide = match (&self.guide, lobe.lambert) {
                    (Some(g), None) => g.at(p),
                    _ => None,
                };
                let mixed = |h: &DirHist, wi: Vec3, v: f64| {
                    GUIDE_FRACTION * h.pdf(wi) + (1.0 - GUIDE_FRACTION) * v
                };
                let m = average(r_u);
                let ld = self.next_event(scene, p, sampler, &mut shadow_segs, |wi| {
                    let v = lobe.eval(wo, wi);
                    (Rgb::splat(v), guide.map_or(v, |h| mixed(h, wi, v)))
                });
                l += beta * ld / m;
                let (wi, value, pdf) = if let Some(h) = guide {
                    let u_sel = sampler.next_f64();
                    let u = sampler.next_2d();
                    if u_sel < GUIDE_FRACTION {
                        let (wi, p_guide) = h.sample(u);
                        let v = lobe.phase.eval(wo, wi);
                        (wi, v, GUIDE_FRACTION * p_guide + (1.0 - GUIDE_FRACTION) * v)
                    } else {
                        let Some(s) = lobe.phase.sample(wo, u) else {
                            break;
                        };
                        (s.wi, s.value, mixed(h, s.wi, s.pdf))
                    }
                } else {
                    let u_lobe = if lobe.lambert.is_some() {
                        sampler.next_f64()
                    } else {
                        0.0
                    };
                    let Some(s) = lobe.sample(wo, sampler.next_2d(), u_lobe) else {
                        break;
                    };
                    s
                };
                if pdf <= 0.0 {
                    break;
                }
                beta *= value / pdf;
                rec.vertex(p, wi, pdf, average(beta) / m, l);
                prev = Prev::Sampled(pdf);
                ray = Ray { o: p, d: wi };
            } else if let Some(h) = hit {
                alpha_t.get_or_insert(Rgb::ZERO);
                if depth >= self.max_depth {
                    break;
                }
                depth += 1;
                crate::stats::count_surface_event();
                let s = &scene.surfaces[h.index];
                if depth == 1 && matches!(first, Prev::Camera) {
                    first_event = Some((h.t, s.albedo));
                }

                let p = ray.at(h.t) + h.normal * (EPS * (1.0 + ray.at(h.t).abs().max_element()));
                let n = h.normal;
                let albedo = s.albedo;
                let m = average(r_u);
                let ld = self.next_event(scene, p, sampler, &mut shadow_segs, |wi| {
                    let c = wi.dot(n);
                    if c <= 0.0 {
                        (Rgb::ZERO, 0.0)
                    } else {
                        (
                            albedo * (c / std::f64::consts::PI),
                            c / std::f64::consts::PI,
                        )
                    }
                });
                l += beta * ld / m;
                let (u1, u2) = sampler.next_2d();
                let local = cosine_hemisphere(u1, u2);
                let wi = Frame::from_z(n).to_world(local).normalize();
                let pdf = local.z / std::f64::consts::PI;
                if pdf <= 0.0 {
                    break;
                }
                beta *= albedo;
                prev = Prev::Sampled(pdf);
                ray = Ray { o: p, d: wi };
            } else {
                let m = average(r_u);
                if m > 0.0 {
                    let (le, sampled) = self.escaped(scene, ray.d, prev);
                    l += beta * le / m;
                    rec.escaped(beta * sampled / m);
                    if alpha_t.is_none() {
                        alpha_t = Some(beta / m);
                    }
                }
                break;
            }
            // Russian roulette on the MIS-weighted throughput, below `rr_threshold`.
            let m = average(r_u);
            if m <= 0.0 {
                break;
            }
            let rr = max_component((beta / m).abs()) / self.rr_threshold;
            let deep = depth > DEEP_DEPTH;
            if (depth > self.rr_depth && rr < 1.0) || deep {
                let survive = if deep { rr.min(DEEP_SURVIVE) } else { rr };
                let q = (1.0 - survive).max(0.0);
                if sampler.next_f64() < q {
                    break;
                }
                beta /= 1.0 - q;
            }
        }
        SCRATCH.with(|s| *s.borrow_mut() = (segs, shadow_segs));
        rec.finish(l);
        let t = alpha_t.unwrap_or(Rgb::ZERO);
        SampleValue {
            rgb: l,
            alpha: 1.0 - average(t),
            aov: crate::film::Aov {
                first_event,
                transmittance: t,
            },
        }
    }
}
