//! Motion blur in a scene: the camera shutter, the camera over the shutter, and the motion of
//! grid media (velocity grids, keyframed placement). The lookup, its bias and the conservative
//! majorants are in [`crate::grid::velocity`].
//!
//! Each camera sample draws a time `t` in `[open, close]` (frames, relative to the frame being
//! rendered; stratified over a pixel's samples, from a stream of its own so that a shutter adds
//! no change to the other random numbers). Keyframed values (`[[animate]]`) are evaluated at
//! nine times across the shutter and interpolated linearly between them: the camera (its rays'
//! origins and directions), each grid medium's density placement (`translate`, `rotate`,
//! `scale`, `up_axis`), and [`ShutterValues`]: lights, the coefficients of grid, homogeneous
//! and height-fog media (density `scale`, σa, σs, emission numbers) and the background.
//! Those are set once per camera sample, before tracing, on the render worker's own copy of
//! the scene ([`SampleScene`]); a scene whose values do not change within the shutter has
//! none, and renders the built scene itself. A grid medium's majorants are its range
//! hierarchy's density bounds times its σ of the moment, so they bound every time; the
//! medium is built with σa, σs at their largest over the shutter so that anything derived
//! from them at build time bounds every time too. Values that cannot change within the
//! shutter (integer keys, grid sources, `velocity_scale`, phase functions, surfaces, …; see
//! `docs/scene-format.md`) take the frame's value.
//!
//! Parameters:
//! - `[camera] shutter` (`[open, close]`, frames, `open ≤ close`, default none: no motion
//!   blur), on perspective and orthographic cameras. A centred 180° shutter is `[-0.25, 0.25]`.
//! - `[camera] fps` (f64 > 0, default 24): frames per second, for velocities per second.
//! - `[[medium]] velocity` (grid media, default none): `"NAME"`, a `[grids.NAME]` VDB table
//!   whose grid holds vectors (class `staggered` is read as Blender's MAC grid), or — when the
//!   file has no such grid — its split grids `NAME.x`, `NAME.y`, `NAME.z` (Houdini); or
//!   `["vx", "vy", "vz"]`, three scalar grid tables of any type. Vectors are in the file's
//!   world directions; the velocity table's placement turns them.
//! - `velocity_scale` (f64, finite, default 1): multiplies the velocity.
//! - `velocity_units` (`"second"`, the default, or `"frame"`).
//!
//! ```toml
//! [camera]
//! type = "perspective"
//! position = [0, 1, 6]
//! look_at = [0, 1, 0]
//! shutter = [-0.25, 0.25]
//! fps = 24
//! [grids.density]
//! type = "vdb"
//! file = "plume.####.vdb"
//! [grids.vel]
//! type = "vdb"
//! file = "plume.####.vdb"
//! [[medium]]
//! type = "grid"
//! density = "density"
//! velocity = "vel"
//! ```

use super::build::{resolve, GridLoader};
use super::desc::{
    CameraDesc, EmissionDesc, GridDesc, GridSourceDesc, HeightFogDesc, HomogeneousDesc, LightDesc,
    MediumDesc, PbrtCloudDesc, RgbDesc, RgbGridDesc, SceneDesc, VelocityDesc, VelocityUnits,
};
use super::Scene;
use crate::camera::Camera;
use crate::grid::budget::MemoryBudget;
use crate::grid::policy::{Loaded, Requirement, ValuePolicy};
use crate::grid::velocity::{dilate, Motion, Velocity};
use crate::grid::Grid;
use crate::light::Light;
use crate::math::Ray;
use crate::math::Rgb;
use crate::medium::GridEmission;
use crate::medium::Medium;
use crate::param::{lerp, lerp3};
use crate::{Error, Result};
use glam::DMat3;
use std::path::Path;
use std::sync::Arc;

/// Keyframed values are evaluated at this many times across the shutter.
pub const SHUTTER_STEPS: usize = 9;

/// The camera shutter of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Shutter {
    pub open: f64,
    pub close: f64,
    /// The camera at increasing shutter times; one entry when it does not move.
    pub cameras: Vec<(f64, Camera)>,
    /// Keyframed lights, media coefficients and background within the shutter; `None` when
    /// none of them changes (the scene is then rendered as built, with no per-sample work).
    pub values: Option<Arc<ShutterValues>>,
}

/// The keyframed values (other than placement and the camera) that change within the shutter,
/// tabulated at the shutter times; each camera sample sees them interpolated linearly at its
/// time (see [`ShutterValues::apply`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ShutterValues {
    times: Vec<f64>,
    /// Directional, point and spot lights (rebuilt from the interpolated description) and
    /// environment lights (their radiance): `(light index, the description at each time)`.
    lights: Vec<(usize, Vec<LightDesc>)>,
    /// `(medium index, its coefficients at each time)`.
    media: Vec<(usize, Vec<MediumValues>)>,
    /// The background colour at each time, when it changes.
    background: Option<Vec<[f64; 3]>>,
}

/// The numbers of a medium that may change within the shutter.
#[derive(Clone, Copy, Debug, PartialEq)]
enum MediumValues {
    /// σa, σs (times `scale`) and the emission's numbers: constant radiance or grid scale (RGB),
    /// or blackbody `[scale, offset, temperature_scale, cutoff]` (first four of the six).
    Grid {
        sigma_a: [f64; 3],
        sigma_s: [f64; 3],
        emission: [f64; 4],
    },
    Homogeneous {
        sigma_a: [f64; 3],
        sigma_s: [f64; 3],
        emission: [f64; 3],
    },
    /// `[density, falloff, ground]`, σa, σs.
    HeightFog {
        shape: [f64; 3],
        sigma_a: [f64; 3],
        sigma_s: [f64; 3],
    },
}

fn mul3(a: [f64; 3], k: f64) -> [f64; 3] {
    a.map(|x| x * k)
}

impl MediumValues {
    /// The values of a medium description (`None` for kinds whose values cannot change within
    /// the shutter: `rgb_grid`, `pbrt_cloud`).
    fn of(m: &MediumDesc) -> Option<MediumValues> {
        Some(match m {
            MediumDesc::Grid(GridDesc {
                sigma_a,
                sigma_s,
                scale,
                emission,
                ..
            }) => MediumValues::Grid {
                sigma_a: mul3(sigma_a.0, *scale),
                sigma_s: mul3(sigma_s.0, *scale),
                emission: match emission {
                    None => [0.0; 4],
                    Some(EmissionDesc::Constant { radiance: c })
                    | Some(EmissionDesc::Grid { scale: c, .. }) => [c.0[0], c.0[1], c.0[2], 0.0],
                    Some(EmissionDesc::Blackbody {
                        scale,
                        offset,
                        temperature_scale,
                        cutoff,
                        ..
                    }) => [*scale, *offset, *temperature_scale, *cutoff],
                },
            },
            MediumDesc::Homogeneous(HomogeneousDesc {
                sigma_a,
                sigma_s,
                emission,
                ..
            }) => MediumValues::Homogeneous {
                sigma_a: sigma_a.0,
                sigma_s: sigma_s.0,
                emission: emission.0,
            },
            MediumDesc::HeightFog(HeightFogDesc {
                density,
                falloff,
                ground,
                sigma_a,
                sigma_s,
                ..
            }) => MediumValues::HeightFog {
                shape: [*density, *falloff, *ground],
                sigma_a: sigma_a.0,
                sigma_s: sigma_s.0,
            },
            MediumDesc::RgbGrid(RgbGridDesc { .. })
            | MediumDesc::PbrtCloud(PbrtCloudDesc { .. }) => return None,
        })
    }

    fn lerp(a: &MediumValues, b: &MediumValues, f: f64) -> MediumValues {
        match (a, b) {
            (
                MediumValues::Grid {
                    sigma_a: a0,
                    sigma_s: a1,
                    emission: a2,
                },
                MediumValues::Grid {
                    sigma_a: b0,
                    sigma_s: b1,
                    emission: b2,
                },
            ) => MediumValues::Grid {
                sigma_a: lerp3(*a0, *b0, f),
                sigma_s: lerp3(*a1, *b1, f),
                emission: std::array::from_fn(|i| lerp(a2[i], b2[i], f)),
            },
            (
                MediumValues::Homogeneous {
                    sigma_a: a0,
                    sigma_s: a1,
                    emission: a2,
                },
                MediumValues::Homogeneous {
                    sigma_a: b0,
                    sigma_s: b1,
                    emission: b2,
                },
            ) => MediumValues::Homogeneous {
                sigma_a: lerp3(*a0, *b0, f),
                sigma_s: lerp3(*a1, *b1, f),
                emission: lerp3(*a2, *b2, f),
            },
            (
                MediumValues::HeightFog {
                    shape: a0,
                    sigma_a: a1,
                    sigma_s: a2,
                },
                MediumValues::HeightFog {
                    shape: b0,
                    sigma_a: b1,
                    sigma_s: b2,
                },
            ) => MediumValues::HeightFog {
                shape: lerp3(*a0, *b0, f),
                sigma_a: lerp3(*a1, *b1, f),
                sigma_s: lerp3(*a2, *b2, f),
            },
            // A medium's kind is a string, never keyframed: both ends have the same kind.
            _ => *a,
        }
    }

    /// Write these values into `m` (the medium they were taken from).
    fn write(&self, m: &mut Medium) {
        match (self, m) {
            (
                MediumValues::Grid {
                    sigma_a,
                    sigma_s,
                    emission,
                },
                Medium::Grid(g),
            ) => {
                g.sigma_a = Rgb::from_array(*sigma_a);
                g.sigma_s = Rgb::from_array(*sigma_s);
                match &mut g.emission {
                    GridEmission::None => {}
                    GridEmission::Constant(c) | GridEmission::Grid { scale: c, .. } => {
                        *c = Rgb::new(emission[0], emission[1], emission[2])
                    }
                    GridEmission::Blackbody {
                        scale,
                        offset,
                        temperature_scale,
                        cutoff,
                        ..
                    } => {
                        [*scale, *offset, *temperature_scale, *cutoff] = *emission;
                    }
                }
            }
            (
                MediumValues::Homogeneous {
                    sigma_a,
                    sigma_s,
                    emission,
                },
                Medium::Homogeneous(h),
            ) => {
                h.coeffs.sigma_a = Rgb::from_array(*sigma_a);
                h.coeffs.sigma_s = Rgb::from_array(*sigma_s);
                h.coeffs.emission = Rgb::from_array(*emission);
            }
            (
                MediumValues::HeightFog {
                    shape,
                    sigma_a,
                    sigma_s,
                },
                Medium::HeightFog(h),
            ) => {
                [h.density, h.falloff, h.ground] = *shape;
                h.sigma_a = Rgb::from_array(*sigma_a);
                h.sigma_s = Rgb::from_array(*sigma_s);
            }
            _ => {}
        }
    }
}

impl ShutterValues {
    /// The values that change over `at_times` (the scene at the tabulated shutter times);
    /// `None` when nothing does.
    fn new(d: &SceneDesc, at_times: &[(f64, SceneDesc)]) -> Option<ShutterValues> {
        if at_times.len() < 2 {
            return None;
        }
        let mut lights = Vec::new();
        for (i, l) in d.lights.iter().enumerate() {
            let table: Vec<LightDesc> = at_times
                .iter()
                .map(|(_, dt)| dt.lights.get(i).cloned().unwrap_or_else(|| l.clone()))
                .collect();
            if table.iter().any(|x| x != &table[0]) {
                lights.push((i, table));
            }
        }
        let mut media = Vec::new();
        for (i, m) in d.media.iter().enumerate() {
            let Some(here) = MediumValues::of(m) else {
                continue;
            };
            let table: Vec<MediumValues> = at_times
                .iter()
                .map(|(_, dt)| dt.media.get(i).and_then(MediumValues::of).unwrap_or(here))
                .collect();
            if table.iter().any(|x| x != &table[0]) {
                media.push((i, table));
            }
        }
        let colours: Vec<[f64; 3]> = at_times
            .iter()
            .map(|(_, dt)| dt.background.color.0)
            .collect();
        let background = colours.iter().any(|c| c != &colours[0]).then_some(colours);
        if lights.is_empty() && media.is_empty() && background.is_none() {
            return None;
        }
        Some(ShutterValues {
            times: at_times.iter().map(|(t, _)| *t).collect(),
            lights,
            media,
            background,
        })
    }

    /// The neighbouring tabulated entries of time `t` and the weight of the second.
    #[inline]
    fn at(&self, t: f64) -> (usize, usize, f64) {
        let n = self.times.len();
        let i = self.times.partition_point(|ti| *ti <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let f = if t1 > t0 {
            ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (i - 1, i, f)
    }

    /// Set `scene`'s changing values to their values at shutter time `t` (linear between the
    /// tabulated times). `scene` is a copy of the built scene: grid media keep their ranges,
    /// which hold density bounds that the medium scales by its σ of the moment, so majorants
    /// stay exact bounds at every time.
    pub fn apply(&self, t: f64, scene: &mut Scene) {
        let (a, b, f) = self.at(t);
        for (i, table) in &self.lights {
            let desc = table[a].lerp(&table[b], f);
            let Some(light) = scene.lights.get_mut(*i) else {
                continue;
            };
            match (light, &desc) {
                (Light::Environment(e), LightDesc::Environment(env)) => {
                    e.radiance = Rgb::from(env.radiance)
                }
                (light, desc) => {
                    if let Some(l) = desc.build_analytic() {
                        *light = l;
                    }
                }
            }
        }
        for (i, table) in &self.media {
            if let Some(m) = scene.media.get_mut(*i) {
                MediumValues::lerp(&table[a], &table[b], f).write(m);
            }
        }
        if let Some(c) = &self.background {
            scene.background = Rgb::from_array(lerp3(c[a], c[b], f));
        }
    }

    /// Make the media built from `media` (the frame's descriptions) bound every time of the
    /// shutter: σa and σs (and a height fog's density) the largest over the tabulated times,
    /// per channel, so whatever the build derives from them (majorant levels, step checks)
    /// holds at any time. Rendering sets each sample's own values ([`ShutterValues::apply`]).
    fn widen(&self, media: &mut [MediumDesc]) {
        let max3 = |a: &mut RgbDesc, b: [f64; 3]| {
            for (x, y) in a.0.iter_mut().zip(b) {
                *x = x.max(y);
            }
        };
        for (i, table) in &self.media {
            let Some(m) = media.get_mut(*i) else { continue };
            for v in table {
                match (&mut *m, v) {
                    (
                        MediumDesc::Grid(GridDesc {
                            sigma_a: a,
                            sigma_s: s,
                            scale,
                            ..
                        }),
                        MediumValues::Grid {
                            sigma_a, sigma_s, ..
                        },
                    ) => {
                        // σ·scale is what the medium holds.
                        *a = RgbDesc(mul3(a.0, *scale));
                        *s = RgbDesc(mul3(s.0, *scale));
                        *scale = 1.0;
                        max3(a, *sigma_a);
                        max3(s, *sigma_s);
                    }
                    (
                        MediumDesc::Homogeneous(HomogeneousDesc {
                            sigma_a: a,
                            sigma_s: s,
                            ..
                        }),
                        MediumValues::Homogeneous {
                            sigma_a, sigma_s, ..
                        },
                    ) => {
                        max3(a, *sigma_a);
                        max3(s, *sigma_s);
                    }
                    (
                        MediumDesc::HeightFog(HeightFogDesc {
                            density,
                            sigma_a: a,
                            sigma_s: s,
                            ..
                        }),
                        MediumValues::HeightFog {
                            shape,
                            sigma_a,
                            sigma_s,
                        },
                    ) => {
                        *density = density.max(shape[0]);
                        max3(a, *sigma_a);
                        max3(s, *sigma_s);
                    }
                    _ => {}
                }
            }
        }
    }
}

/// Scratch for one worker's camera samples: a copy of the scene whose changing values are set
/// to each sample's shutter time. Made lazily: a scene without such values never copies.
#[derive(Default)]
pub struct SampleScene(Option<Scene>);

impl SampleScene {
    /// The scene a camera sample at shutter time `t` sees: `base` itself, or this worker's
    /// copy with [`ShutterValues`] applied at `t`.
    #[inline]
    pub fn at<'a>(&'a mut self, base: &'a Scene, t: f64) -> &'a Scene {
        let Some(values) = base.shutter.as_ref().and_then(|s| s.values.as_ref()) else {
            return base;
        };
        // A copy of another scene (the scratch reused across scenes) is replaced.
        let mine = |s: &Scene| {
            s.shutter
                .as_ref()
                .and_then(|sh| sh.values.as_ref())
                .is_some_and(|v| Arc::ptr_eq(v, values))
        };
        if !self.0.as_ref().is_some_and(mine) {
            self.0 = Some(base.clone());
        }
        let s = self.0.as_mut().expect("set above");
        values.apply(t, s);
        s
    }
}

impl Shutter {
    /// The shutter time at `u ∈ [0, 1)`.
    #[inline]
    pub fn time(&self, u: f64) -> f64 {
        self.open + (self.close - self.open) * u
    }

    /// The camera ray through film position `(fx, fy)` at shutter time `t`: the cameras at the
    /// neighbouring tabulated times, origins and directions interpolated linearly.
    #[inline]
    pub fn ray(&self, t: f64, fx: f64, fy: f64, width: u32, height: u32) -> Ray {
        let c = &self.cameras;
        if c.len() == 1 {
            return c[0].1.ray(fx, fy, width, height);
        }
        let i = c.partition_point(|(ti, _)| *ti <= t).clamp(1, c.len() - 1);
        let ((t0, a), (t1, b)) = (&c[i - 1], &c[i]);
        let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (ra, rb) = (a.ray(fx, fy, width, height), b.ray(fx, fy, width, height));
        Ray::new(ra.o.lerp(rb.o, f), ra.d.lerp(rb.d, f))
    }
}

/// The shutter and fps of a camera description (`None` without a shutter).
pub fn shutter_of(c: &CameraDesc) -> Option<([f64; 2], f64)> {
    match c {
        CameraDesc::Perspective { shutter, fps, .. }
        | CameraDesc::Orthographic { shutter, fps, .. } => shutter.map(|s| (s, *fps)),
        CameraDesc::RadianceMeter { .. } | CameraDesc::IrradianceMeter { .. } => None,
    }
}

/// The shutter times at which keyframed values are tabulated.
pub fn shutter_times(s: [f64; 2]) -> Vec<f64> {
    if s[0] == s[1] {
        return vec![s[0]];
    }
    (0..SHUTTER_STEPS)
        .map(|i| s[0] + (s[1] - s[0]) * i as f64 / (SHUTTER_STEPS - 1) as f64)
        .collect()
}

/// Set up motion blur: the shutter (with the camera over it, from `at_times`, the scene at the
/// tabulated shutter times — empty when nothing is keyframed) and, for each grid medium that
/// moves, its [`Motion`] and dilated majorants.
pub(crate) fn attach(
    d: &SceneDesc,
    at_times: &[(f64, SceneDesc)],
    camera: &Camera,
    media: &mut [Medium],
    loader: &mut GridLoader,
    file: &Path,
) -> Result<Option<Shutter>> {
    let Some(([open, close], fps)) = shutter_of(&d.camera) else {
        return Ok(None);
    };
    let mut cameras = vec![(open, *camera)];
    if !at_times.is_empty() {
        let table = at_times
            .iter()
            .map(|(t, dt)| Ok((*t, dt.camera.build(file)?)))
            .collect::<Result<Vec<_>>>()?;
        if table.iter().any(|(_, c)| c != camera) {
            cameras = table;
        }
    }
    for (i, m) in d.media.iter().enumerate() {
        let MediumDesc::Grid(GridDesc {
            density,
            velocity,
            velocity_scale,
            velocity_units,
            majorant,
            ..
        }) = m
        else {
            continue;
        };
        let velocity = match velocity {
            None => None,
            Some(v) => Some(load_velocity(d, i, v, loader, file)?),
        };
        let per_frame = match velocity_units {
            VelocityUnits::Second => velocity_scale / fps,
            VelocityUnits::Frame => *velocity_scale,
        };
        let place = |desc: &SceneDesc| desc.grids.get(density).map(|g| g.placement().affine());
        let here = place(d);
        let mut transforms = Vec::new();
        if at_times.iter().any(|(_, dt)| place(dt) != here) {
            if let Some(p) = here {
                for (t, dt) in at_times {
                    let pt = place(dt).unwrap_or(p);
                    transforms.push((*t, p * pt.inverse()));
                }
            }
        }
        let motion = Motion {
            velocity,
            per_frame,
            transforms,
        };
        let Medium::Grid(g) = &mut media[i] else {
            continue;
        };
        let bound = motion.displacement_bound([open, close], &g.density.world_bbox());
        if Motion::is_still(bound) || !bound.is_finite() {
            if !bound.is_finite() {
                return Err(Error::Scene {
                    file: file.to_path_buf(),
                    line: None,
                    key: format!("medium[{i}].velocity"),
                    message: "the velocity is not finite".into(),
                });
            }
            continue;
        }
        let Some(dilated) = dilate(&g.density, bound) else {
            return Err(Error::Scene {
                file: file.to_path_buf(),
                line: None,
                key: format!("medium[{i}].velocity_scale"),
                message: format!(
                    "the density moves by up to {:.3e} voxels over the shutter, too far to bound \
                     its majorant (lower velocity_scale or the shutter)",
                    crate::grid::velocity::index_displacement(&g.density, bound)
                ),
            });
        };
        *g = g.clone().with_motion(motion, &dilated, *majorant);
    }
    Ok(Some(Shutter {
        open,
        close,
        cameras,
        values: None,
    }))
}

/// With a shutter: the keyframed values that change within it (lights, medium coefficients,
/// background; see [`ShutterValues`]); the media descriptions of `d` are widened to bound every
/// time of the shutter before the media are built from them.
pub(crate) fn shutter_values(
    d: &mut SceneDesc,
    at_times: &[(f64, SceneDesc)],
) -> Option<Arc<ShutterValues>> {
    shutter_of(&d.camera)?;
    let v = ShutterValues::new(d, at_times)?;
    v.widen(&mut d.media);
    Some(Arc::new(v))
}

/// The velocity of medium `i`: three component grids and the map to world directions. Every
/// component goes through the build's [`GridLoader`]: the memory budget and the sequence's grid
/// cache (a velocity file without a frame pattern is read once for the whole sequence).
fn load_velocity(
    d: &SceneDesc,
    i: usize,
    v: &VelocityDesc,
    loader: &mut GridLoader,
    file: &Path,
) -> Result<Velocity> {
    let key = format!("medium[{i}].velocity");
    let linear = |name: &str| {
        d.grids
            .get(name)
            .map_or(DMat3::IDENTITY, |g| g.placement().affine().matrix3)
    };
    match v {
        VelocityDesc::Split(names) => {
            let mut comps = Vec::with_capacity(3);
            for (c, n) in names.iter().enumerate() {
                comps.push(loader.get(n, format!("{key}[{c}]"))?);
            }
            let components: [Arc<Grid>; 3] = comps.try_into().expect("three components");
            Ok(Velocity {
                components,
                linear: linear(&names[0]),
            })
        }
        VelocityDesc::One(name) => {
            let components = loader.components(name, &key, |src, sanitize_all, budget| {
                read_vdb_velocity(name, src, &key, file, sanitize_all, budget)
            })?;
            Ok(Velocity {
                components,
                linear: linear(name),
            })
        }
    }
}

/// Read the vector grid of the VDB table `name` (a Vec3 grid, Blender's staggered one, or
/// Houdini's split `NAME.x`, `NAME.y`, `NAME.z`) as three placed scalar grids, each checked
/// against `budget` before it is built.
fn read_vdb_velocity(
    name: &str,
    src: &GridSourceDesc,
    key: &str,
    file: &Path,
    sanitize_all: bool,
    budget: &mut MemoryBudget,
) -> Result<[Loaded; 3]> {
    let err = |message: String| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: key.to_string(),
        message,
    };
    let GridSourceDesc::Vdb {
        file: f,
        grid,
        storage,
        sanitize,
        ..
    } = src
    else {
        return Err(err(format!(
            "`{name}` is not a VDB grid holding vectors; give three scalar component \
             grids instead: velocity = [\"vx\", \"vy\", \"vz\"]"
        )));
    };
    let path = resolve(file, f);
    let mut vf = crate::vdb::VdbFile::open(&path)?;
    let gname = grid.as_deref().unwrap_or(name);
    let has = |n: &str| vf.grids().iter().any(|g| g.name == n);
    let policy = ValuePolicy::new(Requirement::Finite, *sanitize || sanitize_all);
    let purpose = "velocity";
    let mut comps: Vec<Loaded> = Vec::with_capacity(3);
    if has(gname) {
        vf.set_memory_budget(budget.remaining());
        let g = vf.read_grid(gname)?;
        if !matches!(
            g.value_type,
            crate::vdb::ValueType::Vec3s | crate::vdb::ValueType::Vec3d
        ) {
            return Err(err(format!(
                "grid `{gname}` of {} holds scalars, not vectors; name three component \
                 grids: velocity = [\"vx\", \"vy\", \"vz\"]",
                path.display()
            )));
        }
        let staggered = g.class == "staggered";
        for c in 0..3 {
            let mut comp = crate::vdb::to_grid_checked(
                &g,
                crate::vdb::Component::Axis(c),
                *storage,
                &path,
                policy,
                purpose,
                budget,
            )?;
            if staggered {
                Velocity::offset_component(&mut comp.grid, Velocity::staggered_offset(c))?;
            }
            comps.push(comp);
        }
    } else if ["x", "y", "z"].iter().all(|a| has(&format!("{gname}.{a}"))) {
        for a in ["x", "y", "z"] {
            let n = format!("{gname}.{a}");
            vf.set_memory_budget(budget.remaining());
            let g = vf.read_grid(&n)?;
            comps.push(crate::vdb::to_grid_checked(
                &g,
                crate::vdb::Component::Scalar,
                *storage,
                &path,
                policy,
                purpose,
                budget,
            )?);
        }
    } else {
        return Err(err(format!(
            "{} has no grid `{gname}` nor `{gname}.x`, `{gname}.y`, `{gname}.z`",
            path.display()
        )));
    }
    let place = src.placement();
    if !place.is_identity() {
        for l in &mut comps {
            l.grid.place(place.affine())?;
        }
    }
    comps
        .try_into()
        .map_err(|_| err("expected three velocity components".into()))
}
