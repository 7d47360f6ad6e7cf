//! A bounds-checked little-endian byte cursor over one window of a `.vdb` file.
//!
//! Every read checks the bytes left first and reports a [`crate::Error::Format`] naming the file,
//! the grid being read (if any) and the absolute byte offset. Nothing here allocates more than the
//! bytes that are actually present in the window.

use crate::{Error, Result};
use std::cell::Cell;
use std::path::Path;

/// Cap on any string in the file (names, type names, metadata strings).
pub const MAX_STRING: usize = 64 << 20;

/// A read position inside `data`, whose first byte sits at absolute file offset `base`.
pub struct Cursor<'a> {
    data: &'a [u8],
    base: u64,
    pos: usize,
    path: &'a Path,
    context: String,
    /// Set when a read failed because the window ended (lets callers retry with a larger window).
    hit_end: Cell<bool>,
}

impl<'a> Cursor<'a> {
    /// A cursor over `data`, which starts at absolute offset `base` of the file `path`.
    pub fn new(path: &'a Path, data: &'a [u8], base: u64) -> Self {
        Cursor {
            data,
            base,
            pos: 0,
            path,
            context: String::new(),
            hit_end: Cell::new(false),
        }
    }

    /// Names what is being read (e.g. `grid 'density'`) in every error message.
    pub fn set_context(&mut self, context: impl Into<String>) {
        self.context = context.into();
    }

    /// The current context string.
    pub fn context(&self) -> &str {
        &self.context
    }

    /// Whether a read ran past the end of the window.
    pub fn hit_end(&self) -> bool {
        self.hit_end.get()
    }

    /// Records that a size check failed only because the window ends: the caller may retry with
    /// a larger window (the check is then made against the file, not the window).
    pub fn ran_out(&self) {
        self.hit_end.set(true);
    }

    /// The absolute file offset of the next byte.
    pub fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// Bytes left in the window.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// Moves to absolute offset `offset`, which must lie inside the window.
    pub fn seek(&mut self, offset: u64) -> Result<()> {
        let end = self.base + self.data.len() as u64;
        if offset < self.base || offset > end {
            return Err(self.err(format!("offset {offset} lies outside the file data")));
        }
        self.pos = (offset - self.base) as usize;
        Ok(())
    }

    /// A format error at the current offset.
    pub fn err(&self, message: impl AsRef<str>) -> Error {
        self.err_at(self.offset(), message)
    }

    /// A format error at absolute offset `at`.
    pub fn err_at(&self, at: u64, message: impl AsRef<str>) -> Error {
        let ctx = if self.context.is_empty() {
            String::new()
        } else {
            format!("{}: ", self.context)
        };
        Error::format(
            self.path,
            format!("{ctx}{} (at byte {at})", message.as_ref()),
        )
    }

    /// Takes the next `n` bytes.
    pub fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            self.hit_end.set(true);
            return Err(self.err(format!(
                "truncated: {what} needs {n} bytes but only {} remain",
                self.remaining()
            )));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Takes exactly `N` bytes as an array.
    pub fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let b = self.bytes(N, what)?;
        let mut out = [0u8; N];
        out.copy_from_slice(b);
        Ok(out)
    }

    pub fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.array::<1>(what)?[0])
    }
    pub fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    pub fn i32(&mut self, what: &str) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }
    pub fn i64(&mut self, what: &str) -> Result<i64> {
        Ok(i64::from_le_bytes(self.array(what)?))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    /// Three `f64` (a `Vec3d`).
    pub fn vec3d(&mut self, what: &str) -> Result<[f64; 3]> {
        Ok([self.f64(what)?, self.f64(what)?, self.f64(what)?])
    }

    /// A `Coord`: three `i32`.
    pub fn coord(&mut self, what: &str) -> Result<[i32; 3]> {
        Ok([self.i32(what)?, self.i32(what)?, self.i32(what)?])
    }

    /// A length-prefixed byte string (`u32 len` + bytes), capped at [`MAX_STRING`].
    pub fn string_bytes(&mut self, what: &str) -> Result<&'a [u8]> {
        let at = self.offset();
        let len = self.u32(what)? as usize;
        if len > MAX_STRING {
            return Err(self.err_at(at, format!("{what}: string length {len} exceeds the cap")));
        }
        if len > self.remaining() {
            self.hit_end.set(true);
            return Err(self.err_at(
                at,
                format!(
                    "truncated: {what} declares {len} bytes but only {} remain",
                    self.remaining()
                ),
            ));
        }
        self.bytes(len, what)
    }

    /// A length-prefixed string, decoded lossily as UTF-8.
    pub fn string(&mut self, what: &str) -> Result<String> {
        Ok(String::from_utf8_lossy(self.string_bytes(what)?).into_owned())
    }

    /// A bit mask of `words` u64 words (LSB-first bit order).
    pub fn mask(&mut self, words: usize, what: &str) -> Result<Vec<u64>> {
        let b = self.bytes(words * 8, what)?;
        Ok(b.chunks_exact(8)
            .map(|c| u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_bounds() {
        let data = [1u8, 0, 0, 0, 0xff, 2, 0, 0, 0, b'h', b'i'];
        let p = Path::new("t.vdb");
        let mut c = Cursor::new(p, &data, 100);
        assert_eq!(c.u32("a").unwrap(), 1);
        assert_eq!(c.u8("b").unwrap(), 0xff);
        assert_eq!(c.string("s").unwrap(), "hi");
        assert_eq!(c.offset(), 111);
        let e = c.u8("c").unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("111"), "{e}");
        assert!(c.hit_end());
    }

    #[test]
    fn string_longer_than_data_is_an_error() {
        let data = [0xff, 0xff, 0xff, 0x00, b'x'];
        let p = Path::new("t.vdb");
        let mut c = Cursor::new(p, &data, 0);
        assert!(c.string("name").is_err());
    }
}
