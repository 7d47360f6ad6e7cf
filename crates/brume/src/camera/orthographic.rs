//! Orthographic (parallel-projection) camera.
//!
//! Parameters: `position`, `look_at`, `up` ([f64; 3]), `width` (f64 > 0, world units: the
//! horizontal extent of the view; the vertical extent follows the image aspect).
//! Scene snippet:
//! ```toml
//! [camera]
//! type = "orthographic"
//! position = [0, 0, 5]
//! look_at = [0, 0, 0]
//! width = 2.5
//! ```

use super::LookAt;
use crate::math::Ray;

/// A parallel-projection camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orthographic {
    pub frame: LookAt,
    view_width: f64,
}

impl Orthographic {
    pub fn new(frame: LookAt, view_width: f64) -> Self {
        Orthographic { frame, view_width }
    }

    /// Ray for normalised screen coordinates (x in [-aspect, aspect], y in [-1, 1]).
    #[inline]
    pub fn ray(&self, sx: f64, sy: f64, aspect: f64) -> Ray {
        let f = &self.frame;
        // The right edge (sx = aspect) maps to view_width / 2; one screen unit is the same
        // world length vertically.
        let unit = self.view_width * 0.5 / aspect;
        let o = f.position + f.right * (sx * unit) + f.up * (sy * unit);
        Ray { o, d: f.forward }
    }
}
