//! pbrt-v4 scenes in brume: the translation of the parsed IR ([`crate::pbrt::PbrtScene`]) into
//! a brume [`Scene`], by pbrt-v4's conventions.
//!
//! - [`camera`]: the camera (fov on the shorter axis, screen window, pbrt's left-handed frame:
//!   brume's image equals pbrt's, not its mirror);
//! - [`lights`]: lights, image environment maps included;
//! - [`media`]: named media over the regions their interfaces enclose, grids with pbrt's sample
//!   positions;
//! - [`surfaces`]: diffuse shapes.
//!
//! Film: `xresolution × yresolution`; `filename` with an `.exr` extension, relative to the
//! current folder (like every output; inputs are relative to the `.pbrt` file), is the default
//! output; `pixelsamples` is the spp; the seed is 0.
//! Integrator: `volpath` (or `path`) → brume's path tracer with `max_depth = maxdepth` — both
//! count scattering and surface events and stop before the one beyond the limit, and both add
//! medium emission only at depths below it — and Russian roulette after depth 1 (as pbrt-v4),
//! on paths whose throughput is below brume's `rr_threshold` (0.25; pbrt-v4 roulettes below 1).
//! Lights: `distant` → directional (travel direction `to − from`, irradiance `scale·L` on a
//! perpendicular patch), `point` → point (intensity), `spot` → spot (same smoothstep falloff),
//! `infinite` → environment (constant, or an equal-area octahedral map, see [`lights`]). Light
//! media are ignored (brume media are global).
//!
//! Strict mode: anything brume can't reproduce is an error naming the file and line. Lenient
//! mode: it becomes a warning and the construct is dropped (or approximated, as said). Known
//! approximations are warnings in both modes (the IR's own warnings are passed on first).

pub mod camera;
pub mod lights;
pub mod media;
pub mod surfaces;

use super::Scene;
use crate::film::ToneSettings;
use crate::integrator::{Integrator, PathTracer};
use crate::math::Rgb;
use crate::pbrt::{PbrtFilter, PbrtScene};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A translated scene and every warning (IR warnings first), one line each, `file:line: ...`.
#[derive(Clone, Debug)]
pub struct PbrtLoaded {
    pub scene: Scene,
    pub warnings: Vec<String>,
}

/// An error at `location` (`file:line` from the IR).
pub(crate) fn located(location: &str, message: impl Into<String>) -> Error {
    let message = message.into();
    match location.rsplit_once(':') {
        Some((file, line)) if line.parse::<usize>().is_ok() => Error::Scene {
            file: PathBuf::from(file),
            line: line.parse().ok(),
            key: String::new(),
            message,
        },
        _ => Error::Invalid(format!("{location}: {message}")),
    }
}

/// Warnings, and what to do with unsupported constructs.
pub(crate) struct Issues {
    lenient: bool,
    warnings: Vec<String>,
}

impl Issues {
    pub(crate) fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// An error in strict mode; a warning (and `Ok`) in lenient mode.
    pub(crate) fn unsupported(&mut self, location: &str, message: impl Into<String>) -> Result<()> {
        let message = message.into();
        if self.lenient {
            self.warnings.push(format!("{location}: {message}"));
            Ok(())
        } else {
            Err(located(location, message))
        }
    }
}

/// Translate a parsed pbrt-v4 scene read from `file`.
pub fn translate(ir: &PbrtScene, file: &Path, lenient: bool) -> Result<PbrtLoaded> {
    let mut issues = Issues {
        lenient,
        warnings: ir.warnings.clone(),
    };
    let here = file.display().to_string();
    let (width, height) = (ir.film.width, ir.film.height);
    if width == 0 || height == 0 {
        return Err(located(&here, "the film has no pixels"));
    }
    let camera = camera::camera(&ir.camera, width, height).map_err(|m| located(&here, m))?;
    if ir.camera.lens_radius > 0.0 {
        issues.unsupported(
            &here,
            format!(
                "a thin-lens camera (lensradius {}) is not supported; brume renders it as a pinhole",
                ir.camera.lens_radius
            ),
        )?;
    }
    if let PbrtFilter::Box { radius } = ir.filter {
        if radius != [0.5, 0.5] {
            issues.warn(format!(
                "{here}: box filter radius {radius:?}: brume averages over the pixel (radius 0.5)"
            ));
        }
    }
    if ir.film.max_component_value.is_finite() {
        issues.warn(format!(
            "{here}: Film \"maxcomponentvalue\" {} is ignored (brume does not clamp samples)",
            ir.film.max_component_value
        ));
    }
    if !matches!(ir.integrator.as_str(), "volpath" | "path") {
        issues.unsupported(
            &here,
            format!(
                "Integrator \"{}\" is not supported; brume renders it with its volumetric path tracer",
                ir.integrator
            ),
        )?;
    }
    if ir.regularize {
        issues.warn(format!(
            "{here}: volpath \"regularize\" is ignored (brume does not regularise)"
        ));
    }
    let lights = lights::lights(ir, &mut issues)?;
    let media = media::media(ir, &mut issues)?;
    let surfaces = surfaces::surfaces(ir, &mut issues)?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    let output =
        (!ir.film.filename.is_empty()).then(|| Path::new(&ir.film.filename).with_extension("exr"));
    let scene = Scene {
        name,
        source: file.to_path_buf(),
        width,
        height,
        spp: ir.spp.max(1),
        seed: 0,
        output,
        preview: None,
        camera,
        integrator: Integrator::Path(PathTracer {
            max_depth: ir.max_depth,
            rr_depth: 1,
            ..PathTracer::default()
        }),
        media,
        lights,
        surface_groups: crate::surface::groups(&surfaces),
        surfaces,
        background: Rgb::ZERO,
        tone: ToneSettings::default(),
        frame: 1,
        shutter: None,
    };
    Ok(PbrtLoaded {
        scene,
        warnings: issues.warnings,
    })
}

/// Parse and translate the pbrt-v4 scene in `path`.
pub fn load(path: &Path, lenient: bool) -> Result<PbrtLoaded> {
    load_within(path, lenient, None)
}

/// [`load`] with the scene text (the file and its `Include`s) held to `budget` while parsing
/// ([`crate::pbrt::parse_file_within`]).
pub fn load_within(
    path: &Path,
    lenient: bool,
    budget: Option<&crate::grid::budget::MemoryBudget>,
) -> Result<PbrtLoaded> {
    let ir = crate::pbrt::parse_file_within(path, lenient, budget)?;
    translate(&ir, path, lenient)
}

/// Parse and translate pbrt-v4 `text` as if read from `path`.
pub fn from_str(text: &str, path: &Path, lenient: bool) -> Result<PbrtLoaded> {
    let ir = crate::pbrt::parse_str(text, path, lenient)?;
    translate(&ir, path, lenient)
}
