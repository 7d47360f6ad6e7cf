//! Render checkpoints: the film's exact sums and what is needed to continue bit-identically
//! (the seed, the strata layout, the passes done, the scene's identity and the content hash of
//! every input file, brume's version), in the shared film-file format ([`super::filmfile`]:
//! sealed with a checksum, the sample counts checked against the header). An adaptive render
//! also stores its per-pixel medium lookups (the cost its allocation steers by).

use super::filmfile::{read_film_bytes, read_film_file, write_film_file, FileKind, FilmHeader};
use super::Film;
use crate::{Error, Result};
use std::path::Path;

/// What a checkpoint records besides the film.
pub type CheckpointMeta = FilmHeader;

/// Write `film`, `meta` and (adaptive renders) the per-pixel lookup counts to `path`
/// atomically.
pub fn write_checkpoint(
    path: &Path,
    film: &Film,
    meta: &CheckpointMeta,
    lookups: Option<&[u64]>,
) -> Result<()> {
    let meta = FilmHeader {
        kind: FileKind::Checkpoint,
        ..meta.clone()
    };
    write_film_file(path, &meta, film, lookups)
}

/// Read and check a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint(path: &Path) -> Result<(Film, CheckpointMeta, Option<Vec<u64>>)> {
    checked_checkpoint(path, read_film_file(path)?)
}

/// [`read_checkpoint`] on a file's bytes already in memory (`path` names it in errors).
pub fn read_checkpoint_bytes(
    path: &Path,
    bytes: &[u8],
) -> Result<(Film, CheckpointMeta, Option<Vec<u64>>)> {
    checked_checkpoint(path, read_film_bytes(path, bytes)?)
}

/// A film file's checks as a checkpoint: its kind, and samples that start at 0.
fn checked_checkpoint(
    path: &Path,
    (meta, film, lookups): (FilmHeader, Film, Option<Vec<u64>>),
) -> Result<(Film, CheckpointMeta, Option<Vec<u64>>)> {
    if meta.kind != FileKind::Checkpoint {
        return Err(Error::format(
            path,
            "a part file, not a checkpoint (merge it with `brume merge`)",
        ));
    }
    if meta.samples[0] != 0 || (!meta.adaptive && meta.samples[1] != meta.done) {
        return Err(Error::format(
            path,
            format!(
                "samples {}..{} but {} passes done (corrupt header)",
                meta.samples[0], meta.samples[1], meta.done
            ),
        ));
    }
    Ok((film, meta, lookups))
}
