//! Delta (null-collision) tracking over majorant segments with a hero channel.
//!
//! Tentative collisions are sampled with density σmaj_h·e^(−σmaj_h·t) of the hero channel `h`
//! segment by segment. At each one the caller receives the point's properties, the majorant and
//! the majorant transmittance `t_maj` (per channel) since the previous tentative collision, and
//! returns whether to keep walking. The return value is the majorant transmittance from the last
//! tentative collision to `tmax` (the caller divides by its hero component when the flight
//! escapes; zero when the walk was cut at [`super::MAX_TENTATIVE`] tentative collisions, which
//! the caller treats as absorption). This is pbrt-v4's `SampleT_maj` in spirit, written for RGB.
//!
//! **Majorant violations.** A tentative collision where σt exceeds σmaj in some channel (beyond
//! [`crate::stats::VIOLATION_EPS`] relative) is counted in [`crate::stats`]. The walk itself
//! stays valid — tentative collisions only need a positive rate — but the null coefficient
//! σn = σmaj − σt is negative there, so the caller must not treat σa/σmaj, σs/σmaj as
//! probabilities: the path tracer then picks real / null in proportion to σt and |σn| and
//! weights by the signed σn (weighted delta tracking, Kutz et al. 2017; see
//! [`crate::integrator::PathTracer`]). Where σmaj = 0 nothing is sampled at all, so such a
//! violation is invisible here; the build-time check of grid majorants covers it.

use super::{sample_optical_depth, tau, Depth, Media, MAX_TENTATIVE};
use crate::math::{exp_neg, Ray, Rgb};
use crate::medium::{PointProperties, Segment};
use crate::sampler::Sampler;

/// One tentative collision.
#[derive(Clone, Copy, Debug)]
pub struct Collision {
    pub t: f64,
    pub props: PointProperties,
    pub sigma_maj: Rgb,
    /// Majorant transmittance since the previous tentative collision (or the ray origin).
    pub t_maj: Rgb,
}

/// Walk the ray's majorants from 0 to `tmax`; see the module docs.
///
/// The walk is lazy: segments are pulled from the media one at a time (see
/// [`Media::walk_majorants`]) and the walk ends at the collision the caller stops at. One unit
/// exponential optical depth is drawn per tentative collision and spent across segments, and the
/// majorant optical depth is summed so that `t_maj` costs one exponential per collision, not one
/// per segment.
pub fn free_flight<M: Media + ?Sized>(
    media: &M,
    ray: &Ray,
    tmax: f64,
    hero: usize,
    sampler: &mut Sampler,
    segments: &mut Vec<Segment>,
    mut on_collision: impl FnMut(&Collision, &mut Sampler) -> bool,
) -> Rgb {
    // Majorant optical depth since the last tentative collision, per channel.
    let mut tau_maj = Rgb::ZERO;
    // Hero optical depth left to the next tentative collision.
    let mut target = sample_optical_depth(sampler.next_f64());
    let mut stopped = false;
    let mut budget = MAX_TENTATIVE;
    let mut cut = false;
    media.walk_majorants(ray, 0.0, tmax, Depth::Cells, segments, |seg| {
        let sm = seg.sigma_maj;
        let sh = sm[hero];
        let mut t = seg.t0;
        // Gaps between segments are empty: nothing to attenuate there.
        if sh <= 0.0 {
            tau_maj += tau(sm, seg.t1 - seg.t0);
            return true;
        }
        loop {
            let left = sh * (seg.t1 - t);
            if target >= left {
                target -= left;
                tau_maj += tau(sm, seg.t1 - t);
                return true;
            }
            if budget == 0 {
                // Cut (see the module docs of `tracking`): ends as if absorbed.
                crate::stats::count_cut();
                cut = true;
                return false;
            }
            budget -= 1;
            let dt = target / sh;
            let tn = (t + dt).min(seg.t1);
            tau_maj += sm * dt;
            let t_maj = grey_exp_neg(tau_maj);
            let u = sampler.next_f64_unstratified();
            let props = media.properties(ray.at(tn), u, hero);
            let st = props.sigma_a + props.sigma_s;
            crate::stats::count_collision(st[hero] / sh);
            if (0..3).any(|c| crate::stats::is_violation(st[c], sm[c])) {
                let worst = (0..3)
                    .map(|c| if st[c] > 0.0 { st[c] / sm[c] } else { 0.0 })
                    .fold(0.0, f64::max);
                crate::stats::count_violation(worst);
            }
            let c = Collision {
                t: tn,
                props,
                sigma_maj: sm,
                t_maj,
            };
            if !on_collision(&c, sampler) {
                stopped = true;
                return false;
            }
            tau_maj = Rgb::ZERO;
            target = sample_optical_depth(sampler.next_f64());
            t = tn;
        }
    });
    if stopped {
        Rgb::ONE
    } else if cut {
        Rgb::ZERO
    } else {
        grey_exp_neg(tau_maj)
    }
}

/// `exp(−τ)` per channel, with one exponential when the channels agree (grey media).
#[inline]
pub(crate) fn grey_exp_neg(tau: Rgb) -> Rgb {
    if tau.x == tau.y && tau.y == tau.z {
        Rgb::splat((-tau.x).exp())
    } else {
        exp_neg(tau)
    }
}
