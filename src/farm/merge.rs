//! `brume merge`: parts of one frame ([`crate::film::FilmHeader`] of kind `part`) added into one
//! film, exactly. The parts must belong to one render — same scene identity (input contents
//! and options), seed, strata layout (`--spp`), resolution, window, frame, AOVs and brume
//! version — and their sample ranges must not overlap; a range they leave out is a gap, reported
//! (the result is then a valid image with fewer samples). Parts are read one at a time, so a
//! merge holds two films, whatever the number of parts.

use crate::film::{read_film_file, FileKind, Film, FilmHeader};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A merged frame.
#[derive(Clone, Debug)]
pub struct Merged {
    pub film: Film,
    /// The first part's header (the render's identity).
    pub header: FilmHeader,
    /// The sample ranges the parts cover, sorted.
    pub ranges: Vec<(u32, u32)>,
    /// The ranges of `[0, strata_spp)` no part covers.
    pub gaps: Vec<(u32, u32)>,
    /// Samples per pixel in the merge.
    pub spp: u32,
    /// The parts' render seconds, summed.
    pub seconds: f64,
}

/// What differs between two parts' identities, if anything.
fn mismatch(a: &FilmHeader, b: &FilmHeader) -> Option<String> {
    if a.scene_hash != b.scene_hash {
        return Some(match crate::inputs::changed(&a.inputs, &b.inputs) {
            Some(why) => format!("a different scene: {why}"),
            None => "a different scene (same input files, other options)".into(),
        });
    }
    let pairs: [(&str, String, String); 6] = [
        ("seed", a.seed.to_string(), b.seed.to_string()),
        (
            "--spp (strata layout)",
            a.strata_spp.to_string(),
            b.strata_spp.to_string(),
        ),
        (
            "resolution",
            format!("{}×{}", a.width, a.height),
            format!("{}×{}", b.width, b.height),
        ),
        (
            "window",
            format!("{:?}", a.window),
            format!("{:?}", b.window),
        ),
        ("frame", format!("{:?}", a.frame), format!("{:?}", b.frame)),
        (
            "AOVs",
            format!("{:?}", a.aov_layers),
            format!("{:?}", b.aov_layers),
        ),
    ];
    pairs
        .into_iter()
        .find(|(_, x, y)| x != y)
        .map(|(what, x, y)| format!("a different {what}: {y}, not {x}"))
}

/// Merge the part files `paths` (any order).
pub fn merge_parts(paths: &[PathBuf]) -> Result<Merged> {
    let Some(first_path) = paths.first() else {
        return Err(Error::Invalid("no part files to merge".into()));
    };
    let mut film: Option<Film> = None;
    let mut first: Option<FilmHeader> = None;
    let mut seen: Vec<(u32, u32, &Path)> = Vec::new();
    let mut seconds = 0.0;
    for path in paths {
        let (h, part, _) = read_film_file(path)?;
        if h.kind != FileKind::Part {
            return Err(Error::format(
                path,
                "a checkpoint, not a part file (resume it with `brume render --resume`)",
            ));
        }
        h.check_version(path)?;
        if let Some(f) = &first {
            if let Some(why) = mismatch(f, &h) {
                return Err(Error::format(
                    path,
                    format!("does not belong with {}: {why}", first_path.display()),
                ));
            }
        }
        let (a, b) = (h.samples[0], h.samples[1]);
        if let Some((c, d, other)) = seen.iter().find(|(c, d, _)| a < *d && *c < b) {
            let what = if (a, b) == (*c, *d) {
                "duplicates".to_string()
            } else {
                format!("samples {a}..{b} overlap samples {c}..{d} of")
            };
            return Err(Error::format(path, format!("{what} {}", other.display())));
        }
        seen.push((a, b, path));
        seconds += h.seconds;
        match &mut film {
            None => film = Some(part),
            Some(f) => f.merge(&part)?,
        }
        first.get_or_insert(h);
    }
    let (mut film, header) = match (film, first) {
        (Some(f), Some(h)) => (f, h),
        _ => return Err(Error::Invalid("no part files to merge".into())),
    };
    let mut ranges: Vec<(u32, u32)> = seen.iter().map(|&(a, b, _)| (a, b)).collect();
    ranges.sort_unstable();
    let mut gaps = Vec::new();
    let mut at = 0;
    for &(a, b) in &ranges {
        if a > at {
            gaps.push((at, a));
        }
        at = b;
    }
    if at < header.strata_spp {
        gaps.push((at, header.strata_spp));
    }
    let spp = ranges.iter().map(|(a, b)| b - a).sum();
    film.set_ranges(ranges.clone());
    Ok(Merged {
        film,
        header,
        ranges,
        gaps,
        spp,
        seconds,
    })
}
