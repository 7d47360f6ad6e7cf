//! The camera's description in the scene file (`[camera]`), its checks and its build.
//!
//! ```toml
//! [camera]
//! type = "perspective"           # or "orthographic", "radiance_meter", "irradiance_meter"
//! position = [0, 1, 5]
//! look_at = [0, 1, 0]
//! up = [0, 1, 0]                 # default
//! fov = 40                       # vertical, degrees in (0, 180); orthographic: width > 0
//! shutter = [-0.25, 0.25]        # motion blur, frames relative to the frame (default none)
//! fps = 24                       # frames per second, for velocities in units per second
//! ```

use super::{Camera, LookAt, Orthographic, Perspective};
use crate::math::{Ray, Vec3};
use crate::param::{default_fps, exact_array, finite3, nonzero_direction, problem, Problem};
use crate::{Error, Result};
use serde::Deserialize;
use std::path::Path;

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

fn default_fov() -> f64 {
    40.0
}

/// `[camera]`: the scene file's description of the camera (see the module docs).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraDesc {
    Perspective {
        #[serde(deserialize_with = "exact_array::position::deserialize")]
        position: [f64; 3],
        #[serde(deserialize_with = "exact_array::look_at::deserialize")]
        look_at: [f64; 3],
        #[serde(
            default = "default_up",
            deserialize_with = "exact_array::up::deserialize"
        )]
        up: [f64; 3],
        /// Vertical field of view, degrees.
        #[serde(default = "default_fov")]
        fov: f64,
        /// Shutter `[open, close]`, frames relative to the frame (motion blur, default none).
        #[serde(default, deserialize_with = "exact_array::shutter::option")]
        shutter: Option<[f64; 2]>,
        /// Frames per second (for velocities in units per second).
        #[serde(default = "default_fps")]
        fps: f64,
    },
    Orthographic {
        #[serde(deserialize_with = "exact_array::position::deserialize")]
        position: [f64; 3],
        #[serde(deserialize_with = "exact_array::look_at::deserialize")]
        look_at: [f64; 3],
        #[serde(
            default = "default_up",
            deserialize_with = "exact_array::up::deserialize"
        )]
        up: [f64; 3],
        /// Horizontal extent of the view, world units.
        width: f64,
        /// Shutter `[open, close]`, frames relative to the frame (motion blur, default none).
        #[serde(default, deserialize_with = "exact_array::shutter::option")]
        shutter: Option<[f64; 2]>,
        /// Frames per second (for velocities in units per second).
        #[serde(default = "default_fps")]
        fps: f64,
    },
    /// Radiance along one ray; the film is 1×1.
    RadianceMeter {
        #[serde(deserialize_with = "exact_array::position::deserialize")]
        position: [f64; 3],
        #[serde(deserialize_with = "exact_array::direction::deserialize")]
        direction: [f64; 3],
    },
    /// Irradiance at a point on a surface facing `normal`; the film is 1×1.
    IrradianceMeter {
        #[serde(deserialize_with = "exact_array::position::deserialize")]
        position: [f64; 3],
        #[serde(deserialize_with = "exact_array::normal::deserialize")]
        normal: [f64; 3],
    },
}

impl CameraDesc {
    /// Ranges and a non-degenerate frame; keys are `camera.*`. (The shutter is checked with
    /// the motion it drives; that an irradiance meter needs the path tracer, by the scene.)
    pub fn check(&self) -> std::result::Result<(), Problem> {
        let frame = match self {
            CameraDesc::Perspective {
                position,
                look_at,
                up,
                fov,
                ..
            } => {
                if !(fov.is_finite() && *fov > 0.0 && *fov < 180.0) {
                    return Err(problem(
                        "camera.fov",
                        format!("must be in (0, 180) degrees, got {fov}"),
                    ));
                }
                Some((position, look_at, up))
            }
            CameraDesc::Orthographic {
                position,
                look_at,
                up,
                width,
                ..
            } => {
                if !(width.is_finite() && *width > 0.0) {
                    return Err(problem(
                        "camera.width",
                        format!("must be finite and > 0, got {width}"),
                    ));
                }
                Some((position, look_at, up))
            }
            CameraDesc::RadianceMeter {
                position,
                direction,
            } => {
                finite3("camera.position", position)?;
                nonzero_direction("camera.direction", direction)?;
                None
            }
            CameraDesc::IrradianceMeter { position, normal } => {
                finite3("camera.position", position)?;
                nonzero_direction("camera.normal", normal)?;
                None
            }
        };
        if let Some((position, look_at, up)) = frame {
            finite3("camera.position", position)?;
            finite3("camera.look_at", look_at)?;
            finite3("camera.up", up)?;
            let p = glam::DVec3::from_array(*position);
            let l = glam::DVec3::from_array(*look_at);
            let u = glam::DVec3::from_array(*up);
            if LookAt::new(p, l, u).is_none() {
                return Err(problem(
                    "camera.look_at",
                    "must differ from position, and up must not be parallel to the view direction",
                ));
            }
        }
        Ok(())
    }

    /// The runtime camera (`file` names the scene in the error of a degenerate frame, which
    /// [`CameraDesc::check`] refuses first).
    pub fn build(&self, file: &Path) -> Result<Camera> {
        let frame = |position: &[f64; 3], look_at: &[f64; 3], up: &[f64; 3]| {
            LookAt::new(
                Vec3::from_array(*position),
                Vec3::from_array(*look_at),
                Vec3::from_array(*up),
            )
            .ok_or_else(|| Error::Scene {
                file: file.to_path_buf(),
                line: None,
                key: "camera".into(),
                message: "degenerate camera frame".into(),
            })
        };
        Ok(match self {
            CameraDesc::Perspective {
                position,
                look_at,
                up,
                fov,
                ..
            } => Camera::Perspective(Perspective::new(frame(position, look_at, up)?, *fov)),
            CameraDesc::Orthographic {
                position,
                look_at,
                up,
                width,
                ..
            } => Camera::Orthographic(Orthographic::new(frame(position, look_at, up)?, *width)),
            CameraDesc::RadianceMeter {
                position,
                direction,
            } => Camera::RadianceMeter {
                ray: Ray::new(Vec3::from_array(*position), Vec3::from_array(*direction)),
            },
            CameraDesc::IrradianceMeter { position, normal } => Camera::IrradianceMeter {
                position: Vec3::from_array(*position),
                normal: Vec3::from_array(*normal).normalize(),
            },
        })
    }
}
