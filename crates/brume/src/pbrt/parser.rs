//! Directive dispatch: walks the tokens, maintains the graphics state, hands each directive to
//! the module that owns it (options, lights, media, shapes) and assembles the IR.

use super::cursor::Cursor;
use super::ir::{PbrtLight, PbrtMaterial, PbrtMedium, PbrtScene};
use super::lexer::{tokenize, Loc, Token, TokenKind};
use super::options::Options;
use super::shapes::PendingShape;
use super::state::{self, GraphicsState, MaterialSel};
use crate::math::Vec3;
use crate::{Error, Result};
use glam::DMat4;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Deepest `Include` nesting accepted (guards against include cycles).
const MAX_INCLUDE_DEPTH: usize = 32;

/// Most `Include`/`Import` directives followed in one scene, counted over the whole tree (a
/// file including the next one twice, 31 deep, would otherwise mean 2³¹ parses).
pub const MAX_INCLUDES: usize = 10_000;

/// Most scene text parsed in one scene: the top file and every inclusion, counted each time.
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

/// Peak bytes parsing holds per byte of scene text (tokens and parameter lists: measured ~26
/// for 4-byte numbers, ~50 for 2-byte ones), the factor a memory budget is checked with.
pub const PARSE_BYTES_PER_TEXT_BYTE: u64 = 60;

/// An object definition being recorded (`ObjectBegin`).
pub struct ObjectDef {
    pub name: String,
    pub loc: Loc,
    pub shapes: Vec<PendingShape>,
}

/// The whole parse state.
pub struct Parser {
    pub lenient: bool,
    pub warnings: Vec<String>,
    pub gs: GraphicsState,
    /// Saved states with the `AttributeBegin` (or `ObjectBegin`) that pushed them.
    pub stack: Vec<(GraphicsState, Loc, &'static str)>,
    pub named_cs: HashMap<String, DMat4>,
    pub in_world: bool,
    pub options: Options,
    pub lights: Vec<PbrtLight>,
    pub media: Vec<PbrtMedium>,
    /// Media references to check once everything is read: (name, where it was used).
    pub medium_refs: Vec<(String, Loc)>,
    pub named_materials: HashMap<String, PbrtMaterial>,
    pub shapes: Vec<PendingShape>,
    pub objects: HashMap<String, Vec<PendingShape>>,
    pub current_object: Option<ObjectDef>,
    /// `Include`s followed so far, and the text parsed so far (bounded by [`MAX_INCLUDES`]
    /// and [`MAX_TEXT_BYTES`]).
    pub includes: usize,
    pub text_bytes: u64,
    /// When set, the text parsed so far (every `Include` counted each time, as in
    /// `text_bytes`) times [`PARSE_BYTES_PER_TEXT_BYTE`] is checked against it before each file
    /// is read, so included files count towards `--max-memory` like the top file.
    pub budget: Option<crate::grid::budget::MemoryBudget>,
}

impl Parser {
    pub fn new(lenient: bool) -> Self {
        Parser {
            lenient,
            warnings: Vec::new(),
            gs: GraphicsState::default(),
            stack: Vec::new(),
            named_cs: HashMap::new(),
            in_world: false,
            options: Options::default(),
            lights: Vec::new(),
            media: Vec::new(),
            medium_refs: Vec::new(),
            named_materials: HashMap::new(),
            shapes: Vec::new(),
            objects: HashMap::new(),
            current_object: None,
            includes: 0,
            text_bytes: 0,
            budget: None,
        }
    }

    /// An unsupported feature: an error, or a warning (with `file:line`) when lenient.
    pub fn unsupported(&mut self, loc: &Loc, message: String) -> Result<()> {
        if self.lenient {
            self.warnings.push(format!("{loc}: {message} (ignored)"));
            Ok(())
        } else {
            Err(loc.error(message))
        }
    }

    /// Parse one file's text (`path` names it; includes resolve against its folder).
    pub fn parse_text(&mut self, text: &str, path: &Path, depth: usize) -> Result<()> {
        self.check_budget(path, text.len() as u64)?;
        self.text_bytes = self.text_bytes.saturating_add(text.len() as u64);
        if self.text_bytes > MAX_TEXT_BYTES {
            return Err(Error::format(
                path,
                format!(
                    "the scene's text, with every Include counted each time it is included, \
                     exceeds {MAX_TEXT_BYTES} bytes"
                ),
            ));
        }
        let toks = tokenize(text, path)?;
        let eof = Loc {
            file: Arc::from(path),
            line: text.lines().count().max(1),
            col: 1,
        };
        self.parse_tokens(&toks, eof, depth)
    }

    fn parse_tokens(&mut self, toks: &[Token], eof: Loc, depth: usize) -> Result<()> {
        let mut c = Cursor::new(toks, eof);
        while let Some(t) = c.next() {
            let TokenKind::Ident(name) = &t.kind else {
                return Err(t
                    .loc
                    .error(format!("expected a directive, found {}", t.kind.describe())));
            };
            self.directive(name, &t.loc, &mut c, depth)?;
        }
        Ok(())
    }

    fn need_world(&mut self, name: &str, loc: &Loc, c: &mut Cursor) -> Result<bool> {
        if self.in_world {
            return Ok(true);
        }
        c.skip_args();
        Err(loc.error(format!("{name} is only allowed after WorldBegin")))
    }

    fn need_options(&mut self, name: &str, loc: &Loc) -> Result<()> {
        if self.in_world {
            Err(loc.error(format!("{name} is only allowed before WorldBegin")))
        } else {
            Ok(())
        }
    }

    fn concat(&mut self, loc: &Loc, name: &str, m: Option<DMat4>) -> Result<()> {
        match m {
            Some(m) if m.is_finite() => {
                self.gs.ctm *= m;
                Ok(())
            }
            _ => Err(loc.error(format!("{name}: degenerate transform"))),
        }
    }

    fn directive(&mut self, name: &str, loc: &Loc, c: &mut Cursor, depth: usize) -> Result<()> {
        match name {
            "Identity" => self.gs.ctm = DMat4::IDENTITY,
            "Translate" => {
                let v = c.nums(name, 3)?;
                self.concat(
                    loc,
                    name,
                    Some(state::translate(Vec3::new(v[0], v[1], v[2]))),
                )?;
            }
            "Scale" => {
                let v = c.nums(name, 3)?;
                self.concat(loc, name, Some(state::scale(Vec3::new(v[0], v[1], v[2]))))?;
            }
            "Rotate" => {
                let v = c.nums(name, 4)?;
                self.concat(loc, name, state::rotate(v[0], Vec3::new(v[1], v[2], v[3])))?;
            }
            "LookAt" => {
                let v = c.nums(name, 9)?;
                let m = state::look_at(
                    Vec3::new(v[0], v[1], v[2]),
                    Vec3::new(v[3], v[4], v[5]),
                    Vec3::new(v[6], v[7], v[8]),
                );
                self.concat(loc, name, m)?;
            }
            "Transform" | "ConcatTransform" => {
                let v = c.nums(name, 16)?;
                let mut a = [0.0; 16];
                a.copy_from_slice(&v);
                let m = state::from_pbrt16(&a);
                if !m.is_finite() {
                    return Err(loc.error(format!("{name}: non-finite matrix")));
                }
                if name == "Transform" {
                    self.gs.ctm = m;
                } else {
                    self.gs.ctm *= m;
                }
            }
            "CoordinateSystem" => {
                let n = c.string(name)?;
                self.named_cs.insert(n, self.gs.ctm);
            }
            "CoordSysTransform" => {
                let n = c.string(name)?;
                match self.named_cs.get(&n) {
                    Some(m) => self.gs.ctm = *m,
                    None => {
                        return Err(loc.error(format!(
                            "CoordSysTransform: unknown coordinate system \"{n}\""
                        )))
                    }
                }
            }
            "TransformBegin" => self
                .stack
                .push((self.gs.clone(), loc.clone(), "TransformBegin")),
            "TransformEnd" => match self.stack.pop() {
                Some((g, _, "TransformBegin")) => self.gs.ctm = g.ctm,
                _ => return Err(loc.error("TransformEnd without matching TransformBegin")),
            },
            "Camera" | "Film" | "Sampler" | "Integrator" | "PixelFilter" | "Option" => {
                self.need_options(name, loc)?;
                self.option_directive(name, loc, c)?;
            }
            "ColorSpace" => {
                let n = c.string(name)?;
                if n != "srgb" {
                    self.unsupported(
                        loc,
                        format!("ColorSpace \"{n}\" is not supported (only \"srgb\")"),
                    )?;
                }
            }
            "WorldBegin" => {
                self.need_options(name, loc)?;
                self.in_world = true;
                self.gs.ctm = DMat4::IDENTITY;
                self.named_cs.insert("world".into(), DMat4::IDENTITY);
            }
            "AttributeBegin" => self
                .stack
                .push((self.gs.clone(), loc.clone(), "AttributeBegin")),
            "AttributeEnd" => match self.stack.pop() {
                Some((g, _, "AttributeBegin")) => self.gs = g,
                Some((_, l, what)) => {
                    return Err(loc.error(format!("AttributeEnd does not match the {what} at {l}")))
                }
                None => return Err(loc.error("AttributeEnd without matching AttributeBegin")),
            },
            "ReverseOrientation" => self.gs.reverse_orientation = !self.gs.reverse_orientation,
            "MediumInterface" => {
                let inside = c.string(name)?;
                let outside = c.string_opt().unwrap_or_else(|| inside.clone());
                let f = |s: String| (!s.is_empty()).then_some(s);
                for n in [&inside, &outside] {
                    if !n.is_empty() {
                        self.medium_refs.push((n.clone(), loc.clone()));
                    }
                }
                self.gs.inside = f(inside);
                self.gs.outside = f(outside);
            }
            "MakeNamedMedium" => {
                let n = c.string(name)?;
                let ps = c.params(format!("MakeNamedMedium \"{n}\""), loc.clone())?;
                self.make_medium(n, ps, loc)?;
            }
            "LightSource" => {
                if self.need_world(name, loc, c)? {
                    let ty = c.string(name)?;
                    let ps = c.params(format!("LightSource \"{ty}\""), loc.clone())?;
                    self.light(&ty, ps, loc)?;
                }
            }
            "Material" | "MakeNamedMaterial" => {
                if self.need_world(name, loc, c)? {
                    let arg = c.string(name)?;
                    let ps = c.params(format!("{name} \"{arg}\""), loc.clone())?;
                    self.material_directive(name, arg, ps, loc)?;
                }
            }
            "NamedMaterial" => {
                if self.need_world(name, loc, c)? {
                    let n = c.string(name)?;
                    self.gs.material = MaterialSel::Named(n, loc.clone());
                }
            }
            "Shape" => {
                if self.need_world(name, loc, c)? {
                    let ty = c.string(name)?;
                    let ps = c.params(format!("Shape \"{ty}\""), loc.clone())?;
                    self.shape(&ty, ps, loc)?;
                }
            }
            "ObjectBegin" => {
                if self.need_world(name, loc, c)? {
                    let n = c.string(name)?;
                    self.object_begin(n, loc)?;
                }
            }
            "ObjectEnd" => self.object_end(loc)?,
            "ObjectInstance" => {
                if self.need_world(name, loc, c)? {
                    let n = c.string(name)?;
                    self.object_instance(&n, loc)?;
                }
            }
            "Include" | "Import" => {
                let f = c.string(name)?;
                self.include(&f, loc, depth)?;
            }
            "Texture" | "AreaLightSource" | "Attribute" | "ActiveTransform" | "TransformTimes"
            | "MakeNamedTexture" => {
                c.skip_args();
                self.unsupported(loc, format!("directive {name} is not supported"))?;
            }
            _ => {
                c.skip_args();
                self.unsupported(loc, format!("unknown directive {name}"))?;
            }
        }
        Ok(())
    }

    /// Resolve `file` against the folder of the file containing `loc`.
    pub fn resolve(&self, loc: &Loc, file: &str) -> PathBuf {
        let p = Path::new(file);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        match loc.file.parent() {
            Some(dir) => dir.join(p),
            None => p.to_path_buf(),
        }
    }

    fn include(&mut self, file: &str, loc: &Loc, depth: usize) -> Result<()> {
        if depth >= MAX_INCLUDE_DEPTH {
            return Err(loc.error(format!(
                "Include \"{file}\": nested more than {MAX_INCLUDE_DEPTH} deep (include cycle?)"
            )));
        }
        self.includes += 1;
        if self.includes > MAX_INCLUDES {
            return Err(loc.error(format!(
                "Include \"{file}\": more than {MAX_INCLUDES} includes in one scene \
                 (a file included many times over?)"
            )));
        }
        let path = self.resolve(loc, file);
        crate::input::note(&path);
        // Before reading it: the text so far and this file's size against the budget.
        if let Ok(m) = std::fs::metadata(&path) {
            self.check_budget(&path, m.len())
                .map_err(|e| loc.error(format!("Include \"{file}\": {e}")))?;
        }
        let left = MAX_TEXT_BYTES.saturating_sub(self.text_bytes);
        let text = crate::input::read_regular_text(&path, left)
            .map_err(|e| loc.error(format!("Include \"{file}\": cannot read it: {e}")))?;
        self.parse_text(&text, &path, depth + 1)
    }

    /// An error when parsing `more` bytes of text (from `path`) on top of the text parsed so
    /// far would not fit in the memory budget (none set: always Ok).
    pub fn check_budget(&self, path: &Path, more: u64) -> Result<()> {
        let Some(budget) = &self.budget else {
            return Ok(());
        };
        let text = self.text_bytes.saturating_add(more);
        let what = if self.text_bytes == 0 {
            format!("{}: the scene text", path.display())
        } else {
            format!(
                "{}: the scene text with its Includes ({} bytes in {} files, counted each time \
                 included)",
                path.display(),
                text,
                self.includes + 1
            )
        };
        budget.check(
            &format!("{what} (parsing holds ~{PARSE_BYTES_PER_TEXT_BYTE} bytes per byte of text)"),
            text.saturating_mul(PARSE_BYTES_PER_TEXT_BYTE),
        )
    }

    /// Everything read: check balance, resolve names, assemble the IR.
    pub fn finish(mut self) -> Result<PbrtScene> {
        if let Some((_, l, what)) = self.stack.last() {
            return Err(l.error(format!("{what} without matching end")));
        }
        if let Some(o) = &self.current_object {
            return Err(o
                .loc
                .error(format!("ObjectBegin \"{}\" without ObjectEnd", o.name)));
        }
        for (n, l) in &self.medium_refs {
            if !self.media.iter().any(|m| &m.name == n) {
                return Err(l.error(format!("medium \"{n}\" is not defined")));
            }
        }
        let shapes = std::mem::take(&mut self.shapes)
            .into_iter()
            .map(|s| s.resolve(&self.named_materials))
            .collect::<Result<Vec<_>>>()?;
        let (camera, film, filter, integ, camera_medium) =
            self.options.build(&mut self.warnings, self.lenient)?;
        Ok(PbrtScene {
            camera,
            film,
            filter,
            spp: integ.spp,
            max_depth: integ.max_depth,
            integrator: integ.name,
            regularize: integ.regularize,
            lights: self.lights,
            media: self.media,
            shapes,
            camera_medium,
            warnings: self.warnings,
        })
    }
}
