//! Parameter lists: `"type name" [ values ]` or `"type name" value` (one value, no brackets).
//!
//! Types (pbrt-v4 names, with the legacy synonyms in parentheses): `integer`, `float`, `point2`,
//! `vector2`, `point3` (`point`), `vector3` (`vector`), `normal3` (`normal`), `bool`, `string`,
//! `texture`, `rgb` (`color`), `blackbody`, `spectrum`. Value counts are checked when the list is
//! read (multiples of 3 for 3-vectors and RGB, of 2 for 2-vectors and for `spectrum`
//! wavelength/value pairs, exactly 1 for `blackbody`), value kinds too (numbers, strings or
//! booleans; `bool` also accepts the quoted strings `"true"` / `"false"`).
//!
//! A [`ParamSet`]'s getters record which parameters were looked up; [`ParamSet::finish`] then
//! reports the first unused one (an error, or a warning in lenient mode), as pbrt-v4 does.
//! Looking a parameter up with the wrong type is an error naming both types.

use super::lexer::Loc;
use crate::math::Vec3;
use crate::Result;
use std::cell::Cell;

/// A parameter's declared type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    Integer,
    Float,
    Point2,
    Vector2,
    Point3,
    Vector3,
    Normal3,
    Bool,
    String,
    Texture,
    Rgb,
    Blackbody,
    Spectrum,
}

impl ParamType {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "integer" => ParamType::Integer,
            "float" => ParamType::Float,
            "point2" => ParamType::Point2,
            "vector2" => ParamType::Vector2,
            "point3" | "point" => ParamType::Point3,
            "vector3" | "vector" => ParamType::Vector3,
            "normal3" | "normal" => ParamType::Normal3,
            "bool" => ParamType::Bool,
            "string" => ParamType::String,
            "texture" => ParamType::Texture,
            "rgb" | "color" => ParamType::Rgb,
            "blackbody" => ParamType::Blackbody,
            "spectrum" => ParamType::Spectrum,
            _ => return None,
        })
    }

    /// The pbrt-v4 name.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Integer => "integer",
            ParamType::Float => "float",
            ParamType::Point2 => "point2",
            ParamType::Vector2 => "vector2",
            ParamType::Point3 => "point3",
            ParamType::Vector3 => "vector3",
            ParamType::Normal3 => "normal3",
            ParamType::Bool => "bool",
            ParamType::String => "string",
            ParamType::Texture => "texture",
            ParamType::Rgb => "rgb",
            ParamType::Blackbody => "blackbody",
            ParamType::Spectrum => "spectrum",
        }
    }
}

/// A parameter's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    Nums(Vec<f64>),
    Strs(Vec<String>),
    Bools(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Nums(v) => v.len(),
            Values::Strs(v) => v.len(),
            Values::Bools(v) => v.len(),
        }
    }
}

/// One raw value token, as the parser collected it.
#[derive(Clone, Debug, PartialEq)]
pub enum RawValue {
    Num(f64),
    Str(String),
    Bool(bool),
}

/// One parameter.
#[derive(Debug)]
pub struct Param {
    pub ty: ParamType,
    pub name: String,
    pub values: Values,
    pub loc: Loc,
    used: Cell<bool>,
}

impl Param {
    /// Build a parameter from its `"type name"` declaration and raw values, checking kinds and
    /// counts.
    pub fn new(decl: &str, raw: Vec<RawValue>, loc: Loc) -> Result<Param> {
        let mut words = decl.split_whitespace();
        let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
            return Err(loc.error(format!(
                "malformed parameter declaration \"{decl}\" (expected \"type name\")"
            )));
        };
        let Some(ty) = ParamType::parse(ty) else {
            return Err(loc.error(format!("unknown parameter type `{ty}` in \"{decl}\"")));
        };
        let bad = |what: &str| loc.error(format!("parameter \"{decl}\": {what}"));
        let values = match ty {
            ParamType::String | ParamType::Texture => Values::Strs(
                raw.into_iter()
                    .map(|v| match v {
                        RawValue::Str(s) => Ok(s),
                        _ => Err(bad("expected string values")),
                    })
                    .collect::<Result<_>>()?,
            ),
            ParamType::Bool => Values::Bools(
                raw.into_iter()
                    .map(|v| match v {
                        RawValue::Bool(b) => Ok(b),
                        RawValue::Str(s) if s == "true" => Ok(true),
                        RawValue::Str(s) if s == "false" => Ok(false),
                        _ => Err(bad("expected `true` or `false`")),
                    })
                    .collect::<Result<_>>()?,
            ),
            ParamType::Spectrum if matches!(raw.first(), Some(RawValue::Str(_))) => {
                if raw.len() != 1 {
                    return Err(bad("expected one spectrum name or file name"));
                }
                let Some(RawValue::Str(s)) = raw.into_iter().next() else {
                    return Err(bad("expected a string"));
                };
                Values::Strs(vec![s])
            }
            _ => Values::Nums(
                raw.into_iter()
                    .map(|v| match v {
                        RawValue::Num(x) => Ok(x),
                        _ => Err(bad("expected numeric values")),
                    })
                    .collect::<Result<_>>()?,
            ),
        };
        let n = values.len();
        let multiple = match ty {
            ParamType::Point3 | ParamType::Vector3 | ParamType::Normal3 | ParamType::Rgb => 3,
            ParamType::Point2 | ParamType::Vector2 => 2,
            ParamType::Spectrum if matches!(values, Values::Nums(_)) => 2,
            _ => 1,
        };
        if n == 0 {
            return Err(bad("no values given"));
        }
        if n % multiple != 0 {
            return Err(bad(&format!(
                "{n} values given; expected a multiple of {multiple}"
            )));
        }
        if ty == ParamType::Blackbody && n != 1 {
            return Err(bad(&format!(
                "expected exactly 1 value (a temperature in kelvin), found {n}"
            )));
        }
        if ty == ParamType::Integer {
            if let Values::Nums(v) = &values {
                if let Some(x) = v
                    .iter()
                    .find(|x| x.fract() != 0.0 || x.abs() > i32::MAX as f64)
                {
                    return Err(bad(&format!("{x} is not a 32-bit integer")));
                }
            }
        }
        Ok(Param {
            ty,
            name: name.to_string(),
            values,
            loc,
            used: Cell::new(false),
        })
    }
}

/// The parameters of one directive, with use tracking.
#[derive(Debug)]
pub struct ParamSet {
    params: Vec<Param>,
    /// What the parameters belong to, e.g. `LightSource "point"` (for messages).
    pub owner: String,
    /// Where the directive starts.
    pub loc: Loc,
}

impl ParamSet {
    /// A set; duplicate names are an error.
    pub fn new(params: Vec<Param>, owner: String, loc: Loc) -> Result<ParamSet> {
        for (i, p) in params.iter().enumerate() {
            if params[..i].iter().any(|q| q.name == p.name) {
                return Err(p
                    .loc
                    .error(format!("parameter `{}` of {owner} given twice", p.name)));
            }
        }
        Ok(ParamSet { params, owner, loc })
    }

    /// The parameter called `name`, marked used, if present.
    pub fn lookup(&self, name: &str) -> Option<&Param> {
        let p = self.params.iter().find(|p| p.name == name)?;
        p.used.set(true);
        Some(p)
    }

    /// Whether a parameter called `name` is present (does not mark it used).
    pub fn has(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    fn wrong_type(&self, p: &Param, want: &str) -> crate::Error {
        p.loc.error(format!(
            "parameter `{}` of {} must be {want}, found \"{} {}\"",
            p.name,
            self.owner,
            p.ty.name(),
            p.name
        ))
    }

    fn nums(&self, name: &str, types: &[ParamType], want: &str) -> Result<Option<&[f64]>> {
        let Some(p) = self.lookup(name) else {
            return Ok(None);
        };
        match (&p.values, types.contains(&p.ty)) {
            (Values::Nums(v), true) => Ok(Some(v)),
            _ => Err(self.wrong_type(p, want)),
        }
    }

    fn one<'a>(&self, name: &str, v: Option<&'a [f64]>, n: usize) -> Result<Option<&'a [f64]>> {
        match v {
            Some(v) if v.len() != n => Err(self
                .params
                .iter()
                .find(|p| p.name == name)
                .map(|p| &p.loc)
                .unwrap_or(&self.loc)
                .error(format!(
                    "parameter `{name}` of {} takes {n} value(s), found {}",
                    self.owner,
                    v.len()
                ))),
            v => Ok(v),
        }
    }

    /// A single `float`.
    pub fn float(&self, name: &str, default: f64) -> Result<f64> {
        let v = self.nums(name, &[ParamType::Float], "a float")?;
        Ok(self.one(name, v, 1)?.map_or(default, |v| v[0]))
    }

    /// A single `float`, if present.
    pub fn float_opt(&self, name: &str) -> Result<Option<f64>> {
        let v = self.nums(name, &[ParamType::Float], "a float")?;
        Ok(self.one(name, v, 1)?.map(|v| v[0]))
    }

    /// A `float` array (empty when absent).
    pub fn floats(&self, name: &str) -> Result<Vec<f64>> {
        let v = self.nums(name, &[ParamType::Float], "a float array")?;
        Ok(v.map(<[f64]>::to_vec).unwrap_or_default())
    }

    /// A single `integer`.
    pub fn int(&self, name: &str, default: i64) -> Result<i64> {
        let v = self.nums(name, &[ParamType::Integer], "an integer")?;
        Ok(self.one(name, v, 1)?.map_or(default, |v| v[0] as i64))
    }

    /// An `integer` array (empty when absent).
    pub fn ints(&self, name: &str) -> Result<Vec<i64>> {
        let v = self.nums(name, &[ParamType::Integer], "an integer array")?;
        Ok(v.map(|v| v.iter().map(|&x| x as i64).collect())
            .unwrap_or_default())
    }

    /// A single `bool`.
    pub fn bool(&self, name: &str, default: bool) -> Result<bool> {
        let Some(p) = self.lookup(name) else {
            return Ok(default);
        };
        match &p.values {
            Values::Bools(b) if p.ty == ParamType::Bool && b.len() == 1 => Ok(b[0]),
            Values::Bools(b) if p.ty == ParamType::Bool => Err(p.loc.error(format!(
                "parameter `{name}` of {} takes 1 value, found {}",
                self.owner,
                b.len()
            ))),
            _ => Err(self.wrong_type(p, "a bool")),
        }
    }

    /// A single `string`.
    pub fn string(&self, name: &str) -> Result<Option<String>> {
        let Some(p) = self.lookup(name) else {
            return Ok(None);
        };
        match &p.values {
            Values::Strs(s) if p.ty == ParamType::String && s.len() == 1 => Ok(Some(s[0].clone())),
            Values::Strs(s) if p.ty == ParamType::String => Err(p.loc.error(format!(
                "parameter `{name}` of {} takes 1 value, found {}",
                self.owner,
                s.len()
            ))),
            _ => Err(self.wrong_type(p, "a string")),
        }
    }

    /// A single 3-vector of one of `types` (point3 / vector3 / normal3).
    pub fn vec3(&self, name: &str, types: &[ParamType], default: Vec3) -> Result<Vec3> {
        let want = types[0].name();
        let v = self.nums(name, types, want)?;
        Ok(self
            .one(name, v, 3)?
            .map_or(default, |v| Vec3::new(v[0], v[1], v[2])))
    }

    /// A 3-vector array of one of `types` (empty when absent).
    pub fn vec3s(&self, name: &str, types: &[ParamType]) -> Result<Vec<Vec3>> {
        let want = types[0].name();
        let v = self.nums(name, types, want)?;
        Ok(v.map(|v| {
            v.chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect()
        })
        .unwrap_or_default())
    }

    /// Every parameter not looked up yet, marked used: `(name, location)` pairs.
    pub fn take_unused(&self) -> Vec<(String, Loc)> {
        self.params
            .iter()
            .filter(|p| !p.used.get())
            .map(|p| {
                p.used.set(true);
                (p.name.clone(), p.loc.clone())
            })
            .collect()
    }

    /// Report unused parameters: an error (the first one) or, when `lenient`, one warning each.
    pub fn finish(&self, lenient: bool, warnings: &mut Vec<String>) -> Result<()> {
        for (name, loc) in self.take_unused() {
            let msg = format!("unused parameter `{name}` of {} at {loc}", self.owner);
            if lenient {
                warnings.push(msg);
            } else {
                return Err(loc.error(format!("unused parameter `{name}` of {}", self.owner)));
            }
        }
        Ok(())
    }
}
