//! The sparse top level of a grid: brick coordinate → slot, and the leaf value payload.
//!
//! A slot is a `u32`: [`EMPTY`] (no brick: the value comes from a large tile or the background),
//! `CONST_BIT | i` (a constant 8³ brick whose value is `constants[i]`), or `i` (a leaf brick whose
//! 512 values start at `i·512` in the payload). The map is a dense array of slots over the bounding
//! box of bricks when that box holds at most `max(4·bricks, 32768)` cells (and at most 2²⁷), and
//! otherwise an open hash map with a multiplicative hash.

use glam::IVec3;
use half::f16;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// No brick at this coordinate.
pub const EMPTY: u32 = u32::MAX;
/// Set on constant-brick slots.
pub const CONST_BIT: u32 = 1 << 31;

/// Largest dense top-level array (entries).
const DENSE_MAX: i64 = 1 << 27;

/// A fast, non-cryptographic hasher for integer keys (Fx-style multiply–rotate).
#[derive(Default, Clone, Copy)]
pub struct IntHasher(u64);

impl Hasher for IntHasher {
    #[inline]
    fn finish(&self) -> u64 {
        // Final avalanche so the high bits (used by hashbrown) depend on every input.
        let z = self.0.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z ^ (z >> 29)
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u32(b as u32);
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.0 = (self.0.rotate_left(5) ^ i as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_i32(&mut self, i: i32) {
        self.write_u32(i as u32);
    }
}

/// A hash map keyed by integer coordinates.
pub type CoordMap<V> = HashMap<IVec3, V, BuildHasherDefault<IntHasher>>;

/// Brick coordinate → slot.
#[derive(Clone, Debug)]
pub enum BrickMap {
    /// Slots over the box `[origin, origin + dims)` of brick coordinates, z fastest.
    Dense {
        origin: IVec3,
        dims: IVec3,
        slots: Vec<u32>,
    },
    /// Sparse map for scattered bricks.
    Hash(CoordMap<u32>),
}

impl BrickMap {
    /// Builds the map from `(brick coord, slot)` pairs (coordinates distinct).
    pub fn build(entries: &[(IVec3, u32)]) -> BrickMap {
        if entries.is_empty() {
            return BrickMap::Dense {
                origin: IVec3::ZERO,
                dims: IVec3::ZERO,
                slots: Vec::new(),
            };
        }
        let mut lo = IVec3::MAX;
        let mut hi = IVec3::MIN;
        for (c, _) in entries {
            lo = lo.min(*c);
            hi = hi.max(*c);
        }
        let ext = (hi.as_i64vec3() - lo.as_i64vec3()) + 1;
        let volume = ext.x.saturating_mul(ext.y).saturating_mul(ext.z);
        let limit = (4 * entries.len() as i64).clamp(32768, DENSE_MAX);
        if volume <= limit {
            let dims = ext.as_ivec3();
            let mut slots = vec![EMPTY; volume as usize];
            for (c, s) in entries {
                let r = *c - lo;
                slots[((r.x * dims.y + r.y) * dims.z + r.z) as usize] = *s;
            }
            BrickMap::Dense {
                origin: lo,
                dims,
                slots,
            }
        } else {
            let mut m = CoordMap::default();
            m.reserve(entries.len());
            for (c, s) in entries {
                m.insert(*c, *s);
            }
            BrickMap::Hash(m)
        }
    }

    /// The slot of brick `b` ([`EMPTY`] when absent).
    #[inline(always)]
    pub fn get(&self, b: IVec3) -> u32 {
        match self {
            BrickMap::Dense {
                origin,
                dims,
                slots,
            } => {
                let r = b.wrapping_sub(*origin);
                if (r.x as u32) < dims.x as u32
                    && (r.y as u32) < dims.y as u32
                    && (r.z as u32) < dims.z as u32
                {
                    slots[((r.x * dims.y + r.y) * dims.z + r.z) as usize]
                } else {
                    EMPTY
                }
            }
            BrickMap::Hash(m) => m.get(&b).copied().unwrap_or(EMPTY),
        }
    }

    /// Calls `f(brick, slot)` for every stored brick.
    pub fn for_each(&self, mut f: impl FnMut(IVec3, u32)) {
        match self {
            BrickMap::Dense {
                origin,
                dims,
                slots,
            } => {
                for (i, &s) in slots.iter().enumerate() {
                    if s != EMPTY {
                        let i = i as i32;
                        let r = IVec3::new(i / (dims.y * dims.z), i / dims.z % dims.y, i % dims.z);
                        f(*origin + r, s);
                    }
                }
            }
            BrickMap::Hash(m) => m.iter().for_each(|(b, s)| f(*b, *s)),
        }
    }

    /// Heap bytes used.
    pub fn memory_bytes(&self) -> usize {
        match self {
            BrickMap::Dense { slots, .. } => slots.capacity() * 4,
            BrickMap::Hash(m) => hash_bytes(m.capacity(), std::mem::size_of::<(IVec3, u32)>()),
        }
    }

    /// True for the dense-array representation.
    pub fn is_dense(&self) -> bool {
        matches!(self, BrickMap::Dense { .. })
    }
}

/// Approximate heap bytes of a hashbrown table with `capacity` entries of `entry` bytes.
pub fn hash_bytes(capacity: usize, entry: usize) -> usize {
    if capacity == 0 {
        return 0;
    }
    let buckets = (capacity * 8 / 7).next_power_of_two();
    buckets * (entry + 1) + 16
}

/// The payload of leaf bricks, 512 values per leaf, linear offset `(x<<6)|(y<<3)|z`.
#[derive(Clone, Debug)]
pub enum Values {
    F32(Vec<f32>),
    F16(Vec<f16>),
}

impl Values {
    #[inline(always)]
    pub fn get(&self, i: usize) -> f32 {
        match self {
            Values::F32(v) => v[i],
            Values::F16(v) => v[i].to_f32(),
        }
    }

    /// The eight values at `base + {0, 1, 8, 9, 64, 65, 72, 73}` in corner order
    /// `(dx<<2)|(dy<<1)|dz`.
    #[inline(always)]
    pub fn corners(&self, base: usize) -> [f32; 8] {
        match self {
            Values::F32(v) => {
                let s = &v[base..base + 74];
                [s[0], s[1], s[8], s[9], s[64], s[65], s[72], s[73]]
            }
            Values::F16(v) => {
                let s = &v[base..base + 74];
                [
                    s[0].to_f32(),
                    s[1].to_f32(),
                    s[8].to_f32(),
                    s[9].to_f32(),
                    s[64].to_f32(),
                    s[65].to_f32(),
                    s[72].to_f32(),
                    s[73].to_f32(),
                ]
            }
        }
    }

    pub fn memory_bytes(&self) -> usize {
        match self {
            Values::F32(v) => v.capacity() * 4,
            Values::F16(v) => v.capacity() * 2,
        }
    }
}
