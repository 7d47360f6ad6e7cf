//! Scenes: parse → validate → build.
//!
//! - [`desc`]: the TOML as serde types (unknown keys rejected, nearest key suggested);
//! - [`validate`]: ranges and consistency, each problem reported with its key path and line;
//! - [`pbrt`]: pbrt-v4 scene files translated to the same [`Scene`];
//! - [`build`]: the immutable [`Scene`] the renderer reads (paths resolved against the scene
//!   file's folder, data loaded once);
//! - [`SceneTemplate`]: a scene file built at any frame (`--set`, `[[animate]]`, frame
//!   patterns, see [`frames`]).

mod animate;
mod build;
pub mod desc;
pub mod frames;
mod locate;
mod memory;
pub mod motion;
pub mod overrides;
pub mod pbrt;
mod sequence;
mod validate;

pub use build::{
    load_env_map, load_grid, load_grid_checked, load_str_with, load_str_with_arrays, load_with,
    with_line, GridCache, GridReport, LoadOptions, LoadReport,
};
pub use locate::{line_of_key, parse_toml};
pub use memory::data_bytes;
pub use sequence::SceneTemplate;

use crate::camera::Camera;
use crate::film::ToneSettings;
use crate::integrator::Integrator;
use crate::math::Rgb;
use crate::medium::Medium;
use crate::Result;

/// Largest scene file read (a scene names its data in other files; this only stops a runaway).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;
use std::path::{Path, PathBuf};

/// A ready-to-render scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scene's name (default output `NAME.exr`).
    pub name: String,
    /// The file it was read from (for messages and EXR metadata).
    pub source: PathBuf,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    /// Output paths from the scene file, as written: relative ones are relative to the current
    /// folder (not the scene's), like the command line's `-o` and `--preview`.
    pub output: Option<PathBuf>,
    pub preview: Option<PathBuf>,
    pub camera: Camera,
    pub integrator: Integrator,
    pub media: Vec<Medium>,
    pub lights: Vec<crate::light::Light>,
    pub surfaces: Vec<crate::surface::Surface>,
    /// Runs of `surfaces` under bounding boxes ([`crate::surface::groups`]; empty: none).
    pub surface_groups: Vec<crate::surface::Group>,
    pub background: Rgb,
    pub tone: ToneSettings,
    /// The frame this scene shows (1 unless built for another frame by [`SceneTemplate`]).
    pub frame: i64,
    /// The camera shutter (motion blur), `None` without one.
    pub shutter: Option<motion::Shutter>,
}

impl Scene {
    /// Read, validate and build the scene in `path`.
    pub fn load(path: &Path) -> Result<Scene> {
        crate::input::note(path);
        let text = crate::input::read_regular_text(path, MAX_SCENE_BYTES)?;
        Scene::from_str(&text, path)
    }

    /// Build a scene from TOML `text` as if it were the file `path` (relative paths resolve
    /// against `path`'s folder).
    /// `[[animate]]` values and frame patterns take the first frame of `render.frames` (else 1).
    pub fn from_str(text: &str, path: &Path) -> Result<Scene> {
        let t = SceneTemplate::from_str(text, path)?;
        Ok(
            t.build_still(&LoadOptions::default(), &mut GridCache::default())?
                .0,
        )
    }

    /// Read a pbrt-v4 scene file and translate it (see [`pbrt`]); `lenient` turns unsupported
    /// constructs into warnings.
    pub fn load_pbrt(path: &Path, lenient: bool) -> Result<pbrt::PbrtLoaded> {
        pbrt::load(path, lenient)
    }
}
