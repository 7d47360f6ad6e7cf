//! A scene file as a template for any frame: `--set` overrides, `[[animate]]` keyframes and
//! frame patterns in file paths, applied to the TOML document before it is read.
//!
//! For frame `f` the document is: the file, with every `--set` value written in, the
//! `[[animate]]` values at `f` written in (they win over `--set` for the same key), and every
//! frame pattern in a `file` or `map` path replaced by `f` (see [`super::frames`]). That document
//! then goes through the usual parse → validate → build. An error names the scene file and the
//! key; its line is the line in the file as written; an error about a value that came from `--set`
//! or `[[animate]]` says so (and for `[[animate]]` points at the entry's line).
//!
//! ```no_run
//! use brume::scene::{SceneTemplate, GridCache, LoadOptions};
//! use brume::scene::frames::FrameSpec;
//! let mut t = SceneTemplate::load("smoke_seq.toml".as_ref()).unwrap();
//! t.set("film.resolution=[320, 240]").unwrap();
//! let mut cache = GridCache::default();
//! for f in FrameSpec::parse("1-24").unwrap().frames() {
//!     let (scene, _report) = t.build_at(f, &LoadOptions::default(), &mut cache).unwrap();
//! }
//! ```

use super::animate::{integer_key, numeric_shape, Animation};
use super::build::{attach_arrays, build_cached_at, with_line, GridCache, LoadOptions, LoadReport};
use super::desc::SceneDesc;
use super::frames::{check_pattern, expand_pattern, has_pattern, FrameSpec};
use super::overrides::{self, concerns, Override};
use super::{line_of_key, parse_toml, Scene};
use crate::grid::array::Arrays;
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use toml_edit::{DocumentMut, Item, Value};

/// Keys whose string values are file paths that may hold frame patterns.
const PATH_KEYS: [&str; 2] = ["file", "map"];

/// A scene file ready to be built at any frame.
#[derive(Clone, Debug)]
pub struct SceneTemplate {
    path: PathBuf,
    /// The file as written.
    text: String,
    /// The document with the overrides written in and `[[animate]]` removed.
    doc: DocumentMut,
    overrides: Vec<Override>,
    animations: Vec<Animation>,
    /// In-memory arrays for `type = "array"` grid sources (attached after parsing).
    arrays: Arrays,
}

impl SceneTemplate {
    /// Read the scene file `path` (its keys are checked here; values when a frame is built).
    pub fn load(path: &Path) -> Result<SceneTemplate> {
        crate::input::note(path);
        let text = crate::input::read_regular_text(path, super::MAX_SCENE_BYTES)?;
        SceneTemplate::from_str(&text, path)
    }

    /// [`SceneTemplate::load`] for TOML `text` as if it were the file `path`.
    pub fn from_str(text: &str, path: &Path) -> Result<SceneTemplate> {
        // Every key and type as written, with exact lines.
        let desc: SceneDesc = parse_toml(path, text)?;
        let mut doc: DocumentMut =
            text.parse()
                .map_err(|e: toml_edit::TomlError| Error::Scene {
                    file: path.to_path_buf(),
                    line: None,
                    key: String::new(),
                    message: e.to_string(),
                })?;
        doc.remove("animate");
        let mut animations = Vec::with_capacity(desc.animate.len());
        for (i, a) in desc.animate.iter().enumerate() {
            let anim = Animation::new(i, a).map_err(|(key, message)| Error::Scene {
                file: path.to_path_buf(),
                line: line_of_key(text, &key),
                key,
                message,
            })?;
            if let Err(m) = overrides::parse_key_path(&anim.key) {
                return Err(Error::Scene {
                    file: path.to_path_buf(),
                    line: line_of_key(text, &format!("animate[{i}].key")),
                    key: format!("animate[{i}].key"),
                    message: m,
                });
            }
            animations.push(anim);
        }
        if let Some((key, message)) = bad_pattern(&doc) {
            return Err(Error::Scene {
                file: path.to_path_buf(),
                line: line_of_key(text, &key),
                key,
                message,
            });
        }
        Ok(SceneTemplate {
            path: path.to_path_buf(),
            text: text.to_string(),
            doc,
            overrides: Vec::new(),
            animations,
            arrays: Arrays::new(),
        })
    }

    /// The in-memory arrays for the scene's `type = "array"` grid sources (see
    /// [`crate::grid::array`]); attached to every frame after parsing, before validation.
    pub fn with_arrays(mut self, arrays: Arrays) -> SceneTemplate {
        self.arrays = arrays;
        self
    }

    /// The scene file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The scene's name (`name`, else the file's stem) and `render.output`, `render.preview`
    /// as written (after `--set`, frame patterns kept); like `-o`, relative to the current
    /// folder.
    pub fn outputs(&self) -> (String, Option<PathBuf>, Option<PathBuf>) {
        let s = |k: &str| overrides::get(&self.doc, k).and_then(|i| i.as_str());
        let name = s("name").map(str::to_string).unwrap_or_else(|| {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "render".into())
        });
        let path = |k: &str| s(k).map(PathBuf::from);
        (name, path("render.output"), path("render.preview"))
    }

    /// Apply one `--set key.path=value`. The key path's shape is checked here (an index past
    /// the end, a key inside a number); whether the key exists and the value is right, when a
    /// frame is built, with the same messages as for the file, saying the value came from `--set`.
    pub fn set(&mut self, assignment: &str) -> Result<()> {
        let o = Override::parse(assignment).map_err(Error::Invalid)?;
        overrides::set(&mut self.doc, &o.key, o.value.clone()).map_err(|m| Error::Scene {
            file: self.path.clone(),
            line: None,
            key: o.key.clone(),
            message: format!("{m} (from --set {})", o.text),
        })?;
        // The file's own paths were checked when it was read: a bad one now came from here.
        if let Some((key, message)) = bad_pattern(&self.doc) {
            return Err(Error::Scene {
                file: self.path.clone(),
                line: None,
                key,
                message: format!("{message} (from --set {})", o.text),
            });
        }
        self.overrides.push(o);
        Ok(())
    }

    /// Whether the scene has `[[animate]]` entries.
    pub fn is_animated(&self) -> bool {
        !self.animations.is_empty()
    }

    /// Whether any file path holds a frame pattern.
    pub fn has_frame_patterns(&self) -> bool {
        let mut found = Vec::new();
        walk(self.doc.as_item(), "", &mut found);
        found.iter().any(|(_, p)| has_pattern(p))
    }

    /// The frames to render without `--frames`: `render.frames`, else frame 1.
    pub fn default_frames(&self) -> Result<FrameSpec> {
        match overrides::get(&self.doc, "render.frames").and_then(|i| i.as_str()) {
            Some(s) => FrameSpec::parse(s).map_err(|e| Error::Scene {
                file: self.path.clone(),
                line: line_of_key(&self.text, "render.frames"),
                key: "render.frames".into(),
                message: e.to_string(),
            }),
            None => Ok(FrameSpec::single(1)),
        }
    }

    /// The input files of `frame` that hold a frame pattern and do not exist: `(key, path)`.
    pub fn missing_inputs(&self, frame: i64) -> Vec<(String, PathBuf)> {
        self.patterned_inputs(frame)
            .into_iter()
            .filter(|(_, p)| !p.exists())
            .collect()
    }

    /// Every patterned input file of `frame` (resolved against the scene's folder): `(key, path)`.
    pub fn patterned_inputs(&self, frame: i64) -> Vec<(String, PathBuf)> {
        let mut found = Vec::new();
        walk(self.doc.as_item(), "", &mut found);
        found
            .into_iter()
            .filter(|(_, p)| has_pattern(p))
            .map(|(k, p)| {
                // Every path's patterns were checked when the file was read and at each --set.
                let e = expand_pattern(&p, frame).unwrap_or_else(|_| p.clone());
                (k, super::build::resolve(&self.path, Path::new(&e)))
            })
            .collect()
    }

    /// The TOML text of `frame`, with the animated values at time `frame + dt` (frames).
    pub fn text_at(&self, frame: i64, dt: f64) -> Result<String> {
        if self.overrides.is_empty() && self.animations.is_empty() && !self.has_frame_patterns() {
            return Ok(self.text.clone());
        }
        let mut doc = self.doc.clone();
        let time = frame as f64 + dt;
        for a in &self.animations {
            let integer = match overrides::get(&doc, &a.key) {
                Some(Item::Value(v)) => match numeric_shape(v) {
                    // Interpolated as floats unless the key is an integer by type (a value
                    // written `[0, 0, 0]` is not one).
                    Some((n, array, _)) if n == a.len() && array == a.is_array() => {
                        integer_key(&a.key)
                    }
                    Some((n, array, _)) => {
                        let have = if array {
                            format!("an array of {n} numbers")
                        } else {
                            "a number".into()
                        };
                        return Err(self.animation_error(
                            a,
                            format!(
                                "`{}` is {have} in the scene, but the keys give {}",
                                a.key,
                                a.shape()
                            ),
                        ));
                    }
                    None => {
                        return Err(self.animation_error(
                            a,
                            format!("`{}` is not a number or an array of numbers", a.key),
                        ))
                    }
                },
                Some(_) => {
                    return Err(
                        self.animation_error(a, format!("`{}` is a table, not a number", a.key))
                    )
                }
                None => integer_key(&a.key),
            };
            overrides::set(&mut doc, &a.key, a.value_at(time, integer))
                .map_err(|m| self.animation_error(a, m))?;
        }
        expand(doc.as_item_mut(), frame);
        Ok(doc.to_string())
    }

    fn animation_error(&self, a: &Animation, message: String) -> Error {
        let key = format!("animate[{}].key", a.index);
        Error::Scene {
            file: self.path.clone(),
            line: line_of_key(&self.text, &key),
            key,
            message,
        }
    }

    /// Re-attribute an error found in a frame's document: to the `--set` or `[[animate]]`
    /// that wrote the value, else to the key's line in the file as written.
    fn attribute(&self, e: Error, edited: bool) -> Error {
        let Error::Scene {
            file,
            line,
            key,
            message,
        } = e
        else {
            return e;
        };
        if let Some(a) = self.animations.iter().find(|a| concerns(&key, &a.key)) {
            let entry = format!("animate[{}].key", a.index);
            return Error::Scene {
                file,
                line: line_of_key(&self.text, &entry),
                key,
                message: format!(
                    "{message} (the value is animated by [[animate]] {})",
                    a.index
                ),
            };
        }
        if let Some(o) = self.overrides.iter().rev().find(|o| concerns(&key, &o.key)) {
            return Error::Scene {
                file,
                line: None,
                key,
                message: format!("{message} (the value came from --set {})", o.text),
            };
        }
        let line = if edited {
            line_of_key(&self.text, &key).or(line)
        } else {
            line
        };
        Error::Scene {
            file,
            line,
            key,
            message,
        }
    }

    /// Read, validate and build `frame`, taking unchanged grids from `cache`. A patterned input
    /// that does not exist is an error naming the file, the key and the frame.
    pub fn build_at(
        &self,
        frame: i64,
        opts: &LoadOptions,
        cache: &mut GridCache,
    ) -> Result<(Scene, LoadReport)> {
        if let Some((key, p)) = self.missing_inputs(frame).into_iter().next() {
            return Err(Error::Scene {
                file: self.path.clone(),
                line: line_of_key(&self.text, &key),
                key,
                message: format!("frame {frame}: {} does not exist", p.display()),
            });
        }
        let text = self.text_at(frame, 0.0)?;
        let edited = text != self.text;
        let mut desc: SceneDesc =
            parse_toml(&self.path, &text).map_err(|e| self.attribute(e, edited))?;
        attach_arrays(&mut desc, &self.arrays, &self.path, &self.text)?;
        super::validate::validate(&desc).map_err(|p| {
            self.attribute(
                Error::Scene {
                    file: self.path.clone(),
                    line: line_of_key(&text, &p.key),
                    key: p.key,
                    message: p.message,
                },
                edited,
            )
        })?;
        let at_times = self.at_shutter_times(frame, &desc)?;
        let (mut scene, report) = build_cached_at(desc, &at_times, &self.path, opts, cache)
            .map_err(|e| self.attribute(with_line(e, &text), edited))?;
        scene.frame = frame;
        Ok((scene, report))
    }

    /// With a shutter and keyframes: the scene description at each of the shutter's tabulated
    /// times (see [`super::motion`]); otherwise empty.
    fn at_shutter_times(&self, frame: i64, desc: &SceneDesc) -> Result<Vec<(f64, SceneDesc)>> {
        let Some((s, _)) = super::motion::shutter_of(&desc.camera) else {
            return Ok(Vec::new());
        };
        if self.animations.is_empty() {
            return Ok(Vec::new());
        }
        super::motion::shutter_times(s)
            .into_iter()
            .map(|t| {
                let text = self.text_at(frame, t)?;
                let mut d: SceneDesc =
                    parse_toml(&self.path, &text).map_err(|e| self.attribute(e, true))?;
                attach_arrays(&mut d, &self.arrays, &self.path, &self.text)?;
                Ok((t, d))
            })
            .collect()
    }

    /// Build the scene for a still render: the first of [`SceneTemplate::default_frames`].
    pub fn build_still(
        &self,
        opts: &LoadOptions,
        cache: &mut GridCache,
    ) -> Result<(Scene, LoadReport)> {
        let frame = self.default_frames()?.frames()[0];
        self.build_at(frame, opts, cache)
    }
}

/// The first path in `doc` whose frame pattern is too wide: `(key, message)`.
fn bad_pattern(doc: &DocumentMut) -> Option<(String, String)> {
    let mut found = Vec::new();
    walk(doc.as_item(), "", &mut found);
    found
        .into_iter()
        .find_map(|(k, p)| check_pattern(&p).err().map(|e| (k, e.to_string())))
}

/// Every string at a path key below `item`: `(key path, value)`.
fn walk(item: &Item, prefix: &str, out: &mut Vec<(String, String)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match item {
        Item::Table(t) => {
            for (k, v) in t.iter() {
                walk_entry(k, v, &join(k), out);
            }
        }
        Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                for (k, v) in t.iter() {
                    walk_entry(k, v, &format!("{prefix}[{i}].{k}"), out);
                }
            }
        }
        Item::Value(v) => walk_value(v, prefix, out),
        Item::None => {}
    }
}

fn walk_entry(k: &str, v: &Item, path: &str, out: &mut Vec<(String, String)>) {
    match v {
        Item::Value(Value::String(s)) if PATH_KEYS.contains(&k) => {
            out.push((path.to_string(), s.value().clone()))
        }
        _ => walk(v, path, out),
    }
}

fn walk_value(v: &Value, prefix: &str, out: &mut Vec<(String, String)>) {
    match v {
        Value::InlineTable(t) => {
            for (k, v) in t.iter() {
                let path = format!("{prefix}.{k}");
                match v {
                    Value::String(s) if PATH_KEYS.contains(&k) => {
                        out.push((path, s.value().clone()))
                    }
                    _ => walk_value(v, &path, out),
                }
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                walk_value(x, &format!("{prefix}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// Replace the frame patterns of every path string below `item` by `frame`.
fn expand(item: &mut Item, frame: i64) {
    match item {
        Item::Table(t) => {
            for (k, v) in t.iter_mut() {
                expand_entry(k.get(), v, frame);
            }
        }
        Item::ArrayOfTables(a) => {
            for t in a.iter_mut() {
                for (k, v) in t.iter_mut() {
                    expand_entry(k.get(), v, frame);
                }
            }
        }
        Item::Value(v) => expand_value(v, frame),
        Item::None => {}
    }
}

fn expand_entry(k: &str, v: &mut Item, frame: i64) {
    match v {
        Item::Value(val @ Value::String(_)) if PATH_KEYS.contains(&k) => expand_string(val, frame),
        _ => expand(v, frame),
    }
}

fn expand_value(v: &mut Value, frame: i64) {
    match v {
        Value::InlineTable(t) => {
            for (k, x) in t.iter_mut() {
                if PATH_KEYS.contains(&k.get()) && x.is_str() {
                    expand_string(x, frame);
                } else {
                    expand_value(x, frame);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| expand_value(x, frame)),
        _ => {}
    }
}

fn expand_string(v: &mut Value, frame: i64) {
    if let Some(s) = v.as_str() {
        if has_pattern(s) {
            let decor = v.decor().clone();
            // Checked when the file was read and at each --set (see `bad_pattern`).
            *v = Value::from(expand_pattern(s, frame).unwrap_or_else(|_| s.to_string()));
            *v.decor_mut() = decor;
        }
    }
}
