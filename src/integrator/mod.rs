//! Integrators: estimate the radiance arriving along a camera ray.
//!
//! The integrator is chosen once per scene; `Integrator::radiance` dispatches once per ray and
//! runs the concrete estimator.

mod emission_absorption;

pub use emission_absorption::EmissionAbsorption;

use crate::film::SampleValue;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The closed set of integrators.
#[derive(Clone, Debug, PartialEq)]
pub enum Integrator {
    EmissionAbsorption(EmissionAbsorption),
}

impl Integrator {
    /// Radiance and alpha along `ray`.
    #[inline]
    pub fn radiance(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> SampleValue {
        match self {
            Integrator::EmissionAbsorption(i) => i.radiance(scene, ray, sampler),
        }
    }
}
