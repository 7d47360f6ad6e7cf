//! The file header: magic, versions, UUID, file metadata and the grid count.
//!
//! Layout: 8-byte magic `20 42 44 56 00 00 00 00`, `u32` file version (222..=224 supported),
//! `u32` library major and minor (informational), `u8` has-grid-offsets (must be 1: streamed files
//! without offsets are rejected), 36 ASCII bytes of UUID, the file metadata map, `i32` grid count.

use super::cursor::Cursor;
use super::metadata::Metadata;
use crate::Result;

/// The magic bytes every `.vdb` file starts with.
pub const MAGIC: [u8; 8] = [0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0];
/// Oldest file version read.
pub const MIN_VERSION: u32 = 222;
/// Newest file version read.
pub const MAX_VERSION: u32 = 224;

/// What the header holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub file_version: u32,
    pub library_version: (u32, u32),
    pub uuid: String,
    pub metadata: Metadata,
    pub grid_count: usize,
}

impl Header {
    /// Reads the header; the cursor ends at the first grid descriptor.
    pub fn read(c: &mut Cursor<'_>) -> Result<Header> {
        let magic: [u8; 8] = c.array("magic")?;
        if magic != MAGIC {
            return Err(c.err_at(0, format!("not an OpenVDB file (magic {magic:02x?})")));
        }
        let at = c.offset();
        let file_version = c.u32("file version")?;
        if !(MIN_VERSION..=MAX_VERSION).contains(&file_version) {
            return Err(c.err_at(
                at,
                format!(
                    "unsupported file format version {file_version} (supported: \
                     {MIN_VERSION}..={MAX_VERSION})"
                ),
            ));
        }
        let library_version = (c.u32("library major")?, c.u32("library minor")?);
        let at = c.offset();
        let offsets = c.u8("has-grid-offsets flag")?;
        if offsets != 1 {
            return Err(c.err_at(
                at,
                "file has no grid offsets (written to a stream); only seekable files are supported",
            ));
        }
        let uuid = String::from_utf8_lossy(c.bytes(36, "uuid")?).into_owned();
        let metadata = Metadata::read(c)?;
        let at = c.offset();
        let count = c.i32("grid count")?;
        // A descriptor is at least three empty strings and three offsets (36 bytes).
        if count < 0 || count as u64 * 36 > c.remaining() as u64 {
            c.ran_out();
            return Err(c.err_at(
                at,
                format!("grid count {count} is impossible for the bytes left"),
            ));
        }
        Ok(Header {
            file_version,
            library_version,
            uuid,
            metadata,
            grid_count: count as usize,
        })
    }
}
