//! Delta (null-collision) tracking over majorant segments with a hero channel.
//!
//! Tentative collisions are sampled with density σmaj_h·e^(−σmaj_h·t) of the hero channel `h`
//! segment by segment. At each one the caller receives the point's properties, the majorant and
//! the majorant transmittance `t_maj` (per channel) since the previous tentative collision, and
//! returns whether to keep walking. The return value is the majorant transmittance from the last
//! tentative collision to `tmax` (the caller divides by its hero component when the flight
//! escapes). This is pbrt-v4's `SampleT_maj` in spirit, written for RGB.
//!
//! **Majorant violations.** A tentative collision where σt exceeds σmaj in some channel (beyond
//! [`crate::stats::VIOLATION_EPS`] relative) is counted in [`crate::stats`]. The walk itself
//! stays valid — tentative collisions only need a positive rate — but the null coefficient
//! σn = σmaj − σt is negative there, so the caller must not treat σa/σmaj, σs/σmaj as
//! probabilities: the path tracer then picks absorb / scatter / null in proportion to σa, σs
//! and |σn| and weights by the signed σn (weighted delta tracking, Kutz et al. 2017; see
//! [`crate::integrator::PathTracer`]). Where σmaj = 0 nothing is sampled at all, so such a
//! violation is invisible here; the build-time check of grid majorants covers it.

use super::{sample_exponential, tau, Media};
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
pub fn free_flight<M: Media + ?Sized>(
    media: &M,
    ray: &Ray,
    tmax: f64,
    hero: usize,
    sampler: &mut Sampler,
    segments: &mut Vec<Segment>,
    mut on_collision: impl FnMut(&Collision, &mut Sampler) -> bool,
) -> Rgb {
    media.majorants(ray, 0.0, tmax, segments);
    let mut t_maj = Rgb::ONE;
    // Gaps between segments are empty: nothing to attenuate there.
    for seg in segments.iter() {
        let sm = seg.sigma_maj;
        let mut t = seg.t0;
        if sm[hero] <= 0.0 {
            t_maj *= exp_neg(tau(sm, seg.t1 - seg.t0));
            continue;
        }
        loop {
            let dt = sample_exponential(sampler.next_f64(), sm[hero]);
            let tn = t + dt;
            if tn >= seg.t1 {
                t_maj *= exp_neg(tau(sm, seg.t1 - t));
                break;
            }
            t_maj *= exp_neg(sm * dt);
            let u = sampler.next_f64();
            let props = media.properties(ray.at(tn), u, hero);
            let st = props.sigma_a + props.sigma_s;
            crate::stats::count_collision(st[hero] / sm[hero]);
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
                return Rgb::ONE;
            }
            t_maj = Rgb::ONE;
            t = tn;
        }
    }
    t_maj
}
