//! A sphere.
//!
//! Parameters: `center` ([f64; 3], world units), `radius` (f64 > 0, world units).
//! Scene snippet: `shape = { type = "sphere", center = [0, 1, 0], radius = 1 }`.

use crate::math::{Aabb, Ray, Vec3};

/// A sphere region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f64,
}

impl Sphere {
    /// Chord interval by the numerically stable quadratic (distance to the chord's midpoint).
    #[inline]
    pub fn interval(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        let oc = self.center - ray.o;
        let tm = oc.dot(ray.d); // parameter of the point closest to the centre
        let closest = oc - ray.d * tm;
        let h2 = self.radius * self.radius - closest.length_squared();
        if h2 < 0.0 {
            return None;
        }
        let h = h2.sqrt();
        let t0 = (tm - h).max(tmin);
        let t1 = (tm + h).min(tmax);
        (t0 <= t1).then_some((t0, t1))
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            self.center - Vec3::splat(self.radius),
            self.center + Vec3::splat(self.radius),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chord_length_matches_geometry() {
        let s = Sphere {
            center: Vec3::ZERO,
            radius: 2.0,
        };
        // A ray at offset b from the centre has chord 2·sqrt(r² − b²).
        for b in [0.0, 0.5, 1.0, 1.9] {
            let r = Ray::new(Vec3::new(b, 0.0, -10.0), Vec3::Z);
            let (t0, t1) = s.interval(&r, 0.0, f64::INFINITY).unwrap();
            assert!((t1 - t0 - 2.0 * (4.0f64 - b * b).sqrt()).abs() < 1e-12);
        }
        let inside = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(s.interval(&inside, 0.0, f64::INFINITY), Some((0.0, 2.0)));
        assert!(s
            .interval(&Ray::new(Vec3::new(3.0, 0.0, -10.0), Vec3::Z), 0.0, 1e9)
            .is_none());
    }
}
