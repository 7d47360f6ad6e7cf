//! Trilinear interpolation inside one cell, in the classic polynomial form.
//!
//! Corners are ordered `b[(dx<<2)|(dy<<1)|dz]`, i.e. `[b000, b001, b010, b011, b100, b101, b110,
//! b111]` with `bXYZ` the value at offset `(X, Y, Z)` from the cell's low corner. The interpolant
//! over local coordinates `(x, y, z) ∈ [0,1]³` is
//! `f = a·xyz + b·yz + c·xz + d·xy + e·x + f·y + g·z + h`; the isosurface integrator uses the
//! coefficients ([`Cubic`]) directly to solve for ray–isosurface crossings.

use glam::DVec3;

/// The coefficients of the cell polynomial `a·xyz + b·yz + c·xz + d·xy + e·x + f·y + g·z + h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cubic {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
    pub f: f64,
    pub g: f64,
    pub h: f64,
}

impl Cubic {
    /// The coefficients from the eight corners (see the module docs for the order).
    #[inline(always)]
    pub fn from_corners(v: &[f32; 8]) -> Cubic {
        let [b000, b001, b010, b011, b100, b101, b110, b111] = v.map(f64::from);
        Cubic {
            a: b111 - b110 - b101 - b011 + b100 + b010 + b001 - b000,
            b: b011 - b010 - b001 + b000,
            c: b101 - b100 - b001 + b000,
            d: b110 - b100 - b010 + b000,
            e: b100 - b000,
            f: b010 - b000,
            g: b001 - b000,
            h: b000,
        }
    }

    /// The polynomial at local coordinates `p` (each in `[0,1]` inside the cell).
    #[inline(always)]
    pub fn eval(&self, p: DVec3) -> f64 {
        let (x, y, z) = (p.x, p.y, p.z);
        // Horner-style grouping of the same polynomial.
        (self.a * y * z + self.c * z + self.d * y + self.e) * x
            + (self.b * z + self.f) * y
            + self.g * z
            + self.h
    }

    /// The analytic gradient of the polynomial at `p` (local units).
    #[inline]
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        let (x, y, z) = (p.x, p.y, p.z);
        DVec3::new(
            self.a * y * z + self.c * z + self.d * y + self.e,
            self.a * x * z + self.b * z + self.d * x + self.f,
            self.a * x * y + self.b * y + self.c * x + self.g,
        )
    }
}

/// Trilinear interpolation of `v` at local coordinates `p` (the classic formula).
#[inline(always)]
pub fn trilinear(v: &[f32; 8], p: DVec3) -> f64 {
    Cubic::from_corners(v).eval(p)
}

/// Reference: seven nested linear interpolations (x, then y, then z).
pub fn trilinear_lerp(v: &[f32; 8], p: DVec3) -> f64 {
    let l = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let v = v.map(f64::from);
    let x00 = l(v[0], v[4], p.x);
    let x01 = l(v[1], v[5], p.x);
    let x10 = l(v[2], v[6], p.x);
    let x11 = l(v[3], v[7], p.x);
    let y0 = l(x00, x10, p.y);
    let y1 = l(x01, x11, p.y);
    l(y0, y1, p.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::mix64;

    #[test]
    fn classic_formula_equals_lerp() {
        let mut s = 7u64;
        let mut u = || {
            s = mix64(s);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let v: [f32; 8] = std::array::from_fn(|_| (u() * 20.0 - 10.0) as f32);
            let p = DVec3::new(u(), u(), u());
            let a = trilinear(&v, p);
            let b = trilinear_lerp(&v, p);
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            // Corners reproduce exactly.
            for (i, &c) in v.iter().enumerate() {
                let q = DVec3::new((i >> 2 & 1) as f64, (i >> 1 & 1) as f64, (i & 1) as f64);
                assert!((trilinear(&v, q) - c as f64).abs() < 1e-12);
            }
            // Analytic gradient vs central difference of the polynomial.
            let cu = Cubic::from_corners(&v);
            let h = 1e-5;
            let g = cu.gradient(p);
            for ax in 0..3 {
                let mut e = DVec3::ZERO;
                e[ax] = h;
                let fd = (cu.eval(p + e) - cu.eval(p - e)) / (2.0 * h);
                assert!((fd - g[ax]).abs() < 1e-6);
            }
        }
    }
}
