//! Pinhole perspective camera.
//!
//! Parameters: `position`, `look_at`, `up` ([f64; 3]; up defaults to [0, 1, 0]),
//! `fov` (f64, degrees, vertical field of view, in (0, 180), default 40).
//! Scene snippet:
//! ```toml
//! [camera]
//! type = "perspective"
//! position = [0, 1, 5]
//! look_at = [0, 1, 0]
//! fov = 40
//! ```

use super::LookAt;
use crate::math::Ray;

/// A pinhole camera with a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perspective {
    pub frame: LookAt,
    /// tan(fov/2).
    tan_half: f64,
}

impl Perspective {
    pub fn new(frame: LookAt, fov_degrees: f64) -> Self {
        Perspective {
            frame,
            tan_half: (fov_degrees.to_radians() * 0.5).tan(),
        }
    }

    /// Ray for normalised screen coordinates (y in [-1, 1] spans the vertical fov).
    #[inline]
    pub fn ray(&self, sx: f64, sy: f64) -> Ray {
        let f = &self.frame;
        let d = f.forward + f.right * (sx * self.tan_half) + f.up * (sy * self.tan_half);
        Ray::new(f.position, d)
    }
}
