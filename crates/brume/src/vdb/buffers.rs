//! Compressed value runs (OpenVDB `readCompressedValues`, file version ≥ 222) and the
//! active-mask reconstruction of inactive values.
//!
//! A run is: `i8 metadata` (0..=6), optional inactive value(s) at full width, an optional
//! selection mask, then a data array of `n` elements where `n` is the popcount of the node's value
//! mask when `ACTIVE_MASK` is set and metadata ≠ 6, else the node size. Inactive slots get
//! `sel ? val1 : val0`, starting from `val1 = +bg`, `val0 = +bg` (metadata 0) or `−bg` (others),
//! overridden by stored values. Half grids with floating types write nothing when `n == 0`.

use super::codec::{read_array, ACTIVE_MASK};
use super::cursor::Cursor;
use super::values::Elem;
use crate::Result;

/// Bit `i` of a LSB-first word mask.
#[inline]
pub fn bit(mask: &[u64], i: usize) -> bool {
    mask[i >> 6] >> (i & 63) & 1 != 0
}

/// Number of set bits.
pub fn popcount(mask: &[u64]) -> usize {
    mask.iter().map(|w| w.count_ones() as usize).sum()
}

/// Reads one compressed run into `dst` (`dst.len()` = node size = bits in `value_mask`).
pub fn read_compressed<T: Elem>(
    c: &mut Cursor<'_>,
    flags: u32,
    half: bool,
    value_mask: &[u64],
    background: T,
    dst: &mut [T],
) -> Result<()> {
    let count = dst.len();
    let at = c.offset();
    let meta = c.u8("value-run metadata byte")?;
    if meta > 6 {
        return Err(c.err_at(
            at,
            format!("invalid value-run metadata code {meta} (0..=6)"),
        ));
    }
    let mut val1 = background;
    let mut val0 = if meta == 0 {
        background
    } else {
        background.neg()
    };
    if matches!(meta, 2 | 4 | 5) {
        val0 = T::read(c.bytes(T::SIZE, "inactive value")?);
    }
    if meta == 5 {
        val1 = T::read(c.bytes(T::SIZE, "second inactive value")?);
    }
    let selection = if matches!(meta, 3..=5) {
        Some(c.mask(count / 64, "selection mask")?)
    } else {
        None
    };
    let sparse = flags & ACTIVE_MASK != 0 && meta != 6;
    let n = if sparse { popcount(value_mask) } else { count };
    let half_elem = if half { T::HALF_SIZE } else { None };
    let esize = half_elem.unwrap_or(T::SIZE);
    if half_elem.is_some() && n == 0 {
        // Nothing at all is written for an empty half array.
        dst.fill(val0);
        if let Some(sel) = &selection {
            for (i, d) in dst.iter_mut().enumerate() {
                if bit(sel, i) {
                    *d = val1;
                }
            }
        }
        return Ok(());
    }
    let data = read_array(c, flags, n * esize)?;
    let decode = |b: &[u8]| {
        if half_elem.is_some() {
            T::read_half(b)
        } else {
            T::read(b)
        }
    };
    if !sparse {
        for (d, b) in dst.iter_mut().zip(data.chunks_exact(esize)) {
            *d = decode(b);
        }
        return Ok(());
    }
    let mut stored = data.chunks_exact(esize);
    for (i, d) in dst.iter_mut().enumerate() {
        *d = if bit(value_mask, i) {
            // popcount(value_mask) == n chunks, so this never runs out.
            stored.next().map(decode).unwrap_or(val0)
        } else if selection.as_ref().is_some_and(|s| bit(s, i)) {
            val1
        } else {
            val0
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn mask_and_two_inactive_values() {
        // 64-slot node: slots 0 and 5 active; selection picks slot 1.
        let mask = [0b100001u64];
        let mut b = vec![5u8];
        b.extend(7.0f32.to_le_bytes()); // inactive0
        b.extend(9.0f32.to_le_bytes()); // inactive1
        b.extend(0b10u64.to_le_bytes()); // selection
        b.extend(1.0f32.to_le_bytes());
        b.extend(2.0f32.to_le_bytes());
        let p = Path::new("t");
        let mut c = Cursor::new(p, &b, 0);
        let mut dst = [0f32; 64];
        read_compressed(&mut c, ACTIVE_MASK, false, &mask, 3.0, &mut dst).unwrap();
        assert_eq!(&dst[..6], &[1.0, 9.0, 7.0, 7.0, 7.0, 2.0]);
        assert_eq!(c.remaining(), 0);
    }

    #[test]
    fn minus_background_and_empty_half() {
        let mask = [0u64];
        let b = vec![1u8];
        let p = Path::new("t");
        let mut c = Cursor::new(p, &b, 0);
        let mut dst = [0f32; 64];
        read_compressed(&mut c, ACTIVE_MASK | 4, true, &mask, 0.5, &mut dst).unwrap();
        assert!(dst.iter().all(|&v| v == -0.5));
        let b = vec![9u8];
        let mut c = Cursor::new(p, &b, 0);
        assert!(read_compressed(&mut c, ACTIVE_MASK, false, &mask, 0.5, &mut dst).is_err());
    }
}
