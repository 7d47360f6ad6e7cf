//! Grid descriptors: name, grid type, instance parent and the byte offsets of each grid record.
//!
//! A record is `string unique_name`, `string grid_type` (`Tree_<token>_5_4_3`, optionally with
//! `_HalfFloat`), `string instance_parent`, then `i64 grid_pos, block_pos, end_pos`. Duplicate
//! names carry a `\x1e<N>` suffix, shown as `name[N]`. Unsupported value types (point, string,
//! vec3i, …) are listed with `value_type: None` and can be skipped, not read.

use super::cursor::Cursor;
use super::values::ValueType;
use crate::Result;

/// One grid record's descriptor.
#[derive(Clone, Debug, PartialEq)]
pub struct GridDescriptor {
    /// The user-visible name (before any `\x1e` index).
    pub name: String,
    /// The name exactly as stored (may contain `\x1e<N>`).
    pub unique_name: String,
    /// The index after `\x1e`, if the name carried one.
    pub name_index: Option<u32>,
    /// The stored grid type, e.g. `Tree_float_5_4_3_HalfFloat`.
    pub grid_type: String,
    /// The value type, `None` when this reader does not support the type.
    pub value_type: Option<ValueType>,
    /// Whether the type carries the `_HalfFloat` suffix.
    pub half_suffix: bool,
    /// Unique name of the grid whose tree this one shares (empty if none).
    pub instance_parent: String,
    pub grid_pos: u64,
    pub block_pos: u64,
    pub end_pos: u64,
}

impl GridDescriptor {
    /// `name` or `name[N]` for duplicates, as OpenVDB prints it.
    pub fn display_name(&self) -> String {
        match self.name_index {
            Some(i) => format!("{}[{i}]", self.name),
            None => self.name.clone(),
        }
    }

    /// Whether this grid shares another grid's tree.
    pub fn is_instance(&self) -> bool {
        !self.instance_parent.is_empty()
    }

    /// Reads one descriptor; `file_len` bounds the offsets.
    pub fn read(c: &mut Cursor<'_>, file_len: u64) -> Result<GridDescriptor> {
        let start = c.offset();
        let unique_name = c.string("grid name")?;
        let grid_type = c.string("grid type")?;
        let instance_parent = c.string("instance parent")?;
        let at = c.offset();
        let grid_pos = c.i64("grid position")?;
        let block_pos = c.i64("block position")?;
        let end_pos = c.i64("end position")?;
        let (name, name_index) = match unique_name.split_once('\x1e') {
            Some((n, i)) => (n.to_string(), i.parse().ok()),
            None => (unique_name.clone(), None),
        };
        let bad = |m: String| {
            c.err_at(
                at,
                format!("grid '{unique_name}' (descriptor at {start}): {m}"),
            )
        };
        if grid_pos != c.offset() as i64 {
            return Err(bad(format!(
                "grid position {grid_pos} is not right after the descriptor"
            )));
        }
        let instance = !instance_parent.is_empty();
        let block_ok = if instance {
            block_pos == 0 || (grid_pos..=end_pos).contains(&block_pos)
        } else {
            grid_pos <= block_pos && block_pos <= end_pos
        };
        if !block_ok || end_pos < grid_pos || end_pos as u64 > file_len {
            return Err(bad(format!(
                "offsets grid {grid_pos}, block {block_pos}, end {end_pos} are inconsistent \
                 (file has {file_len} bytes)"
            )));
        }
        let half_suffix = grid_type.ends_with("_HalfFloat");
        let base = grid_type.strip_suffix("_HalfFloat").unwrap_or(&grid_type);
        let value_type = base
            .strip_prefix("Tree_")
            .and_then(|s| s.strip_suffix("_5_4_3"))
            .and_then(ValueType::from_token);
        Ok(GridDescriptor {
            name,
            unique_name,
            name_index,
            grid_type,
            value_type,
            half_suffix,
            instance_parent,
            grid_pos: grid_pos as u64,
            block_pos: block_pos as u64,
            end_pos: end_pos as u64,
        })
    }
}
