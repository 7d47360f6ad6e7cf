//! `MakeNamedMedium "name" "string type" "..."`: `homogeneous`, `uniformgrid`, `rgbgrid`,
//! `cloud`, `nanovdb` (pbrt-v4 `media.cpp`, `*Medium::Create`). The CTM at the directive is the
//! medium-to-world transform. Parameters and defaults:
//! - common: `sigma_a`, `sigma_s` (unbounded spectra, default 1), `scale` (1), `g` (0, in
//!   (−1, 1));
//! - `homogeneous`: `Le` (illuminant spectrum, default 0), `Lescale` (1); `Le` is divided by
//!   its `SpectrumToPhotometric` when non-zero, as for lights; `preset` is an error;
//! - `uniformgrid`: `density` (nx·ny·nz floats, required), `nx`, `ny`, `nz` (1), `p0` (0,0,0),
//!   `p1` (1,1,1), `Le` + `Lescale` (nx·ny·nz floats, default 1), or `temperature`
//!   (nx·ny·nz floats) + `temperatureoffset` (default `temperaturecutoff`, default 0),
//!   `temperaturescale` (1), `Lescale`; `Le` together with `temperature` is an error;
//! - `rgbgrid`: `sigma_a` and/or `sigma_s` (nx·ny·nz RGB each), `Le` (nx·ny·nz RGB, needs
//!   `sigma_a`), `Lescale` (1), `nx`, `ny`, `nz`, `p0`, `p1`;
//! - `rgbgrid` arrays must hold whole rgb triples, finite and ≥ 0;
//! - `cloud`: `density` (1), `wispiness` (1), `frequency` (5), `p0`, `p1`, `sigma_a`,
//!   `sigma_s`, `g` — no `scale` (pbrt-v4's `CloudMedium::Create` reads none);
//! - `nanovdb`: `filename` (resolved path recorded), `Lescale` (1), `temperatureoffset` /
//!   `temperaturecutoff` (0), `temperaturescale` (1).

use super::ir::{GridDims, LeScale, PbrtMedium, PbrtMediumKind};
use super::lexer::Loc;
use super::params::{ParamSet, ParamType};
use super::parser::Parser;
use super::spectra::{get_spectrum, illuminant_rgb, is_zero, unbounded_rgb};
use crate::math::{Rgb, Vec3};
use crate::Result;

const POINT: &[ParamType] = &[ParamType::Point3];

fn sigma(ps: &ParamSet, name: &str) -> Result<Rgb> {
    match get_spectrum(ps, name)? {
        Some((s, loc)) => unbounded_rgb(&s, &loc, &format!("{}: `{name}`", ps.owner)),
        None => Ok(Rgb::ONE),
    }
}

fn g_param(ps: &ParamSet) -> Result<f64> {
    let g = ps.float("g", 0.0)?;
    if !(g > -1.0 && g < 1.0) {
        return Err(ps
            .loc
            .error(format!("{}: `g` must be in (-1, 1), found {g}", ps.owner)));
    }
    Ok(g)
}

/// `Le` as pbrt-v4 normalises it: `None` when absent or zero.
fn le_normalised(ps: &ParamSet) -> Result<Option<Rgb>> {
    Ok(get_spectrum(ps, "Le")?
        .filter(|(s, _)| !is_zero(s))
        .map(|(s, _)| illuminant_rgb(&s)))
}

fn dims(ps: &ParamSet) -> Result<(GridDims, usize)> {
    let n = |name: &str| -> Result<usize> {
        let v = ps.int(name, 1)?;
        if v < 1 {
            return Err(ps
                .loc
                .error(format!("{}: `{name}` must be >= 1, found {v}", ps.owner)));
        }
        Ok(v as usize)
    };
    let (nx, ny, nz) = (n("nx")?, n("ny")?, n("nz")?);
    let count = nx
        .checked_mul(ny)
        .and_then(|v| v.checked_mul(nz))
        .ok_or_else(|| ps.loc.error(format!("{}: nx·ny·nz overflows", ps.owner)))?;
    let p0 = ps.vec3("p0", POINT, Vec3::ZERO)?;
    let p1 = ps.vec3("p1", POINT, Vec3::ONE)?;
    if !(p1.cmpgt(p0).all()) {
        return Err(ps
            .loc
            .error(format!("{}: need p0 < p1 componentwise", ps.owner)));
    }
    Ok((GridDims { nx, ny, nz, p0, p1 }, count))
}

fn count_error(ps: &ParamSet, what: &str, found: usize, want: usize) -> crate::Error {
    let loc = ps
        .lookup(what)
        .map(|p| p.loc.clone())
        .unwrap_or_else(|| ps.loc.clone());
    loc.error(format!(
        "{}: `{what}` has {found} values; expected nx·ny·nz = {want}",
        ps.owner
    ))
}

/// Grid values must be finite and ≥ 0 (as brume's value policy for media demands of grid files);
/// the error names the parameter's file and line and the first bad voxel.
fn check_values(ps: &ParamSet, what: &str, v: &[f64]) -> Result<()> {
    let bad = v.iter().filter(|x| !(x.is_finite() && **x >= 0.0)).count();
    let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) else {
        return Ok(());
    };
    let loc = ps
        .lookup(what)
        .map(|p| p.loc.clone())
        .unwrap_or_else(|| ps.loc.clone());
    Err(loc.error(format!(
        "{}: `{what}` has {bad} value(s) that are not finite and >= 0; the first is voxel {i}: {}",
        ps.owner, v[i]
    )))
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

fn rgb_grid(ps: &ParamSet, name: &str, want: usize) -> Result<Option<Vec<[f32; 3]>>> {
    let Some(p) = ps.lookup(name) else {
        return Ok(None);
    };
    let super::params::Values::Nums(v) = &p.values else {
        return Err(p
            .loc
            .error(format!("{}: `{name}` must be rgb values", ps.owner)));
    };
    if p.ty != ParamType::Rgb {
        return Err(p.loc.error(format!(
            "{}: `{name}` must be \"rgb {name}\", found \"{} {name}\"",
            ps.owner,
            p.ty.name()
        )));
    }
    if v.len() / 3 != want {
        return Err(count_error(ps, name, v.len() / 3, want));
    }
    if let Some((i, x)) = v
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
    {
        return Err(p.loc.error(format!(
            "{}: `{name}` value {} (voxel {}, channel {}) is {x}; values must be finite and >= 0",
            ps.owner,
            i,
            i / 3,
            ["r", "g", "b"][i % 3]
        )));
    }
    Ok(Some(
        v.chunks_exact(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
            .collect(),
    ))
}

fn temperature_offset(ps: &ParamSet) -> Result<f64> {
    let cutoff = ps.float("temperaturecutoff", 0.0)?;
    ps.float("temperatureoffset", cutoff)
}

impl Parser {
    /// `MakeNamedMedium "name" params`.
    pub fn make_medium(&mut self, name: String, ps: ParamSet, loc: &Loc) -> Result<()> {
        if self.media.iter().any(|m| m.name == name) {
            return Err(loc.error(format!("MakeNamedMedium: medium \"{name}\" redefined")));
        }
        let Some(ty) = ps.string("type")? else {
            return Err(loc.error(format!(
                "MakeNamedMedium \"{name}\": no \"string type\" given"
            )));
        };
        let kind = match ty.as_str() {
            "homogeneous" => {
                if let Some(p) = ps.string("preset")? {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": preset \"{p}\" is not supported; give sigma_a and sigma_s"
                    )));
                }
                let le = le_normalised(&ps)?.unwrap_or(Rgb::ZERO) * ps.float("Lescale", 1.0)?;
                PbrtMediumKind::Homogeneous {
                    sigma_a: sigma(&ps, "sigma_a")?,
                    sigma_s: sigma(&ps, "sigma_s")?,
                    scale: ps.float("scale", 1.0)?,
                    g: g_param(&ps)?,
                    le,
                }
            }
            "uniformgrid" => {
                let density = ps.floats("density")?;
                if density.is_empty() {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": no \"density\" values for uniformgrid"
                    )));
                }
                let (dims, n) = dims(&ps)?;
                if density.len() != n {
                    return Err(count_error(&ps, "density", density.len(), n));
                }
                let temperature = ps.floats("temperature")?;
                if !temperature.is_empty() && temperature.len() != n {
                    return Err(count_error(&ps, "temperature", temperature.len(), n));
                }
                if ps.has("Le") && !temperature.is_empty() {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": both \"Le\" and \"temperature\" given"
                    )));
                }
                check_values(&ps, "density", &density)?;
                check_values(&ps, "temperature", &temperature)?;
                let le = le_normalised(&ps)?.unwrap_or(Rgb::ZERO);
                let ls = ps.floats("Lescale")?;
                let le_scale = match ls.len() {
                    0 => LeScale::Constant(1.0),
                    1 if n == 1 => LeScale::Constant(ls[0]),
                    k if k == n => LeScale::Grid(to_f32(&ls)),
                    k => return Err(count_error(&ps, "Lescale", k, n)),
                };
                PbrtMediumKind::UniformGrid {
                    dims,
                    density: to_f32(&density),
                    sigma_a: sigma(&ps, "sigma_a")?,
                    sigma_s: sigma(&ps, "sigma_s")?,
                    scale: ps.float("scale", 1.0)?,
                    g: g_param(&ps)?,
                    le,
                    le_scale,
                    temperature: (!temperature.is_empty()).then(|| to_f32(&temperature)),
                    temperature_offset: temperature_offset(&ps)?,
                    temperature_scale: ps.float("temperaturescale", 1.0)?,
                }
            }
            "rgbgrid" => {
                let (dims, n) = dims(&ps)?;
                let sigma_a = rgb_grid(&ps, "sigma_a", n)?;
                let sigma_s = rgb_grid(&ps, "sigma_s", n)?;
                let le = rgb_grid(&ps, "Le", n)?;
                if sigma_a.is_none() && sigma_s.is_none() {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": rgbgrid needs \"sigma_a\" and/or \"sigma_s\""
                    )));
                }
                if le.is_some() && sigma_a.is_none() {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": rgbgrid needs \"sigma_a\" when \"Le\" is given"
                    )));
                }
                PbrtMediumKind::RgbGrid {
                    dims,
                    sigma_a,
                    sigma_s,
                    le,
                    le_scale: ps.float("Lescale", 1.0)?,
                    scale: ps.float("scale", 1.0)?,
                    g: g_param(&ps)?,
                }
            }
            "cloud" => {
                let p0 = ps.vec3("p0", POINT, Vec3::ZERO)?;
                let p1 = ps.vec3("p1", POINT, Vec3::ONE)?;
                if !(p1.cmpgt(p0).all()) {
                    return Err(loc.error(format!("{}: need p0 < p1 componentwise", ps.owner)));
                }
                PbrtMediumKind::Cloud {
                    p0,
                    p1,
                    density: ps.float("density", 1.0)?,
                    wispiness: ps.float("wispiness", 1.0)?,
                    frequency: ps.float("frequency", 5.0)?,
                    sigma_a: sigma(&ps, "sigma_a")?,
                    sigma_s: sigma(&ps, "sigma_s")?,
                    // pbrt-v4's cloud reads no `scale` (an unused parameter if given).
                    scale: 1.0,
                    g: g_param(&ps)?,
                }
            }
            "nanovdb" => {
                let Some(f) = ps.string("filename")? else {
                    return Err(loc.error(format!(
                        "MakeNamedMedium \"{name}\": nanovdb needs \"filename\""
                    )));
                };
                PbrtMediumKind::NanoVdb {
                    filename: self.resolve(loc, &f),
                    sigma_a: sigma(&ps, "sigma_a")?,
                    sigma_s: sigma(&ps, "sigma_s")?,
                    scale: ps.float("scale", 1.0)?,
                    g: g_param(&ps)?,
                    le_scale: ps.float("Lescale", 1.0)?,
                    temperature_offset: temperature_offset(&ps)?,
                    temperature_scale: ps.float("temperaturescale", 1.0)?,
                }
            }
            other => {
                ps.take_unused();
                return self.unsupported(
                    loc,
                    format!("MakeNamedMedium \"{name}\": medium type \"{other}\" is not supported"),
                );
            }
        };
        ps.finish(self.lenient, &mut self.warnings)?;
        self.media.push(PbrtMedium {
            name,
            medium_to_world: self.gs.ctm,
            kind,
            location: loc.to_string(),
        });
        Ok(())
    }
}
