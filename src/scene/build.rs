//! Building the immutable scene from a validated description.

use super::desc::*;
use super::Scene;
use crate::camera::{Camera, LookAt, Orthographic, Perspective};
use crate::film::ToneSettings;
use crate::grid::Grid;
use crate::integrator::{EmissionAbsorption, Integrator, PathTracer};
use crate::light::environment::EnvMap;
use crate::light::{Directional, Environment, Light, Point, Spot};
use crate::math::{Aabb, Rgb, Vec3};
use crate::medium::{
    BlackbodyTable, Coefficients, GridEmission, GridMedium, HeightFog, Homogeneous, Medium,
};
use crate::phase::{Hg, Isotropic, Phase, TwoLobe};
use crate::shape::{Cuboid, Shape, Sphere};
use crate::surface::{Geometry, Surface};
use crate::tracking::TransmittanceOptions;
use crate::{Error, Result};
use std::path::Path;
use std::sync::Arc;

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn shape(s: &ShapeDesc) -> Shape {
    match s {
        ShapeDesc::Cuboid { min, max } => Shape::Cuboid(Cuboid {
            aabb: Aabb::new(v3(*min), v3(*max)),
        }),
        ShapeDesc::Sphere { center, radius } => Shape::Sphere(Sphere {
            center: v3(*center),
            radius: *radius,
        }),
        ShapeDesc::Everywhere {} => Shape::Everywhere,
    }
}

fn phase(p: &PhaseDesc) -> Result<Phase> {
    Ok(match p {
        PhaseDesc::Isotropic => Phase::Isotropic(Isotropic),
        PhaseDesc::Hg { g } => Phase::HenyeyGreenstein(Hg::new(*g)?),
        PhaseDesc::TwoLobeHg { g1, g2, w } => Phase::TwoLobeHg(TwoLobe::new(*g1, *g2, *w)?),
    })
}

/// Read an equirectangular environment map from an EXR file (R, G, B channels, or Y).
pub fn load_env_map(path: &Path) -> Result<EnvMap> {
    EnvMap::load(path, Default::default())
}

/// Load one grid source (paths resolved against the scene file).
pub fn load_grid(name: &str, src: &GridSourceDesc, scene_file: &Path) -> Result<Grid> {
    match src {
        GridSourceDesc::Procedural { field, bake } => {
            crate::grid::procedural::bake(name, field, bake)
        }
        GridSourceDesc::Raw {
            file,
            dims,
            kind,
            endian,
            spacing,
            origin,
            header_bytes,
            storage,
        } => crate::grid::raw::RawDesc {
            path: resolve(scene_file, file),
            dims: *dims,
            kind: *kind,
            endian: *endian,
            spacing: *spacing,
            origin: *origin,
            header_bytes: *header_bytes,
        }
        .load_storage(name, *storage),
        GridSourceDesc::Nrrd { file, storage } => {
            crate::grid::nrrd::load_storage(&resolve(scene_file, file), name, *storage)
        }
        GridSourceDesc::Vdb {
            file,
            grid,
            storage,
        } => crate::vdb::load_grid(
            &resolve(scene_file, file),
            grid.as_deref().unwrap_or(name),
            *storage,
        ),
    }
}

/// Resolve `p` against the folder of the scene file.
pub fn resolve(scene_file: &Path, p: &Path) -> std::path::PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scene_file.parent().unwrap_or(Path::new("")).join(p)
    }
}

pub fn build(d: SceneDesc, file: &Path) -> Result<Scene> {
    let frame = |position: &[f64; 3], look_at: &[f64; 3], up: &[f64; 3]| {
        LookAt::new(v3(*position), v3(*look_at), v3(*up)).ok_or_else(|| Error::Scene {
            file: file.to_path_buf(),
            line: None,
            key: "camera".into(),
            message: "degenerate camera frame".into(),
        })
    };
    let camera = match &d.camera {
        CameraDesc::Perspective {
            position,
            look_at,
            up,
            fov,
        } => Camera::Perspective(Perspective::new(frame(position, look_at, up)?, *fov)),
        CameraDesc::Orthographic {
            position,
            look_at,
            up,
            width,
        } => Camera::Orthographic(Orthographic::new(frame(position, look_at, up)?, *width)),
        CameraDesc::RadianceMeter {
            position,
            direction,
        } => Camera::RadianceMeter {
            ray: crate::math::Ray::new(v3(*position), v3(*direction)),
        },
        CameraDesc::IrradianceMeter { position, normal } => Camera::IrradianceMeter {
            position: v3(*position),
            normal: v3(*normal).normalize(),
        },
    };
    let meter = matches!(
        camera,
        Camera::RadianceMeter { .. } | Camera::IrradianceMeter { .. }
    );
    let viz_desc = d.integrator.clone();
    let integrator = match d.integrator {
        IntegratorDesc::EmissionAbsorption { .. }
        | IntegratorDesc::Isosurface { .. }
        | IntegratorDesc::Xray { .. }
        | IntegratorDesc::Mip { .. } => {
            // The visualisation integrators replace this below (`build_viz`).
            Integrator::EmissionAbsorption(EmissionAbsorption::default())
        }
        IntegratorDesc::Path {
            max_depth,
            rr_depth,
            transmittance,
            closed_form,
            gradient_shading,
        } => Integrator::Path(PathTracer {
            max_depth,
            rr_depth,
            transmittance: TransmittanceOptions {
                estimator: transmittance,
                closed_form,
                ..Default::default()
            },
            gradient_shading: gradient_shading.map(|g| crate::integrator::GradientShading {
                weight: g.weight,
                scale: g.scale,
            }),
        }),
    };
    let scene_err = |key: String, message: String| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key,
        message,
    };
    // Grids are loaded only when a medium names them, and once each.
    let mut grids: std::collections::HashMap<String, Arc<Grid>> = Default::default();
    let mut get_grid = |name: &str, key: String| -> Result<Arc<Grid>> {
        if let Some(g) = grids.get(name) {
            return Ok(g.clone());
        }
        let src = d
            .grids
            .get(name)
            .ok_or_else(|| scene_err(key.clone(), format!("no grid named `{name}`")))?;
        let g = Arc::new(load_grid(name, src, file).map_err(|e| match e {
            e @ (Error::Io { .. } | Error::Format { .. }) => e,
            e => scene_err(format!("grids.{name}"), e.to_string()),
        })?);
        grids.insert(name.to_string(), g.clone());
        Ok(g)
    };
    let mut media = Vec::with_capacity(d.media.len());
    for (i, m) in d.media.iter().enumerate() {
        let ph = |p: &PhaseDesc| {
            phase(p).map_err(|e| scene_err(format!("medium[{i}].phase"), e.to_string()))
        };
        media.push(match m {
            MediumDesc::Homogeneous {
                shape: s,
                sigma_a,
                sigma_s,
                emission,
                phase: p,
            } => Medium::Homogeneous(Homogeneous {
                shape: shape(s),
                coeffs: Coefficients {
                    sigma_a: Rgb::from(*sigma_a),
                    sigma_s: Rgb::from(*sigma_s),
                    emission: Rgb::from(*emission),
                },
                phase: ph(p)?,
            }),
            MediumDesc::Grid {
                density,
                sigma_a,
                sigma_s,
                scale,
                phase: p,
                emission,
                majorant,
            } => {
                let grid = get_grid(density, format!("medium[{i}].density"))?;
                let emission = match emission {
                    None => GridEmission::None,
                    Some(EmissionDesc::Constant { radiance }) => {
                        GridEmission::Constant(Rgb::from(*radiance))
                    }
                    Some(EmissionDesc::Grid { grid, scale }) => GridEmission::Grid {
                        grid: get_grid(grid, format!("medium[{i}].emission.grid"))?,
                        scale: Rgb::from(*scale),
                    },
                    Some(EmissionDesc::Blackbody {
                        temperature,
                        scale,
                        offset,
                        temperature_scale,
                        cutoff,
                        normalized,
                    }) => GridEmission::Blackbody {
                        grid: get_grid(temperature, format!("medium[{i}].emission.temperature"))?,
                        scale: *scale,
                        offset: *offset,
                        temperature_scale: *temperature_scale,
                        cutoff: *cutoff,
                        table: BlackbodyTable::shared(*normalized),
                    },
                };
                Medium::Grid(GridMedium::new(
                    grid,
                    *majorant,
                    Rgb::from(*sigma_a) * *scale,
                    Rgb::from(*sigma_s) * *scale,
                    emission,
                    ph(p)?,
                ))
            }
            MediumDesc::HeightFog {
                density,
                falloff,
                ground,
                sigma_a,
                sigma_s,
                phase: p,
            } => Medium::HeightFog(HeightFog {
                density: *density,
                falloff: *falloff,
                ground: *ground,
                sigma_a: Rgb::from(*sigma_a),
                sigma_s: Rgb::from(*sigma_s),
                phase: ph(p)?,
            }),
            MediumDesc::RgbGrid { .. } | MediumDesc::PbrtCloud { .. } => {
                build_pbrt_medium(i, m, ph(m_phase(m))?, &mut get_grid, file)?
            }
        });
    }
    let integrator = build_viz(&d, viz_desc, integrator, &media, file, &mut get_grid)?;
    let mut lights = Vec::with_capacity(d.lights.len());
    for (i, l) in d.lights.iter().enumerate() {
        lights.push(match l {
            LightDesc::Directional {
                direction,
                irradiance,
                angular_radius,
            } => Light::Directional(Directional::new(
                v3(*direction),
                Rgb::from(*irradiance),
                angular_radius.to_radians(),
            )),
            LightDesc::Point {
                position,
                intensity,
            } => Light::Point(Point {
                position: v3(*position),
                intensity: Rgb::from(*intensity),
            }),
            LightDesc::Spot {
                position,
                look_at,
                intensity,
                cone_angle,
                cone_delta,
            } => Light::Spot(Spot::new(
                v3(*position),
                v3(*look_at),
                Rgb::from(*intensity),
                cone_angle.to_radians(),
                cone_delta.to_radians(),
            )),
            LightDesc::Environment {
                radiance,
                map,
                mapping,
            } => {
                let map = match map {
                    None => None,
                    Some(p) => Some(
                        EnvMap::load(&resolve(file, p), *mapping)
                            .map_err(|e| scene_err(format!("light[{i}].map"), e.to_string()))?,
                    ),
                };
                Light::Environment(Environment {
                    radiance: Rgb::from(*radiance),
                    map,
                })
            }
        });
    }
    let surfaces = d
        .surfaces
        .iter()
        .map(|s| match s {
            SurfaceDesc::Plane {
                point,
                normal,
                albedo,
            } => Surface {
                geometry: Geometry::Plane {
                    point: v3(*point),
                    normal: v3(*normal).normalize(),
                },
                albedo: Rgb::from(*albedo),
            },
            SurfaceDesc::Cuboid { min, max, albedo } => Surface {
                geometry: Geometry::Cuboid(Aabb::new(v3(*min), v3(*max))),
                albedo: Rgb::from(*albedo),
            },
            SurfaceDesc::Sphere {
                center,
                radius,
                albedo,
            } => Surface {
                geometry: Geometry::Sphere(Sphere {
                    center: v3(*center),
                    radius: *radius,
                }),
                albedo: Rgb::from(*albedo),
            },
        })
        .collect();
    let name = d.name.clone().unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    Ok(Scene {
        name,
        source: file.to_path_buf(),
        width: if meter { 1 } else { d.film.resolution[0] },
        height: if meter { 1 } else { d.film.resolution[1] },
        spp: d.render.spp,
        seed: d.render.seed,
        output: d.render.output.as_deref().map(|p| resolve(file, p)),
        preview: d.render.preview.as_deref().map(|p| resolve(file, p)),
        camera,
        integrator,
        media,
        lights,
        surfaces,
        background: Rgb::from(d.background.color),
        tone: ToneSettings {
            exposure: d.film.exposure,
            tonemap: d.film.tonemap,
        },
    })
}

/// The phase description of the media built by [`build_pbrt_medium`].
fn m_phase(m: &MediumDesc) -> &PhaseDesc {
    match m {
        MediumDesc::Homogeneous { phase, .. }
        | MediumDesc::Grid { phase, .. }
        | MediumDesc::HeightFog { phase, .. }
        | MediumDesc::RgbGrid { phase, .. }
        | MediumDesc::PbrtCloud { phase, .. } => phase,
    }
}

/// `rgb_grid` and `pbrt_cloud` media (the pbrt-v4 kinds).
fn build_pbrt_medium(
    i: usize,
    m: &MediumDesc,
    ph: Phase,
    get_grid: &mut impl FnMut(&str, String) -> Result<Arc<Grid>>,
    file: &Path,
) -> Result<Medium> {
    use crate::medium::{Channel, CloudMedium, RgbEmission, RgbGridMedium};
    let err = |key: &str, e: Error| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: format!("medium[{i}].{key}"),
        message: e.to_string(),
    };
    match m {
        MediumDesc::RgbGrid {
            sigma_a,
            sigma_s,
            scale,
            emission,
            majorant,
            ..
        } => {
            let mut grids3 = |names: &[String; 3], key: &str| -> Result<[Arc<Grid>; 3]> {
                Ok([
                    get_grid(&names[0], format!("medium[{i}].{key}"))?,
                    get_grid(&names[1], format!("medium[{i}].{key}"))?,
                    get_grid(&names[2], format!("medium[{i}].{key}"))?,
                ])
            };
            let mut channels = |names: &Option<[String; 3]>, key: &str| -> Result<[Channel; 3]> {
                Ok(match names {
                    None => std::array::from_fn(|_| Channel::Constant(0.0)),
                    Some(n) => grids3(n, key)?.map(|g| Channel::grid(g, *majorant)),
                })
            };
            let sa = channels(sigma_a, "sigma_a")?;
            let ss = channels(sigma_s, "sigma_s")?;
            let emission = match emission {
                None => None,
                Some(e) => Some(RgbEmission {
                    grids: grids3(&e.grids, "emission.grids")?,
                    scale: Rgb::from(e.scale),
                }),
            };
            RgbGridMedium::new(sa, ss, *scale, emission, ph, None)
                .map(Medium::RgbGrid)
                .map_err(|e| err("type", e))
        }
        MediumDesc::PbrtCloud {
            p0,
            p1,
            density,
            wispiness,
            frequency,
            sigma_a,
            sigma_s,
            translate,
            stretch,
            ..
        } => {
            let to_world = glam::DAffine3::from_scale_rotation_translation(
                v3(*stretch),
                glam::DQuat::IDENTITY,
                v3(*translate),
            );
            CloudMedium::new(
                v3(*p0),
                v3(*p1),
                *density,
                *wispiness,
                *frequency,
                Rgb::from(*sigma_a),
                Rgb::from(*sigma_s),
                ph,
                to_world,
            )
            .map(Medium::Cloud)
            .map_err(|e| err("type", e))
        }
        _ => Err(err(
            "type",
            Error::Invalid("not an rgb_grid or pbrt_cloud medium".into()),
        )),
    }
}

fn shading_of(s: &Option<ShadingDesc>) -> Option<crate::integrator::Shading> {
    s.as_ref().map(|s| crate::integrator::Shading {
        ambient: s.ambient,
        diffuse: s.diffuse,
        specular: s.specular,
        shininess: s.shininess,
    })
}

/// The transfer function of `[volume]` (files resolved against the scene file).
fn transfer_of(t: &TransferDesc, file: &Path) -> Result<crate::transfer::TransferFunction> {
    use crate::transfer::TransferFunction;
    let err = |key: &str, e: crate::transfer::PointError| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: format!("volume.transfer.{key}[{}]", e.index),
        message: e.message,
    };
    if let Some(p) = &t.points {
        return TransferFunction::from_rows(p).map_err(|e| err("points", e));
    }
    if let Some(f) = &t.file {
        return crate::transfer::file::load(&resolve(file, f));
    }
    let map = t.colormap.unwrap_or_default();
    let [lo, hi] = t.range.unwrap_or([0.0, 1.0]);
    TransferFunction::from_colormap(map, lo, hi, t.opacity.as_deref().unwrap_or(&[]))
        .map_err(|e| err("opacity", e))
}

/// The visualisation integrators, which need the `[volume]` grid; emission–absorption over grid
/// media becomes the ray marcher (homogeneous-only scenes keep the exact integrator).
fn build_viz(
    d: &SceneDesc,
    desc: IntegratorDesc,
    built: Integrator,
    media: &[Medium],
    file: &Path,
    get_grid: &mut impl FnMut(&str, String) -> Result<Arc<Grid>>,
) -> Result<Integrator> {
    use crate::integrator::{Isosurface, Isovalue, Mip, RayMarch, Volume, Xray};
    let mut volume = |with_transfer: bool| -> Result<Option<Volume>> {
        let Some(v) = &d.volume else { return Ok(None) };
        let grid = get_grid(&v.grid, "volume.grid".into())?;
        let transfer = match (&v.transfer, with_transfer) {
            (Some(t), true) => Some(transfer_of(t, file)?),
            _ => None,
        };
        Ok(Some(Volume::new(grid, transfer)))
    };
    let missing = || Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: "volume".into(),
        message: "this integrator needs a [volume] table".into(),
    };
    Ok(match desc {
        IntegratorDesc::EmissionAbsorption {
            step,
            epsilon,
            shading,
            shadows,
        } => {
            let vol = volume(true)?;
            let homogeneous = media.iter().all(|m| matches!(m, Medium::Homogeneous(_)));
            if vol.is_none() && homogeneous {
                built
            } else {
                Integrator::RayMarch(RayMarch {
                    step,
                    epsilon,
                    shading: shading_of(&shading),
                    shadows,
                    volume: vol,
                })
            }
        }
        IntegratorDesc::Path { .. } => built,
        IntegratorDesc::Isosurface {
            isovalues,
            shading,
            shadows,
        } => Integrator::Isosurface(Isosurface {
            isovalues: isovalues
                .iter()
                .map(|h| Isovalue {
                    value: h.value,
                    color: Rgb::from(h.color),
                })
                .collect(),
            shading: shading_of(&shading).unwrap_or_default(),
            shadows,
            volume: volume(false)?.ok_or_else(missing)?,
        }),
        IntegratorDesc::Xray {
            window,
            colormap,
            beer_lambert,
        } => Integrator::Xray(Xray {
            window: window.unwrap_or([0.0, 1.0]),
            colormap,
            beer_lambert,
            volume: volume(false)?.ok_or_else(missing)?,
        }),
        IntegratorDesc::Mip { window, colormap } => {
            let vol = volume(false)?.ok_or_else(missing)?;
            let (lo, hi) = vol.grid.value_range();
            let auto = if hi > lo {
                [lo as f64, hi as f64]
            } else {
                [lo as f64, lo as f64 + 1.0]
            };
            Integrator::Mip(Mip {
                window: window.unwrap_or(auto),
                colormap,
                volume: vol,
            })
        }
    })
}
