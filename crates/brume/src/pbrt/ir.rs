//! The intermediate representation of a parsed pbrt-v4 scene: plain data, `f64`, world space,
//! every transform applied, every spectrum reduced to linear sRGB (see [`super::spectra`]),
//! every default filled in. Media are referred to by name (`None` = vacuum).

use crate::math::{Rgb, Vec3};
use glam::DMat4;
use std::path::PathBuf;

/// A whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct PbrtScene {
    pub camera: PbrtCamera,
    pub film: PbrtFilm,
    pub filter: PbrtFilter,
    /// `Sampler "…" "integer pixelsamples"` (pbrt-v4 default 16).
    pub spp: u32,
    /// `Integrator` `maxdepth` (pbrt-v4 default 5).
    pub max_depth: u32,
    /// The integrator named in the file (`"volpath"` when none is given).
    pub integrator: String,
    /// `volpath`'s `regularize` (default false).
    pub regularize: bool,
    pub lights: Vec<PbrtLight>,
    pub media: Vec<PbrtMedium>,
    pub shapes: Vec<PbrtShape>,
    /// The medium the camera sits in: the *outside* medium of the `MediumInterface` current at
    /// `Camera` (as pbrt-v4 records it).
    pub camera_medium: Option<String>,
    /// Everything accepted but not honoured, each with `file:line`.
    pub warnings: Vec<String>,
}

/// Projection of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// `fov_degrees` spans the screen window's `[-1, 1]` range, which by default is the
    /// *shorter* image axis.
    Perspective {
        fov_degrees: f64,
    },
    Orthographic,
}

/// The camera, in world space.
///
/// A raster position `(px, py)` (pixels, origin at the image's top-left corner, `py` down) of a
/// `width × height` film maps to screen coordinates
/// `sx = x0 + (x1 − x0)·px/width`, `sy = y1 − (y1 − y0)·py/height` with
/// `screen_window = [x0, x1, y0, y1]` (pbrt-v4 default: `[-a, a, -1, 1]` for aspect
/// `a = width/height ≥ 1`, else `[-1, 1, -1/a, 1/a]`). Then:
/// - perspective: direction `normalize(forward + (sx·t)·right + (sy·t)·up)`, `t = tan(fov/2)`,
///   from `position`;
/// - orthographic: origin `position + sx·right + sy·up`, direction `forward`.
///
/// `forward`, `up` and `right` are the world images of pbrt camera space's +z, +y and +x
/// (unit vectors; the camera-to-world transform must be a similarity, and for the orthographic
/// camera its uniform scale is folded into `screen_window`). Image +x is `right`, image "up"
/// (−py) is `up`.
///
/// pbrt's camera space is left-handed: for a plain `LookAt`, `right = up × forward`, the
/// *mirror image* of a right-handed camera's `forward × up`. `mirrored` is true exactly when
/// `right · (forward × up) < 0`; a right-handed renderer (brume) reproduces pbrt's image by
/// using `right` as given (or, equivalently, by flipping its own image horizontally when
/// `mirrored`). Scenes exported with a leading `Scale -1 1 1` have `mirrored == false`.
#[derive(Clone, Debug, PartialEq)]
pub struct PbrtCamera {
    pub projection: Projection,
    pub screen_window: [f64; 4],
    pub position: Vec3,
    pub forward: Vec3,
    pub up: Vec3,
    pub right: Vec3,
    pub mirrored: bool,
    /// Inverse of the CTM at `Camera` (pbrt's CTM there is world→camera).
    pub camera_to_world: DMat4,
    /// Thin-lens radius (scene units, default 0 = pinhole) and focal distance (default 1e6).
    pub lens_radius: f64,
    pub focal_distance: f64,
}

/// `Film "rgb"`.
#[derive(Clone, Debug, PartialEq)]
pub struct PbrtFilm {
    pub width: u32,
    pub height: u32,
    /// As written (pbrt-v4 default `pbrt.exr`), not resolved: it is an output name.
    pub filename: String,
    /// `maxcomponentvalue` (default infinite): sample RGB is scaled down so that its largest
    /// component is at most this.
    pub max_component_value: f64,
}

/// The pixel reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PbrtFilter {
    /// `PixelFilter "box"` with its radii (default 0.5, 0.5 pixels).
    Box { radius: [f64; 2] },
    /// No `PixelFilter` directive: pbrt-v4 would use its default Gaussian (radius 1.5,
    /// sigma 0.5); a warning is recorded.
    DefaultGaussian,
}

/// A light source (world space). Radiance / intensity values already include `scale` and the
/// `power` / `illuminance` renormalisation.
#[derive(Clone, Debug, PartialEq)]
pub enum PbrtLight {
    /// Parallel light arriving *from* `direction` (unit vector towards the light) with
    /// radiance `radiance` (irradiance on a perpendicular patch).
    Distant { direction: Vec3, radiance: Rgb },
    /// Isotropic point light: intensity (W/sr-like) at `position`.
    Point {
        position: Vec3,
        intensity: Rgb,
        medium: Option<String>,
    },
    /// Spot light: full intensity inside `cos_falloff_start`, smoothstep falloff to zero at
    /// `cos_falloff_end` (pbrt-v4: `smoothstep(cosθ, cos_end, cos_start)`), around the unit
    /// `axis`.
    Spot {
        position: Vec3,
        axis: Vec3,
        intensity: Rgb,
        cos_falloff_start: f64,
        cos_falloff_end: f64,
        medium: Option<String>,
    },
    /// Constant environment radiance from every direction.
    InfiniteUniform { radiance: Rgb },
    /// Environment map. pbrt-v4 reads *square, equal-area octahedral* images
    /// (`EqualAreaSquareToSphere`), in light space (`light_to_world`, the CTM at the directive)
    /// with the image centre at +z; the pixel RGB times `scale` is the radiance. When
    /// `illuminance` is given the radiance is further multiplied by `E_v / k_e` with `k_e` the
    /// image's illuminance on an upward-facing (light-space +z) patch: that needs the image, so
    /// it is left to the consumer. `location` is the directive's `file:line`.
    InfiniteImage {
        filename: PathBuf,
        scale: f64,
        illuminance: Option<f64>,
        location: String,
        light_to_world: DMat4,
    },
}

/// Per-voxel or constant emission scale (`Lescale`) of a uniform grid.
#[derive(Clone, Debug, PartialEq)]
pub enum LeScale {
    Constant(f64),
    /// nx·ny·nz values, same layout as the density.
    Grid(Vec<f32>),
}

/// Grid layout shared by the grid media: `nx·ny·nz` values, x fastest
/// (`index = x + nx·(y + ny·z)`), as pbrt-v4's `SampledGrid`: trilinear interpolation over the
/// box `[p0, p1]` in medium space with sample `i` at normalised coordinate `(i + 0.5)/n`.
#[derive(Clone, Debug, PartialEq)]
pub struct GridDims {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    pub p0: Vec3,
    pub p1: Vec3,
}

/// What kind of medium, with its parameters (medium space).
#[derive(Clone, Debug, PartialEq)]
pub enum PbrtMediumKind {
    /// σ_a and σ_s are per unit length *before* `scale` (σ = scale·value); `le` is the final
    /// emitted radiance (`Lescale` × photometrically normalised `Le`, zero when absent).
    Homogeneous {
        sigma_a: Rgb,
        sigma_s: Rgb,
        scale: f64,
        g: f64,
        le: Rgb,
    },
    /// σ(p) = scale · σ · density(p). Emission: `le · le_scale(p)` where `le` is the
    /// photometrically normalised `Le` colour; or, with a temperature grid,
    /// `le_scale(p) · BlackbodySpectrum((T(p) − temperature_offset) · temperature_scale)`
    /// (peak-normalised Planck, not photometrically normalised; pbrt-v4 emits nothing where
    /// that temperature is ≤ 100 K). `temperature_offset` defaults to `temperaturecutoff`,
    /// itself 0.
    UniformGrid {
        dims: GridDims,
        density: Vec<f32>,
        sigma_a: Rgb,
        sigma_s: Rgb,
        scale: f64,
        g: f64,
        le: Rgb,
        le_scale: LeScale,
        temperature: Option<Vec<f32>>,
        temperature_offset: f64,
        temperature_scale: f64,
    },
    /// Per-voxel RGB σ_a / σ_s (each optional; pbrt-v4 uses 1 where absent) and Le
    /// (`RGBIlluminantSpectrum`, scaled by `le_scale` *without* photometric normalisation in
    /// pbrt-v4).
    RgbGrid {
        dims: GridDims,
        sigma_a: Option<Vec<[f32; 3]>>,
        sigma_s: Option<Vec<[f32; 3]>>,
        le: Option<Vec<[f32; 3]>>,
        le_scale: f64,
        scale: f64,
        g: f64,
    },
    /// pbrt-v4's procedural cloud (`CloudMedium`), in the box `[p0, p1]`.
    Cloud {
        p0: Vec3,
        p1: Vec3,
        density: f64,
        wispiness: f64,
        frequency: f64,
        sigma_a: Rgb,
        sigma_s: Rgb,
        scale: f64,
        g: f64,
    },
    /// A NanoVDB file, recorded only.
    NanoVdb {
        filename: PathBuf,
        sigma_a: Rgb,
        sigma_s: Rgb,
        scale: f64,
        g: f64,
        le_scale: f64,
        temperature_offset: f64,
        temperature_scale: f64,
    },
}

/// A named medium.
#[derive(Clone, Debug, PartialEq)]
pub struct PbrtMedium {
    pub name: String,
    /// The CTM at `MakeNamedMedium`.
    pub medium_to_world: DMat4,
    pub kind: PbrtMediumKind,
    /// `file:line` of the definition.
    pub location: String,
}

/// A surface's material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PbrtMaterial {
    /// `"interface"`: the surface only separates media; rays pass straight through.
    Interface,
    /// Lambertian reflector with the given albedo (pbrt-v4 default material: 0.5).
    Diffuse(Rgb),
}

/// World-space geometry. Orientation is baked in: the surface normal pbrt-v4 would use (after
/// `ReverseOrientation`, handedness-swapping transforms and shading normals `N`) is
/// `(p1 − p0) × (p2 − p0)` for a triangle, `(p10 − p00) × (p01 − p00)` for a bilinear patch
/// given as `[p00, p10, p01, p11]`, and outward for a sphere unless `inward_normal`.
/// The medium interface's `inside` is on the side opposite that normal, `outside` on its side.
#[derive(Clone, Debug, PartialEq)]
pub enum PbrtGeometry {
    Sphere {
        center: Vec3,
        radius: f64,
        inward_normal: bool,
    },
    Triangles(Vec<[Vec3; 3]>),
    /// Bilinear patches `[p00, p10, p01, p11]`.
    Quads(Vec<[Vec3; 4]>),
}

/// A shape with its attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct PbrtShape {
    pub geometry: PbrtGeometry,
    pub material: PbrtMaterial,
    pub inside: Option<String>,
    pub outside: Option<String>,
    /// `file:line` of the `Shape` directive.
    pub location: String,
}
