//! pbrt-v4's procedural cloud (`CloudMedium`): a box `[p0, p1]` in medium space whose density
//! comes from Perlin noise, evaluated at every lookup (nothing is baked).
//!
//! Density at a medium-space point `p` (pbrt-v4 `CloudMedium::Density`):
//! 1. `q = frequency · p`; when `wispiness > 0`, `q` is displaced twice by the noise gradient
//!    (forward differences, step 0.01): `q += ω·∇N(λ·q)` with (ω, λ) = (0.05·wispiness, 10),
//!    then (ω/2, 1.99·λ);
//! 2. `f = Σ_{i<5} ω_i N(λ_i q)` with ω = ½, ¼, …, and λ = 1, 1.99, 1.99², …;
//! 3. `d = clamp((1 − p_y)·4.5·density·f, 0, 1) + 2·max(0, ½ − p_y)`, clamped to `[0, 1]`.
//!
//! σa = d·sigma_a and σs = d·sigma_s (pbrt's cloud has no `scale`), no emission.
//!
//! Majorant: pbrt bounds d by 1 (`σmaj = σt`). brume uses the same bound refined by height, from
//! |N| ≤ 3/2: N is a blend of the corners' gradient terms with weights `w_c ≥ 0` summing to 1,
//! each term is `±u ± v` for two components of the corner offset `o_c`, so
//! `|N| ≤ Σ_c w_c |o_c|₁ = Σ_axes g(t)` with `g(t) = (1 − s(t))·t + s(t)·(1 − t)` and `s` the fade;
//! `g(t) − ½ = (t − ½)(1 − 2s(t)) ≤ 0` because `s` is increasing with `s(½) = ½`, so `|N| ≤ 3/2`.
//! Hence |f| ≤ (3/2)·(1 − 2⁻⁵), and over a ray piece whose `p_y` lies in `[y0, y1]`,
//! `d ≤ min(1, min(1, 4.5·|density|·|f|max·max|1 − y|) + 2·max(0, ½ − y0))` and
//! `d ≥ min(1, 2·max(0, ½ − y1))`. One segment per ray (the box interval).
//!
//! Parameters (`[[medium]] type = "pbrt_cloud"`, or pbrt's `"cloud"`):
//! - `p0`, `p1` (point, medium space, defaults (0,0,0) and (1,1,1), p0 < p1): the box;
//! - `density` (f64, default 1), `wispiness` (f64, default 1), `frequency` (f64, default 5);
//! - `sigma_a`, `sigma_s` (RGB ≥ 0, per unit length, default 1);
//! - `phase` (table, default isotropic; pbrt: HG `g`);
//! - TOML only: `transform` — the medium-to-world map is `translate + scale` (defaults 0 and 1).
//!
//! Scene snippet:
//! ```toml
//! [[medium]]
//! type = "pbrt_cloud"
//! p0 = [-1, 0, -1]
//! p1 = [1, 1, 1]
//! density = 1.0
//! sigma_s = 6.0
//! sigma_a = 0.5
//! ```

use super::{PointProperties, Segment};
use crate::math::{Aabb, Ray, Rgb, Vec3};
use crate::param::{exact_array, non_negative_rgb, one, one_rgb, ones3, problem};
use crate::param::{Problem, RgbDesc};
use crate::phase::Phase;
use crate::phase::PhaseDesc;
use glam::DAffine3;
use serde::Deserialize;

/// Ken Perlin's published permutation of 0..=255 (his reference "improved noise", 2002).
const PERM: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

/// A proven bound on |N| (see the module docs).
pub const NOISE_BOUND: f64 = 1.5;
/// Σ of the five octave weights ½ … 1/32.
const OCTAVE_WEIGHT_SUM: f64 = 1.0 - 1.0 / 32.0;

/// [`PERM`] repeated three times, so a sum of two table entries and a lattice coordinate
/// (each at most 256) indexes it without a mask: `P[i] = PERM[i mod 256]`.
const P: [u8; 768] = {
    let mut t = [0u8; 768];
    let mut i = 0;
    while i < 768 {
        t[i] = PERM[i % 256];
        i += 1;
    }
    t
};

/// Per gradient hash `h` (0..16), the gradient `(gx, gy, gz)` with entries in {−1, 0, 1}: Perlin's
/// 12 edge directions, four of them twice. The term `gx·dx + gy·dy + gz·dz` equals his
/// branching `±u ± v` exactly (adding a zero product changes at most the sign of a zero).
const GRAD: [[f64; 3]; 16] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
];

/// The gradient term of a corner with hash `h` (0..16) for offset `d`.
#[inline(always)]
fn grad(h: u8, d: [f64; 3]) -> f64 {
    let g = GRAD[h as usize];
    g[0] * d[0] + g[1] * d[1] + g[2] * d[2]
}

/// Quintic fade 6t⁵ − 15t⁴ + 10t³.
#[inline(always)]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline(always)]
fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// The gradient hashes (`& 15`) of the eight corners of lattice cell `(x, y, z)` (each in
/// 0..=255), corner `(i, j, k)` at index `(i<<2)|(j<<1)|k`.
#[inline(always)]
fn corner_hashes(x: usize, y: usize, z: usize) -> [u8; 8] {
    let (a, b) = (P[x] as usize + y, P[x + 1] as usize + y);
    let (aa, ab) = (P[a] as usize + z, P[a + 1] as usize + z);
    let (ba, bb) = (P[b] as usize + z, P[b + 1] as usize + z);
    [
        P[aa] & 15,
        P[aa + 1] & 15,
        P[ab] & 15,
        P[ab + 1] & 15,
        P[ba] & 15,
        P[ba + 1] & 15,
        P[bb] & 15,
        P[bb + 1] & 15,
    ]
}

/// The noise inside a cell with corner hashes `h`, at offset `d ∈ [0, 1)³` from its low corner.
#[inline(always)]
fn blend(h: &[u8; 8], d: [f64; 3]) -> f64 {
    let [dx, dy, dz] = d;
    let (ex, ey, ez) = (dx - 1.0, dy - 1.0, dz - 1.0);
    let w000 = grad(h[0], [dx, dy, dz]);
    let w100 = grad(h[4], [ex, dy, dz]);
    let w010 = grad(h[2], [dx, ey, dz]);
    let w110 = grad(h[6], [ex, ey, dz]);
    let w001 = grad(h[1], [dx, dy, ez]);
    let w101 = grad(h[5], [ex, dy, ez]);
    let w011 = grad(h[3], [dx, ey, ez]);
    let w111 = grad(h[7], [ex, ey, ez]);
    let (wx, wy, wz) = (fade(dx), fade(dy), fade(dz));
    let y0 = lerp(wy, lerp(wx, w000, w100), lerp(wx, w010, w110));
    let y1 = lerp(wy, lerp(wx, w001, w101), lerp(wx, w011, w111));
    let n = lerp(wz, y0, y1);
    if n.is_finite() {
        n
    } else {
        0.0
    }
}

/// Below this magnitude a coordinate's floor is an exact integer cast; above it (or for a
/// non-finite input) the lattice is taken from `f64::floor`.
const FAST_FLOOR: f64 = 1e15;

/// The lattice cell (coordinates mod 256) and the offset in it of one coordinate.
#[inline(always)]
fn split(v: f64) -> (usize, f64) {
    if v.abs() < FAST_FLOOR {
        let i = v as i64;
        let i = i - (v < i as f64) as i64;
        ((i & 255) as usize, v - i as f64)
    } else {
        let f = v.floor();
        // Saturating cast: non-finite or huge inputs still index the table safely.
        ((f as i64 & 255) as usize, v - f)
    }
}

/// Perlin's gradient noise at `p` (period 256 on each axis).
pub fn noise(p: Vec3) -> f64 {
    let (ix, dx) = split(p.x);
    let (iy, dy) = split(p.y);
    let (iz, dz) = split(p.z);
    blend(&corner_hashes(ix, iy, iz), [dx, dy, dz])
}

/// Forward-difference gradient of [`noise`] with step 0.01 (pbrt's `DNoise`). The four
/// evaluations share the cell's corner hashes when they fall in one cell (almost always).
pub fn dnoise(p: Vec3) -> Vec3 {
    const DELTA: f64 = 0.01;
    let (ix, dx) = split(p.x);
    let (iy, dy) = split(p.y);
    let (iz, dz) = split(p.z);
    let h = corner_hashes(ix, iy, iz);
    let n = blend(&h, [dx, dy, dz]);
    // The neighbour along one axis: in the same cell, or anywhere else.
    let along = |a: usize| {
        let mut q = p;
        q[a] += DELTA;
        let (i, d) = split(q[a]);
        let same = [ix, iy, iz][a] == i && d >= [dx, dy, dz][a];
        if same {
            let mut o = [dx, dy, dz];
            o[a] = d;
            blend(&h, o)
        } else {
            noise(q)
        }
    };
    Vec3::new(along(0) - n, along(1) - n, along(2) - n) / DELTA
}

/// The cloud medium (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct CloudMedium {
    /// The box in medium space.
    pub p0: Vec3,
    pub p1: Vec3,
    pub density: f64,
    pub wispiness: f64,
    pub frequency: f64,
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    pub phase: Phase,
    medium_to_world: DAffine3,
    world_to_medium: DAffine3,
    bounds: Aabb,
}

impl CloudMedium {
    /// Errors when the transform is singular, the box is empty or a parameter is not finite.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        p0: Vec3,
        p1: Vec3,
        density: f64,
        wispiness: f64,
        frequency: f64,
        sigma_a: Rgb,
        sigma_s: Rgb,
        phase: Phase,
        medium_to_world: DAffine3,
    ) -> crate::Result<Self> {
        let bad = |m: String| Err(crate::Error::Invalid(format!("cloud medium: {m}")));
        if !(p0.is_finite() && p1.is_finite() && p1.cmpgt(p0).all()) {
            return bad(format!(
                "need finite p0 < p1 componentwise, found {p0} and {p1}"
            ));
        }
        if !(density.is_finite() && wispiness.is_finite() && frequency.is_finite()) {
            return bad("density, wispiness and frequency must be finite".into());
        }
        if !(crate::math::is_finite(sigma_a)
            && crate::math::is_finite(sigma_s)
            && sigma_a.min_element() >= 0.0
            && sigma_s.min_element() >= 0.0)
        {
            return bad(format!(
                "sigma_a and sigma_s must be finite and >= 0, found {sigma_a} and {sigma_s}"
            ));
        }
        let det = medium_to_world.matrix3.determinant();
        if !(det.is_finite() && det.abs() > 1e-300 && medium_to_world.translation.is_finite()) {
            return bad("the medium-to-world transform is singular or not finite".into());
        }
        let world_to_medium = medium_to_world.inverse();
        let mut bounds = Aabb::EMPTY;
        for i in 0..8 {
            let q = Vec3::new(
                if i & 4 != 0 { p1.x } else { p0.x },
                if i & 2 != 0 { p1.y } else { p0.y },
                if i & 1 != 0 { p1.z } else { p0.z },
            );
            let w = medium_to_world.transform_point3(q);
            bounds = bounds.union(&Aabb { min: w, max: w });
        }
        Ok(CloudMedium {
            p0,
            p1,
            density,
            wispiness,
            frequency,
            sigma_a,
            sigma_s,
            phase,
            medium_to_world,
            world_to_medium,
            bounds,
        })
    }

    /// The medium-to-world transform.
    pub fn medium_to_world(&self) -> &DAffine3 {
        &self.medium_to_world
    }

    /// The world bounding box of the medium's box.
    pub fn world_bounds(&self) -> Aabb {
        self.bounds
    }

    /// The density at medium-space point `p` (pbrt's formula, not clipped to the box).
    pub fn density_medium(&self, p: Vec3) -> f64 {
        let mut q = p * self.frequency;
        if self.wispiness > 0.0 {
            let (mut omega, mut lambda) = (0.05 * self.wispiness, 10.0);
            for _ in 0..2 {
                q += dnoise(q * lambda) * omega;
                omega *= 0.5;
                lambda *= 1.99;
            }
        }
        let (mut f, mut omega, mut lambda) = (0.0, 0.5, 1.0);
        for _ in 0..5 {
            f += omega * noise(q * lambda);
            omega *= 0.5;
            lambda *= 1.99;
        }
        let d = ((1.0 - p.y) * 4.5 * self.density * f).clamp(0.0, 1.0);
        let d = (d + 2.0 * (0.5 - p.y).max(0.0)).clamp(0.0, 1.0);
        if d.is_nan() {
            0.0
        } else {
            d
        }
    }

    /// Bounds `(lower, upper)` on the density over medium-space heights `[y0, y1]`.
    pub fn density_bounds(&self, y0: f64, y1: f64) -> (f64, f64) {
        let a = 4.5 * self.density.abs() * NOISE_BOUND * OCTAVE_WEIGHT_SUM;
        let far = (1.0 - y0).abs().max((1.0 - y1).abs());
        let upper = ((a * far).min(1.0) + 2.0 * (0.5 - y0).max(0.0)).min(1.0);
        let lower = (2.0 * (0.5 - y1).max(0.0)).min(1.0);
        (lower, upper)
    }

    #[inline]
    fn inside(&self, q: Vec3) -> bool {
        q.cmpge(self.p0).all() && q.cmple(self.p1).all()
    }

    /// The density at world point `p` (0 outside the box).
    #[inline]
    pub fn density_at(&self, p: Vec3) -> f64 {
        let q = self.world_to_medium.transform_point3(p);
        if self.inside(q) {
            self.density_medium(q)
        } else {
            0.0
        }
    }

    #[inline]
    pub fn properties(&self, p: Vec3) -> PointProperties {
        let d = self.density_at(p);
        PointProperties {
            sigma_a: self.sigma_a * d,
            sigma_s: self.sigma_s * d,
            source: Rgb::ZERO,
            phase: self.phase,
        }
    }

    /// One segment over the ray's interval inside the box, bounded by its height range.
    pub fn majorants(&self, ray: &Ray, tmin: f64, tmax: f64, out: &mut Vec<Segment>) {
        let mray = Ray {
            o: self.world_to_medium.transform_point3(ray.o),
            d: self.world_to_medium.transform_vector3(ray.d),
        };
        let b = Aabb {
            min: self.p0,
            max: self.p1,
        };
        let Some((t0, t1)) = b.intersect(&mray, tmin, tmax) else {
            return;
        };
        if t0 >= t1 {
            return;
        }
        let y_at = |t: f64| {
            if mray.d.y == 0.0 {
                mray.o.y
            } else {
                mray.o.y + mray.d.y * t
            }
        };
        let (ya, yb) = (y_at(t0), y_at(t1));
        // The box clamps the heights (guards against rounding and infinite t).
        let clampy = |y: f64| {
            if y.is_nan() {
                self.p0.y
            } else {
                y.clamp(self.p0.y, self.p1.y)
            }
        };
        let (ya, yb) = (clampy(ya), clampy(yb));
        let (lo, hi) = self.density_bounds(ya.min(yb), ya.max(yb));
        let st = self.sigma_a + self.sigma_s;
        out.push(Segment {
            t0,
            t1,
            sigma_maj: st * hi,
            sigma_min: st * lo,
        });
    }
}

fn five() -> f64 {
    5.0
}

/// pbrt-v4's procedural cloud in the box `[p0, p1]`, placed by `p ↦ stretch ⊙ p + translate`.
/// `[[medium]] type = "pbrt_cloud"`: the scene file's description (parameters above).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PbrtCloudDesc {
    #[serde(default, deserialize_with = "exact_array::p0::deserialize")]
    pub p0: [f64; 3],
    #[serde(default = "ones3", deserialize_with = "exact_array::p1::deserialize")]
    pub p1: [f64; 3],
    #[serde(default = "one")]
    pub density: f64,
    #[serde(default = "one")]
    pub wispiness: f64,
    #[serde(default = "five")]
    pub frequency: f64,
    #[serde(default = "one_rgb")]
    pub sigma_a: RgbDesc,
    #[serde(default = "one_rgb")]
    pub sigma_s: RgbDesc,
    #[serde(default)]
    pub phase: PhaseDesc,
    #[serde(default, deserialize_with = "exact_array::translate::deserialize")]
    pub translate: [f64; 3],
    #[serde(
        default = "ones3",
        deserialize_with = "exact_array::stretch::deserialize"
    )]
    pub stretch: [f64; 3],
}

impl PbrtCloudDesc {
    /// Ranges, with `key` the medium's key path (`medium[0]`).
    pub fn check(&self, key: &str) -> Result<(), Problem> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let (p0, p1) = (&self.p0, &self.p1);
        if !(finite(p0) && finite(p1) && (0..3).all(|a| p0[a] < p1[a])) {
            return Err(problem(
                format!("{key}.p1"),
                "p0 and p1 must be finite with p0 < p1 componentwise",
            ));
        }
        for (k, v) in [
            ("density", self.density),
            ("wispiness", self.wispiness),
            ("frequency", self.frequency),
        ] {
            if !v.is_finite() {
                return Err(problem(format!("{key}.{k}"), "must be finite"));
            }
        }
        non_negative_rgb(&format!("{key}.sigma_a"), &self.sigma_a)?;
        non_negative_rgb(&format!("{key}.sigma_s"), &self.sigma_s)?;
        self.phase.check(&format!("{key}.phase"))?;
        if !finite(&self.translate) {
            return Err(problem(format!("{key}.translate"), "must be finite"));
        }
        if !self.stretch.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(problem(format!("{key}.stretch"), "must be finite and > 0"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The noise as first written (branching gradient terms, `f64::floor`, one hash chain per
    /// corner): the fast version must agree with it bit for bit.
    fn noise_reference(p: Vec3) -> f64 {
        let perm = |i: usize| PERM[i & 255] as usize;
        let grad = |x: usize, y: usize, z: usize, dx: f64, dy: f64, dz: f64| {
            let h = perm(perm(perm(x) + y) + z) & 15;
            let u = if h < 8 || h == 12 || h == 13 { dx } else { dy };
            let v = if h < 4 || h == 12 || h == 13 { dy } else { dz };
            (if h & 1 != 0 { -u } else { u }) + (if h & 2 != 0 { -v } else { v })
        };
        let f = p.floor();
        let d = p - f;
        let cell = |v: f64| (v as i64 & 255) as usize;
        let (ix, iy, iz) = (cell(f.x), cell(f.y), cell(f.z));
        let (dx, dy, dz) = (d.x, d.y, d.z);
        let w000 = grad(ix, iy, iz, dx, dy, dz);
        let w100 = grad(ix + 1, iy, iz, dx - 1.0, dy, dz);
        let w010 = grad(ix, iy + 1, iz, dx, dy - 1.0, dz);
        let w110 = grad(ix + 1, iy + 1, iz, dx - 1.0, dy - 1.0, dz);
        let w001 = grad(ix, iy, iz + 1, dx, dy, dz - 1.0);
        let w101 = grad(ix + 1, iy, iz + 1, dx - 1.0, dy, dz - 1.0);
        let w011 = grad(ix, iy + 1, iz + 1, dx, dy - 1.0, dz - 1.0);
        let w111 = grad(ix + 1, iy + 1, iz + 1, dx - 1.0, dy - 1.0, dz - 1.0);
        let (wx, wy, wz) = (fade(dx), fade(dy), fade(dz));
        let y0 = lerp(wy, lerp(wx, w000, w100), lerp(wx, w010, w110));
        let y1 = lerp(wy, lerp(wx, w001, w101), lerp(wx, w011, w111));
        let n = lerp(wz, y0, y1);
        if n.is_finite() {
            n
        } else {
            0.0
        }
    }

    fn dnoise_reference(p: Vec3) -> Vec3 {
        const DELTA: f64 = 0.01;
        let n = noise_reference(p);
        Vec3::new(
            noise_reference(p + Vec3::new(DELTA, 0.0, 0.0)) - n,
            noise_reference(p + Vec3::new(0.0, DELTA, 0.0)) - n,
            noise_reference(p + Vec3::new(0.0, 0.0, DELTA)) - n,
        ) / DELTA
    }

    #[test]
    fn fast_noise_and_gradient_equal_the_reference_bit_for_bit() {
        let mut s = crate::sampler::Sampler::from_seed(77);
        let mut points: Vec<Vec3> = (0..200_000)
            .map(|i| {
                let scale = [1.0, 10.0, 300.0, 1e6, 1e14][i % 5];
                let u = Vec3::new(s.next_f64(), s.next_f64(), s.next_f64());
                (u * 2.0 - 1.0) * scale
            })
            .collect();
        // Lattice points, cells' far edges (where p + 0.01 crosses into the next cell), huge
        // and non-finite coordinates.
        for v in [
            0.0, -0.0, 1.0, -1.0, 0.995, 0.99, -0.005, 255.999, 1e15, -1e15, 3e16, 1e300,
        ] {
            points.push(Vec3::splat(v));
            points.push(Vec3::new(v, 0.5, -0.25));
        }
        points.push(Vec3::new(f64::NAN, 0.5, 0.5));
        points.push(Vec3::new(f64::INFINITY, 0.5, 0.5));
        points.push(Vec3::new(0.5, f64::NEG_INFINITY, 0.5));
        for p in points {
            let (a, b) = (noise(p), noise_reference(p));
            assert!(
                a.to_bits() == b.to_bits() || a == b,
                "noise {p}: {a} vs {b}"
            );
            let (g, r) = (dnoise(p), dnoise_reference(p));
            for k in 0..3 {
                let same = g[k].to_bits() == r[k].to_bits() || g[k] == r[k];
                assert!(
                    same || (g[k].is_nan() && r[k].is_nan()),
                    "dnoise {p}: {g} vs {r}"
                );
            }
        }
    }
}
