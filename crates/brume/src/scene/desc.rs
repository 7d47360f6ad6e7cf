//! The scene file format as serde types: a direct image of the TOML, before validation.
//! Every table rejects unknown keys; tagged enums use `type = "..."`. `docs/scene-format.md`
//! documents each key (type, default, range, units).

pub use crate::camera::CameraDesc;
pub use crate::light::LightDesc;
pub use crate::medium::{
    EmissionDesc, GridDesc, HeightFogDesc, HomogeneousDesc, MediumDesc, PbrtCloudDesc,
    RgbEmissionDesc, RgbGridDesc, VelocityDesc, VelocityUnits,
};
pub use crate::param::keyed;
use crate::param::{default_true, one, one_rgb, ones3, zero_rgb};
pub use crate::param::{exact_array, RgbDesc};
pub use crate::phase::PhaseDesc;
pub use crate::shape::ShapeDesc;
pub use crate::surface::SurfaceDesc;
use serde::de::Deserializer;
use serde::Deserialize;
use std::path::PathBuf;

/// The whole scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// Name of the scene; the default output is `NAME.exr`. Defaults to the file stem.
    pub name: Option<String>,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub integrator: IntegratorDesc,
    pub camera: CameraDesc,
    #[serde(default)]
    pub film: FilmDesc,
    #[serde(default)]
    pub background: BackgroundDesc,
    /// `[[medium]]` tables.
    #[serde(default, rename = "medium")]
    pub media: Vec<MediumDesc>,
    /// `[grids.NAME]` tables: named data sources, loaded only when a medium names them.
    #[serde(default)]
    pub grids: std::collections::BTreeMap<String, GridSourceDesc>,
    /// `[[light]]` tables.
    #[serde(default, rename = "light")]
    pub lights: Vec<LightDesc>,
    /// `[[surface]]` tables.
    #[serde(default, rename = "surface")]
    pub surfaces: Vec<SurfaceDesc>,
    /// `[volume]`: data for the visualisation integrators.
    pub volume: Option<VolumeDesc>,
    /// `[[animate]]` tables: keyframed values (evaluated per frame by
    /// [`crate::scene::SceneTemplate`] before the rest is read).
    #[serde(default)]
    pub animate: Vec<AnimateDesc>,
}

/// `[[animate]]`: one scene value keyframed over frames.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AnimateDesc {
    /// Key path of the value, e.g. `camera.position`, `light[0].direction`, `medium[0].scale`.
    pub key: String,
    /// `[[frame, value], ...]`, frames increasing; a value is a number or an array of numbers.
    #[serde(deserialize_with = "exact_array::pairs")]
    pub keys: Vec<(f64, AnimValue)>,
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// A keyframe's value: a number or an array of numbers (a vector, an RGB triple).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum AnimValue {
    Number(f64),
    Array(Vec<f64>),
}

/// How `[[animate]]` interpolates between keys (values are constant outside the keys).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    #[default]
    Linear,
    /// Catmull–Rom through the keys.
    Smooth,
}

/// `[render]`: sampling and output settings (CLI flags override them).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// 0 … 2⁶⁴−1: an integer (TOML integers stop at 2⁶³−1), or a string of decimal digits
    /// for any value (`"18446744073709551615"`).
    #[serde(default, deserialize_with = "seed")]
    pub seed: u64,
    /// Relative to the current folder (like `-o`); default `NAME.exr` in the current folder.
    pub output: Option<PathBuf>,
    /// Relative to the current folder (like `--preview`); no PNG preview by default, and none
    /// with `-o` unless `--preview` asks for one.
    pub preview: Option<PathBuf>,
    /// Memory budget for all grids and the film: bytes, or a string like `"512M"`, `"2G"`
    /// (`--max-memory` overrides). Default: the machine's RAM.
    pub max_memory: Option<SizeDesc>,
    /// The frames `brume render` renders when `--frames` is not given (same syntax, e.g.
    /// `"1-24"`); a still render of an animated scene shows the first.
    pub frames: Option<String>,
}

/// A size in bytes: an integer, or a string with a binary suffix (`"512M"`, `"2G"`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum SizeDesc {
    Bytes(u64),
    Text(String),
}

impl SizeDesc {
    /// The size in bytes, or what is wrong with it.
    pub fn bytes(&self) -> Result<u64, String> {
        match self {
            SizeDesc::Bytes(0) => Err("the budget must be more than 0 bytes".into()),
            SizeDesc::Bytes(b) => Ok(*b),
            SizeDesc::Text(t) => crate::grid::budget::parse_size(t),
        }
    }
}

fn default_spp() -> u32 {
    16
}

/// `render.seed`: a whole number 0 … 2⁶⁴−1, as a TOML integer (≥ 0) or a string of decimal
/// digits (the values beyond TOML's integers).
fn seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    struct Seed;
    const WANT: &str =
        "a whole number 0 … 18446744073709551615: an integer, or a string of digits for values \
         beyond 9223372036854775807";
    impl serde::de::Visitor<'_> for Seed {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(WANT)
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::custom(format!("must be ≥ 0, got {v} ({WANT})")))
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<u64, E> {
            if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
                return Err(E::custom(format!("`{v}` is not {WANT}")));
            }
            v.parse()
                .map_err(|_| E::custom(format!("{v} is beyond 18446744073709551615 ({WANT})")))
        }
    }
    d.deserialize_any(Seed)
}

impl Default for RenderDesc {
    fn default() -> Self {
        RenderDesc {
            spp: default_spp(),
            seed: 0,
            output: None,
            preview: None,
            max_memory: None,
            frames: None,
        }
    }
}

/// `[integrator]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorDesc {
    /// Emission and absorption only: closed form per homogeneous segment; ray marching for
    /// grid media and `[volume]` data (see `integrator::raymarch`).
    EmissionAbsorption {
        #[serde(default = "default_step")]
        step: f64,
        #[serde(default = "default_epsilon")]
        epsilon: f64,
        shading: Option<ShadingDesc>,
        #[serde(default)]
        shadows: bool,
    },
    /// The volumetric path tracer.
    Path {
        #[serde(default = "default_max_depth")]
        max_depth: u32,
        #[serde(default = "default_rr_depth")]
        rr_depth: u32,
        #[serde(default = "default_rr_threshold")]
        rr_threshold: f64,
        #[serde(default)]
        transmittance: crate::tracking::Estimator,
        #[serde(default = "default_true")]
        closed_form: bool,
        #[serde(default)]
        environment_nee: bool,
        #[serde(default)]
        guiding: bool,
        /// Off by default; `{ weight = 1, scale = 1 }`.
        gradient_shading: Option<GradientShadingDesc>,
    },
    /// First crossing of the `[volume]` grid with one of several isovalues, shaded.
    Isosurface {
        isovalues: Vec<IsovalueDesc>,
        shading: Option<ShadingDesc>,
        #[serde(default)]
        shadows: bool,
    },
    /// Line integral of the `[volume]` grid (a radiograph).
    Xray {
        #[serde(default, deserialize_with = "exact_array::window::option")]
        window: Option<[f64; 2]>,
        #[serde(default)]
        colormap: crate::transfer::Colormap,
        beer_lambert: Option<f64>,
    },
    /// Maximum intensity projection of the `[volume]` grid.
    Mip {
        #[serde(default, deserialize_with = "exact_array::window::option")]
        window: Option<[f64; 2]>,
        #[serde(default)]
        colormap: crate::transfer::Colormap,
    },
}

fn default_step() -> f64 {
    0.5
}

fn default_epsilon() -> f64 {
    1e-3
}

/// Blinn–Phong coefficients (`integrator.shading`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShadingDesc {
    #[serde(default = "default_ambient")]
    pub ambient: f64,
    #[serde(default = "default_diffuse")]
    pub diffuse: f64,
    #[serde(default = "default_specular")]
    pub specular: f64,
    #[serde(default = "default_shininess")]
    pub shininess: f64,
}

fn default_ambient() -> f64 {
    0.2
}

fn default_diffuse() -> f64 {
    0.8
}

fn default_specular() -> f64 {
    0.3
}

fn default_shininess() -> f64 {
    32.0
}

/// One isovalue of `integrator.isovalues`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IsovalueDesc {
    pub value: f64,
    #[serde(default = "one_rgb")]
    pub color: RgbDesc,
}

/// `[volume]`: the grid the visualisation integrators show, and its transfer function.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VolumeDesc {
    pub grid: String,
    pub transfer: Option<TransferDesc>,
}

/// `volume.transfer`: control points inline, a file, or a colour map with an opacity curve.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransferDesc {
    /// `[[value, r, g, b, opacity], ...]`.
    #[serde(default, deserialize_with = "exact_array::points::option_vec")]
    pub points: Option<Vec<[f64; 5]>>,
    /// A `.toml` or `.csv` file of points, relative to the scene file.
    pub file: Option<PathBuf>,
    pub colormap: Option<crate::transfer::Colormap>,
    /// `[lo, hi]` for `colormap`.
    #[serde(default, deserialize_with = "exact_array::range::option")]
    pub range: Option<[f64; 2]>,
    /// `[[value, opacity], ...]` for `colormap`.
    #[serde(default, deserialize_with = "exact_array::opacity::option_vec")]
    pub opacity: Option<Vec<[f64; 2]>>,
}

/// Gradient-normal shading settings of the path tracer.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GradientShadingDesc {
    #[serde(default = "one")]
    pub weight: f64,
    #[serde(default = "one")]
    pub scale: f64,
}

fn default_max_depth() -> u32 {
    128
}

fn default_rr_depth() -> u32 {
    3
}

fn default_rr_threshold() -> f64 {
    crate::integrator::PathTracer::default().rr_threshold
}

impl Default for IntegratorDesc {
    fn default() -> Self {
        IntegratorDesc::EmissionAbsorption {
            step: default_step(),
            epsilon: default_epsilon(),
            shading: None,
            shadows: false,
        }
    }
}

/// `[film]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    #[serde(
        default = "default_resolution",
        deserialize_with = "exact_array::resolution::deserialize"
    )]
    pub resolution: [u32; 2],
    /// Preview exposure in stops.
    #[serde(default)]
    pub exposure: f64,
    #[serde(default)]
    pub tonemap: crate::film::Tonemap,
}

fn default_resolution() -> [u32; 2] {
    [320, 240]
}

impl Default for FilmDesc {
    fn default() -> Self {
        FilmDesc {
            resolution: default_resolution(),
            exposure: 0.0,
            tonemap: Default::default(),
        }
    }
}

/// `[background]`: radiance seen by rays that leave the scene.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackgroundDesc {
    #[serde(default = "zero_rgb")]
    pub color: RgbDesc,
}

impl Default for BackgroundDesc {
    fn default() -> Self {
        BackgroundDesc { color: zero_rgb() }
    }
}

/// A named grid source. Every variant takes `sanitize` (default false): see
/// [`crate::grid::policy`].
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum GridSourceDesc {
    /// A field baked at a resolution over a world box.
    Procedural {
        field: crate::grid::procedural::Field,
        bake: crate::grid::procedural::Bake,
        /// Replace NaN, ±Inf and (where the use forbids them) negative values by 0.
        #[serde(default)]
        sanitize: bool,
        /// Placement in the world (after the file's own transform): see [`GridSourceDesc::placement`].
        #[serde(default)]
        up_axis: UpAxis,
        #[serde(default)]
        scale: ScaleDesc,
        /// Degrees about x, then y, then z (world axes).
        #[serde(default, deserialize_with = "exact_array::rotate::deserialize")]
        rotate: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
        translate: [f64; 3],
    },
    /// A raw scan: `file`, `dims`, `kind` (u8, u16, i16, f32), `endian`, `spacing`, `origin`.
    Raw {
        file: PathBuf,
        #[serde(deserialize_with = "exact_array::dims::deserialize")]
        dims: [usize; 3],
        kind: crate::grid::raw::ScalarKind,
        #[serde(default)]
        endian: crate::grid::raw::Endian,
        #[serde(
            default = "ones3",
            deserialize_with = "exact_array::spacing::deserialize"
        )]
        spacing: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::origin::deserialize")]
        origin: [f64; 3],
        #[serde(default)]
        header_bytes: u64,
        #[serde(default)]
        storage: crate::grid::Storage,
        #[serde(default)]
        sanitize: bool,
        /// Placement in the world (after the file's own transform): see [`GridSourceDesc::placement`].
        #[serde(default)]
        up_axis: UpAxis,
        #[serde(default)]
        scale: ScaleDesc,
        /// Degrees about x, then y, then z (world axes).
        #[serde(default, deserialize_with = "exact_array::rotate::deserialize")]
        rotate: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
        translate: [f64; 3],
    },
    /// An NRRD file (`.nrrd` or `.nhdr`).
    Nrrd {
        file: PathBuf,
        #[serde(default)]
        storage: crate::grid::Storage,
        #[serde(default)]
        sanitize: bool,
        /// Placement in the world (after the file's own transform): see [`GridSourceDesc::placement`].
        #[serde(default)]
        up_axis: UpAxis,
        #[serde(default)]
        scale: ScaleDesc,
        /// Degrees about x, then y, then z (world axes).
        #[serde(default, deserialize_with = "exact_array::rotate::deserialize")]
        rotate: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
        translate: [f64; 3],
    },
    /// An in-memory array (numpy from Python): `data` is its key in the
    /// [`crate::grid::array::Arrays`] given with the scene; `origin`, `spacing` as for `raw`.
    Array {
        data: crate::grid::array::ArrayRef,
        #[serde(default, deserialize_with = "exact_array::origin::deserialize")]
        origin: [f64; 3],
        #[serde(
            default = "ones3",
            deserialize_with = "exact_array::spacing::deserialize"
        )]
        spacing: [f64; 3],
        #[serde(default)]
        storage: crate::grid::Storage,
        #[serde(default)]
        sanitize: bool,
        /// Placement in the world (after `origin`, `spacing`): see [`GridSourceDesc::placement`].
        #[serde(default)]
        up_axis: UpAxis,
        #[serde(default)]
        scale: ScaleDesc,
        /// Degrees about x, then y, then z (world axes).
        #[serde(default, deserialize_with = "exact_array::rotate::deserialize")]
        rotate: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
        translate: [f64; 3],
    },
    /// A grid of an OpenVDB file (`grid` defaults to the table's name).
    Vdb {
        file: PathBuf,
        grid: Option<String>,
        #[serde(default)]
        storage: crate::grid::Storage,
        #[serde(default)]
        sanitize: bool,
        /// Placement in the world (after the file's own transform): see [`GridSourceDesc::placement`].
        #[serde(default)]
        up_axis: UpAxis,
        #[serde(default)]
        scale: ScaleDesc,
        /// Degrees about x, then y, then z (world axes).
        #[serde(default, deserialize_with = "exact_array::rotate::deserialize")]
        rotate: [f64; 3],
        #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
        translate: [f64; 3],
    },
}

impl GridSourceDesc {
    /// Where the grid goes in the world: `p_world = translate + R·(scale ⊙ U·p)` for a point
    /// `p` of the file's own world space, with `U` the `up_axis` conversion (`"z"`: a Z-up file,
    /// as Blender writes, turned Y-up: (x, y, z) ↦ (x, z, −y)) and `R` the rotation by
    /// `rotate[0]` degrees about x, then `rotate[1]` about y, then `rotate[2]` about z.
    /// Identity by default.
    pub fn placement(&self) -> Placement {
        let (GridSourceDesc::Procedural {
            up_axis,
            scale,
            rotate,
            translate,
            ..
        }
        | GridSourceDesc::Raw {
            up_axis,
            scale,
            rotate,
            translate,
            ..
        }
        | GridSourceDesc::Nrrd {
            up_axis,
            scale,
            rotate,
            translate,
            ..
        }
        | GridSourceDesc::Array {
            up_axis,
            scale,
            rotate,
            translate,
            ..
        }
        | GridSourceDesc::Vdb {
            up_axis,
            scale,
            rotate,
            translate,
            ..
        }) = self;
        Placement {
            up_axis: *up_axis,
            scale: scale.0,
            rotate: *rotate,
            translate: *translate,
        }
    }
}

/// A grid source's placement in the world (see [`GridSourceDesc::placement`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub up_axis: UpAxis,
    pub scale: [f64; 3],
    pub rotate: [f64; 3],
    pub translate: [f64; 3],
}

impl Placement {
    /// Whether it changes nothing.
    pub fn is_identity(&self) -> bool {
        self.up_axis == UpAxis::Y
            && self.scale == [1.0; 3]
            && self.rotate == [0.0; 3]
            && self.translate == [0.0; 3]
    }

    /// The world→world map.
    pub fn affine(&self) -> glam::DAffine3 {
        use glam::{DAffine3, DMat3, DVec3};
        let up = match self.up_axis {
            UpAxis::Y => DMat3::IDENTITY,
            // Columns: the images of x, y, z: x ↦ x, y ↦ −z, z ↦ y.
            UpAxis::Z => DMat3::from_cols(DVec3::X, -DVec3::Z, DVec3::Y),
        };
        let [rx, ry, rz] = self.rotate.map(f64::to_radians);
        let r =
            DMat3::from_rotation_z(rz) * DMat3::from_rotation_y(ry) * DMat3::from_rotation_x(rx);
        let s = DMat3::from_diagonal(DVec3::from_array(self.scale));
        DAffine3::from_mat3_translation(r * s * up, DVec3::from_array(self.translate))
    }
}

/// The up axis of a grid file: `"y"` (brume's convention, the default) or `"z"` (Blender).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum UpAxis {
    #[default]
    Y,
    Z,
}

/// A scale: one number (uniform) or `[sx, sy, sz]`; default 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleDesc(pub [f64; 3]);

impl Default for ScaleDesc {
    fn default() -> Self {
        ScaleDesc([1.0; 3])
    }
}

impl<'de> Deserialize<'de> for ScaleDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        RgbDesc::deserialize(d).map(|c| ScaleDesc(c.0))
    }
}
