//! The files a scene reads. Every reader notes the path it opens ([`note`]); [`record`] collects
//! those notes while a scene loads (on the calling thread), and [`hash_files`] turns them into
//! content hashes — what a checkpoint or a part file records, so a resumed render or a merge can
//! tell that an input (a VDB, a pbrt `Include`, an environment map, a transfer-function file)
//! changed.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::path::{Path, PathBuf};

thread_local! {
    static RECORDING: RefCell<Option<Vec<PathBuf>>> = const { RefCell::new(None) };
}

/// Note that the scene being loaded reads `path` (a no-op outside [`record`]).
pub fn note(path: &Path) {
    RECORDING.with(|r| {
        if let Some(list) = r.borrow_mut().as_mut() {
            if !list.iter().any(|p| p == path) {
                list.push(path.to_path_buf());
            }
        }
    });
}

/// Run `f` and return what it returned with the files it read, in the order first read.
pub fn record<T>(f: impl FnOnce() -> T) -> (T, Vec<PathBuf>) {
    let outer = RECORDING.with(|r| r.borrow_mut().replace(Vec::new()));
    let value = f();
    let files = RECORDING.with(|r| {
        let mine = r.borrow_mut().take().unwrap_or_default();
        *r.borrow_mut() = outer;
        mine
    });
    // Files noted inside are inputs of an enclosing recording too.
    for p in &files {
        note(p);
    }
    (value, files)
}

/// One input file: its path (as the scene names it) and a hash of its contents.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    pub path: String,
    /// The [`crate::hash`] of the contents, 32 hex digits.
    pub hash: String,
    pub bytes: u64,
}

/// The content hash of each file.
pub fn hash_files(paths: &[PathBuf]) -> Result<Vec<InputFile>> {
    paths
        .iter()
        .map(|p| {
            let f = std::fs::File::open(p).map_err(|e| Error::io(p, e))?;
            let bytes = f.metadata().map_err(|e| Error::io(p, e))?.len();
            let h = crate::hash::hash_reader(std::io::BufReader::new(f))
                .map_err(|e| Error::io(p, e))?;
            Ok(InputFile {
                path: p.display().to_string(),
                hash: format!("{h:032x}"),
                bytes,
            })
        })
        .collect()
}

/// One hash for a render's identity: the input contents in reading order (not their paths, so a
/// copy of the scene elsewhere on a farm is the same scene) and `settings`, the options that
/// change the image besides spp and seed.
pub fn scene_hash(inputs: &[InputFile], settings: &str) -> u64 {
    let mut h = crate::hash::Hasher::default();
    for i in inputs {
        h.update(i.hash.as_bytes());
        h.update(b"\n");
    }
    h.update(settings.as_bytes());
    h.finish() as u64
}

/// The first difference between the inputs a file recorded (`then`) and the scene's now, as a
/// message naming the file; `None` when they agree.
pub fn changed(then: &[InputFile], now: &[InputFile]) -> Option<String> {
    for (a, b) in then.iter().zip(now) {
        if a.hash != b.hash {
            return Some(if a.path == b.path {
                format!("input {} changed (content hash differs)", b.path)
            } else {
                format!("input {} differs from {} (content hash)", b.path, a.path)
            });
        }
    }
    match then.len().cmp(&now.len()) {
        std::cmp::Ordering::Less => {
            Some(format!("the scene now also reads {}", now[then.len()].path))
        }
        std::cmp::Ordering::Greater => Some(format!(
            "the scene no longer reads {}",
            then[now.len()].path
        )),
        std::cmp::Ordering::Equal => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_are_recorded_once_in_order_and_nest() {
        note(Path::new("ignored"));
        let ((), outer) = record(|| {
            note(Path::new("a"));
            let ((), inner) = record(|| {
                note(Path::new("b"));
                note(Path::new("a"));
            });
            assert_eq!(inner, vec![PathBuf::from("b"), PathBuf::from("a")]);
            note(Path::new("c"));
        });
        assert_eq!(
            outer,
            vec![PathBuf::from("a"), PathBuf::from("b"), PathBuf::from("c")]
        );
    }
}
