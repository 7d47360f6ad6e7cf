//! Exact, order-independent per-pixel sums: every value the film accumulates is rounded once to
//! a fixed-point integer with [`FRAC_BITS`] fractional bits (2⁻⁶⁰ ≈ 8.7·10⁻¹⁹) and summed in
//! `i128`. Integer addition is associative, so a pixel's sums do not depend on the order its
//! samples arrive in — threads, tiles, or parts of a frame rendered on different machines and
//! merged later ([`crate::film::Film::merge`]) all give the same bits.
//!
//! Range: sums are kept within 2¹²⁶ at 2⁻⁶⁰, magnitudes up to 2⁶⁶ ≈ 7.4·10¹⁹, far beyond any
//! radiance a film sees (the squared sums reach it only for samples above ~10⁸ at 10⁴ spp). A
//! value or a sum beyond the range saturates at the range's edge and is counted
//! ([`crate::film::Film::saturated`]), so the CLI can warn; it never wraps.

/// Fractional bits of the fixed-point sums.
pub const FRAC_BITS: i32 = 60;

/// The largest magnitude a sum holds, as the integer (2¹²⁶: sums saturate here, with headroom
/// so adding two saturated values cannot wrap).
const LIMIT: i128 = 1 << 126;

/// 2⁶⁰ as f64.
const SCALE: f64 = (1u64 << FRAC_BITS) as f64;

/// `v` rounded to the nearest fixed-point integer, and whether it had to be clamped to the
/// range (NaN becomes 0, ±∞ the range's edge, both flagged).
///
/// Values below 2³ (2⁶³ at 2⁻⁶⁰, nearly every sample) take a fast path through 64-bit hardware
/// conversions; it rounds exactly like the general path (half away from zero).
#[inline]
pub fn to_fixed(v: f64) -> (i128, bool) {
    match to_fixed_small(v) {
        Some(t) => (t as i128, false),
        None => to_fixed_wide(v),
    }
}

/// [`to_fixed`]'s fast path: `v` rounded to fixed point when that fits an `i64` (|v| < 2³).
#[inline]
fn to_fixed_small(v: f64) -> Option<i64> {
    let x = v * SCALE;
    if x.abs() < I64_EDGE {
        // trunc(x) is exact in i64 and in f64, and x − trunc(x) is exact (Sterbenz).
        let t = x as i64;
        let frac = x - t as f64;
        return Some(t + (frac >= 0.5) as i64 - (frac <= -0.5) as i64);
    }
    None
}

/// 2⁶³ as f64: below it, a fixed-point value fits an `i64`.
const I64_EDGE: f64 = 9_223_372_036_854_775_808.0;

/// [`to_fixed`] for any `v` (NaN, infinities and magnitudes beyond 2³ included).
#[inline(never)]
fn to_fixed_wide(v: f64) -> (i128, bool) {
    if v.is_nan() {
        return (0, true);
    }
    let x = (v * SCALE).round();
    if x.abs() >= LIMIT as f64 {
        (if x > 0.0 { LIMIT } else { -LIMIT }, true)
    } else {
        (x as i128, false)
    }
}

/// The value of a fixed-point integer (correctly rounded to f64).
///
/// Sums that fit an `i64` (below 8) convert in hardware. Larger ones keep their top 63 bits
/// with a sticky bit for the rest (set when any dropped bit is), which one hardware conversion
/// then rounds to nearest-even exactly as a direct conversion would: the sticky bit lies 10 bits
/// below f64's last place, so it can only break ties, never make one. The power-of-two scales
/// are exact. The same bits as `x as f64 / SCALE` (the software conversion), a few times faster.
#[inline]
pub fn to_f64(x: i128) -> f64 {
    match i64::try_from(x) {
        Ok(small) => small as f64 / SCALE,
        Err(_) => {
            let u = x.unsigned_abs();
            // 1 ≤ k ≤ 65: bits dropped so that the rest fits 63 bits.
            let k = 128 - u.leading_zeros() - 63;
            let sticky = (u & ((1u128 << k) - 1) != 0) as u64;
            let m = ((u >> k) as u64 | sticky) as i64;
            let v = m as f64 * f64::from_bits(((1023 + k) as u64) << 52);
            (if x < 0 { -v } else { v }) / SCALE
        }
    }
}

/// `a + b`, saturated to the range; the flag says whether it saturated.
#[inline]
pub fn add(a: i128, b: i128) -> (i128, bool) {
    let s = a.saturating_add(b);
    if s > LIMIT {
        (LIMIT, true)
    } else if s < -LIMIT {
        (-LIMIT, true)
    } else {
        (s, false)
    }
}

/// Whether `x` lies in the range sums are kept in (a file holding more is corrupt).
#[inline]
pub fn in_range(x: i128) -> bool {
    (-LIMIT..=LIMIT).contains(&x)
}

/// Adds values to fixed-point sums and counts the saturations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Acc {
    /// How many additions saturated (or met a non-finite value).
    pub saturated: u64,
}

impl Acc {
    /// `*sum += v`, rounded to fixed point.
    #[inline]
    pub fn add_f64(&mut self, sum: &mut i128, v: f64) {
        let (x, clamped) = to_fixed(v);
        self.add_fixed(sum, x);
        self.saturated += clamped as u64;
    }

    /// `*sum += x` for a fixed-point `x`.
    #[inline]
    pub fn add_fixed(&mut self, sum: &mut i128, x: i128) {
        let (s, sat) = add(*sum, x);
        *sum = s;
        self.saturated += sat as u64;
    }

    /// `*run += v`, rounded to fixed point, for a partial sum of fewer than
    /// 2⁶³ values that is folded into its pixel's sum afterwards ([`Acc::add_fixed`]): a value
    /// below 2³ (nearly every sample) is added without a range check, since such values cannot
    /// take `run` more than 2⁶³·2⁶³ = 2¹²⁶ past the range, well inside `i128`; a larger one is
    /// added with saturation as [`Acc::add_f64`] would. Folded sums equal those of adding each
    /// value to the pixel in turn unless the pixel's sum reaches the range's edge (2⁶⁶).
    #[inline]
    pub fn add_to_run(&mut self, run: &mut i128, v: f64) {
        match to_fixed_small(v) {
            Some(t) => *run += t as i128,
            None => self.add_f64(run, v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_resolution() {
        for v in [0.0, 1.0, -2.5, 1e-18, 3.25e19, 0.1] {
            let (x, c) = to_fixed(v);
            assert!(!c);
            assert!((to_f64(x) - v).abs() <= 0.5 / SCALE * 1.000001 + v.abs() * 1e-16);
        }
        assert_eq!(to_fixed(f64::NAN), (0, true));
        assert_eq!(to_fixed(f64::INFINITY), (LIMIT, true));
        assert_eq!(to_fixed(-1e300), (-LIMIT, true));
    }

    /// The wide conversion gives the bits of the software `i128 → f64` conversion: powers of
    /// two and their neighbours (ties and near-ties), the range's edges, and a sweep of
    /// pseudo-random values at every magnitude.
    #[test]
    fn to_f64_matches_the_correctly_rounded_conversion() {
        let mut xs = vec![
            LIMIT,
            -LIMIT,
            i128::from(i64::MAX) + 1,
            i128::from(i64::MIN) - 1,
        ];
        for e in 63..127 {
            let p = 1i128 << e;
            for d in [-2i128, -1, 0, 1, 2] {
                xs.push(p + d);
                xs.push(-(p + d));
            }
            // Exact ties between two f64 neighbours, and one unit either side of them.
            if e >= 54 {
                let half = 1i128 << (e - 53);
                for d in [-1i128, 0, 1] {
                    xs.push(p + half + d);
                    xs.push(p + 3 * half + d);
                }
            }
        }
        let mut s = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let hi = s;
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = ((hi as u128) << 64 | s as u128) as i128 >> (hi % 64);
            xs.push(x.clamp(-LIMIT, LIMIT));
        }
        for x in xs {
            assert_eq!(to_f64(x).to_bits(), (x as f64 / SCALE).to_bits(), "x = {x}");
        }
    }

    /// The fast paths give the general paths' bits.
    #[test]
    fn fast_paths_agree_with_the_general_ones() {
        let mut vals = vec![
            0.0,
            -0.0,
            0.5 / SCALE,
            -0.5 / SCALE,
            1.5 / SCALE,
            2.5 / SCALE,
        ];
        vals.extend([
            7.999999999999999,
            8.0,
            -8.0,
            8.000000000000002,
            1e-300,
            0.1,
            -3.7,
        ]);
        let mut r: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            // Magnitudes from 2⁻⁷⁰ to 2¹⁰, either sign, and exact half-way points.
            let m = f64::from_bits((r >> 12) | 0x3ff0_0000_0000_0000) - 1.0;
            let e = (r % 80) as i32 - 70;
            let v = m * 2f64.powi(e) * if r & 1 == 0 { 1.0 } else { -1.0 };
            vals.push(v);
            vals.push(((v * SCALE).trunc() + 0.5) / SCALE);
        }
        for v in vals {
            let (a, b) = (to_fixed(v), to_fixed_wide(v));
            assert_eq!(a, b, "to_fixed({v:e})");
            assert_eq!(
                to_f64(a.0).to_bits(),
                (a.0 as f64 / SCALE).to_bits(),
                "{v:e}"
            );
        }
    }

    #[test]
    fn sums_are_order_independent_and_saturate() {
        let values: Vec<f64> = (0..1000)
            .map(|i| ((i * 7919) % 1013) as f64 * 1e-3 + 1e-9 * i as f64)
            .collect();
        let sum = |vals: &mut dyn Iterator<Item = &f64>| {
            let mut acc = Acc::default();
            let mut s = 0i128;
            for v in vals {
                acc.add_f64(&mut s, *v);
            }
            s
        };
        let forward = sum(&mut values.iter());
        let backward = sum(&mut values.iter().rev());
        assert_eq!(forward, backward);
        // Two halves summed separately and added: the same integer.
        let (a, b) = values.split_at(377);
        assert_eq!(add(sum(&mut a.iter()), sum(&mut b.iter())).0, forward);
        let mut acc = Acc::default();
        let mut s = 0i128;
        acc.add_f64(&mut s, 5e19);
        acc.add_f64(&mut s, 5e19);
        assert_eq!((s, acc.saturated), (LIMIT, 1));
    }
}
