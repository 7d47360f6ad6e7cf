//! Opening input files safely: only regular files (a device such as `/dev/zero` would read
//! forever, a FIFO would block until a writer comes), and never more than a stated length.

use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The length of `path`, refusing anything that is not a regular file. Checked with `stat`
/// before any `open`, since opening a FIFO blocks.
pub fn regular_len(path: &Path) -> Result<u64> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::format(
            path,
            format!(
                "not a regular file ({}); brume reads inputs from regular files only",
                kind(&meta)
            ),
        ));
    }
    Ok(meta.len())
}

/// What a non-regular file is, for messages.
fn kind(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "a device, FIFO or socket"
    }
}

/// Read the regular file `path` whole, refusing one longer than `max` bytes. At most its
/// length at `stat` time (and at most `max`) is read, whatever it grows to meanwhile.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>> {
    let len = regular_len(path)?;
    if len > max {
        return Err(Error::format(
            path,
            format!("{len} bytes is more than the {max} bytes accepted here"),
        ));
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::with_capacity(len as usize);
    f.take(len)
        .read_to_end(&mut out)
        .map_err(|e| Error::io(path, e))?;
    Ok(out)
}

/// [`read_regular`] as UTF-8 text.
pub fn read_regular_text(path: &Path, max: u64) -> Result<String> {
    String::from_utf8(read_regular(path, max)?)
        .map_err(|_| Error::format(path, "the file is not UTF-8 text"))
}
