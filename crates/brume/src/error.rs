//! The library's error type. Every error names where it came from: a file and, for scene files,
//! the line and key path; for binary files, the byte offset or the grid.

use std::path::PathBuf;

/// Result with brume's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in brume, as values.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file is malformed or out of range. `line` is 1-based when known.
    #[error("{}{}: {}{}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), if key.is_empty() { String::new() } else { format!("key `{key}`: ") }, message)]
    Scene {
        file: PathBuf,
        line: Option<usize>,
        key: String,
        message: String,
    },
    /// Reading or writing a file failed. The OS error is part of the message, not a separate
    /// source, so a chain printed with its causes (`{:#}`) says it once.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A data file (VDB, raw, NRRD, EXR) is malformed or unsupported.
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    /// An image could not be encoded or decoded.
    #[error("{}: {message}", path.display())]
    Image { path: PathBuf, message: String },
    /// A request that cannot be honoured (e.g. a memory budget exceeded).
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }

    /// A format error on `path`.
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}
