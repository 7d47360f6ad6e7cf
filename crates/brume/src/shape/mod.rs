//! Regions of space: where a medium lives (and, later, simple surfaces).
//!
//! A shape answers one question for volumes: over which parameter interval is a ray inside it.
//! Every shape is convex, so that is one interval.
//!
//! Scene snippets:
//! `shape = { type = "box", min = [-1, 0, -1], max = [1, 2, 1] }`,
//! `shape = { type = "sphere", center = [0, 1, 0], radius = 1 }`, `shape = { type = "everywhere" }`.

mod cuboid;
mod mesh;
mod sphere;

pub use cuboid::Cuboid;
pub use mesh::ConvexMesh;
pub use sphere::Sphere;

use crate::math::{Aabb, Ray, Vec3};
use crate::param::{exact_array, finite3, problem, Problem};
use serde::Deserialize;

/// A closed set of shapes.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An axis-aligned box.
    Cuboid(Cuboid),
    /// A sphere.
    Sphere(Sphere),
    /// A closed convex triangle mesh (the pbrt front end's interface meshes).
    Convex(std::sync::Arc<ConvexMesh>),
    /// All of space.
    Everywhere,
}

impl Shape {
    /// The interval `[t0, t1] ⊂ [tmin, tmax]` of the ray inside the shape, if any.
    #[inline]
    pub fn interval(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        match self {
            Shape::Cuboid(c) => c.interval(ray, tmin, tmax),
            Shape::Sphere(s) => s.interval(ray, tmin, tmax),
            Shape::Convex(m) => m.interval(ray, tmin, tmax),
            Shape::Everywhere => (tmin <= tmax).then_some((tmin, tmax)),
        }
    }

    /// Whether `p` is inside (boundary included).
    #[inline]
    pub fn contains(&self, p: crate::math::Vec3) -> bool {
        match self {
            Shape::Cuboid(c) => c.aabb.contains(p),
            Shape::Sphere(s) => (p - s.center).length_squared() <= s.radius * s.radius,
            Shape::Convex(m) => m.contains(p),
            Shape::Everywhere => true,
        }
    }

    /// A bounding box (infinite for `Everywhere`).
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Cuboid(c) => c.aabb,
            Shape::Sphere(s) => s.bounds(),
            Shape::Convex(m) => m.bounds(),
            Shape::Everywhere => Aabb {
                min: crate::math::Vec3::splat(f64::NEG_INFINITY),
                max: crate::math::Vec3::splat(f64::INFINITY),
            },
        }
    }
}

/// A region of space in the scene file (`shape = { type = "box", min = [..], max = [..] }`,
/// `"sphere"` with `center` and `radius`, or `"everywhere"`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeDesc {
    #[serde(rename = "box")]
    Cuboid {
        #[serde(deserialize_with = "exact_array::min::deserialize")]
        min: [f64; 3],
        #[serde(deserialize_with = "exact_array::max::deserialize")]
        max: [f64; 3],
    },
    Sphere {
        #[serde(deserialize_with = "exact_array::center::deserialize")]
        center: [f64; 3],
        radius: f64,
    },
    Everywhere {},
}

impl ShapeDesc {
    /// Finite corners with `min ≤ max`, a finite centre and a radius > 0; `key` is the table's key
    /// path (`medium[0].shape`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        match self {
            ShapeDesc::Cuboid { min, max } => {
                finite3(&format!("{key}.min"), min)?;
                finite3(&format!("{key}.max"), max)?;
                if (0..3).any(|i| min[i] > max[i]) {
                    return Err(problem(
                        format!("{key}.max"),
                        format!("must be ≥ min on every axis (min {min:?}, max {max:?})"),
                    ));
                }
            }
            ShapeDesc::Sphere { center, radius } => {
                finite3(&format!("{key}.center"), center)?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(problem(
                        format!("{key}.radius"),
                        format!("must be finite and > 0, got {radius}"),
                    ));
                }
            }
            ShapeDesc::Everywhere {} => {}
        }
        Ok(())
    }

    /// The runtime region.
    pub fn build(&self) -> Shape {
        match self {
            ShapeDesc::Cuboid { min, max } => Shape::Cuboid(Cuboid {
                aabb: Aabb::new(Vec3::from_array(*min), Vec3::from_array(*max)),
            }),
            ShapeDesc::Sphere { center, radius } => Shape::Sphere(Sphere {
                center: Vec3::from_array(*center),
                radius: *radius,
            }),
            ShapeDesc::Everywhere {} => Shape::Everywhere,
        }
    }
}
