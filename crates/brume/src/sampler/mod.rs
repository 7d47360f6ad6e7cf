//! Random numbers and warps.
//!
//! Every pixel sample owns a small-state PCG generator seeded from (scene seed, pixel, sample
//! index) only, so an image is bit-identical whatever the thread count or tile order.
//!
//! A camera sample ([`Sampler::for_pixel_sample`]) also stratifies its first
//! [`STRATIFIED_DIMS`] numbers over the pixel's samples: number `d` of sample `s` of `n` lies in
//! stratum `π_d(s mod n)` of `n` equal strata of `[0, 1)`, jittered inside it, where `π_d` is a
//! permutation keyed by (seed, pixel, d, s div n). Each dimension's permutation is keyed on its
//! own, so within one sample the numbers are independent and uniform (every sample on its own
//! is an ordinary Monte Carlo sample, unbiased whatever sample count a render stops at), while
//! over the pixel's `n` samples each of those dimensions covers every stratum once (a Latin
//! hypercube, as pbrt's padded samplers do per dimension). Numbers past `STRATIFIED_DIMS` come
//! from the PCG stream alone.

pub mod distribution;
pub mod warp;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// How many leading numbers of a camera sample are stratified over the pixel's samples.
///
/// The path tracer spends them, in path order until eight are used, on the numbers that decide
/// where the path goes and what it gathers: the hero channel, the free flights' distances and
/// real-or-null choices, the light samples of lights with an area, the phase or BSDF samples
/// and Russian roulette. Numbers that barely matter take the PCG stream alone
/// ([`Sampler::next_f64_unstratified`]): the choice among overlapping media's phase functions
/// and shadow-ray tracking. A delta light takes no numbers, and a lobe without a Lambert part
/// draws no lobe choice. Giving them strata took them from the phase samples and the second
/// flight: 64 spp, 8 seeds, MSE 0.86× on `explosion`, 0.93× on `mitsuba_grid`, 0.96–1.00× on
/// the rest.
pub const STRATIFIED_DIMS: u32 = 8;

/// The largest number below 1 (an f64 in `[0, 1)` never rounds up to 1).
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

/// The per-sample random number generator.
pub struct Sampler {
    rng: Pcg32,
    /// Key of the stratum permutations (seed, pixel, cycle); unused when `dims_left` is 0.
    key: u64,
    /// This sample's index within its cycle of `strata` samples.
    index: u32,
    /// Strata per stratified dimension (the pixel's sample count).
    strata: u32,
    /// The next dimension's number.
    dim: u32,
    /// Dimensions still to be stratified.
    dims_left: u32,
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
        Sampler::unstratified(Pcg32::new(state, stream))
    }

    /// The generator for camera sample `sample` of the `total` samples pixel `(x, y)` is
    /// rendered with: as [`Sampler::for_pixel`], its first [`STRATIFIED_DIMS`] numbers
    /// stratified over the pixel's samples (samples past `total` start new cycles, each with
    /// permutations of its own).
    pub fn for_pixel_sample(seed: u64, x: u32, y: u32, sample: u32, total: u32) -> Self {
        let mut s = Sampler::for_pixel(seed, x, y, sample);
        let total = total.max(1);
        if total > 1 {
            let cycle = (sample / total) as u64;
            let pixel = ((y as u64) << 32) | x as u64;
            s.key = mix64(mix64(seed ^ 0x6a09_e667_f3bc_c909) ^ pixel) ^ mix64(cycle);
            s.index = sample % total;
            s.strata = total;
            s.dims_left = STRATIFIED_DIMS;
        }
        s
    }

    fn unstratified(rng: Pcg32) -> Self {
        Sampler {
            rng,
            key: 0,
            index: 0,
            strata: 1,
            dim: 0,
            dims_left: 0,
        }
    }

    /// A generator from a single 64-bit seed (tests, meters).
    pub fn from_seed(seed: u64) -> Self {
        Sampler::unstratified(Pcg32::seed_from_u64(seed))
    }

    /// A uniform number in `[0, 1)` with 53 bits of precision (stratified over the pixel's
    /// samples while this is one of a camera sample's first dimensions).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        let u = self.rng.random::<f64>();
        if self.dims_left == 0 {
            return u;
        }
        self.stratify(u)
    }

    /// `u` moved into this sample's stratum of the next dimension.
    #[inline(never)]
    fn stratify(&mut self, u: f64) -> f64 {
        let d = self.dim as u64;
        self.dim += 1;
        self.dims_left -= 1;
        let cell = permute(
            self.index,
            self.strata,
            self.key ^ d.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        ((cell as f64 + u) / self.strata as f64).min(ONE_MINUS_EPSILON)
    }

    /// A uniform number in `[0, 1)` from the PCG stream alone (not a stratified dimension; for
    /// numbers stratified by other means, such as the sub-pixel position).
    #[inline]
    pub fn next_f64_unstratified(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Two uniform numbers in `[0, 1)`.
    #[inline]
    pub fn next_2d(&mut self) -> (f64, f64) {
        (self.next_f64(), self.next_f64())
    }
}

/// A bijection on `[0, n)` keyed by `key` (cycle-walking over a mixing permutation of the
/// enclosing power of two).
pub fn permute(i: u32, n: u32, key: u64) -> u32 {
    if n <= 1 {
        return 0;
    }
    let bits = 32 - (n - 1).leading_zeros();
    let mask = if bits == 32 {
        u32::MAX
    } else {
        (1u32 << bits) - 1
    };
    let k = mix64(key);
    let (k0, k1) = ((k as u32) | 1, (k >> 32) as u32);
    let mut x = i;
    loop {
        // Each step is invertible on `bits` bits: xor with a key, multiply by an odd
        // number, xor-shift right.
        x ^= k1 & mask;
        x = x.wrapping_mul(k0) & mask;
        x ^= x >> (bits / 2).max(1);
        x = x.wrapping_mul(0x2c1b_3c6d | 1) & mask;
        x ^= x >> (bits / 3).max(1);
        if x < n {
            return x;
        }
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

#[cfg(test)]
mod strata_tests {
    use super::*;

    /// The first `count` numbers of camera sample `s` of `n` in pixel (3, 9).
    fn numbers(s: u32, n: u32, count: u32) -> Vec<f64> {
        let mut smp = Sampler::for_pixel_sample(5, 3, 9, s, n);
        (0..count).map(|_| smp.next_f64()).collect()
    }

    #[test]
    fn each_leading_dimension_covers_every_stratum_once_per_cycle() {
        for n in [2u32, 7, 16, 100] {
            for cycle in 0..2 {
                let mut hits = vec![vec![0u32; n as usize]; STRATIFIED_DIMS as usize];
                for s in cycle * n..(cycle + 1) * n {
                    for (d, u) in numbers(s, n, STRATIFIED_DIMS).into_iter().enumerate() {
                        assert!((0.0..1.0).contains(&u), "{u}");
                        hits[d][(u * n as f64) as usize] += 1;
                    }
                }
                for (d, h) in hits.iter().enumerate() {
                    assert!(
                        h.iter().all(|&c| c == 1),
                        "n {n} cycle {cycle} dim {d}: {h:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_stratified_number_never_rounds_up_to_one() {
        let mut smp = Sampler::for_pixel_sample(1, 0, 0, 0, 3);
        smp.index = 2;
        // The largest jitter in the last stratum.
        let u = smp.stratify(ONE_MINUS_EPSILON);
        assert!(u < 1.0, "{u}");
    }

    /// χ² of `pairs` in an 8×8 histogram of the unit square against the uniform distribution.
    fn chi2_8x8(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, usize) {
        let mut h = [0u32; 64];
        let mut n = 0;
        for (a, b) in pairs {
            h[(a * 8.0) as usize * 8 + (b * 8.0) as usize] += 1;
            n += 1;
        }
        let e = n as f64 / 64.0;
        (h.iter().map(|&c| (c as f64 - e).powi(2) / e).sum(), n)
    }

    #[test]
    fn within_one_sample_the_numbers_are_independent_and_uniform() {
        // Sample 5 of 16 over 20 000 pixels: pairs of its dimensions (two stratified ones, a
        // stratified and a free one) fill the unit square uniformly. χ² with 63 degrees of
        // freedom has mean 63 and standard deviation √126 ≈ 11.2; the bound is 5σ above.
        for (a, b) in [(0usize, 1usize), (2, 9), (3, STRATIFIED_DIMS as usize + 1)] {
            let (chi2, _) = chi2_8x8((0..20_000u32).map(|p| {
                let mut smp = Sampler::for_pixel_sample(77, p % 200, p / 200, 5, 16);
                let v: Vec<f64> = (0..=b).map(|_| smp.next_f64()).collect();
                (v[a], v[b])
            }));
            assert!(chi2 < 63.0 + 5.0 * 126f64.sqrt(), "dims {a},{b}: χ² {chi2}");
        }
    }

    #[test]
    fn one_sample_of_a_pixel_is_uniform_on_its_own() {
        // Dimension 4 of sample s for every s of a 64-sample pixel cycle, over many pixels,
        // against its own sample index: no stratum is tied to an index.
        let (chi2, _) = chi2_8x8((0..20_000u32).map(|p| {
            let s = p % 64;
            let mut smp = Sampler::for_pixel_sample(3, p / 64, 1, s, 64);
            let u = (0..5).map(|_| smp.next_f64()).last().unwrap();
            ((s as f64 + 0.5) / 64.0, u)
        }));
        assert!(chi2 < 63.0 + 5.0 * 126f64.sqrt(), "χ² {chi2}");
    }

    #[test]
    fn an_unstratified_generator_is_the_pcg_stream() {
        let mut a = Sampler::for_pixel(9, 1, 2, 3);
        let mut b = Sampler::for_pixel_sample(9, 1, 2, 3, 1);
        for _ in 0..40 {
            assert_eq!(a.next_f64().to_bits(), b.next_f64().to_bits());
        }
    }
}
