//! Voxel value types: the on-disk element encodings and the printable [`Value`].
//!
//! Each in-memory element type implements [`Elem`]: its full on-disk size (`sizeof(V)`, used for
//! the background, root tiles and stored inactive values), its size when the grid is saved as
//! half floats (floating-point types only), decoding both, and negation (for "−background").
//! Storage stays compact: f32 for float and half grids, f64 for double, `[f32; 3]` for Vec3s, …

use std::fmt;

/// The value type of a grid, as stored in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueType {
    /// 32-bit float.
    Float,
    /// 32-bit float saved as 16-bit half floats (`is_saved_as_half_float`).
    Half,
    Double,
    Int32,
    Int64,
    Bool,
    /// Topology-only grid: the value of a voxel is its active state.
    Mask,
    /// Three 32-bit floats (possibly saved as halves, see `VdbGrid::saved_as_half`).
    Vec3s,
    /// Three 64-bit floats (possibly saved as halves).
    Vec3d,
}

impl ValueType {
    /// Maps the value token of a `Tree_<token>_5_4_3` grid type (without `_HalfFloat`).
    pub fn from_token(token: &str) -> Option<ValueType> {
        Some(match token {
            "float" => ValueType::Float,
            "double" => ValueType::Double,
            "int32" => ValueType::Int32,
            "int64" => ValueType::Int64,
            "bool" => ValueType::Bool,
            "mask" => ValueType::Mask,
            "vec3s" => ValueType::Vec3s,
            "vec3d" => ValueType::Vec3d,
            _ => return None,
        })
    }

    /// Whether the type has floating-point components (and so can be saved as half).
    pub fn is_floating(self) -> bool {
        matches!(
            self,
            ValueType::Float
                | ValueType::Half
                | ValueType::Double
                | ValueType::Vec3s
                | ValueType::Vec3d
        )
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            ValueType::Float => "float",
            ValueType::Half => "half",
            ValueType::Double => "double",
            ValueType::Int32 => "int32",
            ValueType::Int64 => "int64",
            ValueType::Bool => "bool",
            ValueType::Mask => "mask",
            ValueType::Vec3s => "vec3s",
            ValueType::Vec3d => "vec3d",
        };
        f.write_str(s)
    }
}

/// One voxel or tile value, widened losslessly (f32 → f64 is exact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Scalar(f64),
    Int(i64),
    Bool(bool),
    Vec3([f64; 3]),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Scalar(v) => write!(f, "{v}"),
            Value::Int(v) => write!(f, "{v}"),
            Value::Bool(v) => write!(f, "{v}"),
            Value::Vec3(v) => write!(f, "[{}, {}, {}]", v[0], v[1], v[2]),
        }
    }
}

/// A borrowed run of typed leaf values (512 per leaf, OpenVDB order: x slowest, z fastest).
#[derive(Clone, Copy, Debug)]
pub enum LeafValues<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    I32(&'a [i32]),
    I64(&'a [i64]),
    Bool(&'a [bool]),
    Vec3f(&'a [[f32; 3]]),
    Vec3d(&'a [[f64; 3]]),
}

impl LeafValues<'_> {
    /// Value `i` (0..512) as a [`Value`].
    pub fn get(&self, i: usize) -> Value {
        match self {
            LeafValues::F32(v) => v[i].to_value(),
            LeafValues::F64(v) => v[i].to_value(),
            LeafValues::I32(v) => v[i].to_value(),
            LeafValues::I64(v) => v[i].to_value(),
            LeafValues::Bool(v) => v[i].to_value(),
            LeafValues::Vec3f(v) => v[i].to_value(),
            LeafValues::Vec3d(v) => v[i].to_value(),
        }
    }
}

fn w<const N: usize>(b: &[u8]) -> [u8; N] {
    std::array::from_fn(|i| b[i])
}

fn half(b: &[u8]) -> f32 {
    half::f16::from_le_bytes([b[0], b[1]]).to_f32()
}

/// An in-memory element type with its on-disk encodings.
pub trait Elem: Copy + Default + PartialEq + Send + Sync + 'static {
    /// Bytes of the full-precision encoding (`sizeof(V)`).
    const SIZE: usize;
    /// Bytes per element when the grid is saved as half; `None` for non-floating types.
    const HALF_SIZE: Option<usize>;
    /// Decodes the full-precision encoding from `SIZE` bytes.
    fn read(b: &[u8]) -> Self;
    /// Decodes the half encoding from `HALF_SIZE` bytes.
    fn read_half(b: &[u8]) -> Self;
    /// Component-wise negation (identity for bool).
    fn neg(self) -> Self;
    /// Widens to a [`Value`].
    fn to_value(self) -> Value;
    /// Wraps a slice as [`LeafValues`].
    fn leaf_values(s: &[Self]) -> LeafValues<'_>;
}

impl Elem for f32 {
    const SIZE: usize = 4;
    const HALF_SIZE: Option<usize> = Some(2);
    fn read(b: &[u8]) -> Self {
        f32::from_le_bytes(w(b))
    }
    fn read_half(b: &[u8]) -> Self {
        half(b)
    }
    fn neg(self) -> Self {
        -self
    }
    fn to_value(self) -> Value {
        Value::Scalar(f64::from(self))
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::F32(s)
    }
}

impl Elem for f64 {
    const SIZE: usize = 8;
    const HALF_SIZE: Option<usize> = Some(2);
    fn read(b: &[u8]) -> Self {
        f64::from_le_bytes(w(b))
    }
    fn read_half(b: &[u8]) -> Self {
        f64::from(half(b))
    }
    fn neg(self) -> Self {
        -self
    }
    fn to_value(self) -> Value {
        Value::Scalar(self)
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::F64(s)
    }
}

impl Elem for i32 {
    const SIZE: usize = 4;
    const HALF_SIZE: Option<usize> = None;
    fn read(b: &[u8]) -> Self {
        i32::from_le_bytes(w(b))
    }
    fn read_half(b: &[u8]) -> Self {
        Self::read(b)
    }
    fn neg(self) -> Self {
        self.wrapping_neg()
    }
    fn to_value(self) -> Value {
        Value::Int(i64::from(self))
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::I32(s)
    }
}

impl Elem for i64 {
    const SIZE: usize = 8;
    const HALF_SIZE: Option<usize> = None;
    fn read(b: &[u8]) -> Self {
        i64::from_le_bytes(w(b))
    }
    fn read_half(b: &[u8]) -> Self {
        Self::read(b)
    }
    fn neg(self) -> Self {
        self.wrapping_neg()
    }
    fn to_value(self) -> Value {
        Value::Int(self)
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::I64(s)
    }
}

impl Elem for bool {
    const SIZE: usize = 1;
    const HALF_SIZE: Option<usize> = None;
    fn read(b: &[u8]) -> Self {
        b[0] != 0
    }
    fn read_half(b: &[u8]) -> Self {
        Self::read(b)
    }
    fn neg(self) -> Self {
        self
    }
    fn to_value(self) -> Value {
        Value::Bool(self)
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::Bool(s)
    }
}

impl Elem for [f32; 3] {
    const SIZE: usize = 12;
    const HALF_SIZE: Option<usize> = Some(6);
    fn read(b: &[u8]) -> Self {
        std::array::from_fn(|i| f32::from_le_bytes(w(&b[4 * i..])))
    }
    fn read_half(b: &[u8]) -> Self {
        std::array::from_fn(|i| half(&b[2 * i..]))
    }
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
    fn to_value(self) -> Value {
        Value::Vec3(self.map(f64::from))
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::Vec3f(s)
    }
}

impl Elem for [f64; 3] {
    const SIZE: usize = 24;
    const HALF_SIZE: Option<usize> = Some(6);
    fn read(b: &[u8]) -> Self {
        std::array::from_fn(|i| f64::from_le_bytes(w(&b[8 * i..])))
    }
    fn read_half(b: &[u8]) -> Self {
        std::array::from_fn(|i| f64::from(half(&b[2 * i..])))
    }
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
    fn to_value(self) -> Value {
        Value::Vec3(self)
    }
    fn leaf_values(s: &[Self]) -> LeafValues<'_> {
        LeafValues::Vec3d(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodings() {
        assert_eq!(<f32 as Elem>::read_half(&[0x00, 0x3c]), 1.0);
        assert_eq!(
            <[f32; 3] as Elem>::read_half(&[0, 0x3c, 0, 0xc0, 0, 0]),
            [1.0, -2.0, 0.0]
        );
        assert_eq!(<f64 as Elem>::read(&2.5f64.to_le_bytes()), 2.5);
        assert_eq!(Elem::neg([1.0f64, -2.0, 0.5]), [-1.0, 2.0, -0.5]);
        assert_eq!(Value::Vec3([1.0, 0.5, -3.0]).to_string(), "[1, 0.5, -3]");
        assert_eq!(ValueType::from_token("vec3d"), Some(ValueType::Vec3d));
        assert_eq!(ValueType::from_token("string"), None);
    }
}
