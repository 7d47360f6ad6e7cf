//! The OpenVDB reader. (being merged)

use crate::grid::{Grid, Storage};
use std::path::Path;

/// Load grid `name` of the `.vdb` file `path` as a brume grid.
pub fn load_grid(path: &Path, name: &str, _storage: Storage) -> crate::Result<Grid> {
    Err(crate::Error::format(path, format!("cannot read grid `{name}`: the OpenVDB reader is not merged yet")))
}
