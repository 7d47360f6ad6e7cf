//! Writing an output file so that nothing but that output is ever touched, and never half of it.
//! Every writer of brume (EXR, PNG, part files, checkpoints, farm plans, benchmark reports) goes
//! through [`write_with`] or [`write_atomically`].
//!
//! Where the bytes go depends on what the output's name is when the write begins:
//! - **a regular file, or nothing yet**: the bytes go to a fresh temporary file in the same
//!   folder, created exclusively (`O_CREAT|O_EXCL`, so an existing file or a planted symbolic
//!   link at that name is never opened) under an unpredictable name (`.NAME.RANDOM.tmp`, a new
//!   name on a collision), which is then renamed over the output. An interrupted write leaves
//!   the old file whole; an existing file's permissions are kept.
//! - **a symbolic link**: followed (as editors do) to the file it names, which is then written as
//!   above: the link stays a link and its target gets the new contents. A link to nothing
//!   creates its target.
//! - **a character device (`/dev/null`, a terminal) or a FIFO**: written through in place — no
//!   temporary, no rename, so a device or a pipe is never replaced by a regular file. The bytes
//!   are encoded in memory first (an EXR writer seeks, a FIFO cannot).
//! - **a folder, a block device or a socket**: refused.

use crate::{Error, Result};
use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Cursor, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Most symbolic links followed from an output's name to the file written (as Linux's limit).
const MAX_LINKS: usize = 40;

/// Temporary names tried before giving up (a collision of 64 random bits is practically never).
const TRIES: usize = 16;

/// Longest output file name that keeps its name in the temporary's (file names are limited to
/// 255 bytes on most file systems).
const MAX_NAME_IN_TEMP: usize = 200;

/// What an output path leads to (see the module's notes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// A regular file, existing or not (symbolic links followed): replaced atomically.
    File(PathBuf),
    /// A character device or a FIFO (symbolic links followed): written in place.
    Stream(PathBuf),
}

impl Target {
    /// The file written, symbolic links followed.
    pub fn path(&self) -> &Path {
        match self {
            Target::File(p) | Target::Stream(p) => p,
        }
    }
}

/// Where writing `path` puts the bytes: symbolic links followed, then what the file there is.
/// Refuses a folder, a block device, a socket, a loop of links. Only `lstat` and `readlink`
/// are used: nothing is opened (opening a FIFO would block).
pub fn target(path: &Path) -> Result<Target> {
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            // Nothing there (a missing folder on the way, or a file where a folder should be,
            // which creating the output reports).
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                return Ok(Target::File(p))
            }
            Err(e) => return Err(Error::io(&p, e)),
        };
        let t = meta.file_type();
        if t.is_symlink() {
            let link = std::fs::read_link(&p).map_err(|e| Error::io(&p, e))?;
            // A relative link is relative to the folder holding it.
            p = match p.parent() {
                Some(dir) => dir.join(link),
                None => link,
            };
            continue;
        }
        if t.is_file() {
            return Ok(Target::File(p));
        }
        if t.is_dir() {
            return Err(refused(path, &p, "is a folder, not a file"));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_char_device() || t.is_fifo() {
                return Ok(Target::Stream(p));
            }
            if t.is_block_device() {
                return Err(refused(
                    path,
                    &p,
                    "is a block device: brume writes images to files, character devices and FIFOs only",
                ));
            }
        }
        return Err(refused(
            path,
            &p,
            "is a socket or another special file: brume writes images to files, character \
             devices and FIFOs only",
        ));
    }
    Err(Error::Invalid(format!(
        "{}: more than {MAX_LINKS} symbolic links (a loop?)",
        path.display()
    )))
}

/// The error for an output `path` whose target `p` cannot be written.
fn refused(path: &Path, p: &Path, why: &str) -> Error {
    // An I/O error, so callers (Python: `OSError`) see it as what it is: a path that cannot be
    // written as a file.
    let why = if path == p {
        why.to_string()
    } else {
        format!("a symbolic link to {}: {why}", p.display())
    };
    Error::io(path, std::io::Error::other(why))
}

/// The writer [`write_with`] hands out: a buffered temporary file, or memory for a device or
/// FIFO. Seekable either way (the EXR encoder seeks back to its offset tables).
pub struct AtomicWriter {
    sink: Sink,
}

enum Sink {
    File(BufWriter<File>),
    Memory(Cursor<Vec<u8>>),
}

impl Write for AtomicWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.sink {
            Sink::File(f) => f.write(buf),
            Sink::Memory(m) => m.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match &mut self.sink {
            Sink::File(f) => f.write_all(buf),
            Sink::Memory(m) => m.write_all(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.sink {
            Sink::File(f) => f.flush(),
            Sink::Memory(m) => m.flush(),
        }
    }
}

impl Seek for AtomicWriter {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        match &mut self.sink {
            Sink::File(f) => f.seek(pos),
            Sink::Memory(m) => m.seek(pos),
        }
    }
}

/// Create a temporary file for `target` in its folder, exclusively, under a random name.
fn create_temp(target: &Path) -> Result<(PathBuf, File)> {
    let name = target
        .file_name()
        .ok_or_else(|| Error::Invalid(format!("{}: not a file name", target.display())))?;
    for _ in 0..TRIES {
        let mut tmp_name = OsString::from(".");
        if name.len() <= MAX_NAME_IN_TEMP {
            tmp_name.push(name);
        } else {
            tmp_name.push("brume");
        }
        tmp_name.push(format!(".{:016x}.tmp", rand::random::<u64>()));
        let tmp = target.with_file_name(tmp_name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(Error::io(&tmp, e)),
        }
    }
    Err(Error::Invalid(format!(
        "{}: could not create a temporary file beside it ({TRIES} names taken)",
        target.display()
    )))
}

/// Create the folder `path` is to be written in when it is missing.
fn make_folder(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() && !dir.exists() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
    }
    Ok(())
}

/// Write the output `path` with `write`, which gets a seekable writer (see the module's notes
/// for where the bytes go). On an error nothing is left behind and an old file is kept.
pub fn write_with(path: &Path, write: impl FnOnce(&mut AtomicWriter) -> Result<()>) -> Result<()> {
    match target(path)? {
        Target::Stream(dev) => {
            let mut w = AtomicWriter {
                sink: Sink::Memory(Cursor::new(Vec::new())),
            };
            write(&mut w)?;
            let Sink::Memory(bytes) = w.sink else {
                unreachable!("a stream is encoded in memory")
            };
            write_through(&dev, &bytes.into_inner())
        }
        Target::File(file) => {
            make_folder(&file)?;
            let (tmp, f) = create_temp(&file)?;
            let mut w = AtomicWriter {
                sink: Sink::File(BufWriter::new(f)),
            };
            let result = write(&mut w).and_then(|()| {
                let Sink::File(b) = w.sink else {
                    unreachable!("a file is written through a file")
                };
                let f = b
                    .into_inner()
                    .map_err(|e| Error::io(&tmp, e.into_error()))?;
                finish(&tmp, f, &file)
            });
            if result.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            result
        }
    }
}

/// Write the output `path` with `write`, which gets the path of a fresh, empty, exclusively
/// created temporary file to write (for encoders that open the file themselves); otherwise as
/// [`write_with`]. For a device or FIFO the temporary is in the system's temporary folder and
/// is copied through, then removed.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    match target(path)? {
        Target::Stream(dev) => {
            let (tmp, _) = create_temp(&std::env::temp_dir().join("brume-output"))?;
            let result = write(&tmp).and_then(|()| {
                let bytes = std::fs::read(&tmp).map_err(|e| Error::io(&tmp, e))?;
                write_through(&dev, &bytes)
            });
            let _ = std::fs::remove_file(&tmp);
            result
        }
        Target::File(file) => {
            make_folder(&file)?;
            let (tmp, f) = create_temp(&file)?;
            let result = write(&tmp).and_then(|()| finish(&tmp, f, &file));
            if result.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            result
        }
    }
}

/// Give the written temporary `tmp` (open as `f`) the permissions of the file it replaces, and
/// rename it over `file`.
fn finish(tmp: &Path, f: File, file: &Path) -> Result<()> {
    if let Ok(old) = std::fs::metadata(file) {
        if old.is_file() {
            f.set_permissions(old.permissions())
                .map_err(|e| Error::io(tmp, e))?;
        }
    }
    drop(f);
    std::fs::rename(tmp, file).map_err(|e| Error::io(file, e))
}

/// Write `bytes` into the existing device or FIFO `dev` (no create, no truncate; a FIFO's
/// open waits for its reader).
fn write_through(dev: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .open(dev)
        .map_err(|e| Error::io(dev, e))?;
    f.write_all(bytes).map_err(|e| Error::io(dev, e))?;
    f.flush().map_err(|e| Error::io(dev, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("brume-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_nothing() {
        let d = dir("fail");
        let out = d.join("o.txt");
        std::fs::write(&out, b"old").unwrap();
        let r = write_with(&out, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Invalid("stop".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&out).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        write_atomically(&out, |tmp| {
            std::fs::write(tmp, b"new").map_err(|e| Error::io(tmp, e))
        })
        .unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).ok();
    }

    #[cfg(unix)]
    #[test]
    fn targets_follow_links_and_name_special_files() {
        let d = dir("targets");
        std::os::unix::fs::symlink("a/b.txt", d.join("l")).unwrap();
        std::os::unix::fs::symlink("l", d.join("ll")).unwrap();
        std::os::unix::fs::symlink("loop", d.join("loop")).unwrap();
        assert_eq!(
            target(&d.join("ll")).unwrap(),
            Target::File(d.join("a/b.txt"))
        );
        assert!(target(&d.join("loop")).is_err());
        assert!(target(&d).is_err());
        if Path::new("/dev/null").exists() {
            assert_eq!(
                target(Path::new("/dev/null")).unwrap(),
                Target::Stream("/dev/null".into())
            );
        }
        // A long name still gets a temporary beside it.
        let long = d.join("x".repeat(250));
        write_with(&long, |w| {
            w.write_all(b"1").map_err(|e| Error::io("long", e))
        })
        .unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"1");
        std::fs::remove_dir_all(&d).ok();
    }
}
