//! Opaque diffuse surfaces, as far as smoke scenes need them: a ground plane, boxes and
//! spheres with a Lambert reflectance, so smoke casts shadows and receives bounce light.
//!
//! Parameters (every surface): `albedo` (RGB in [0, 1], default 0.5), and its geometry:
//! - `type = "plane"`: `point` ([f64; 3], default origin), `normal` ([f64; 3], default +y);
//! - `type = "box"`: `min`, `max`;
//! - `type = "sphere"`: `center`, `radius`;
//! - a triangle `p0`, `p1`, `p2` ([`Geometry::Triangle`], built by the pbrt-v4 front end for
//!   meshes; not a TOML surface type yet). Its normal is `(p1 − p0) × (p2 − p0)`; like every
//!   brume surface it reflects on both sides.
//!
//! Scene snippet:
//! ```toml
//! [[surface]]
//! type = "plane"
//! point = [0, 0, 0]
//! normal = [0, 1, 0]
//! albedo = 0.4
//! ```

use crate::math::{Aabb, Ray, Rgb, Vec3};
use crate::shape::Sphere;

/// The geometry of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Geometry {
    Plane {
        point: Vec3,
        normal: Vec3,
    },
    Cuboid(Aabb),
    Sphere(Sphere),
    /// A bounded triangle (Möller–Trumbore intersection).
    Triangle {
        p0: Vec3,
        p1: Vec3,
        p2: Vec3,
    },
}

/// A Lambertian surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    pub geometry: Geometry,
    pub albedo: Rgb,
}

/// A ray–surface hit: distance, the geometric normal facing the ray, and the surface index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub normal: Vec3,
    pub index: usize,
}

impl Geometry {
    /// The nearest intersection in `(tmin, tmax)` with the outward normal.
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, Vec3)> {
        match self {
            Geometry::Plane { point, normal } => {
                let den = ray.d.dot(*normal);
                if den == 0.0 {
                    return None;
                }
                let t = (*point - ray.o).dot(*normal) / den;
                (t > tmin && t < tmax).then_some((t, *normal))
            }
            Geometry::Sphere(s) => {
                let (t0, t1) = s.interval(ray, f64::NEG_INFINITY, f64::INFINITY)?;
                let t = if t0 > tmin { t0 } else { t1 };
                (t > tmin && t < tmax).then(|| (t, (ray.at(t) - s.center) / s.radius))
            }
            Geometry::Cuboid(b) => {
                let (t0, t1) = b.intersect(ray, f64::NEG_INFINITY, f64::INFINITY)?;
                let t = if t0 > tmin { t0 } else { t1 };
                if !(t > tmin && t < tmax) {
                    return None;
                }
                // The face whose plane the hit lies on.
                let p = ray.at(t);
                let c = (b.min + b.max) * 0.5;
                let h = (b.max - b.min) * 0.5;
                let q = (p - c) / h.max(Vec3::splat(1e-300));
                let a = q.abs();
                let n = if a.x >= a.y && a.x >= a.z {
                    Vec3::new(q.x.signum(), 0.0, 0.0)
                } else if a.y >= a.z {
                    Vec3::new(0.0, q.y.signum(), 0.0)
                } else {
                    Vec3::new(0.0, 0.0, q.z.signum())
                };
                Some((t, n))
            }
            Geometry::Triangle { p0, p1, p2 } => {
                let e1 = *p1 - *p0;
                let e2 = *p2 - *p0;
                let pv = ray.d.cross(e2);
                let det = e1.dot(pv);
                if det == 0.0 || !det.is_finite() {
                    return None;
                }
                let inv = 1.0 / det;
                let s = ray.o - *p0;
                let u = s.dot(pv) * inv;
                if !(0.0..=1.0).contains(&u) {
                    return None;
                }
                let q = s.cross(e1);
                let v = ray.d.dot(q) * inv;
                if v < 0.0 || u + v > 1.0 {
                    return None;
                }
                let t = e2.dot(q) * inv;
                if !(t > tmin && t < tmax) {
                    return None;
                }
                let n = e1.cross(e2).try_normalize()?;
                Some((t, n))
            }
        }
    }
}

/// The nearest hit among `surfaces` in `(tmin, tmax)`, with the normal turned to face the ray.
pub fn nearest(surfaces: &[Surface], ray: &Ray, tmin: f64, tmax: f64) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut limit = tmax;
    for (index, s) in surfaces.iter().enumerate() {
        if let Some((t, n)) = s.geometry.intersect(ray, tmin, limit) {
            limit = t;
            let normal = if n.dot(ray.d) > 0.0 { -n } else { n };
            best = Some(Hit { t, normal, index });
        }
    }
    best
}

/// Whether anything blocks the ray over `(tmin, tmax)`.
pub fn occluded(surfaces: &[Surface], ray: &Ray, tmin: f64, tmax: f64) -> bool {
    surfaces
        .iter()
        .any(|s| s.geometry.intersect(ray, tmin, tmax).is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_hits_and_normals() {
        let surfaces = [
            Surface {
                geometry: Geometry::Plane {
                    point: Vec3::ZERO,
                    normal: Vec3::Y,
                },
                albedo: Rgb::ONE,
            },
            Surface {
                geometry: Geometry::Cuboid(Aabb::new(
                    Vec3::new(-1.0, 0.0, -1.0),
                    Vec3::new(1.0, 2.0, 1.0),
                )),
                albedo: Rgb::ONE,
            },
        ];
        let down = Ray::new(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y);
        let h = nearest(&surfaces, &down, 0.0, f64::INFINITY).unwrap();
        assert_eq!((h.index, h.t), (1, 3.0));
        assert_eq!(h.normal, Vec3::Y);
        let side = Ray::new(Vec3::new(5.0, 1.0, 0.5), -Vec3::X);
        let h = nearest(&surfaces, &side, 0.0, f64::INFINITY).unwrap();
        assert_eq!((h.t, h.normal), (4.0, Vec3::X));
        let tri = Geometry::Triangle {
            p0: Vec3::new(0.0, 0.0, 0.0),
            p1: Vec3::new(2.0, 0.0, 0.0),
            p2: Vec3::new(0.0, 2.0, 0.0),
        };
        let hit = tri.intersect(&Ray::new(Vec3::new(0.5, 0.5, 3.0), -Vec3::Z), 0.0, 1e9);
        assert_eq!(hit, Some((3.0, Vec3::Z)));
        // Just outside the hypotenuse, and behind the origin.
        assert!(tri
            .intersect(&Ray::new(Vec3::new(1.01, 1.0, 3.0), -Vec3::Z), 0.0, 1e9)
            .is_none());
        assert!(tri
            .intersect(&Ray::new(Vec3::new(0.5, 0.5, 3.0), Vec3::Z), 0.0, 1e9)
            .is_none());
        assert!(!occluded(
            &surfaces,
            &Ray::new(Vec3::new(5.0, 1.0, 0.5), Vec3::X),
            0.0,
            1e9
        ));
    }
}
