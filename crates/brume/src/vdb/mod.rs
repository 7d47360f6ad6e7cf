//! brume's own safe OpenVDB (`.vdb`) reader, file format versions 222–224.
//!
//! [`VdbFile::open`] reads only the header, file metadata and grid descriptors;
//! [`VdbFile::read_grid`] seeks to one grid's record and decodes just that grid. Value types:
//! float (full or saved as half), double, int32, int64, bool, mask, Vec3s and Vec3d (full or
//! half); compression none, ZIP and blosc (lz4/zlib, byte shuffle) with every active-mask mode;
//! tiles at every level; instanced grids; every linear transform map. Every malformed input
//! yields [`crate::Error::Format`] naming the grid and the byte offset: no panics, and no
//! allocation is sized by file data that has not been checked against the bytes present.

mod bridge;
mod buffers;
mod codec;
mod cursor;
mod descriptor;
mod grid;
mod header;
pub mod info;
mod metadata;
mod topology;
mod transform;
mod values;

pub use bridge::{load_grid, load_grid_checked, to_grid, to_grid_checked, Component};
pub use descriptor::GridDescriptor;
pub use grid::{Leaf, Tile, VdbGrid};
pub use header::Header;
pub use metadata::{MetaValue, Metadata};
pub use transform::MapKind;
pub use values::{LeafValues, Value, ValueType};

use crate::{Error, Result};
use cursor::Cursor;
use grid::AnyTree;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use topology::{LeafKind, ReadOpts, Tree};
use values::Elem;

/// Default cap on the decoded size of one grid (16 GiB).
pub const DEFAULT_MEMORY_BUDGET: u64 = 16 << 30;

enum Source {
    Bytes(Vec<u8>),
    File(u64),
}

/// An opened `.vdb` file: header, file metadata and grid descriptors.
pub struct VdbFile {
    path: PathBuf,
    source: Source,
    header: Header,
    grids: Vec<GridDescriptor>,
    budget: u64,
}

impl VdbFile {
    /// Opens `path` and reads its header, metadata and grid descriptors (no grid data).
    pub fn open(path: &Path) -> Result<VdbFile> {
        crate::input::note(path);
        let len = crate::input::regular_len(path)?;
        Self::build(path, Source::File(len))
    }

    /// Parses an in-memory file; `name` is used in error messages.
    pub fn from_bytes(name: &Path, bytes: Vec<u8>) -> Result<VdbFile> {
        Self::build(name, Source::Bytes(bytes))
    }

    fn build(path: &Path, source: Source) -> Result<VdbFile> {
        let mut f = VdbFile {
            path: path.to_path_buf(),
            source,
            header: Header {
                file_version: 0,
                library_version: (0, 0),
                uuid: String::new(),
                metadata: Metadata::default(),
                grid_count: 0,
            },
            grids: Vec::new(),
            budget: DEFAULT_MEMORY_BUDGET,
        };
        let (header, mut pos) = f.windowed(0, |c| Ok((Header::read(c)?, c.offset())))?;
        let len = f.len();
        for i in 0..header.grid_count {
            let d = f
                .windowed(pos, |c| GridDescriptor::read(c, len))
                .map_err(|e| prefix(e, &format!("grid descriptor {i}")))?;
            if d.is_instance() && !f.grids.iter().any(|g| g.unique_name == d.instance_parent) {
                return Err(Error::format(
                    path,
                    format!(
                        "grid '{}': instance parent '{}' is not an earlier grid",
                        d.unique_name, d.instance_parent
                    ),
                ));
            }
            if f.grids.iter().any(|g| g.unique_name == d.unique_name) {
                return Err(Error::format(
                    path,
                    format!("duplicate grid name '{}'", d.unique_name),
                ));
            }
            pos = d.end_pos;
            f.grids.push(d);
        }
        f.header = header;
        Ok(f)
    }

    /// Sets the cap on the decoded size of one grid, in bytes.
    pub fn set_memory_budget(&mut self, bytes: u64) {
        self.budget = bytes;
    }

    /// The file's path (or the name given to [`VdbFile::from_bytes`]).
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// The file format version (222..=224).
    pub fn file_version(&self) -> u32 {
        self.header.file_version
    }
    /// The writing library's (major, minor) version, informational only.
    pub fn library_version(&self) -> (u32, u32) {
        self.header.library_version
    }
    /// The file's UUID string.
    pub fn uuid(&self) -> &str {
        &self.header.uuid
    }
    /// File-level metadata.
    pub fn metadata(&self) -> &Metadata {
        &self.header.metadata
    }
    /// The grid descriptors, in file order.
    pub fn grids(&self) -> &[GridDescriptor] {
        &self.grids
    }

    fn len(&self) -> u64 {
        match &self.source {
            Source::Bytes(b) => b.len() as u64,
            Source::File(l) => *l,
        }
    }

    /// Reads `len` bytes at `offset` (both already checked against the file length).
    fn read_range(&self, offset: u64, len: u64) -> Result<Vec<u8>> {
        let end = offset.saturating_add(len).min(self.len());
        let offset = offset.min(end);
        match &self.source {
            Source::Bytes(b) => Ok(b[offset as usize..end as usize].to_vec()),
            Source::File(_) => {
                let io = |e| Error::io(&self.path, e);
                let mut f = std::fs::File::open(&self.path).map_err(io)?;
                f.seek(SeekFrom::Start(offset)).map_err(io)?;
                let mut buf = Vec::with_capacity((end - offset) as usize);
                f.take(end - offset).read_to_end(&mut buf).map_err(io)?;
                if buf.len() as u64 != end - offset {
                    return Err(Error::format(&self.path, "file shrank while reading"));
                }
                Ok(buf)
            }
        }
    }

    /// Runs `parse` on a window at `offset`, growing the window while the parse runs off its end.
    fn windowed<R>(&self, offset: u64, parse: impl Fn(&mut Cursor<'_>) -> Result<R>) -> Result<R> {
        let mut size: u64 = 1 << 16;
        loop {
            let data = self.read_range(offset, size)?;
            let mut c = Cursor::new(&self.path, &data, offset);
            match parse(&mut c) {
                Err(_) if c.hit_end() && offset + size < self.len() => size *= 4,
                r => return r,
            }
        }
    }

    fn find(&self, name: &str) -> Option<usize> {
        let g = &self.grids;
        g.iter()
            .position(|d| d.unique_name == name)
            .or_else(|| g.iter().position(|d| d.display_name() == name))
            .or_else(|| g.iter().position(|d| d.name == name))
    }

    /// Reads and decodes the grid called `name` (its visible name, `name[N]`, or the stored name).
    pub fn read_grid(&self, name: &str) -> Result<VdbGrid> {
        let Some(i) = self.find(name) else {
            let names: Vec<String> = self
                .grids
                .iter()
                .map(|d| format!("'{}'", d.display_name()))
                .collect();
            return Err(Error::format(
                &self.path,
                format!("no grid named '{name}'; the file has: {}", names.join(", ")),
            ));
        };
        self.read_index(i)
    }

    /// Reads and decodes the `i`-th grid in file order.
    pub fn read_index(&self, i: usize) -> Result<VdbGrid> {
        let Some(d) = self.grids.get(i) else {
            return Err(Error::Invalid(format!("grid index {i} out of range")));
        };
        // The record is held whole while decoding: check its length before reading it.
        let record = d.end_pos - d.grid_pos;
        if record > self.budget {
            return Err(Error::format(
                &self.path,
                format!(
                    "grid '{}': its record of {record} bytes is more than the memory budget of {} bytes",
                    d.display_name(),
                    self.budget
                ),
            ));
        }
        let data = self.read_range(d.grid_pos, record)?;
        let mut c = Cursor::new(&self.path, &data, d.grid_pos);
        c.set_context(format!("grid '{}'", d.display_name()));
        let flags_at = c.offset();
        let flags = c.u32("compression flags")?;
        if flags & !7 != 0 {
            return Err(c.err_at(flags_at, format!("unknown compression flags {flags:#x}")));
        }
        let metadata = Metadata::read(&mut c)?;
        let map = MapKind::read(&mut c)?;
        let class = metadata.get_str("class").unwrap_or("unknown").to_string();
        let Some(mut value_type) = d.value_type else {
            return Err(c.err(format!("unsupported grid type '{}'", d.grid_type)));
        };
        let half = match metadata.get_bool("is_saved_as_half_float") {
            Some(h) if h != d.half_suffix && value_type.is_floating() => {
                return Err(c.err(format!(
                    "is_saved_as_half_float = {h} disagrees with grid type '{}'",
                    d.grid_type
                )))
            }
            Some(h) => h,
            None => d.half_suffix,
        } && value_type.is_floating();
        let (tree, instance_of) = if d.is_instance() {
            let Some(p) = self
                .grids
                .iter()
                .position(|g| g.unique_name == d.instance_parent)
            else {
                return Err(c.err(format!("instance parent '{}' missing", d.instance_parent)));
            };
            let parent = &self.grids[p];
            if parent.is_instance() || p >= i {
                return Err(c.err(format!(
                    "instance parent '{}' is invalid",
                    d.instance_parent
                )));
            }
            if parent.value_type != d.value_type {
                return Err(c.err("instance and parent grid types differ"));
            }
            let pg = self.read_index(p)?;
            (pg.tree, Some(parent.unique_name.clone()))
        } else {
            if c.offset() > d.block_pos {
                return Err(c.err(format!(
                    "grid header runs past the block position {}",
                    d.block_pos
                )));
            }
            (
                self.read_tree(&mut c, d, value_type, flags, half, record)?,
                None,
            )
        };
        if half && value_type == ValueType::Float {
            value_type = ValueType::Half;
        }
        let background = grid::with_tree!(&tree, t => t.background.to_value());
        Ok(VdbGrid {
            name: d.name.clone(),
            value_type,
            saved_as_half: half,
            class,
            metadata,
            background,
            index_to_world: map.index_to_world(),
            map,
            compression: flags,
            instance_of,
            tree,
        })
    }

    fn read_tree(
        &self,
        c: &mut Cursor<'_>,
        d: &GridDescriptor,
        vt: ValueType,
        flags: u32,
        half: bool,
        record: u64,
    ) -> Result<AnyTree> {
        let kind = match vt {
            ValueType::Bool => LeafKind::Bool,
            ValueType::Mask => LeafKind::Mask,
            _ => LeafKind::Standard,
        };
        let o = ReadOpts {
            flags,
            half,
            kind,
            // The record is still held while the tree is decoded.
            budget: self.budget.saturating_sub(record),
        };
        Ok(match vt {
            ValueType::Float | ValueType::Half => AnyTree::F32(passes(c, d, &o)?),
            ValueType::Double => AnyTree::F64(passes(c, d, &o)?),
            ValueType::Int32 => AnyTree::I32(passes(c, d, &o)?),
            ValueType::Int64 => AnyTree::I64(passes(c, d, &o)?),
            ValueType::Bool | ValueType::Mask => AnyTree::Bool(passes(c, d, &o)?),
            ValueType::Vec3s => AnyTree::Vec3f(passes(c, d, &o)?),
            ValueType::Vec3d => AnyTree::Vec3d(passes(c, d, &o)?),
        })
    }
}

/// Topology pass (must end at `block_pos`), then buffer pass (must end at `end_pos`).
fn passes<T: Elem>(c: &mut Cursor<'_>, d: &GridDescriptor, o: &ReadOpts) -> Result<Tree<T>> {
    let mut t = Tree::<T>::read_topology(c, o)?;
    if c.offset() != d.block_pos {
        return Err(c.err(format!(
            "topology ends here, but the block position is {}",
            d.block_pos
        )));
    }
    t.read_buffers(c, o)?;
    if c.offset() != d.end_pos {
        return Err(c.err(format!(
            "leaf buffers end here, but the grid ends at {}",
            d.end_pos
        )));
    }
    Ok(t)
}

fn prefix(e: Error, what: &str) -> Error {
    match e {
        Error::Format { path, message } => Error::Format {
            path,
            message: format!("{what}: {message}"),
        },
        other => other,
    }
}
