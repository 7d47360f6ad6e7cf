//! Blinn–Phong shading for the visualisation integrators (isosurfaces and shaded volume
//! rendering): `c·(ka + kd·Σ E·max(n·l, 0)·V) + ks·Σ E·max(n·h, 0)^p·V` over the scene's
//! directional, point and spot lights (environment lights are not used: `ka` stands in for
//! them). `E` is the light's irradiance at the point (for a directional light with an angular
//! radius, its total irradiance from the disc's centre direction), `V ∈ [0, 1]` the visibility
//! supplied by the caller (shadow rays), `n` the unit normal already turned towards the viewer.
//!
//! Parameters (`shading = { ... }` in the scene):
//! - `ambient: f64` (default 0.2, ≥ 0), `diffuse: f64` (default 0.8, ≥ 0),
//!   `specular: f64` (default 0.3, ≥ 0), `shininess: f64` (default 32, > 0).

use crate::light::Light;
use crate::math::{Rgb, Vec3};

/// Blinn–Phong coefficients (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub shininess: f64,
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            ambient: 0.2,
            diffuse: 0.8,
            specular: 0.3,
            shininess: 32.0,
        }
    }
}

/// What one light delivers to a point: direction towards it, irradiance, distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    pub wi: Vec3,
    pub irradiance: Rgb,
    pub dist: f64,
}

/// The incident light at `p` from `light` (`None` for environment lights and unlit points).
#[inline]
pub fn incident(light: &Light, p: Vec3) -> Option<Incident> {
    if matches!(light, Light::Environment(_)) {
        return None;
    }
    let s = light.sample(p, (0.5, 0.5))?;
    if s.pdf <= 0.0 {
        return None;
    }
    Some(Incident {
        wi: s.wi,
        irradiance: s.li / s.pdf,
        dist: s.dist,
    })
}

impl Shading {
    /// The shaded colour of base colour `c` at `p` with viewer-facing unit normal `n` and unit
    /// direction to the viewer `wo`; `visibility(incident)` returns V for each light.
    pub fn shade(
        &self,
        c: Rgb,
        p: Vec3,
        n: Vec3,
        wo: Vec3,
        lights: &[Light],
        mut visibility: impl FnMut(&Incident) -> f64,
    ) -> Rgb {
        let mut diffuse = Rgb::ZERO;
        let mut specular = Rgb::ZERO;
        for l in lights {
            let Some(inc) = incident(l, p) else { continue };
            let cos = n.dot(inc.wi);
            if cos <= 0.0 {
                continue;
            }
            let v = visibility(&inc);
            if v <= 0.0 {
                continue;
            }
            diffuse += inc.irradiance * (cos * v);
            let h = (inc.wi + wo).normalize_or_zero();
            let nh = n.dot(h).max(0.0);
            specular += inc.irradiance * (nh.powf(self.shininess) * v);
        }
        c * (Rgb::splat(self.ambient) + diffuse * self.diffuse) + specular * self.specular
    }
}
