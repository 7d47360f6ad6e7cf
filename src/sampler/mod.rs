//! Random numbers and warps.
//!
//! Every pixel sample owns a small-state PCG generator seeded from (scene seed, pixel, sample
//! index) only, so an image is bit-identical whatever the thread count or tile order.

pub mod distribution;
pub mod warp;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// The per-sample random number generator.
pub struct Sampler {
    rng: Pcg32,
}

/// SplitMix64 finaliser: a bijective 64-bit mix.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

impl Sampler {
    /// The generator for sample `sample` of pixel `(x, y)` under scene seed `seed`.
    pub fn for_pixel(seed: u64, x: u32, y: u32, sample: u32) -> Self {
        let pixel = ((y as u64) << 32) | x as u64;
        let state = mix64(seed ^ mix64(pixel ^ mix64(sample as u64 + 0x9e3779b97f4a7c15)));
        let stream = mix64(state ^ 0x2545f4914f6cdd1d);
        Sampler {
            rng: Pcg32::new(state, stream),
        }
    }

    /// A generator from a single 64-bit seed (tests, meters).
    pub fn from_seed(seed: u64) -> Self {
        Sampler {
            rng: Pcg32::seed_from_u64(seed),
        }
    }

    /// A uniform number in `[0, 1)` with 53 bits of precision.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Two uniform numbers in `[0, 1)`.
    #[inline]
    pub fn next_2d(&mut self) -> (f64, f64) {
        (self.next_f64(), self.next_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeding_is_deterministic_and_distinct() {
        let a = Sampler::for_pixel(1, 3, 4, 5).next_f64();
        let b = Sampler::for_pixel(1, 3, 4, 5).next_f64();
        let c = Sampler::for_pixel(1, 4, 3, 5).next_f64();
        let d = Sampler::for_pixel(2, 3, 4, 5).next_f64();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
