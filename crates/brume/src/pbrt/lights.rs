//! `LightSource`: `distant`, `point`, `spot`, `infinite`, with pbrt-v4's normalisation
//! (`lights.cpp`, `*Light::Create`).
//!
//! Every light first divides its `scale` (default 1) by `SpectrumToPhotometric` of its spectrum
//! ("scale the light spectrum to be equivalent to 1 nit"); in RGB that leaves `scale · rgb` for an
//! `rgb` spectrum and a unit-luminance colour for the others ([`super::spectra`]). The default
//! spectrum is the colour space's illuminant, i.e. RGB (1, 1, 1). Then:
//! - `point` (`from` (0,0,0), `I`, `scale`, `power`): when `power` Φ > 0, scale ·= Φ / (4π) —
//!   an isotropic source of unit luminous intensity emits 4π.
//! - `spot` (`from` (0,0,0), `to` (0,0,1), `I`, `coneangle` 30°, `conedelta` 5°, `scale`,
//!   `power`): falloff from `cos(coneangle − conedelta)` to `cos(coneangle)`; when `power` > 0,
//!   scale ·= Φ / k_e with `k_e = 2π ((1 − cos_start) + (cos_start − cos_end) / 2)`, the solid
//!   angle integral of the smoothstep falloff.
//! - `distant` (`from` (0,0,0), `to` (0,0,1), `L`, `scale`, `illuminance`): light arrives from
//!   the direction `from − to`; when `illuminance` E > 0, scale ·= E (unit radiance of a
//!   distant light gives unit illuminance on a perpendicular patch).
//! - `infinite` (`L` or `filename`, `scale`, `illuminance`; `portal` is an error): uniform
//!   `L`: when `illuminance` E > 0, scale ·= E / π (the illuminance of unit uniform radiance on
//!   an upward-facing patch is π). With `filename`, the resolved path, the scale, the
//!   illuminance target, the CTM (light to world) and the directive's location are recorded
//!   ([`PbrtLight::InfiniteImage`]); the image is read when the scene is translated
//!   (`scene::pbrt::lights`).
//!
//! Positions and directions are mapped to world space by the CTM at the directive. Point and
//! spot lights take the current *outside* medium.

use super::ir::PbrtLight;
use super::lexer::Loc;
use super::params::{ParamSet, ParamType};
use super::parser::Parser;
use super::spectra::{get_spectrum, illuminant_rgb};
use crate::math::{Rgb, Vec3};
use crate::Result;
use std::f64::consts::PI;

const POINT: &[ParamType] = &[ParamType::Point3];

fn spectrum_or_white(ps: &ParamSet, name: &str) -> Result<Rgb> {
    Ok(get_spectrum(ps, name)?
        .map(|(s, _)| illuminant_rgb(&s))
        .unwrap_or(Rgb::ONE))
}

fn positive_opt(ps: &ParamSet, name: &str) -> Result<Option<f64>> {
    // pbrt-v4 reads these with a default of -1 and applies them only when > 0.
    Ok(ps.float_opt(name)?.filter(|v| *v > 0.0))
}

impl Parser {
    /// `LightSource "type" params`.
    pub fn light(&mut self, ty: &str, ps: ParamSet, loc: &Loc) -> Result<()> {
        if self.current_object.is_some() {
            return Err(loc.error("LightSource inside ObjectBegin/ObjectEnd is not supported"));
        }
        let ctm = self.gs.ctm;
        let medium = self.gs.outside.clone();
        let scale = ps.float("scale", 1.0)?;
        let light = match ty {
            "point" => {
                let i = spectrum_or_white(&ps, "I")?;
                let mut sc = scale;
                if let Some(phi) = positive_opt(&ps, "power")? {
                    sc *= phi / (4.0 * PI);
                }
                let from = ps.vec3("from", POINT, Vec3::ZERO)?;
                PbrtLight::Point {
                    position: ctm.transform_point3(from),
                    intensity: i * sc,
                    medium,
                }
            }
            "spot" => {
                let i = spectrum_or_white(&ps, "I")?;
                let cone = ps.float("coneangle", 30.0)?;
                let delta = ps.float("conedelta", 5.0)?;
                if !(cone > 0.0 && cone <= 180.0 && delta >= 0.0 && delta <= cone) {
                    return Err(loc.error(format!(
                        "LightSource \"spot\": need 0 < coneangle <= 180 and 0 <= conedelta <= coneangle, found {cone}, {delta}"
                    )));
                }
                let cos_end = cone.to_radians().cos();
                let cos_start = (cone - delta).to_radians().cos();
                let mut sc = scale;
                if let Some(phi) = positive_opt(&ps, "power")? {
                    let k_e = 2.0 * PI * ((1.0 - cos_start) + (cos_start - cos_end) / 2.0);
                    sc *= phi / k_e;
                }
                let from = ps.vec3("from", POINT, Vec3::ZERO)?;
                let to = ps.vec3("to", POINT, Vec3::Z)?;
                let Some(axis) = ctm.transform_vector3(to - from).try_normalize() else {
                    return Err(loc.error("LightSource \"spot\": `from` and `to` coincide"));
                };
                PbrtLight::Spot {
                    position: ctm.transform_point3(from),
                    axis,
                    intensity: i * sc,
                    cos_falloff_start: cos_start,
                    cos_falloff_end: cos_end,
                    medium,
                }
            }
            "distant" => {
                let l = spectrum_or_white(&ps, "L")?;
                let mut sc = scale;
                if let Some(e) = positive_opt(&ps, "illuminance")? {
                    sc *= e;
                }
                let from = ps.vec3("from", POINT, Vec3::ZERO)?;
                let to = ps.vec3("to", POINT, Vec3::Z)?;
                let Some(direction) = ctm.transform_vector3(from - to).try_normalize() else {
                    return Err(loc.error("LightSource \"distant\": `from` and `to` coincide"));
                };
                PbrtLight::Distant {
                    direction,
                    radiance: l * sc,
                }
            }
            "infinite" => {
                if ps.lookup("portal").is_some() {
                    return Err(loc.error("LightSource \"infinite\": `portal` is not supported"));
                }
                let l = get_spectrum(&ps, "L")?;
                let file = ps.string("filename")?.filter(|f| !f.is_empty());
                let e_v = positive_opt(&ps, "illuminance")?;
                match (l, file) {
                    (Some(_), Some(_)) => {
                        return Err(loc.error(
                            "LightSource \"infinite\": can't specify both \"L\" and \"filename\"",
                        ))
                    }
                    (l, None) => {
                        let c = l.map(|(s, _)| illuminant_rgb(&s)).unwrap_or(Rgb::ONE);
                        let sc = scale * e_v.map_or(1.0, |e| e / PI);
                        PbrtLight::InfiniteUniform { radiance: c * sc }
                    }
                    (None, Some(f)) => PbrtLight::InfiniteImage {
                        filename: self.resolve(loc, &f),
                        scale,
                        illuminance: e_v,
                        location: loc.to_string(),
                        light_to_world: ctm,
                    },
                }
            }
            other => {
                ps.take_unused();
                return self.unsupported(loc, format!("LightSource \"{other}\" is not supported"));
            }
        };
        if let PbrtLight::Point {
            medium: Some(m), ..
        }
        | PbrtLight::Spot {
            medium: Some(m), ..
        } = &light
        {
            self.medium_refs.push((m.clone(), loc.clone()));
        }
        ps.finish(self.lenient, &mut self.warnings)?;
        self.lights.push(light);
        Ok(())
    }
}
