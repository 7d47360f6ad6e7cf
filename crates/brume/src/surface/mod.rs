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
use crate::param::RgbDesc;
use crate::param::{exact_array, finite3, half_rgb, nonzero_direction, unit_rgb, Problem};
use crate::shape::{ShapeDesc, Sphere};
use serde::Deserialize;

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

/// A run of consecutive surfaces under one box: a ray that misses the box skips the run. Mesh
/// triangles come in runs of up to [`GROUP`]; every other surface is a run of its own with no box
/// (planes are unbounded, spheres and boxes are their own bounds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Group {
    /// `None`: test the run's surfaces without a box.
    pub bounds: Option<Aabb>,
    pub start: usize,
    pub end: usize,
}

/// Most triangles in one [`Group`].
pub const GROUP: usize = 8;

/// The runs of `surfaces` (see [`Group`]), covering them in order.
pub fn groups(surfaces: &[Surface]) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    for (i, s) in surfaces.iter().enumerate() {
        let tri = match s.geometry {
            Geometry::Triangle { p0, p1, p2 }
                if (p0.is_finite() && p1.is_finite() && p2.is_finite()) =>
            {
                Some(Aabb::new(p0.min(p1).min(p2), p0.max(p1).max(p2)))
            }
            _ => None,
        };
        match (tri, out.last_mut()) {
            (Some(b), Some(g)) if g.bounds.is_some() && g.end == i && g.end - g.start < GROUP => {
                g.bounds = g.bounds.map(|a| a.union(&b));
                g.end = i + 1;
            }
            (bounds, _) => out.push(Group {
                bounds,
                start: i,
                end: i + 1,
            }),
        }
    }
    out
}

/// The nearest hit among `surfaces` (in runs `groups`, see [`groups`]; empty: no runs) in
/// `(tmin, tmax)`, with the normal turned to face the ray.
pub fn nearest(
    surfaces: &[Surface],
    groups: &[Group],
    ray: &Ray,
    tmin: f64,
    tmax: f64,
) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut limit = tmax;
    let mut visit = |index: usize, s: &Surface, limit: &mut f64| {
        if let Some((t, n)) = s.geometry.intersect(ray, tmin, *limit) {
            *limit = t;
            let normal = if n.dot(ray.d) > 0.0 { -n } else { n };
            best = Some(Hit { t, normal, index });
        }
    };
    if groups.is_empty() {
        for (i, s) in surfaces.iter().enumerate() {
            visit(i, s, &mut limit);
        }
    } else {
        for g in groups {
            if let Some(b) = g.bounds {
                if b.intersect(ray, tmin, limit).is_none() {
                    continue;
                }
            }
            for (i, s) in surfaces[g.start..g.end].iter().enumerate() {
                visit(g.start + i, s, &mut limit);
            }
        }
    }
    best
}

/// Whether anything among `surfaces` (in runs `groups`, see [`nearest`]) blocks the ray over
/// `(tmin, tmax)`.
pub fn occluded(surfaces: &[Surface], groups: &[Group], ray: &Ray, tmin: f64, tmax: f64) -> bool {
    if groups.is_empty() {
        return surfaces
            .iter()
            .any(|s| s.geometry.intersect(ray, tmin, tmax).is_some());
    }
    groups.iter().any(|g| {
        let reached = match g.bounds {
            None => true,
            Some(b) => b.intersect(ray, tmin, tmax).is_some(),
        };
        reached
            && surfaces[g.start..g.end]
                .iter()
                .any(|s| s.geometry.intersect(ray, tmin, tmax).is_some())
    })
}

fn origin() -> [f64; 3] {
    [0.0; 3]
}

fn up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// `[[surface]]`: an opaque Lambertian surface.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SurfaceDesc {
    Plane {
        #[serde(
            default = "origin",
            deserialize_with = "exact_array::point::deserialize"
        )]
        point: [f64; 3],
        #[serde(default = "up", deserialize_with = "exact_array::normal::deserialize")]
        normal: [f64; 3],
        #[serde(default = "half_rgb")]
        albedo: RgbDesc,
    },
    #[serde(rename = "box")]
    Cuboid {
        #[serde(deserialize_with = "exact_array::min::deserialize")]
        min: [f64; 3],
        #[serde(deserialize_with = "exact_array::max::deserialize")]
        max: [f64; 3],
        #[serde(default = "half_rgb")]
        albedo: RgbDesc,
    },
    Sphere {
        #[serde(deserialize_with = "exact_array::center::deserialize")]
        center: [f64; 3],
        radius: f64,
        #[serde(default = "half_rgb")]
        albedo: RgbDesc,
    },
}

impl SurfaceDesc {
    /// Ranges, with `key` the surface's key path (`surface[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        let k = key;
        match self {
            SurfaceDesc::Plane {
                point,
                normal,
                albedo,
            } => {
                finite3(&format!("{k}.point"), point)?;
                nonzero_direction(&format!("{k}.normal"), normal)?;
                unit_rgb(&format!("{k}.albedo"), albedo)?;
            }
            SurfaceDesc::Cuboid { min, max, albedo } => {
                ShapeDesc::Cuboid {
                    min: *min,
                    max: *max,
                }
                .check(k)?;
                unit_rgb(&format!("{k}.albedo"), albedo)?;
            }
            SurfaceDesc::Sphere {
                center,
                radius,
                albedo,
            } => {
                ShapeDesc::Sphere {
                    center: *center,
                    radius: *radius,
                }
                .check(k)?;
                unit_rgb(&format!("{k}.albedo"), albedo)?;
            }
        }
        Ok(())
    }

    /// The runtime surface.
    pub fn build(&self) -> Surface {
        match self {
            SurfaceDesc::Plane {
                point,
                normal,
                albedo,
            } => Surface {
                geometry: Geometry::Plane {
                    point: Vec3::from_array(*point),
                    normal: Vec3::from_array(*normal).normalize(),
                },
                albedo: Rgb::from(*albedo),
            },
            SurfaceDesc::Cuboid { min, max, albedo } => Surface {
                geometry: Geometry::Cuboid(Aabb::new(
                    Vec3::from_array(*min),
                    Vec3::from_array(*max),
                )),
                albedo: Rgb::from(*albedo),
            },
            SurfaceDesc::Sphere {
                center,
                radius,
                albedo,
            } => Surface {
                geometry: Geometry::Sphere(Sphere {
                    center: Vec3::from_array(*center),
                    radius: *radius,
                }),
                albedo: Rgb::from(*albedo),
            },
        }
    }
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
        let h = nearest(&surfaces, &[], &down, 0.0, f64::INFINITY).unwrap();
        assert_eq!((h.index, h.t), (1, 3.0));
        assert_eq!(h.normal, Vec3::Y);
        let side = Ray::new(Vec3::new(5.0, 1.0, 0.5), -Vec3::X);
        let h = nearest(&surfaces, &[], &side, 0.0, f64::INFINITY).unwrap();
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
            &[],
            &Ray::new(Vec3::new(5.0, 1.0, 0.5), Vec3::X),
            0.0,
            1e9
        ));
    }

    #[test]
    fn runs_under_boxes_give_the_hits_of_a_plain_loop() {
        let mut r = crate::sampler::Sampler::from_seed(5);
        let mut u3 = || Vec3::new(r.next_f64(), r.next_f64(), r.next_f64()) * 4.0 - 2.0;
        let mut surfaces = vec![Surface {
            geometry: Geometry::Plane {
                point: Vec3::new(0.0, -1.5, 0.0),
                normal: Vec3::Y,
            },
            albedo: Rgb::ONE,
        }];
        for _ in 0..40 {
            let c = u3();
            let (a, b) = (u3() * 0.2, u3() * 0.2);
            surfaces.push(Surface {
                geometry: Geometry::Triangle {
                    p0: c,
                    p1: c + a,
                    p2: c + b,
                },
                albedo: Rgb::ONE,
            });
        }
        let g = groups(&surfaces);
        assert_eq!(g.len(), 1 + 40usize.div_ceil(GROUP));
        assert!(g.windows(2).all(|w| w[0].end == w[1].start));
        let (mut hits, mut skipped) = (0, 0);
        for _ in 0..20_000 {
            let ray = Ray::new(u3() * 2.0, u3());
            let tmax = 5.0;
            let plain = nearest(&surfaces, &[], &ray, 1e-9, tmax);
            assert_eq!(nearest(&surfaces, &g, &ray, 1e-9, tmax), plain);
            assert_eq!(
                occluded(&surfaces, &g, &ray, 1e-9, tmax),
                occluded(&surfaces, &[], &ray, 1e-9, tmax)
            );
            hits += usize::from(plain.is_some_and(|h| h.index > 0));
            skipped += g
                .iter()
                .filter(|x| {
                    x.bounds
                        .is_some_and(|b| b.intersect(&ray, 1e-9, tmax).is_none())
                })
                .count();
        }
        assert!(
            hits > 100 && skipped > 20_000,
            "{hits} triangle hits, {skipped} runs skipped"
        );
    }
}
