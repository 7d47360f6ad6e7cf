//! Cameras: map a continuous film position (pixels, x right, y down, origin at the top-left corner)
//! to a world-space ray.
//!
//! Both cameras share a look-at frame: `forward = normalize(look_at − position)`,
//! `right = normalize(forward × up)`, `up' = right × forward` (right-handed world, y up by
//! convention). The image's +x is `right`, its +y is `−up'`.

mod desc;
mod orthographic;
mod perspective;

pub use desc::CameraDesc;
pub use orthographic::Orthographic;
pub use perspective::Perspective;

use crate::math::{Ray, Vec3};

/// A look-at frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAt {
    pub position: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
}

impl LookAt {
    /// The frame, or `None` when `look_at == position` or `up` is parallel to the view direction.
    pub fn new(position: Vec3, look_at: Vec3, up: Vec3) -> Option<Self> {
        let forward = (look_at - position).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        Some(LookAt {
            position,
            forward,
            right,
            up,
        })
    }
}

/// The closed set of cameras and measurement sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    Perspective(Perspective),
    Orthographic(Orthographic),
    /// Radiance along one ray (every pixel sample traces the same ray).
    RadianceMeter {
        ray: Ray,
    },
    /// Irradiance at a point on a surface facing `normal` (cosine-weighted hemisphere).
    IrradianceMeter {
        position: Vec3,
        normal: Vec3,
    },
}

impl Camera {
    /// The ray through film position `(fx, fy)` in pixels of a `width × height` image.
    #[inline]
    pub fn ray(&self, fx: f64, fy: f64, width: u32, height: u32) -> Ray {
        // Normalised device coordinates: x in [-aspect, aspect], y in [-1, 1] (up positive).
        let (w, h) = (width as f64, height as f64);
        let sx = (2.0 * fx - w) / h;
        let sy = (h - 2.0 * fy) / h;
        match self {
            Camera::Perspective(c) => c.ray(sx, sy),
            Camera::Orthographic(c) => c.ray(sx, sy, w / h),
            Camera::RadianceMeter { ray } => *ray,
            Camera::IrradianceMeter { position, normal } => Ray {
                o: *position,
                d: *normal,
            },
        }
    }

    /// Whether this is a measurement sensor (radiance or irradiance meter) rather than a camera
    /// with a frame.
    pub fn is_meter(&self) -> bool {
        matches!(
            self,
            Camera::RadianceMeter { .. } | Camera::IrradianceMeter { .. }
        )
    }

    /// Where the camera sits.
    pub fn position(&self) -> Vec3 {
        match self {
            Camera::Perspective(c) => c.frame.position,
            Camera::Orthographic(c) => c.frame.position,
            Camera::RadianceMeter { ray } => ray.o,
            Camera::IrradianceMeter { position, .. } => *position,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_at_target_and_corners_span_fov() {
        let f = LookAt::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y).unwrap();
        let cam = Camera::Perspective(Perspective::new(f, 90.0));
        let r = cam.ray(50.0, 50.0, 100, 100);
        assert!((r.d - (-Vec3::Z)).length() < 1e-12);
        // Top edge centre: 45° above the axis for a 90° vertical fov.
        let top = cam.ray(50.0, 0.0, 100, 100);
        assert!((top.d.y - (0.5f64).sqrt()).abs() < 1e-12);
        // Image +x is world +x when looking down −z with y up.
        assert!(cam.ray(100.0, 50.0, 100, 100).d.x > 0.0);
        let ortho = Camera::Orthographic(Orthographic::new(f, 4.0));
        let r = ortho.ray(200.0, 50.0, 200, 100);
        assert!((r.o.x - 2.0).abs() < 1e-12 && (r.d - (-Vec3::Z)).length() < 1e-12);
    }

    #[test]
    fn degenerate_frames_are_rejected() {
        assert!(LookAt::new(Vec3::ZERO, Vec3::ZERO, Vec3::Y).is_none());
        assert!(LookAt::new(Vec3::ZERO, Vec3::Y, Vec3::Y).is_none());
    }
}
