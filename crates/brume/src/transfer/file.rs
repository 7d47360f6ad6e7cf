//! Transfer-function files: control points `[value, r, g, b, opacity]` in TOML or CSV.
//!
//! - `.toml`: a top-level `points = [[value, r, g, b, opacity], ...]` (no other keys).
//! - `.csv` (any other extension): one point per line, five comma-separated numbers; blank lines
//!   and lines starting with `#` are skipped, and so is a first line that is not numeric (a
//!   header).
//!
//! Limits: files above [`MAX_BYTES`] are refused before reading; the points are then checked by
//! [`super::TransferFunction::new`]. Errors name the file and, for CSV, the line.

use super::TransferFunction;
use crate::param::exact_array;
use crate::{Error, Result};
use std::path::Path;

/// Largest transfer-function file read.
pub const MAX_BYTES: u64 = 4 << 20;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlPoints {
    #[serde(deserialize_with = "exact_array::points::vec")]
    points: Vec<[f64; 5]>,
}

/// Parse CSV text into rows.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<[f64; 5]>> {
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        let nums: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        if rows.is_empty() && n == 0 && nums.iter().any(|x| x.is_none()) {
            continue; // header
        }
        if fields.len() != 5 {
            return Err(Error::format(
                path,
                format!(
                    "line {}: expected 5 numbers (value, r, g, b, opacity), got {}",
                    n + 1,
                    fields.len()
                ),
            ));
        }
        let mut row = [0.0; 5];
        for (k, (v, f)) in nums.iter().zip(&fields).enumerate() {
            row[k] = v.ok_or_else(|| {
                Error::format(path, format!("line {}: `{f}` is not a number", n + 1))
            })?;
        }
        rows.push(row);
        if rows.len() > super::MAX_POINTS {
            return Err(Error::format(path, "too many control points"));
        }
    }
    Ok(rows)
}

/// Read and check a transfer-function file.
pub fn load(path: &Path) -> Result<TransferFunction> {
    let len = crate::input::regular_len(path)?;
    if len > MAX_BYTES {
        return Err(Error::format(
            path,
            format!("{} bytes is more than a transfer function needs", len),
        ));
    }
    crate::input::note(path);
    let text = crate::input::read_regular_text(path, MAX_BYTES)?;
    let rows = if path.extension().is_some_and(|e| e == "toml") {
        // Errors name the file, the line and the key (`points[3]`), as for scene files.
        let t: TomlPoints = crate::scene::parse_toml(path, &text)?;
        t.points
    } else {
        parse_csv(path, &text)?
    };
    TransferFunction::from_rows(&rows)
        .map_err(|e| Error::format(path, format!("point {}: {}", e.index, e.message)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_and_comments() {
        let p = Path::new("tf.csv");
        let rows = parse_csv(p, "value,r,g,b,opacity\n# c\n0, 0,0,0, 0\n\n1,1,1,1,2\n").unwrap();
        assert_eq!(rows, vec![[0.0; 5], [1.0, 1.0, 1.0, 1.0, 2.0]]);
        let e = parse_csv(p, "0,0,0,0,0\n1,2,x,4,5\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("tf.csv"), "{e}");
        assert!(parse_csv(p, "0,0,0\n").is_err());
    }
}
