//! File- and grid-level metadata maps (OpenVDB `MetaMap`).
//!
//! A map is `u32 count` entries of `(string name, string type, u32 size, size bytes)`. Known types
//! are decoded into [`MetaValue`]; unknown types (and OpenVDB-internal `__`-prefixed ones such as
//! `__delayedload`) are kept as [`MetaValue::Unknown`] with their type name, skipped by size.
//! Known types must have their exact sizes. All metadata is advisory: nothing is sized from it.

use super::cursor::Cursor;
use crate::Result;
use std::fmt;

/// One decoded metadata value.
#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    Bool(bool),
    Int32(i32),
    Int64(i64),
    Float(f32),
    Double(f64),
    String(String),
    Vec2i([i32; 2]),
    Vec2s([f32; 2]),
    Vec2d([f64; 2]),
    Vec3i([i32; 3]),
    Vec3s([f32; 3]),
    Vec3d([f64; 3]),
    Vec4i([i32; 4]),
    Vec4s([f32; 4]),
    Vec4d([f64; 4]),
    /// 4×4 matrix, row-major (`m[row][col]`), stored as f64 (exact for `mat4s`).
    Mat4([[f64; 4]; 4]),
    /// A type this reader does not decode: its type name and byte size.
    Unknown {
        type_name: String,
        size: usize,
    },
}

impl fmt::Display for MetaValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MetaValue::Bool(v) => write!(f, "{v}"),
            MetaValue::Int32(v) => write!(f, "{v}"),
            MetaValue::Int64(v) => write!(f, "{v}"),
            MetaValue::Float(v) => write!(f, "{v}"),
            MetaValue::Double(v) => write!(f, "{v}"),
            MetaValue::String(v) => write!(f, "{v:?}"),
            MetaValue::Vec2i(v) => write!(f, "{v:?}"),
            MetaValue::Vec2s(v) => write!(f, "{v:?}"),
            MetaValue::Vec2d(v) => write!(f, "{v:?}"),
            MetaValue::Vec3i(v) => write!(f, "{v:?}"),
            MetaValue::Vec3s(v) => write!(f, "{v:?}"),
            MetaValue::Vec3d(v) => write!(f, "{v:?}"),
            MetaValue::Vec4i(v) => write!(f, "{v:?}"),
            MetaValue::Vec4s(v) => write!(f, "{v:?}"),
            MetaValue::Vec4d(v) => write!(f, "{v:?}"),
            MetaValue::Mat4(v) => write!(f, "{v:?}"),
            MetaValue::Unknown { type_name, size } => write!(f, "<{type_name}, {size} bytes>"),
        }
    }
}

/// An ordered list of `(name, value)` metadata entries, as stored in the file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metadata {
    pub entries: Vec<(String, MetaValue)>,
}

impl Metadata {
    /// The value stored under `name` (the first one if repeated).
    pub fn get(&self, name: &str) -> Option<&MetaValue> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The string stored under `name`, if it is a string.
    pub fn get_str(&self, name: &str) -> Option<&str> {
        match self.get(name) {
            Some(MetaValue::String(s)) => Some(s),
            _ => None,
        }
    }

    /// The bool stored under `name`, if it is a bool.
    pub fn get_bool(&self, name: &str) -> Option<bool> {
        match self.get(name) {
            Some(MetaValue::Bool(b)) => Some(*b),
            _ => None,
        }
    }

    /// The integer stored under `name`, if it is an int32 or int64.
    pub fn get_int(&self, name: &str) -> Option<i64> {
        match self.get(name) {
            Some(MetaValue::Int32(v)) => Some(i64::from(*v)),
            Some(MetaValue::Int64(v)) => Some(*v),
            _ => None,
        }
    }

    /// Reads a metadata map at the cursor.
    pub(crate) fn read(c: &mut Cursor<'_>) -> Result<Metadata> {
        let at = c.offset();
        let count = c.u32("metadata count")? as usize;
        // Each entry costs at least 12 bytes (three u32 lengths).
        if count > c.remaining() / 12 {
            c.ran_out();
            return Err(c.err_at(
                at,
                format!("metadata count {count} is larger than the bytes left allow"),
            ));
        }
        let mut entries = Vec::with_capacity(count);
        for _ in 0..count {
            let name = c.string("metadata name")?;
            let type_name = c.string("metadata type name")?;
            let vat = c.offset();
            let size = c.u32("metadata value size")? as usize;
            if size > c.remaining() {
                c.ran_out();
                return Err(c.err_at(
                    vat,
                    format!(
                        "metadata '{name}' ({type_name}) declares {size} bytes but only {} remain",
                        c.remaining()
                    ),
                ));
            }
            let b = c.bytes(size, "metadata value")?;
            let value = decode(&type_name, b).ok_or_else(|| {
                c.err_at(
                    vat,
                    format!("metadata '{name}' of type {type_name} has wrong size {size}"),
                )
            })?;
            entries.push((name, value));
        }
        Ok(Metadata { entries })
    }
}

fn f32s<const N: usize>(b: &[u8]) -> Option<[f32; N]> {
    (b.len() == 4 * N).then(|| std::array::from_fn(|i| f32::from_le_bytes(w4(&b[4 * i..]))))
}
fn f64s<const N: usize>(b: &[u8]) -> Option<[f64; N]> {
    (b.len() == 8 * N).then(|| std::array::from_fn(|i| f64::from_le_bytes(w8(&b[8 * i..]))))
}
fn i32s<const N: usize>(b: &[u8]) -> Option<[i32; N]> {
    (b.len() == 4 * N).then(|| std::array::from_fn(|i| i32::from_le_bytes(w4(&b[4 * i..]))))
}
fn w4(b: &[u8]) -> [u8; 4] {
    [b[0], b[1], b[2], b[3]]
}
fn w8(b: &[u8]) -> [u8; 8] {
    [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]
}

/// Decodes a value of a known type; `None` if the size is wrong. Unknown types always succeed.
fn decode(type_name: &str, b: &[u8]) -> Option<MetaValue> {
    use MetaValue as M;
    Some(match type_name {
        "bool" => {
            if b.len() != 1 {
                return None;
            }
            M::Bool(b[0] != 0)
        }
        "int32" | "ptidx32" => M::Int32(i32s::<1>(b)?[0]),
        "int64" | "ptidx64" => {
            if b.len() != 8 {
                return None;
            }
            M::Int64(i64::from_le_bytes(w8(b)))
        }
        "float" => M::Float(f32s::<1>(b)?[0]),
        "double" => M::Double(f64s::<1>(b)?[0]),
        "string" => M::String(String::from_utf8_lossy(b).into_owned()),
        "vec2i" => M::Vec2i(i32s(b)?),
        "vec2s" => M::Vec2s(f32s(b)?),
        "vec2d" => M::Vec2d(f64s(b)?),
        "vec3i" => M::Vec3i(i32s(b)?),
        "vec3s" => M::Vec3s(f32s(b)?),
        "vec3d" => M::Vec3d(f64s(b)?),
        "vec4i" => M::Vec4i(i32s(b)?),
        "vec4s" => M::Vec4s(f32s(b)?),
        "vec4d" => M::Vec4d(f64s(b)?),
        "mat4s" => {
            let m = f32s::<16>(b)?;
            M::Mat4(std::array::from_fn(|r| {
                std::array::from_fn(|c| f64::from(m[4 * r + c]))
            }))
        }
        "mat4d" => {
            let m = f64s::<16>(b)?;
            M::Mat4(std::array::from_fn(|r| {
                std::array::from_fn(|c| m[4 * r + c])
            }))
        }
        other => M::Unknown {
            type_name: other.to_string(),
            size: b.len(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn entry(out: &mut Vec<u8>, name: &str, ty: &str, val: &[u8]) {
        for s in [name, ty] {
            out.extend((s.len() as u32).to_le_bytes());
            out.extend(s.as_bytes());
        }
        out.extend((val.len() as u32).to_le_bytes());
        out.extend(val);
    }

    #[test]
    fn decodes_known_and_skips_unknown() {
        let mut b = 3u32.to_le_bytes().to_vec();
        entry(&mut b, "class", "string", b"fog volume");
        entry(&mut b, "x", "__delayedload", &[1, 2, 3]);
        entry(
            &mut b,
            "bb",
            "vec3i",
            &[1, 0, 0, 0, 2, 0, 0, 0, 0xff, 0xff, 0xff, 0xff],
        );
        let p = Path::new("t");
        let m = Metadata::read(&mut Cursor::new(p, &b, 0)).unwrap();
        assert_eq!(m.get_str("class"), Some("fog volume"));
        assert_eq!(m.get("bb"), Some(&MetaValue::Vec3i([1, 2, -1])));
        assert!(matches!(
            m.get("x"),
            Some(MetaValue::Unknown { size: 3, .. })
        ));
    }

    #[test]
    fn wrong_size_and_huge_count_are_errors() {
        let mut b = 1u32.to_le_bytes().to_vec();
        entry(&mut b, "f", "float", &[0, 0]);
        let p = Path::new("t");
        assert!(Metadata::read(&mut Cursor::new(p, &b, 0)).is_err());
        let b = u32::MAX.to_le_bytes();
        assert!(Metadata::read(&mut Cursor::new(p, &b, 0)).is_err());
    }
}
