//! pbrt-v4 camera → brume camera, so that brume's image equals pbrt's image pixel for pixel.
//!
//! pbrt maps raster `(px, py)` to screen `sx = x0 + (x1 − x0)·px/w`, `sy = y1 − (y1 − y0)·py/h`
//! over its screen window `[x0, x1, y0, y1]`; brume maps it to `bx = (2px − w)/h`,
//! `by = (h − 2py)/h`. Hence `sx = cx + (x1 − x0)/(2a)·bx` and `sy = cy + (y1 − y0)/2·by` with
//! `a = w/h` and `(cx, cy)` the window's centre. The translation:
//! - perspective: brume's *vertical* half-angle tangent is `tan(fov/2)·(y1 − y0)/2` — for pbrt's
//!   default windows, `fov` itself on a landscape film and `2·atan(tan(fov/2)·h/w)` on a portrait
//!   one (pbrt's `fov` spans the shorter axis); an off-centre window tilts `forward` by
//!   `tan(fov/2)·(cx·right + cy·up)`;
//! - orthographic: brume's view width is `a·(y1 − y0)`; an off-centre window shifts the position
//!   by `cx·right + cy·up`;
//! - both: brume's frame takes pbrt's `right` and `up` *as given*, so a left-handed pbrt camera
//!   (`mirrored`, every plain `LookAt`) gives pbrt's image, not its mirror; a window whose
//!   aspect differs from the film's (non-square pixels) scales `right` by
//!   `(x1 − x0)/(a·(y1 − y0))`.
//!
//! Parameters: the IR camera and the film size in pixels. Thin lenses (`lensradius` > 0) are not
//! supported (the caller reports it).

use crate::camera::{Camera, LookAt, Orthographic, Perspective};
use crate::pbrt::{PbrtCamera, Projection};

/// The brume camera reproducing `c` on a `width × height` film; an error message when the
/// window is degenerate.
pub fn camera(c: &PbrtCamera, width: u32, height: u32) -> Result<Camera, String> {
    let a = width as f64 / height as f64;
    let [x0, x1, y0, y1] = c.screen_window;
    let (cx, cy) = ((x0 + x1) * 0.5, (y0 + y1) * 0.5);
    let half_y = (y1 - y0) * 0.5;
    let half_x = (x1 - x0) * 0.5 / a;
    if !(half_y.is_finite() && half_x.is_finite() && half_y > 0.0 && half_x > 0.0) {
        return Err(format!(
            "screen window {:?} is empty or not finite",
            c.screen_window
        ));
    }
    let x_scale = half_x / half_y;
    match c.projection {
        Projection::Perspective { fov_degrees } => {
            let t = (fov_degrees.to_radians() * 0.5).tan();
            let tan_v = t * half_y;
            if !(t.is_finite() && t > 0.0 && tan_v.is_finite()) {
                return Err(format!("perspective fov {fov_degrees}° is out of range"));
            }
            let frame = LookAt {
                position: c.position,
                forward: c.forward + c.right * (cx * t) + c.up * (cy * t),
                right: c.right * x_scale,
                up: c.up,
            };
            let fov_v = 2.0 * tan_v.atan().to_degrees();
            Ok(Camera::Perspective(Perspective::new(frame, fov_v)))
        }
        Projection::Orthographic => {
            let frame = LookAt {
                position: c.position + c.right * cx + c.up * cy,
                forward: c.forward,
                right: c.right * x_scale,
                up: c.up,
            };
            Ok(Camera::Orthographic(Orthographic::new(
                frame,
                2.0 * a * half_y,
            )))
        }
    }
}

/// brume's vertical field of view (degrees) for pbrt's `fov` on a `width × height` film with the
/// default screen window: `fov` spans the shorter axis.
pub fn vertical_fov(fov_degrees: f64, width: u32, height: u32) -> f64 {
    if width >= height {
        fov_degrees
    } else {
        let t = (fov_degrees.to_radians() * 0.5).tan() * height as f64 / width as f64;
        2.0 * t.atan().to_degrees()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use glam::DMat4;

    fn pbrt_dir(c: &PbrtCamera, px: f64, py: f64, w: u32, h: u32, fov: f64) -> Vec3 {
        let [x0, x1, y0, y1] = c.screen_window;
        let sx = x0 + (x1 - x0) * px / w as f64;
        let sy = y1 - (y1 - y0) * py / h as f64;
        let t = (fov.to_radians() * 0.5).tan();
        (c.forward + c.right * (sx * t) + c.up * (sy * t)).normalize()
    }

    #[test]
    fn rays_match_pbrt_for_default_and_odd_windows() {
        let mut c = PbrtCamera {
            projection: Projection::Perspective { fov_degrees: 50.0 },
            screen_window: [-1.0, 1.0, -2.0, 2.0],
            position: Vec3::new(1.0, 2.0, 3.0),
            forward: -Vec3::Z,
            up: Vec3::Y,
            right: -Vec3::X,
            mirrored: true,
            camera_to_world: DMat4::IDENTITY,
            lens_radius: 0.0,
            focal_distance: 1e6,
        };
        for (w, h, win) in [
            (20, 40, [-1.0, 1.0, -2.0, 2.0]),
            (40, 20, [-2.0, 2.0, -1.0, 1.0]),
            (30, 20, [-0.2, 1.0, -0.5, 0.3]),
        ] {
            c.screen_window = win;
            let cam = camera(&c, w, h).unwrap();
            for (px, py) in [(0.0, 0.0), (3.5, 7.25), (w as f64, h as f64)] {
                let d = cam.ray(px, py, w, h).d;
                let e = pbrt_dir(&c, px, py, w, h, 50.0);
                assert!((d - e).length() < 1e-12, "{w}×{h} {win:?} ({px}, {py})");
            }
        }
    }
}
