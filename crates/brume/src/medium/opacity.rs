//! The densest medium f64 tracking can resolve, checked once when a scene is built.
//!
//! Delta and ratio tracking advance `t` by steps of about `1/σmaj`. Once a step falls below half
//! an ulp of `t` (or of the coordinates of the point it names) the walk no longer moves: it meets
//! null collisions at the same point until [`crate::tracking::MAX_TENTATIVE`] cuts it, and the
//! image comes out darker than it should. This happens at `σmaj·L ≳ 10¹⁶` for a medium of size
//! `L` (f64 has 53 bits: 2⁵³ ≈ 9·10¹⁵), e.g. a homogeneous sphere with σs = 10¹⁷, a grid whose
//! voxels are 10¹⁰⁰ long, or a chromatic medium with σa = [10²⁹⁹, 0.1, 0.1].
//!
//! [`Medium::majorant_extent`] gives a medium's largest majorant over channels and the length it
//! applies over (its world bounding-box diagonal); a scene whose product exceeds
//! [`MAX_OPTICAL_EXTENT`] = 10¹² is refused ([`unresolvable`]). The threshold: at σ·L = 10¹² a
//! mean step `L/10¹²` is still ~4500 ulps of coordinates of size `L` (2⁵²/10¹²), so tracking
//! works with room to spare for positions a few times farther out than the medium's size, while
//! nothing physical needs more — an optical depth of 10¹² is opaque (its transmittance is
//! `e^(−10¹²) = 0` in f64 from an optical depth of ~745 on), and the medium is then better a
//! surface. The cap on tentative collisions stays as a safety net for what this check cannot see
//! (e.g. a medium far from the origin compared with its size).
//!
//! Media without a finite extent are not checked: a homogeneous medium filling all space has an
//! exact majorant (every tentative collision is real, so tracking never stalls), and a grid or
//! RGB grid with a non-zero background reaches everywhere. A height fog's length is its band's
//! thickness (28 falloff lengths), the distance a vertical ray spends in it.

use super::Medium;
use crate::math::{max_component, Aabb};

/// The largest majorant optical depth across a medium's extent that a scene may have (see the
/// module docs for the choice).
pub const MAX_OPTICAL_EXTENT: f64 = 1e12;

/// The length of a box's diagonal (`None` when empty or not finite).
fn diagonal(b: &Aabb) -> Option<f64> {
    if b.is_empty() {
        return None;
    }
    let d = b.extent().length();
    d.is_finite().then_some(d)
}

impl Medium {
    /// The largest majorant over channels (per unit length) and the world length it applies over
    /// (the bounding-box diagonal); `None` when the medium has no finite extent (see the module
    /// docs).
    pub fn majorant_extent(&self) -> Option<(f64, f64)> {
        match self {
            Medium::Homogeneous(m) => {
                let l = diagonal(&m.shape.bounds())?;
                Some((max_component(m.coeffs.sigma_t()), l))
            }
            Medium::HeightFog(m) => Some((
                max_component(m.sigma_a + m.sigma_s) * m.density.max(0.0),
                super::height_fog::TOP_FALLOFFS * m.falloff,
            )),
            Medium::Grid(m) => {
                let l = diagonal(&m.density.world_bbox())?;
                let hi = (m.ranges.global_range().1 as f64).max(0.0);
                Some((max_component(m.sigma_a + m.sigma_s) * hi, l))
            }
            Medium::RgbGrid(m) => {
                let l = diagonal(&m.world_bounds())?;
                let top = |c: &super::Channel| match c {
                    super::Channel::Constant(v) => v.max(0.0),
                    super::Channel::Grid { grid, .. } => (grid.value_range().1 as f64).max(0.0),
                };
                let sigma = (0..3)
                    .map(|c| (top(&m.sigma_a[c]) + top(&m.sigma_s[c])) * m.scale)
                    .fold(0.0, f64::max);
                Some((sigma, l))
            }
            Medium::Cloud(m) => {
                let l = diagonal(&m.world_bounds())?;
                // The density is at most 1 (pbrt's bound).
                Some((max_component(m.sigma_a + m.sigma_s), l))
            }
        }
    }
}

/// Why `m` cannot be tracked in f64, when its majorant optical depth across its extent exceeds
/// [`MAX_OPTICAL_EXTENT`] (or is not finite); `None` when it can. The message says what to do.
pub fn unresolvable(m: &Medium) -> Option<String> {
    let (sigma, length) = m.majorant_extent()?;
    let depth = sigma * length;
    if depth <= MAX_OPTICAL_EXTENT || (sigma == 0.0 || length == 0.0) {
        return None;
    }
    Some(format!(
        "the medium is opaque at this density: its largest extinction σt = {} per unit length \
         over its extent of {} (bounding-box diagonal) is an optical depth of {}, beyond the \
         {MAX_OPTICAL_EXTENT:e} that f64 tracking can resolve (free-flight steps would no longer \
         move along the ray); lower the density (σa, σs, `scale`, the grid's values or its size) \
         or use a surface for an opaque object",
        short(sigma),
        short(length),
        short(depth)
    ))
}

/// `x` with four significant digits, in scientific notation when far from 1.
fn short(x: f64) -> String {
    if (1e-3..1e6).contains(&x.abs()) {
        format!("{}", (x * 1e4).round() / 1e4)
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::{Coefficients, Homogeneous};
    use crate::phase::Phase;
    use crate::shape::{Shape, Sphere};
    use glam::DVec3;

    fn sphere(sigma_s: f64) -> Medium {
        Medium::Homogeneous(Homogeneous {
            shape: Shape::Sphere(Sphere {
                center: DVec3::ZERO,
                radius: 1.0,
            }),
            coeffs: Coefficients {
                sigma_s: crate::math::Rgb::splat(sigma_s),
                ..Default::default()
            },
            phase: Phase::default(),
        })
    }

    #[test]
    fn the_threshold_is_on_optical_depth_across_the_extent() {
        // Diagonal of the unit sphere's box: 2√3.
        let l = 2.0 * 3f64.sqrt();
        assert!(unresolvable(&sphere(0.99 * MAX_OPTICAL_EXTENT / l)).is_none());
        let m = unresolvable(&sphere(1.01 * MAX_OPTICAL_EXTENT / l)).expect("refused");
        assert!(m.contains("opaque") && m.contains("surface"), "{m}");
        assert!(unresolvable(&sphere(f64::INFINITY)).is_some());
        let everywhere = Medium::Homogeneous(Homogeneous {
            shape: Shape::Everywhere,
            coeffs: Coefficients {
                sigma_s: crate::math::Rgb::splat(1e300),
                ..Default::default()
            },
            phase: Phase::default(),
        });
        assert!(unresolvable(&everywhere).is_none());
    }
}
