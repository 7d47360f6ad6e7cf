//! Building the immutable scene from a validated description.

use super::desc::*;
use super::Scene;
use crate::camera::{Camera, LookAt, Orthographic, Perspective};
use crate::film::ToneSettings;
use crate::integrator::{EmissionAbsorption, Integrator};
use crate::math::{Aabb, Rgb, Vec3};
use crate::medium::{Coefficients, Homogeneous, Medium};
use crate::shape::{Cuboid, Shape, Sphere};
use crate::{Error, Result};
use std::path::Path;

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
    };
    let integrator = match d.integrator {
        IntegratorDesc::EmissionAbsorption {} => {
            Integrator::EmissionAbsorption(EmissionAbsorption::default())
        }
    };
    let media = d
        .media
        .iter()
        .map(|m| match m {
            MediumDesc::Homogeneous {
                shape: s,
                sigma_a,
                sigma_s,
                emission,
            } => Medium::Homogeneous(Homogeneous {
                shape: shape(s),
                coeffs: Coefficients {
                    sigma_a: Rgb::from(*sigma_a),
                    sigma_s: Rgb::from(*sigma_s),
                    emission: Rgb::from(*emission),
                },
            }),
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
        width: d.film.resolution[0],
        height: d.film.resolution[1],
        spp: d.render.spp,
        seed: d.render.seed,
        output: d.render.output.as_deref().map(|p| resolve(file, p)),
        preview: d.render.preview.as_deref().map(|p| resolve(file, p)),
        camera,
        integrator,
        media,
        background: Rgb::from(d.background.color),
        tone: ToneSettings {
            exposure: d.film.exposure,
            tonemap: d.film.tonemap,
        },
    })
}
