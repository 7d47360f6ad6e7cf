//! The equal-area octahedral mapping between the unit square and the unit sphere (Clarberg,
//! "Fast equal-area mapping of the (hemi)sphere using SIMD", 2008), the parameterisation of
//! pbrt-v4's image environment maps (`EqualAreaSquareToSphere` / `EqualAreaSphereToSquare`).
//!
//! Square coordinates `(s, t) ∈ [0, 1]²` are first centred, `(u, v) = (2s − 1, 2t − 1)`. The
//! inner diamond `|u| + |v| ≤ 1` is the hemisphere `z ≥ 0` (its centre is +z), the four outer
//! triangles fold over onto `z ≤ 0` (the four corners are −z). With `r = 1 − |1 − |u| − |v||`
//! the "radius" (distance from the pole in the octahedron's L1 metric):
//! - `z = ±(1 − r²)` (sign of `1 − |u| − |v|`),
//! - `φ = π/4 · ((|v| − |u|)/r + 1)` in the first quadrant, mirrored by the signs of `u`, `v`,
//! - `(x, y) = r·√(2 − r²)·(cos φ, sin φ)`.
//!
//! The inverse takes `r = √(1 − |z|)`, computed here as `√(x² + y²) / √(1 + |z|)` (the same
//! number, without the cancellation near the poles), and `φ` from `atan(min/max)` of `|x|`, `|y|`.
//!
//! Jacobian: the map is area-preserving up to the constant `dω = 4π · ds dt` (the whole square
//! covers the sphere once), so each pixel of an `N × N` map subtends exactly `4π / N²`
//! steradians and a density `p(s, t)` on the square is the solid-angle density `p / 4π`.
//!
//! Boundary: the square's edges are glued to themselves — `(0, t) ~ (0, 1 − t)`,
//! `(1, t) ~ (1, 1 − t)`, `(s, 0) ~ (1 − s, 0)`, `(s, 1) ~ (1 − s, 1)` — which is pbrt-v4's
//! `OctahedralSphere` wrap mode for filtered lookups outside the square. Nearest-texel lookups
//! (what pbrt-v4's `ImageInfiniteLight` uses, and brume) never leave the square.

use crate::math::Vec3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Solid angle per unit square area: `dω / (ds dt)`.
pub const JACOBIAN: f64 = 4.0 * PI;

/// Square `(s, t) ∈ [0, 1]²` → unit direction.
pub fn square_to_sphere(s: f64, t: f64) -> Vec3 {
    let (u, v) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let (au, av) = (u.abs(), v.abs());
    let signed = 1.0 - (au + av);
    let r = 1.0 - signed.abs();
    let phi = if r == 0.0 {
        FRAC_PI_4
    } else {
        ((av - au) / r + 1.0) * FRAC_PI_4
    };
    let z = (1.0 - r * r).copysign(signed);
    let rho = r * (2.0 - r * r).max(0.0).sqrt();
    let (sin_phi, cos_phi) = phi.sin_cos();
    Vec3::new((rho * cos_phi).copysign(u), (rho * sin_phi).copysign(v), z)
}

/// Direction (need not be unit, must not be zero) → square `(s, t) ∈ [0, 1]²`.
pub fn sphere_to_square(d: Vec3) -> (f64, f64) {
    let d = d.normalize_or_zero();
    let (ax, ay, az) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = ((ax * ax + ay * ay) / (1.0 + az)).sqrt();
    let (a, b) = (ax.max(ay), ax.min(ay));
    let mut phi = if a == 0.0 {
        0.0
    } else {
        (b / a).atan() / FRAC_PI_2
    };
    if ax < ay {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        (u, v) = (1.0 - v, 1.0 - u);
    }
    let u = u.copysign(d.x);
    let v = v.copysign(d.y);
    ((u + 1.0) * 0.5, (v + 1.0) * 0.5)
}

/// The texel `(x, y)` of an `n × n` map containing square point `(s, t)` (clamped to the map).
#[inline]
pub fn texel(s: f64, t: f64, n: usize) -> (usize, usize) {
    let f = |c: f64| ((c * n as f64).max(0.0) as usize).min(n - 1);
    (f(s), f(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poles_and_axes() {
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-12;
        assert!(close(square_to_sphere(0.5, 0.5), Vec3::Z));
        assert!(close(square_to_sphere(0.0, 0.0), -Vec3::Z));
        assert!(close(square_to_sphere(1.0, 0.5), Vec3::X));
        assert!(close(square_to_sphere(0.5, 1.0), Vec3::Y));
        assert!(close(square_to_sphere(0.0, 0.5), -Vec3::X));
        let (s, t) = sphere_to_square(Vec3::new(0.0, -1.0, 0.0));
        assert!((s - 0.5).abs() < 1e-12 && t.abs() < 1e-12);
    }
}
