//! pbrt-v4 lights → brume lights.
//!
//! - `distant` → directional (travel direction `to − from`, irradiance `scale·L` on a
//!   perpendicular patch); `point` → point (intensity); `spot` → spot (same smoothstep falloff);
//!   uniform `infinite` → constant environment.
//! - image `infinite` (`filename`): pbrt-v4's `ImageInfiniteLight`. The EXR file (R, G, B, or Y
//!   as grey) must be square — a non-square image is an error naming the file and the
//!   directive's line, as in pbrt-v4 — and is read as an equal-area octahedral map
//!   ([`crate::light::equal_area`]) in light space: the image centre is light-space +z, column
//!   `s` grows towards +x and row `t` (downwards) towards +y. The light-to-world transform is the
//!   CTM at the directive (pbrt-v4 adds no default rotation for infinite lights), so
//!   `Rotate`/`Scale` before `LightSource` turn the sky; a world direction `ω` reads the texel at
//!   `normalize(M⁻¹ ω)` (nearest texel, as pbrt-v4's `LookupNearest`). Negative texels are
//!   clamped to zero (pbrt-v4's `ClampZero`); infinite or NaN texels are an error. Radiance =
//!   `scale` × texel RGB (an RGB illuminant spectrum normalised to 1 nit is the RGB itself).
//! - `illuminance` E > 0 with an image: the radiance is multiplied by `E / k_e`, where `k_e` is
//!   computed exactly as pbrt-v4 does, `Σ_{texels, w.z > 0} Y(texel) · w.z · 2π/N²` (texel
//!   centres `w`, `Y` the Rec.709 luminance of the unclamped RGB), so a `.pbrt` file renders the
//!   same image in both renderers. Every texel subtends `4π/N²`, so that `k_e` is half the map's
//!   true illuminance on an upward light-space patch and the patch receives 2·E, in pbrt-v4 and
//!   in brume alike; a warning says so (write `illuminance` 2× smaller, or use `scale`, to get E).
//!   A map that is black over the upper hemisphere cannot meet a target: an error.

use super::{located, Issues};
use crate::light::environment::{read_rgb_exr, EnvMap, Mapping};
use crate::light::{equal_area, Directional, Environment, Light, Point, Spot};
use crate::math::{luminance, Rgb};
use crate::pbrt::{PbrtLight, PbrtScene};
use crate::Result;
use glam::{DMat3, DMat4};
use std::path::Path;

/// The brume lights of `ir`.
pub(crate) fn lights(ir: &PbrtScene, issues: &mut Issues) -> Result<Vec<Light>> {
    let mut out = Vec::new();
    for l in &ir.lights {
        out.push(match l {
            PbrtLight::Distant {
                direction,
                radiance,
            } => Light::Directional(Directional::new(-*direction, *radiance, 0.0)),
            PbrtLight::Point {
                position,
                intensity,
                ..
            } => Light::Point(Point {
                position: *position,
                intensity: *intensity,
            }),
            PbrtLight::Spot {
                position,
                axis,
                intensity,
                cos_falloff_start,
                cos_falloff_end,
                ..
            } => {
                let cone = cos_falloff_end.clamp(-1.0, 1.0).acos();
                let start = cos_falloff_start.clamp(-1.0, 1.0).acos();
                Light::Spot(Spot::new(
                    *position,
                    *position + *axis,
                    *intensity,
                    cone,
                    (cone - start).max(0.0),
                ))
            }
            PbrtLight::InfiniteUniform { radiance } => Light::Environment(Environment {
                radiance: *radiance,
                map: None,
            }),
            PbrtLight::InfiniteImage {
                filename,
                scale,
                illuminance,
                location,
                light_to_world,
            } => Light::Environment(image_light(
                filename,
                *scale,
                *illuminance,
                location,
                light_to_world,
                issues,
            )?),
        });
    }
    Ok(out)
}

/// The illuminance of an `n × n` equal-area map (row-major texels) on a patch facing map-space
/// +z, by the midpoint rule over texels: `Σ_{w.z > 0} Y · w.z · 4π/n²`.
pub fn upward_illuminance(n: usize, texels: &[Rgb]) -> f64 {
    let mut sum = 0.0;
    for (i, t) in texels.iter().enumerate() {
        let s = ((i % n) as f64 + 0.5) / n as f64;
        let u = ((i / n) as f64 + 0.5) / n as f64;
        let w = equal_area::square_to_sphere(s, u);
        if w.z > 0.0 {
            sum += luminance(*t) * w.z;
        }
    }
    sum * equal_area::JACOBIAN / (n * n) as f64
}

fn image_light(
    file: &Path,
    scale: f64,
    illuminance: Option<f64>,
    location: &str,
    light_to_world: &DMat4,
    issues: &mut Issues,
) -> Result<Environment> {
    let what = format!("LightSource \"infinite\" image {}", file.display());
    let (w, h, texels) = read_rgb_exr(file).map_err(|e| located(location, format!("{e}")))?;
    if w != h {
        return Err(located(
            location,
            format!("{what} is {w}×{h}: pbrt-v4 needs a square equal-area octahedral map"),
        ));
    }
    if let Some(i) = texels.iter().position(|t| !crate::math::is_finite(*t)) {
        return Err(located(
            location,
            format!(
                "{what}: texel ({}, {}) is not finite; not suitable as a light",
                i % w,
                i / w
            ),
        ));
    }
    let mut k = scale;
    if let Some(e) = illuminance {
        let k_e = upward_illuminance(w, &texels);
        if k_e <= 0.0 {
            return Err(located(
                location,
                format!(
                    "{what} is black over the upper hemisphere: \"illuminance\" {e} can't be met"
                ),
            ));
        }
        // pbrt-v4 weighs each texel by 2π/N², half its solid angle: reproduce its image.
        k *= e / (0.5 * k_e);
        issues.warn(format!(
            "{location}: {what}: \"illuminance\" {e}: like pbrt-v4 (which weighs texels by 2π/N², half their solid angle), an upward patch receives {}, twice the requested value",
            2.0 * e
        ));
    }
    let texels = texels.into_iter().map(|t| t.max(Rgb::ZERO)).collect();
    let map = EnvMap::with_mapping(w, h, texels, Mapping::EqualArea)
        .and_then(|m| m.oriented(DMat3::from_mat4(*light_to_world)))
        .map_err(|e| located(location, format!("{what}: {e}")))?;
    Ok(Environment {
        radiance: Rgb::splat(k),
        map: Some(std::sync::Arc::new(map)),
    })
}
