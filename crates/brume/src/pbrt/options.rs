//! Scene-wide options (the block before `WorldBegin`): `Camera`, `Film`, `Sampler`,
//! `Integrator`, `PixelFilter`, `Option`.
//!
//! Accepted parameters (pbrt-v4 defaults in parentheses):
//! - `Camera "perspective"`: `fov` (90°, on the shorter image axis), `screenwindow`,
//!   `frameaspectratio`, `lensradius` (0), `focaldistance` (1e6); `"orthographic"`:
//!   `screenwindow`, `frameaspectratio`, `lensradius`, `focaldistance`. `shutteropen` /
//!   `shutterclose` only at their defaults 0 / 1 (they set the exposure time).
//! - `Film "rgb"`: `xresolution` (1280), `yresolution` (720), `filename` ("pbrt.exr"),
//!   `maxcomponentvalue` (∞); `iso` only 100, `whitebalance` only 0, `sensor` only "cie1931"
//!   (the pass-through sensor with imaging ratio 1); `savefp16` and `diagonal` (used by the
//!   realistic camera only) are accepted and ignored.
//! - `Sampler` of any pbrt-v4 type: `pixelsamples` (16) → spp; `"stratified"`:
//!   `xsamples`·`ysamples` (4·4); other sampler parameters are ignored with a warning.
//! - `Integrator "volpath"`: `maxdepth` (5), `regularize` (false), `lightsampler` (ignored,
//!   warning). Other pbrt-v4 integrators are rendered as volpath-like with a warning.
//! - `PixelFilter "box"`: `xradius`, `yradius` (0.5); other filters are errors.
//! - `Option`: `seed`, `disablepixeljitter`, `disablewavelengthjitter`,
//!   `displacementedgescale`, `rendercoordsys`, `forcediffuse`, `pixelstats`, `wavefront` are
//!   ignored with a warning; anything else is an error.

use super::cursor::Cursor;
use super::ir::{PbrtCamera, PbrtFilm, PbrtFilter, Projection};
use super::lexer::Loc;
use super::params::ParamSet;
use super::parser::Parser;
use super::state;
use crate::math::Vec3;
use crate::Result;
use glam::DMat4;

const SAMPLERS: &[&str] = &[
    "halton",
    "independent",
    "pmj02bn",
    "paddedsobol",
    "sobol",
    "stratified",
    "zsobol",
];
const INTEGRATORS: &[&str] = &[
    "path",
    "simplepath",
    "simplevolpath",
    "bdpt",
    "mlt",
    "sppm",
    "randomwalk",
    "lightpath",
    "ambientocclusion",
    "aov",
];
const HARMLESS_OPTIONS: &[&str] = &[
    "seed",
    "disablepixeljitter",
    "disablewavelengthjitter",
    "displacementedgescale",
    "rendercoordsys",
    "forcediffuse",
    "pixelstats",
    "wavefront",
];

/// A `Camera` directive, kept until the film resolution is known.
pub struct CameraDecl {
    ty: String,
    params: ParamSet,
    camera_from_world: DMat4,
    medium: Option<String>,
    loc: Loc,
}

/// Sampler/integrator results.
pub struct IntegratorSettings {
    pub spp: u32,
    pub max_depth: u32,
    pub name: String,
    pub regularize: bool,
}

/// What the options block said.
pub struct Options {
    camera: Option<CameraDecl>,
    film: PbrtFilm,
    filter: PbrtFilter,
    integ: IntegratorSettings,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            camera: None,
            film: PbrtFilm {
                width: 1280,
                height: 720,
                filename: "pbrt.exr".into(),
                max_component_value: f64::INFINITY,
            },
            filter: PbrtFilter::DefaultGaussian,
            integ: IntegratorSettings {
                spp: 16,
                max_depth: 5,
                name: "volpath".into(),
                regularize: false,
            },
        }
    }
}

fn positive_u32(ps: &ParamSet, name: &str, default: i64) -> Result<u32> {
    let v = ps.int(name, default)?;
    if v < 1 {
        return Err(ps
            .loc
            .error(format!("{}: `{name}` must be >= 1, found {v}", ps.owner)));
    }
    Ok(v.min(u32::MAX as i64) as u32)
}

impl Parser {
    /// `Camera`, `Film`, `Sampler`, `Integrator`, `PixelFilter`, `Option`.
    pub fn option_directive(&mut self, name: &str, loc: &Loc, c: &mut Cursor) -> Result<()> {
        if name == "Option" {
            let ps = c.params("Option".into(), loc.clone())?;
            for (n, l) in ps.take_unused() {
                if HARMLESS_OPTIONS.contains(&n.as_str()) {
                    self.warnings.push(format!("{l}: Option `{n}` ignored"));
                } else {
                    self.unsupported(&l, format!("Option `{n}` is not supported"))?;
                }
            }
            return Ok(());
        }
        let ty = c.string(name)?;
        let ps = c.params(format!("{name} \"{ty}\""), loc.clone())?;
        match name {
            "Camera" => {
                if ty != "perspective" && ty != "orthographic" {
                    return self.unsupported(loc, format!("Camera \"{ty}\" is not supported"));
                }
                let Some(inv) = state::is_valid(&self.gs.ctm).then(|| self.gs.ctm.inverse()) else {
                    return Err(loc.error("Camera: the current transform is not invertible"));
                };
                self.named_cs.insert("camera".into(), inv);
                self.options.camera = Some(CameraDecl {
                    ty,
                    params: ps,
                    camera_from_world: self.gs.ctm,
                    medium: self.gs.outside.clone(),
                    loc: loc.clone(),
                });
                return Ok(());
            }
            "Film" => {
                if ty != "rgb" {
                    return self.unsupported(loc, format!("Film \"{ty}\" is not supported"));
                }
                let f = &mut self.options.film;
                f.width = positive_u32(&ps, "xresolution", 1280)?;
                f.height = positive_u32(&ps, "yresolution", 720)?;
                if let Some(n) = ps.string("filename")? {
                    f.filename = n;
                }
                let m = ps.float("maxcomponentvalue", f64::INFINITY)?;
                if m <= 0.0 {
                    return Err(loc.error("Film: `maxcomponentvalue` must be > 0"));
                }
                f.max_component_value = m;
                if ps.float("iso", 100.0)? != 100.0 {
                    self.unsupported(loc, "Film: `iso` other than 100 is not supported".into())?;
                }
                if ps.float("whitebalance", 0.0)? != 0.0 {
                    self.unsupported(loc, "Film: `whitebalance` is not supported".into())?;
                }
                if let Some(s) = ps.string("sensor")? {
                    if s != "cie1931" {
                        self.unsupported(loc, format!("Film: sensor \"{s}\" is not supported"))?;
                    }
                }
                ps.bool("savefp16", true)?;
                ps.float("diagonal", 35.0)?;
            }
            "Sampler" => {
                if !SAMPLERS.contains(&ty.as_str()) {
                    return self.unsupported(loc, format!("Sampler \"{ty}\" is not supported"));
                }
                self.options.integ.spp = if ty == "stratified" {
                    let x = positive_u32(&ps, "xsamples", 4)?;
                    let y = positive_u32(&ps, "ysamples", 4)?;
                    x.saturating_mul(y)
                } else {
                    positive_u32(&ps, "pixelsamples", 16)?
                };
                for (n, l) in ps.take_unused() {
                    self.warnings
                        .push(format!("{l}: Sampler parameter `{n}` ignored"));
                }
            }
            "Integrator" => {
                let known = ty == "volpath" || INTEGRATORS.contains(&ty.as_str());
                if !known {
                    return self.unsupported(loc, format!("Integrator \"{ty}\" is not supported"));
                }
                let md = ps.int("maxdepth", 5)?;
                if md < 0 {
                    return Err(
                        loc.error(format!("Integrator: `maxdepth` must be >= 0, found {md}"))
                    );
                }
                self.options.integ.max_depth = md.min(u32::MAX as i64) as u32;
                self.options.integ.regularize = ps.bool("regularize", false)?;
                if ps.string("lightsampler")?.is_some() {
                    self.warnings
                        .push(format!("{loc}: Integrator `lightsampler` ignored"));
                }
                if ty != "volpath" {
                    self.warnings.push(format!(
                        "{loc}: Integrator \"{ty}\" rendered as volpath-like"
                    ));
                    for (n, l) in ps.take_unused() {
                        self.warnings
                            .push(format!("{l}: Integrator parameter `{n}` ignored"));
                    }
                }
                self.options.integ.name = ty;
            }
            "PixelFilter" => {
                if ty != "box" {
                    return self.unsupported(
                        loc,
                        format!("PixelFilter \"{ty}\" is not supported (only \"box\")"),
                    );
                }
                let x = ps.float("xradius", 0.5)?;
                let y = ps.float("yradius", 0.5)?;
                if !(x > 0.0 && y > 0.0) {
                    return Err(loc.error("PixelFilter: radii must be > 0"));
                }
                self.options.filter = PbrtFilter::Box { radius: [x, y] };
            }
            _ => {}
        }
        ps.finish(self.lenient, &mut self.warnings)
    }
}

impl Options {
    /// Resolve the camera against the film and hand out the options' IR pieces.
    #[allow(clippy::type_complexity)]
    pub fn build(
        self,
        warnings: &mut Vec<String>,
        lenient: bool,
    ) -> Result<(
        PbrtCamera,
        PbrtFilm,
        PbrtFilter,
        IntegratorSettings,
        Option<String>,
    )> {
        if self.filter == PbrtFilter::DefaultGaussian {
            warnings.push(
                "no PixelFilter given: pbrt-v4 would use a Gaussian filter (radius 1.5)".into(),
            );
        }
        let (camera, medium) = match self.camera {
            Some(decl) => {
                let medium = decl.medium.clone();
                (build_camera(decl, &self.film, warnings, lenient)?, medium)
            }
            None => (default_camera(&self.film), None),
        };
        Ok((camera, self.film, self.filter, self.integ, medium))
    }
}

fn default_window(film: &PbrtFilm, aspect: Option<f64>) -> [f64; 4] {
    let a = aspect.unwrap_or(film.width as f64 / film.height as f64);
    if a > 1.0 {
        [-a, a, -1.0, 1.0]
    } else {
        [-1.0, 1.0, -1.0 / a, 1.0 / a]
    }
}

fn default_camera(film: &PbrtFilm) -> PbrtCamera {
    PbrtCamera {
        projection: Projection::Perspective { fov_degrees: 90.0 },
        screen_window: default_window(film, None),
        position: Vec3::ZERO,
        forward: Vec3::Z,
        up: Vec3::Y,
        right: Vec3::X,
        mirrored: true,
        camera_to_world: DMat4::IDENTITY,
        lens_radius: 0.0,
        focal_distance: 1e6,
    }
}

fn build_camera(
    d: CameraDecl,
    film: &PbrtFilm,
    warnings: &mut Vec<String>,
    lenient: bool,
) -> Result<PbrtCamera> {
    let ps = &d.params;
    let c2w = d.camera_from_world.inverse();
    let Some(s) = state::similarity_scale(&c2w) else {
        return Err(d
            .loc
            .error("Camera: the camera transform has shear or non-uniform scale (not supported)"));
    };
    let lin = state::linear(&c2w);
    let (right, up, forward) = (lin.x_axis / s, lin.y_axis / s, lin.z_axis / s);
    let aspect = ps.float_opt("frameaspectratio")?;
    if aspect.is_some_and(|a| a <= 0.0) {
        return Err(d.loc.error("Camera: `frameaspectratio` must be > 0"));
    }
    let sw = ps.floats("screenwindow")?;
    let mut window = match sw.len() {
        0 => default_window(film, aspect),
        4 => [sw[0], sw[1], sw[2], sw[3]],
        n => {
            return Err(d
                .loc
                .error(format!("Camera: `screenwindow` takes 4 values, found {n}")))
        }
    };
    if !(window[1] > window[0] && window[3] > window[2]) {
        return Err(d
            .loc
            .error("Camera: `screenwindow` must have x0 < x1 and y0 < y1"));
    }
    let projection = if d.ty == "perspective" {
        let fov = ps.float("fov", 90.0)?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(d
                .loc
                .error(format!("Camera: `fov` must be in (0, 180), found {fov}")));
        }
        Projection::Perspective { fov_degrees: fov }
    } else {
        for w in &mut window {
            *w *= s;
        }
        Projection::Orthographic
    };
    let lens_radius = ps.float("lensradius", 0.0)?;
    let focal_distance = ps.float("focaldistance", 1e6)?;
    if !(lens_radius >= 0.0 && focal_distance > 0.0) {
        return Err(d
            .loc
            .error("Camera: need `lensradius` >= 0 and `focaldistance` > 0"));
    }
    if ps.float("shutteropen", 0.0)? != 0.0 || ps.float("shutterclose", 1.0)? != 1.0 {
        let m = format!("{}: Camera shutter times other than [0, 1] ignored", d.loc);
        if !lenient {
            return Err(d
                .loc
                .error("Camera: shutter times other than [0, 1] are not supported"));
        }
        warnings.push(m);
    }
    ps.finish(lenient, warnings)?;
    Ok(PbrtCamera {
        projection,
        screen_window: window,
        position: c2w.w_axis.truncate(),
        forward,
        up,
        right,
        mirrored: right.dot(forward.cross(up)) < 0.0,
        camera_to_world: c2w,
        lens_radius,
        focal_distance,
    })
}
