//! Integrators: estimate the radiance arriving along a camera ray.
//!
//! The integrator is chosen once per scene; `Integrator::radiance` dispatches once per ray and
//! runs the concrete estimator.

mod emission_absorption;
mod path;

pub use emission_absorption::EmissionAbsorption;
pub use path::{GradientShading, PathTracer};

use crate::film::SampleValue;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The closed set of integrators.
#[derive(Clone, Debug, PartialEq)]
pub enum Integrator {
    EmissionAbsorption(EmissionAbsorption),
    Path(PathTracer),
}

impl Integrator {
    /// One sample of the irradiance at `p` facing `n` (the path tracer only; others give 0).
    pub fn irradiance(
        &self,
        scene: &Scene,
        p: crate::math::Vec3,
        n: crate::math::Vec3,
        sampler: &mut Sampler,
    ) -> SampleValue {
        match self {
            Integrator::Path(i) => i.irradiance(scene, p, n, sampler),
            Integrator::EmissionAbsorption(_) => SampleValue::default(),
        }
    }

    /// Radiance and alpha along `ray`.
    #[inline]
    pub fn radiance(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> SampleValue {
        match self {
            Integrator::EmissionAbsorption(i) => i.radiance(scene, ray, sampler),
            Integrator::Path(i) => i.radiance(scene, ray, sampler),
        }
    }
}
