//! Procedural scalar fields baked into a [`Grid`] over a world box.
//!
//! Parameters (all lengths in world units):
//! - [`Bake`]: `min`, `max` (`[f64; 3]`, the world box, `min < max`), `resolution`
//!   (`[usize; 3]`, voxels per axis, each 2 ..= 4096; the total is bounded by the memory budget,
//!   checked before anything is allocated), `storage` (default `f32`).
//!   Voxel `(i, j, k)` sits at `min + (i, j, k)·(max − min)/(resolution − 1)`: the box corners
//!   are voxel centres.
//! - [`Field::Gaussians`]: a sum of isotropic Gaussians `Σ wᵢ·exp(−|x−cᵢ|²/(2σᵢ²))`
//!   (`centre`, `sigma > 0`, `weight`, any sign). Blobby implicit surfaces or soft puffs.
//! - [`Field::SdfFog`]: fog `density·(1 − smoothstep(−edge/2, edge/2, sdf))` of the union of
//!   spheres (`centre`, `radius > 0`) and boxes (`centre`, `half_size > 0`); `edge ≥ 0`
//!   (0 = hard edge), `density ≥ 0` (default 1).
//! - [`Field::Cloud`]: a noise-modulated ellipsoid: with `e = |(x−centre)/radii|`,
//!   `density·smoothstep(0, edge, 1 − e + amplitude·fbm(x))`; `edge > 0` (default 0.3),
//!   `amplitude` (default 0.5), `noise` ([`Noise`]).
//! - [`Field::SphereSdf`]: the raw signed distance `|x − centre| − radius` (negative inside),
//!   for isosurface tests. Its grid background is the largest distance inside the box plus one.
//! - [`Noise`]: seeded value-noise fBm in `[−1, 1]`; `seed` (default 0), `frequency` (cycles per
//!   world unit, default 1), `octaves` (1..=12, default 5), `lacunarity` (default 2), `gain`
//!   (default 0.5). Deterministic for a given seed on every platform.
//!
//! Fog fields have background 0.

use super::budget::{brick_count, grid_bytes, MemoryBudget};
use super::builder::Dense;
use super::policy::{Loaded, ValueCheck, ValuePolicy};
use super::raw::finish;
use super::{Grid, Storage, Transform};
use crate::param::exact_array;
use crate::sampler::mix64;
use crate::{Error, Result};
use glam::{DAffine3, DMat3, DVec3};
use rayon::prelude::*;
use serde::Deserialize;

/// The world box and resolution of a bake (see the module docs).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bake {
    #[serde(deserialize_with = "exact_array::min::deserialize")]
    pub min: [f64; 3],
    #[serde(deserialize_with = "exact_array::max::deserialize")]
    pub max: [f64; 3],
    #[serde(deserialize_with = "exact_array::resolution::deserialize")]
    pub resolution: [usize; 3],
    #[serde(default)]
    pub storage: Storage,
}

/// One Gaussian blob.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gaussian {
    #[serde(deserialize_with = "exact_array::centre::deserialize")]
    pub centre: [f64; 3],
    pub sigma: f64,
    pub weight: f64,
}

/// A primitive for [`Field::SdfFog`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "snake_case")]
pub enum Shape {
    Sphere {
        #[serde(deserialize_with = "exact_array::centre::deserialize")]
        centre: [f64; 3],
        radius: f64,
    },
    Box {
        #[serde(deserialize_with = "exact_array::centre::deserialize")]
        centre: [f64; 3],
        #[serde(deserialize_with = "exact_array::half_size::deserialize")]
        half_size: [f64; 3],
    },
}

/// Fractal value noise (see the module docs).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    pub seed: u64,
    pub frequency: f64,
    pub octaves: u32,
    pub lacunarity: f64,
    pub gain: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            seed: 0,
            frequency: 1.0,
            octaves: 5,
            lacunarity: 2.0,
            gain: 0.5,
        }
    }
}

fn one() -> f64 {
    1.0
}
fn edge_default() -> f64 {
    0.3
}
fn amp_default() -> f64 {
    0.5
}

/// A procedural field (see the module docs), tagged by `type = "..."`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", deny_unknown_fields, rename_all = "snake_case")]
pub enum Field {
    Gaussians {
        blobs: Vec<Gaussian>,
    },
    SdfFog {
        shapes: Vec<Shape>,
        edge: f64,
        #[serde(default = "one")]
        density: f64,
    },
    Cloud {
        #[serde(deserialize_with = "exact_array::centre::deserialize")]
        centre: [f64; 3],
        #[serde(deserialize_with = "exact_array::radii::deserialize")]
        radii: [f64; 3],
        #[serde(default = "one")]
        density: f64,
        #[serde(default = "edge_default")]
        edge: f64,
        #[serde(default = "amp_default")]
        amplitude: f64,
        #[serde(default)]
        noise: Noise,
    },
    SphereSdf {
        #[serde(deserialize_with = "exact_array::centre::deserialize")]
        centre: [f64; 3],
        radius: f64,
    },
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    if b <= a {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Signed distance of a shape.
pub fn shape_sdf(s: &Shape, p: DVec3) -> f64 {
    match s {
        Shape::Sphere { centre, radius } => (p - DVec3::from(*centre)).length() - radius,
        Shape::Box { centre, half_size } => {
            let q = (p - DVec3::from(*centre)).abs() - DVec3::from(*half_size);
            q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
        }
    }
}

/// Hash of a lattice point to `[−1, 1]`.
fn lattice(seed: u64, x: i64, y: i64, z: i64) -> f64 {
    let h = mix64(seed ^ mix64(x as u64 ^ mix64(y as u64 ^ mix64(z as u64 ^ 0x5851_f42d))));
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Value noise in `[−1, 1]` with quintic fade.
pub fn value_noise(seed: u64, p: DVec3) -> f64 {
    let f = p.floor();
    let u = p - f;
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let w = DVec3::new(fade(u.x), fade(u.y), fade(u.z));
    // Saturated at ±2⁶³ for huge coordinates (a frequency of 1e300): wrap to the next lattice
    // point rather than overflow.
    let (x, y, z) = (f.x as i64, f.y as i64, f.z as i64);
    let c: [f32; 8] = std::array::from_fn(|i| {
        lattice(
            seed,
            x.wrapping_add((i >> 2 & 1) as i64),
            y.wrapping_add((i >> 1 & 1) as i64),
            z.wrapping_add((i & 1) as i64),
        ) as f32
    });
    super::trilinear(&c, w)
}

/// Fractal Brownian motion of [`value_noise`], normalised to `[−1, 1]`.
pub fn fbm(n: &Noise, p: DVec3) -> f64 {
    let (mut sum, mut norm, mut amp, mut freq) = (0.0, 0.0, 1.0, n.frequency);
    for o in 0..n.octaves.clamp(1, 12) {
        sum += amp * value_noise(n.seed.wrapping_add(o as u64), p * freq);
        norm += amp;
        amp *= n.gain;
        freq *= n.lacunarity;
    }
    if norm > 0.0 {
        sum / norm
    } else {
        0.0
    }
}

impl Field {
    /// The field at world point `p`.
    pub fn eval(&self, p: DVec3) -> f64 {
        match self {
            Field::Gaussians { blobs } => blobs
                .iter()
                .map(|b| {
                    let r2 = (p - DVec3::from(b.centre)).length_squared();
                    b.weight * (-r2 / (2.0 * b.sigma * b.sigma)).exp()
                })
                .sum(),
            Field::SdfFog {
                shapes,
                edge,
                density,
            } => {
                let d = shapes
                    .iter()
                    .map(|s| shape_sdf(s, p))
                    .fold(f64::INFINITY, f64::min);
                density * (1.0 - smoothstep(-edge / 2.0, edge / 2.0, d))
            }
            Field::Cloud {
                centre,
                radii,
                density,
                edge,
                amplitude,
                noise,
            } => {
                let e = ((p - DVec3::from(*centre)) / DVec3::from(*radii)).length();
                density * smoothstep(0.0, *edge, 1.0 - e + amplitude * fbm(noise, p))
            }
            Field::SphereSdf { centre, radius } => (p - DVec3::from(*centre)).length() - radius,
        }
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let fin3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        let ok = match self {
            Field::Gaussians { blobs } => blobs
                .iter()
                .all(|b| fin3(&b.centre) && pos(b.sigma) && b.weight.is_finite()),
            Field::SdfFog {
                shapes,
                edge,
                density,
            } => {
                edge.is_finite()
                    && *edge >= 0.0
                    && density.is_finite()
                    && *density >= 0.0
                    && shapes.iter().all(|s| match s {
                        Shape::Sphere { centre, radius } => fin3(centre) && pos(*radius),
                        Shape::Box { centre, half_size } => {
                            fin3(centre) && half_size.iter().all(|&h| pos(h))
                        }
                    })
            }
            Field::Cloud {
                centre,
                radii,
                density,
                edge,
                amplitude,
                noise,
            } => {
                fin3(centre)
                    && radii.iter().all(|&r| pos(r))
                    && density.is_finite()
                    && *density >= 0.0
                    && pos(*edge)
                    && amplitude.is_finite()
                    && noise.frequency.is_finite()
                    && noise.lacunarity.is_finite()
                    && noise.gain.is_finite()
            }
            Field::SphereSdf { centre, radius } => fin3(centre) && radius.is_finite(),
        };
        if ok {
            Ok(())
        } else {
            Err("parameters out of range (see brume::grid::procedural)".into())
        }
    }
}

/// Bakes `field` over `bake`'s box into a grid called `name` (every value accepted, no budget
/// beyond the machine's RAM).
pub fn bake(name: &str, field: &Field, bake: &Bake) -> Result<Grid> {
    let mut budget = MemoryBudget::system_default();
    Ok(bake_checked(name, field, bake, ValuePolicy::ANY, "data", &mut budget)?.grid)
}

/// Bakes `field`, checking each value against `policy` (`purpose` names the use in messages) and
/// the memory against `budget` before anything is allocated: the f32 samples of the whole
/// resolution plus the grid if every brick were stored (the bound the resolution gives). The
/// grid's bytes are committed to `budget`.
pub fn bake_checked(
    name: &str,
    field: &Field,
    bake: &Bake,
    policy: ValuePolicy,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let err = |m: String| Error::Invalid(format!("procedural grid `{name}`: {m}"));
    field.validate().map_err(err)?;
    let r = bake.resolution;
    let lo = DVec3::from(bake.min);
    let hi = DVec3::from(bake.max);
    if r.iter().any(|&n| !(2..=4096).contains(&n)) {
        return Err(err(format!(
            "resolution {r:?} out of range (2..=4096 per axis)"
        )));
    }
    if !(lo.is_finite() && hi.is_finite() && lo.cmplt(hi).all()) {
        return Err(err("bake box needs finite min < max".into()));
    }
    let n = (r[0] * r[1]) as u64 * r[2] as u64;
    let samples = n.saturating_mul(4);
    let bound = samples.saturating_add(grid_bytes(brick_count(r), 0, bake.storage));
    budget.check(&format!("procedural grid `{name}` at {r:?}"), bound)?;
    if n > 1 << 32 {
        return Err(err(format!("resolution {r:?} holds more than 2³² voxels")));
    }
    let step = (hi - lo) / (DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64) - 1.0);
    let transform = Transform::from_affine(DAffine3::from_mat3_translation(
        DMat3::from_diagonal(step),
        lo,
    ))?;
    let mut data = vec![0.0f32; n as usize];
    data.par_chunks_mut(r[0] * r[1])
        .enumerate()
        .for_each(|(z, slab)| {
            for y in 0..r[1] {
                for x in 0..r[0] {
                    let p =
                        transform.index_to_world_point(DVec3::new(x as f64, y as f64, z as f64));
                    slab[x + r[0] * y] = field.eval(p) as f32;
                }
            }
        });
    let background = match field {
        Field::SphereSdf { .. } => data.iter().fold(0.0f32, |a, &b| a.max(b)) + 1.0,
        _ => 0.0,
    };
    let dense = Dense {
        name,
        dims: r,
        transform,
        background,
        storage: bake.storage,
        held: samples,
    };
    let mut check = ValueCheck::new(policy, bake.storage);
    let built = dense.build(|i| data.get(i).copied().unwrap_or(0.0), &mut check, budget)?;
    let path = std::path::PathBuf::from(format!("procedural grid `{name}`"));
    finish(built, &check, &path, &dense, purpose, budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_and_bounded() {
        let n = Noise::default();
        for i in 0..500 {
            let p = DVec3::new(i as f64 * 0.137, i as f64 * -0.071, 3.3);
            let v = fbm(&n, p);
            assert!((-1.0..=1.0).contains(&v));
            assert_eq!(v, fbm(&n, p));
        }
        let other = Noise {
            seed: 9,
            ..n.clone()
        };
        assert_ne!(fbm(&n, DVec3::splat(0.3)), fbm(&other, DVec3::splat(0.3)));
    }
}
