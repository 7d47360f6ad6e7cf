//! The tree: root table, internal nodes (log2 sizes 5 and 4), leaves (8³), read in two passes
//! (topology, then leaf buffers) and queried like OpenVDB's `getValue`/`isValueOn`.
//!
//! Storage is typed and compact: one `Vec<T>` of 512 values per leaf, one of 32768 per level-2
//! node and 4096 per level-1 node (their tile values), plus per-slot child indices. Root entries
//! are found through a `HashMap` keyed by the 4096-aligned origin.

use super::buffers::{bit, popcount, read_compressed};
use super::cursor::Cursor;
use super::values::Elem;
use crate::Result;
use std::collections::HashMap;

/// Marks a slot without a child.
const NONE: u32 = u32::MAX;

/// One internal node: its origin, masks and child index per slot.
pub struct Internal {
    pub origin: [i32; 3],
    pub value_mask: Vec<u64>,
    pub children: Vec<u32>,
}

/// A leaf's origin and active mask; its values live in `Tree::leaf_values`.
pub struct LeafNode {
    pub origin: [i32; 3],
    pub mask: [u64; 8],
}

/// What a root slot holds.
#[derive(Clone, Copy)]
pub enum RootEntry {
    /// Index into `Tree::root_tiles`.
    Tile(u32),
    /// Index into `Tree::n5`.
    Node(u32),
}

/// Leaf storage flavour.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum LeafKind {
    /// Mask + compressed value run.
    Standard,
    /// Mask + origin + value bits.
    Bool,
    /// Mask + origin, values are the mask bits.
    Mask,
}

/// A whole tree of element type `T`.
pub struct Tree<T: Elem> {
    pub background: T,
    pub root: HashMap<[i32; 3], RootEntry>,
    pub root_tiles: Vec<([i32; 3], T, bool)>,
    pub n5: Vec<Internal>,
    pub n5_values: Vec<T>,
    pub n4: Vec<Internal>,
    pub n4_values: Vec<T>,
    pub leaves: Vec<LeafNode>,
    pub leaf_values: Vec<T>,
}

/// How to decode one tree.
pub struct ReadOpts {
    pub flags: u32,
    pub half: bool,
    pub kind: LeafKind,
    /// Upper bound on the bytes of decoded storage.
    pub budget: u64,
}

fn child_origin(o: [i32; 3], n: usize, log2: u32, child: u32) -> [i32; 3] {
    let m = (1usize << log2) - 1;
    let x = (n >> (2 * log2)) & m;
    let y = (n >> log2) & m;
    let z = n & m;
    // o is aligned to the node size and each offset stays below it, so this cannot overflow.
    [
        o[0] + ((x as i32) << child),
        o[1] + ((y as i32) << child),
        o[2] + ((z as i32) << child),
    ]
}

impl<T: Elem> Tree<T> {
    /// Reads the topology pass at the cursor (ends at `block_pos`).
    pub fn read_topology(c: &mut Cursor<'_>, o: &ReadOpts) -> Result<Tree<T>> {
        let at = c.offset();
        let buffer_count = c.i32("buffer count")?;
        if buffer_count != 1 {
            return Err(c.err_at(at, format!("buffer count is {buffer_count}, expected 1")));
        }
        let background = T::read(c.bytes(T::SIZE, "background")?);
        let at = c.offset();
        let num_tiles = c.u32("root tile count")? as u64;
        let num_children = c.u32("root child count")? as u64;
        let min_bytes = num_tiles * (13 + T::SIZE as u64) + num_children * (12 + 2 * 4096);
        if min_bytes > c.remaining() as u64 {
            return Err(c.err_at(
                at,
                format!(
                    "root declares {num_tiles} tiles and {num_children} children, more than the \
                     {} bytes left can hold",
                    c.remaining()
                ),
            ));
        }
        let mut t = Tree {
            background,
            root: HashMap::new(),
            root_tiles: Vec::new(),
            n5: Vec::new(),
            n5_values: Vec::new(),
            n4: Vec::new(),
            n4_values: Vec::new(),
            leaves: Vec::new(),
            leaf_values: Vec::new(),
        };
        for _ in 0..num_tiles {
            let at = c.offset();
            let origin = Self::root_origin(c, "root tile origin")?;
            let value = T::read(c.bytes(T::SIZE, "root tile value")?);
            let active = c.u8("root tile active flag")? != 0;
            let idx = t.root_tiles.len() as u32;
            t.root_tiles.push((origin, value, active));
            if t.root.insert(origin, RootEntry::Tile(idx)).is_some() {
                return Err(c.err_at(at, format!("duplicate root entry at {origin:?}")));
            }
        }
        let mut prev: Option<[i32; 3]> = None;
        for _ in 0..num_children {
            let at = c.offset();
            let origin = Self::root_origin(c, "root child origin")?;
            if prev.is_some_and(|p| p >= origin) {
                return Err(c.err_at(at, format!("root children are not sorted at {origin:?}")));
            }
            prev = Some(origin);
            let idx = t.n5.len() as u32;
            if t.root.insert(origin, RootEntry::Node(idx)).is_some() {
                return Err(c.err_at(at, format!("duplicate root entry at {origin:?}")));
            }
            t.read_internal(c, o, origin, 5)?;
        }
        t.check_budget(c, o, 0)?;
        t.leaf_values = vec![background; t.leaves.len() * 512];
        Ok(t)
    }

    /// Bytes the decoded tree holds, with `more` internal-node slots about to be allocated:
    /// per internal slot its value, its child index (u32) and its value-mask bit; per leaf its
    /// 512 values, origin and mask.
    pub fn decoded_bytes(&self, more: usize) -> u64 {
        let size = std::mem::size_of::<T>() as u64;
        let slots = (self.n5_values.len() + self.n4_values.len() + more) as u64;
        slots
            .saturating_mul(size + 4)
            .saturating_add(slots / 8)
            .saturating_add((self.leaves.len() as u64).saturating_mul(512 * size + 80))
    }

    /// Refuse the tree when [`Self::decoded_bytes`] exceeds `o.budget` (checked before each
    /// internal node's allocation, so a file of many empty nodes is refused before it is held,
    /// and once the topology is read, before the leaf values are).
    fn check_budget(&self, c: &Cursor<'_>, o: &ReadOpts, more: usize) -> Result<()> {
        let bytes = self.decoded_bytes(more);
        if bytes <= o.budget {
            return Ok(());
        }
        let nodes = format!(
            "{} internal nodes of 32³ and {} of 16³",
            self.n5_values.len() / 32768,
            self.n4_values.len() / 4096
        );
        Err(c.err(if more > 0 {
            format!(
                "the tree's {nodes} read so far and one more, with {} leaves, need {bytes} bytes, \
                 more than the memory budget of {} bytes",
                self.leaves.len(),
                o.budget
            )
        } else {
            format!(
                "the tree's {nodes} and {} leaves need {bytes} bytes, more than the memory \
                 budget of {} bytes",
                self.leaves.len(),
                o.budget
            )
        }))
    }

    fn root_origin(c: &mut Cursor<'_>, what: &str) -> Result<[i32; 3]> {
        let at = c.offset();
        let origin = c.coord(what)?;
        if origin.iter().any(|v| v & 4095 != 0) {
            return Err(c.err_at(at, format!("{what} {origin:?} is not a multiple of 4096")));
        }
        Ok(origin)
    }

    fn read_internal(
        &mut self,
        c: &mut Cursor<'_>,
        o: &ReadOpts,
        origin: [i32; 3],
        log2: u32,
    ) -> Result<()> {
        let count = 1usize << (3 * log2);
        let words = count / 64;
        let at = c.offset();
        let child_mask = c.mask(words, "internal child mask")?;
        let value_mask = c.mask(words, "internal value mask")?;
        if child_mask.iter().zip(&value_mask).any(|(a, b)| a & b != 0) {
            return Err(c.err_at(
                at,
                format!("node at {origin:?} has slots both child and active tile"),
            ));
        }
        // Every child costs at least its masks (leaf: 64 bytes), which bounds the recursion's memory.
        let min_child = if log2 == 5 { 1024 } else { 64 } as u64;
        if popcount(&child_mask) as u64 * min_child > c.remaining() as u64 {
            return Err(c.err_at(
                at,
                format!("node at {origin:?} has more children than bytes left"),
            ));
        }
        self.check_budget(c, o, count)?;
        let values = if log2 == 5 {
            &mut self.n5_values
        } else {
            &mut self.n4_values
        };
        let start = values.len();
        values.resize(start + count, self.background);
        read_compressed(
            c,
            o.flags,
            o.half,
            &value_mask,
            self.background,
            &mut values[start..],
        )
        .map_err(|e| add_node(e, origin))?;
        let mut children = vec![NONE; count];
        let idx = if log2 == 5 {
            self.n5.len()
        } else {
            self.n4.len()
        };
        let node = Internal {
            origin,
            value_mask,
            children: Vec::new(),
        };
        if log2 == 5 {
            self.n5.push(node);
        } else {
            self.n4.push(node);
        }
        for (w, &word) in child_mask.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let n = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if log2 == 5 {
                    children[n] = self.n4.len() as u32;
                    self.read_internal(c, o, child_origin(origin, n, 5, 7), 4)?;
                } else {
                    children[n] = self.leaves.len() as u32;
                    let mask = c.mask(8, "leaf value mask")?;
                    self.leaves.push(LeafNode {
                        origin: child_origin(origin, n, 4, 3),
                        mask: std::array::from_fn(|i| mask[i]),
                    });
                }
            }
        }
        if log2 == 5 {
            self.n5[idx].children = children;
        } else {
            self.n4[idx].children = children;
        }
        Ok(())
    }

    /// Reads the buffer pass (leaf values) at the cursor.
    pub fn read_buffers(&mut self, c: &mut Cursor<'_>, o: &ReadOpts) -> Result<()> {
        for (i, leaf) in self.leaves.iter().enumerate() {
            let at = c.offset();
            let mask = c.mask(8, "leaf buffer value mask")?;
            if mask[..] != leaf.mask[..] {
                return Err(c.err_at(
                    at,
                    format!(
                        "leaf at {:?}: buffer mask differs from topology mask",
                        leaf.origin
                    ),
                ));
            }
            let dst = &mut self.leaf_values[i * 512..(i + 1) * 512];
            match o.kind {
                LeafKind::Standard => {
                    read_compressed(c, o.flags, o.half, &leaf.mask, self.background, dst)
                        .map_err(|e| add_node(e, leaf.origin))?;
                }
                LeafKind::Bool | LeafKind::Mask => {
                    if T::SIZE != 1 {
                        return Err(c.err("bool/mask leaves in a grid of another value type"));
                    }
                    let at = c.offset();
                    let origin = c.coord("leaf origin")?;
                    if origin != leaf.origin {
                        return Err(c.err_at(
                            at,
                            format!(
                                "leaf origin {origin:?} differs from topology {:?}",
                                leaf.origin
                            ),
                        ));
                    }
                    let bits = if o.kind == LeafKind::Bool {
                        c.mask(8, "bool leaf values")?
                    } else {
                        mask
                    };
                    let on = <T as Elem>::read(&[1]);
                    let off = <T as Elem>::read(&[0]);
                    for (k, d) in dst.iter_mut().enumerate() {
                        *d = if bit(&bits, k) { on } else { off };
                    }
                }
            }
        }
        Ok(())
    }

    /// The value and active state at index `p`, as OpenVDB reports them.
    pub fn probe(&self, p: [i32; 3]) -> (T, bool) {
        let key = p.map(|v| v & !4095);
        let Some(entry) = self.root.get(&key) else {
            return (self.background, false);
        };
        let n5 = match *entry {
            RootEntry::Tile(i) => {
                let (_, v, a) = self.root_tiles[i as usize];
                return (v, a);
            }
            RootEntry::Node(i) => i as usize,
        };
        let s5 = (((p[0] & 4095) >> 7) << 10 | ((p[1] & 4095) >> 7) << 5 | ((p[2] & 4095) >> 7))
            as usize;
        let node = &self.n5[n5];
        let n4 = node.children[s5];
        if n4 == NONE {
            return (self.n5_values[n5 * 32768 + s5], bit(&node.value_mask, s5));
        }
        let n4 = n4 as usize;
        let s4 =
            (((p[0] & 127) >> 3) << 8 | ((p[1] & 127) >> 3) << 4 | ((p[2] & 127) >> 3)) as usize;
        let node = &self.n4[n4];
        let leaf = node.children[s4];
        if leaf == NONE {
            return (self.n4_values[n4 * 4096 + s4], bit(&node.value_mask, s4));
        }
        let leaf = leaf as usize;
        let s = ((p[0] & 7) << 6 | (p[1] & 7) << 3 | (p[2] & 7)) as usize;
        (
            self.leaf_values[leaf * 512 + s],
            bit(&self.leaves[leaf].mask, s),
        )
    }

    /// All tiles (non-child slots) at every level: `(origin, edge in voxels, value, active)`.
    pub fn tiles(&self) -> impl Iterator<Item = ([i32; 3], u32, T, bool)> + '_ {
        let root = self.root_tiles.iter().map(|&(o, v, a)| (o, 4096, v, a));
        let n5 = self.n5.iter().enumerate().flat_map(move |(i, n)| {
            (0..32768)
                .filter(move |&s| n.children[s] == NONE)
                .map(move |s| {
                    (
                        child_origin(n.origin, s, 5, 7),
                        128,
                        self.n5_values[i * 32768 + s],
                        bit(&n.value_mask, s),
                    )
                })
        });
        let n4 = self.n4.iter().enumerate().flat_map(move |(i, n)| {
            (0..4096)
                .filter(move |&s| n.children[s] == NONE)
                .map(move |s| {
                    (
                        child_origin(n.origin, s, 4, 3),
                        8,
                        self.n4_values[i * 4096 + s],
                        bit(&n.value_mask, s),
                    )
                })
        });
        root.chain(n5).chain(n4)
    }

    /// Active voxels, counting active tiles by their volume.
    pub fn active_voxel_count(&self) -> u64 {
        let leaves: u64 = self.leaves.iter().map(|l| popcount(&l.mask) as u64).sum();
        let root = self.root_tiles.iter().filter(|t| t.2).count() as u64 * (1 << 36);
        let n5 = self
            .n5
            .iter()
            .map(|n| popcount(&n.value_mask) as u64)
            .sum::<u64>()
            << 21;
        let n4 = self
            .n4
            .iter()
            .map(|n| popcount(&n.value_mask) as u64)
            .sum::<u64>()
            << 9;
        leaves + root + n5 + n4
    }

    /// Inclusive index bounds of the active voxels and active tiles.
    pub fn active_bbox(&self) -> Option<([i32; 3], [i32; 3])> {
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        let mut add = |a: [i32; 3], b: [i32; 3]| {
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        };
        for leaf in &self.leaves {
            for w in 0..8 {
                let mut bits = leaf.mask[w];
                while bits != 0 {
                    let s = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let p = child_origin(leaf.origin, s, 3, 0);
                    add(p, p);
                }
            }
        }
        for (o, edge, _, active) in self.tiles() {
            if active {
                let e = edge as i32 - 1;
                add(o, [o[0] + e, o[1] + e, o[2] + e]);
            }
        }
        (lo[0] <= hi[0]).then_some((lo, hi))
    }
}

fn add_node(e: crate::Error, origin: [i32; 3]) -> crate::Error {
    match e {
        crate::Error::Format { path, message } => crate::Error::Format {
            path,
            message: format!("{message} (node at {origin:?})"),
        },
        other => other,
    }
}
