//! A pbrt-v4 scene-file front end: tokenizer, parameter lists, graphics state and directives of
//! the subset volumetric scenes use, producing a fully resolved intermediate representation
//! ([`PbrtScene`]) in world space.
//!
//! - [`lexer`]: tokens with file/line/column;
//! - [`params`]: typed parameter lists with use tracking (unused parameters are errors);
//! - [`spectra`]: pbrt-v4 spectrum semantics reduced to linear sRGB;
//! - [`state`]: the graphics state and transform constructors (pbrt's composition order);
//! - `parser` (dispatch, `Include`), `options` (camera, film, sampler, integrator, filter),
//!   `lights`, `media`, `shapes` (also materials and instancing);
//! - [`ir`]: the output.
//!
//! Anything outside the subset is an error naming the directive, the file and the line; with
//! `lenient`, unsupported directives, types and parameters become warnings (`file:line: ...`)
//! in [`PbrtScene::warnings`] instead.
//!
//! Relative paths (`Include`, `Import`, image and NanoVDB file names) resolve against the folder
//! of the file containing the directive, as the brume issue asks. (As far as we know, pbrt-v4
//! resolves them against one search directory set from the main scene file; the two agree
//! unless included files live in other folders and use relative names themselves.) `Import` is
//! treated exactly like `Include`.

mod cursor;
pub mod ir;
pub mod lexer;
mod lights;
mod media;
mod options;
pub mod params;
mod parser;
mod shapes;
pub mod spectra;
pub mod state;

pub use ir::*;
pub use parser::PARSE_BYTES_PER_TEXT_BYTE;

use crate::Result;
use std::path::Path;

/// Parse the pbrt-v4 scene in `path`.
pub fn parse_file(path: &Path, lenient: bool) -> Result<PbrtScene> {
    parse_file_within(path, lenient, None)
}

/// [`parse_file`] holding the text it parses — the file and everything it includes — to
/// `budget` (see [`PARSE_BYTES_PER_TEXT_BYTE`]): each file's size is checked before it is read.
pub fn parse_file_within(
    path: &Path,
    lenient: bool,
    budget: Option<&crate::grid::budget::MemoryBudget>,
) -> Result<PbrtScene> {
    crate::input::note(path);
    let mut p = parser::Parser::new(lenient);
    p.budget = budget.cloned();
    if let Ok(m) = std::fs::metadata(path) {
        p.check_budget(path, m.len())?;
    }
    let text = crate::input::read_regular_text(path, parser::MAX_TEXT_BYTES)?;
    p.parse_text(&text, path, 0)?;
    p.finish()
}

/// Parse pbrt-v4 scene `text` as if read from `path` (relative paths resolve against its
/// folder).
pub fn parse_str(text: &str, path: &Path, lenient: bool) -> Result<PbrtScene> {
    let mut p = parser::Parser::new(lenient);
    p.parse_text(text, path, 0)?;
    p.finish()
}
