//! Small geometric and colour types shared by every module.
//!
//! `Vec3` is `f64`: rays, transforms and transport are computed in double precision, so grids far
//! from the origin and extreme voxel sizes stay accurate; stored voxel data is `f32`.

mod aabb;
mod frame;
mod ray;

pub use aabb::Aabb;
pub use frame::Frame;
pub use ray::Ray;

/// A point or direction in world space (double precision).
pub type Vec3 = glam::DVec3;
/// Linear RGB radiance or coefficient (Rec.709 primaries).
pub type Rgb = glam::DVec3;

/// Maximum component.
#[inline]
pub fn max_component(v: Rgb) -> f64 {
    v.x.max(v.y).max(v.z)
}

/// Mean of the three components.
#[inline]
pub fn average(v: Rgb) -> f64 {
    (v.x + v.y + v.z) / 3.0
}

/// Rec.709 luminance of a linear RGB value.
#[inline]
pub fn luminance(v: Rgb) -> f64 {
    0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z
}

/// True when all components are finite.
#[inline]
pub fn is_finite(v: Rgb) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// `exp(-tau)` per channel.
#[inline]
pub fn exp_neg(tau: Rgb) -> Rgb {
    Rgb::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp())
}

/// `1 - exp(-x)` computed without cancellation for small `x`.
#[inline]
pub fn one_minus_exp_neg(x: f64) -> f64 {
    -(-x).exp_m1()
}
