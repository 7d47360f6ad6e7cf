//! A fast 128-bit content hash (two independent 64-bit lanes over little-endian words, with the
//! length mixed in): checkpoints and part files seal their bytes with it, and record it for every
//! input file a scene reads, so a flipped bit or a replaced file is noticed. Not cryptographic:
//! it detects accidents (corruption, an edited or replaced file), not an adversary.

use std::io::Read;

/// A streaming 128-bit hash.
#[derive(Clone, Debug)]
pub struct Hasher {
    a: u64,
    b: u64,
    len: u64,
    /// Bytes not yet making up a whole word.
    tail: Vec<u8>,
}

impl Default for Hasher {
    fn default() -> Self {
        Hasher {
            a: 0x243f_6a88_85a3_08d3,
            b: 0x1319_8a2e_0370_7344,
            len: 0,
            tail: Vec::with_capacity(8),
        }
    }
}

#[inline]
fn mix(x: u64) -> u64 {
    let x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    let x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

impl Hasher {
    #[inline]
    fn word(&mut self, w: u64) {
        self.a = (self.a ^ w)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
        self.b = (self.b.wrapping_add(w) ^ (self.b >> 23)).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
    }

    /// Add `bytes`.
    pub fn update(&mut self, mut bytes: &[u8]) {
        self.len += bytes.len() as u64;
        if !self.tail.is_empty() {
            let take = (8 - self.tail.len()).min(bytes.len());
            self.tail.extend_from_slice(&bytes[..take]);
            bytes = &bytes[take..];
            if self.tail.len() < 8 {
                return;
            }
            let w = u64::from_le_bytes(self.tail[..8].try_into().unwrap_or([0; 8]));
            self.tail.clear();
            self.word(w);
        }
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.word(u64::from_le_bytes(c.try_into().unwrap_or([0; 8])));
        }
        self.tail.extend_from_slice(chunks.remainder());
    }

    /// The hash of everything added.
    pub fn finish(&self) -> u128 {
        let mut last = [0u8; 8];
        last[..self.tail.len()].copy_from_slice(&self.tail);
        let w = u64::from_le_bytes(last);
        let a = mix(self.a ^ mix(w ^ self.len));
        let b = mix(self.b ^ mix(w.wrapping_add(self.len.rotate_left(32))) ^ a);
        (a as u128) << 64 | b as u128
    }
}

/// The hash of `bytes`.
pub fn hash_bytes(bytes: &[u8]) -> u128 {
    let mut h = Hasher::default();
    h.update(bytes);
    h.finish()
}

/// The hash of everything `r` yields (read in 1 MiB pieces).
pub fn hash_reader(mut r: impl Read) -> std::io::Result<u128> {
    let mut h = Hasher::default();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let k = r.read(&mut buf)?;
        if k == 0 {
            return Ok(h.finish());
        }
        h.update(&buf[..k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_matches_one_shot_and_bits_matter() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 31 % 251) as u8).collect();
        let whole = hash_bytes(&data);
        let mut h = Hasher::default();
        for piece in data.chunks(13) {
            h.update(piece);
        }
        assert_eq!(h.finish(), whole);
        assert_eq!(hash_reader(&data[..]).unwrap(), whole);
        let mut flipped = data.clone();
        flipped[500] ^= 4;
        assert_ne!(hash_bytes(&flipped), whole);
        // Length matters even when the extra bytes are zero.
        assert_ne!(hash_bytes(&[0u8; 8]), hash_bytes(&[0u8; 9]));
        assert_ne!(hash_bytes(&[]), hash_bytes(&[0u8]));
    }
}
