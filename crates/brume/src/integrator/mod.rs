//! Integrators: estimate the radiance arriving along a camera ray.
//!
//! The integrator is chosen once per scene; `Integrator::radiance` dispatches once per ray and
//! runs the concrete estimator.

mod emission_absorption;
pub mod isosurface;
pub mod mip;
mod path;
pub mod raymarch;
pub mod shading;
pub mod volume;
pub mod xray;

pub use emission_absorption::EmissionAbsorption;
pub use isosurface::{IsoHit, Isosurface, Isovalue};
pub use mip::Mip;
pub use path::{GradientShading, PathTracer};
pub use raymarch::RayMarch;
pub use shading::Shading;
pub use volume::Volume;
pub use xray::Xray;

use crate::film::SampleValue;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The closed set of integrators.
#[derive(Clone, Debug, PartialEq)]
pub enum Integrator {
    EmissionAbsorption(EmissionAbsorption),
    Path(PathTracer),
    /// Emission–absorption by ray marching (grid media, `[volume]` + transfer function).
    RayMarch(RayMarch),
    Isosurface(Isosurface),
    Xray(Xray),
    Mip(Mip),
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
            Integrator::EmissionAbsorption(_)
            | Integrator::RayMarch(_)
            | Integrator::Isosurface(_)
            | Integrator::Xray(_)
            | Integrator::Mip(_) => SampleValue::default(),
        }
    }

    /// Radiance and alpha along `ray`.
    #[inline]
    pub fn radiance(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> SampleValue {
        match self {
            Integrator::EmissionAbsorption(i) => i.radiance(scene, ray, sampler),
            Integrator::Path(i) => i.radiance(scene, ray, sampler),
            Integrator::RayMarch(i) => i.radiance(scene, ray, sampler),
            Integrator::Isosurface(i) => i.radiance(scene, ray, sampler),
            Integrator::Xray(i) => i.radiance(scene, ray, sampler),
            Integrator::Mip(i) => i.radiance(scene, ray, sampler),
        }
    }
}
