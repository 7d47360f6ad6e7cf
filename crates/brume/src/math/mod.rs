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

/// `⌊x⌋` as an integer without a libm call (the baseline x86-64 target has no rounding
/// instruction, so `f64::floor` is a function call). Exact for |x| < 2³¹; saturates beyond, and
/// NaN gives 0 (callers clamp or reject such coordinates before using them).
#[inline(always)]
pub fn floor_i32(x: f64) -> i32 {
    let i = x as i32;
    i - ((x < i as f64) as i32)
}

/// [`floor_i32`] per component.
#[inline(always)]
pub fn floor_ivec3(p: glam::DVec3) -> glam::IVec3 {
    glam::IVec3::new(floor_i32(p.x), floor_i32(p.y), floor_i32(p.z))
}

/// `1 - exp(-x)` computed without cancellation for small `x`.
#[inline]
pub fn one_minus_exp_neg(x: f64) -> f64 {
    -(-x).exp_m1()
}

#[cfg(test)]
mod floor_tests {
    use super::*;

    #[test]
    fn floor_i32_matches_floor() {
        for x in [
            -2.5,
            -2.0,
            -1e-300,
            -0.0,
            0.0,
            0.5,
            1.0,
            7.999_999,
            1e9,
            -1e9,
            2147483646.5,
        ] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
        assert_eq!(floor_i32(f64::NAN), 0);
    }
}
