//! A closed convex triangle mesh, held as the planes of its faces (the inside is where every
//! plane's half-space meets): the region a pbrt `trianglemesh` or `bilinearmesh` encloses.
//!
//! Parameters: the triangles (world space, outward winding: `(v1 − v0) × (v2 − v0)` points out
//! of the mesh). [`ConvexMesh::from_triangles`] refuses a mesh that is not closed (every edge
//! shared by exactly two triangles, once each way), is inward-facing, or is not convex — a
//! non-convex mesh's inside is several intervals along a ray, which brume's regions do not hold.
//! There is no scene-file form; the pbrt front end builds it (`Shape::Convex`).
//!
//! The ray's interval inside is the slab clip against every plane (Cyrus–Beck): one interval
//! `[t_enter, t_exit]`, so a medium clipped to the mesh costs one pass over the planes per ray.

use crate::math::{Aabb, Ray, Vec3};
use std::collections::HashMap;

/// A plane `n·p = d` with `n` the outward unit normal; the inside is `n·p ≤ d`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plane {
    n: Vec3,
    d: f64,
}

/// A closed convex mesh region (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexMesh {
    planes: Vec<Plane>,
    bounds: Aabb,
}

/// Bit pattern of a vertex, `-0.0` as `0.0` (welds the vertices faces share).
fn key(v: Vec3) -> [u64; 3] {
    (v + Vec3::ZERO).to_array().map(f64::to_bits)
}

impl ConvexMesh {
    /// The region `triangles` close; `Err` says why they close none (see the module docs).
    pub fn from_triangles(triangles: &[[Vec3; 3]]) -> Result<ConvexMesh, String> {
        let mut bounds = Aabb::EMPTY;
        for v in triangles.iter().flatten() {
            if !v.is_finite() {
                return Err("a vertex is not finite".into());
            }
            bounds = bounds.union(&Aabb { min: *v, max: *v });
        }
        let ext = bounds.max - bounds.min;
        if triangles.is_empty() || ext.min_element() <= 0.0 {
            return Err("its vertices do not span a non-zero volume".into());
        }
        // Closed: every directed edge once, and its reverse once.
        let mut ids: HashMap<[u64; 3], usize> = HashMap::new();
        let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
        for t in triangles {
            let i = t.map(|v| {
                let n = ids.len();
                *ids.entry(key(v)).or_insert(n)
            });
            for k in 0..3 {
                *edges.entry((i[k], i[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            if count != 1 || edges.get(&(b, a)) != Some(&1) {
                return Err(
                    "it is not closed (an edge is not shared by exactly two triangles, once each \
                     way round: a hole, a T-junction or inconsistent winding)"
                        .into(),
                );
            }
        }
        // Outward: positive signed volume.
        let volume: f64 = triangles
            .iter()
            .map(|t| t[0].dot(t[1].cross(t[2])) / 6.0)
            .sum();
        if volume.is_nan() || volume <= 0.0 {
            return Err(
                "its normals point into it (the medium would be outside it; brume's regions hold \
                 the medium inside)"
                    .into(),
            );
        }
        let tol = 1e-7 * ext.max_element();
        let mut planes: Vec<Plane> = Vec::new();
        for t in triangles {
            let c = (t[1] - t[0]).cross(t[2] - t[0]);
            let len = c.length();
            // Degenerate (zero-area) triangles bound nothing.
            if len.is_nan() || len <= 1e-12 * ext.max_element() * ext.max_element() {
                continue;
            }
            let n = c / len;
            let d = n.dot(t[0]);
            if !planes
                .iter()
                .any(|p| p.n.dot(n) > 1.0 - 1e-9 && (p.d - d).abs() <= tol)
            {
                planes.push(Plane { n, d });
            }
        }
        // Convex: every vertex on the inner side of every face's plane.
        for p in &planes {
            if triangles.iter().flatten().any(|v| p.n.dot(*v) - p.d > tol) {
                return Err(
                    "it is not convex (brume clips a medium to a convex mesh, a box or \
                            a sphere; split the medium or use a convex interface shape)"
                        .into(),
                );
            }
        }
        Ok(ConvexMesh { planes, bounds })
    }

    /// The interval `[t0, t1] ⊂ [tmin, tmax]` of the ray inside the mesh, if any.
    #[inline]
    pub fn interval(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (tmin, tmax);
        for p in &self.planes {
            let denom = p.n.dot(ray.d);
            let num = p.d - p.n.dot(ray.o);
            if denom == 0.0 {
                if num < 0.0 {
                    return None;
                }
                continue;
            }
            let t = num / denom;
            if denom < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Whether `p` is inside (boundary included).
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        self.planes.iter().all(|pl| pl.n.dot(p) <= pl.d)
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// How many distinct face planes bound it.
    pub fn plane_count(&self) -> usize {
        self.planes.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 12 outward triangles of a box.
    fn cube(lo: Vec3, hi: Vec3) -> Vec<[Vec3; 3]> {
        let v = |i: usize| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        };
        // Quads, counter-clockwise seen from outside.
        let quads = [
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
        ];
        quads
            .iter()
            .flat_map(|q| [[v(q[0]), v(q[1]), v(q[2])], [v(q[0]), v(q[2]), v(q[3])]])
            .collect()
    }

    #[test]
    fn a_cube_clips_like_its_box() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 3.0, 2.5));
        let m = ConvexMesh::from_triangles(&cube(lo, hi)).unwrap();
        assert_eq!(m.plane_count(), 6);
        let b = Aabb::new(lo, hi);
        for (o, d) in [
            (Vec3::new(0.1, 1.0, -5.0), Vec3::Z),
            (
                Vec3::new(-3.0, -2.0, 0.0),
                Vec3::new(1.0, 0.9, 0.8).normalize(),
            ),
            (
                Vec3::new(0.5, 1.5, 2.2),
                Vec3::new(-0.3, 1.0, 0.1).normalize(),
            ),
            (Vec3::new(5.0, 1.0, 2.2), Vec3::Y),
        ] {
            let r = Ray::new(o, d);
            let (a, c) = (m.interval(&r, 0.0, 1e9), b.intersect(&r, 0.0, 1e9));
            match (a, c) {
                (Some(a), Some(c)) => {
                    assert!((a.0 - c.0).abs() < 1e-12 && (a.1 - c.1).abs() < 1e-12)
                }
                (None, None) => {}
                other => panic!("{other:?}"),
            }
        }
        assert!(m.contains(Vec3::new(0.0, 1.0, 2.25)));
        assert!(!m.contains(Vec3::new(0.0, 1.0, 2.6)));
    }

    #[test]
    fn open_inward_and_concave_meshes_are_refused() {
        let c = cube(Vec3::ZERO, Vec3::ONE);
        let e = ConvexMesh::from_triangles(&c[..11]).unwrap_err();
        assert!(e.contains("not closed"), "{e}");
        let inward: Vec<[Vec3; 3]> = c.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let e = ConvexMesh::from_triangles(&inward).unwrap_err();
        assert!(e.contains("point into it"), "{e}");
        // Push the +z face's centre in: a closed, outward, non-convex mesh (a dimple).
        let mut dimpled: Vec<[Vec3; 3]> = c[..10].to_vec();
        let (a, b, cc, d) = (
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        );
        let m = Vec3::new(0.5, 0.5, 0.5);
        dimpled.extend([[a, b, m], [b, cc, m], [cc, d, m], [d, a, m]]);
        let e = ConvexMesh::from_triangles(&dimpled).unwrap_err();
        assert!(e.contains("not convex"), "{e}");
    }
}
