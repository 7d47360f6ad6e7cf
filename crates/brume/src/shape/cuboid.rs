//! An axis-aligned box.
//!
//! Parameters: `min`, `max` ([f64; 3], world units; min ≤ max per axis).
//! Scene snippet: `shape = { type = "box", min = [-1, 0, -1], max = [1, 2, 1] }`.

use crate::math::{Aabb, Ray};

/// An axis-aligned box region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    pub aabb: Aabb,
}

impl Cuboid {
    #[inline]
    pub fn interval(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        self.aabb.intersect(ray, tmin, tmax)
    }
}
