//! What a volume file holds, as JSON (`brume info --json`, the Python API's `vdb.open`): per
//! grid its name, value type, class, background, transform, voxel size, index and world bounding
//! boxes (`world_bbox_active`: the active voxels' centres, for framing a camera; the brume
//! `world_bbox`: the stored bricks with the trilinear apron), active voxel count, brick and tile
//! counts, value range and memory once loaded into brume. `.vdb`, `.nrrd` and `.nhdr` files.

use super::{to_grid, Component, ValueType, VdbFile};
use crate::grid::{Grid, Storage};
use crate::{Error, Result};
use serde_json::json;
use std::path::Path;

/// brume's view of a loaded grid: bricks, tiles, value range, world bounds, memory.
pub fn grid_stats(g: &Grid) -> serde_json::Value {
    let m = g.memory_report();
    let (lo, hi) = g.value_range();
    let wb = g.world_bbox();
    json!({
        "bricks": g.brick_count(),
        "tiles": g.tile_count(),
        "min": lo,
        "max": hi,
        "world_bbox": [wb.min.to_array(), wb.max.to_array()],
        "memory_bytes": m.bytes,
        "bytes_per_active_voxel": m.bytes_per_active_voxel,
    })
}

/// The description of a `.vdb` file.
pub fn vdb_info(path: &Path) -> Result<serde_json::Value> {
    let file = VdbFile::open(path)?;
    let mut grids = Vec::new();
    for d in file.grids() {
        let name = d.display_name();
        let g = file
            .read_grid(&name)
            .map_err(|e| Error::format(path, format!("grid `{name}`: {e}")))?;
        let m = g.index_to_world;
        let voxel = [
            m.matrix3.x_axis.length(),
            m.matrix3.y_axis.length(),
            m.matrix3.z_axis.length(),
        ];
        let bbox = g.index_bbox().map(|(a, b)| [a.to_array(), b.to_array()]);
        // The world box of the active voxels' centres (not padded to leaves or bricks): frame a
        // camera from it.
        let world_active = g.index_bbox().map(|(a, b)| {
            let (a, b) = (a.as_dvec3(), b.as_dvec3());
            let mut lo = glam::DVec3::splat(f64::INFINITY);
            let mut hi = -lo;
            for i in 0..8 {
                let c = glam::DVec3::new(
                    if i & 4 != 0 { b.x } else { a.x },
                    if i & 2 != 0 { b.y } else { a.y },
                    if i & 1 != 0 { b.z } else { a.z },
                );
                let w = m.transform_point3(c);
                lo = lo.min(w);
                hi = hi.max(w);
            }
            [lo.to_array(), hi.to_array()]
        });
        let mut entry = json!({
            "name": name,
            "value_type": g.value_type.to_string(),
            "saved_as_half": g.saved_as_half,
            "class": g.class,
            "background": g.background.to_string(),
            "map": g.map.type_name(),
            "index_to_world": [m.matrix3.x_axis.to_array(), m.matrix3.y_axis.to_array(), m.matrix3.z_axis.to_array(), m.translation.to_array()],
            "voxel_size": voxel,
            "index_bbox": bbox,
            "world_bbox_active": world_active,
            "active_voxels": g.active_voxel_count(),
            "leaves": g.leaf_count(),
            "instance_of": g.instance_of,
        });
        let components: Vec<Component> =
            if matches!(g.value_type, ValueType::Vec3s | ValueType::Vec3d) {
                (0..3).map(Component::Axis).collect()
            } else {
                vec![Component::Scalar]
            };
        let mut brume = Vec::new();
        for c in components {
            brume.push(grid_stats(&to_grid(&g, c, Storage::F32)?));
        }
        entry["brume"] = serde_json::Value::Array(brume);
        grids.push(entry);
    }
    let (maj, min) = file.library_version();
    Ok(json!({
        "file": path.display().to_string(),
        "format": "vdb",
        "file_version": file.file_version(),
        "library_version": format!("{maj}.{min}"),
        "grids": grids,
    }))
}

/// The description of an NRRD file (one grid, `data`).
pub fn nrrd_info(path: &Path) -> Result<serde_json::Value> {
    let g = crate::grid::nrrd::load(path, "data")?;
    let mut s = grid_stats(&g);
    s["name"] = json!("data");
    s["index_bbox"] = json!(g.index_bbox().map(|(a, b)| [a.to_array(), b.to_array()]));
    s["voxel_size"] = json!(g.transform().voxel_size().to_array());
    s["active_voxels"] = json!(g.active_voxel_count());
    Ok(json!({ "file": path.display().to_string(), "format": "nrrd", "grids": [s] }))
}

/// The description of a volume file, by its extension (`.vdb`, `.nrrd`, `.nhdr`).
pub fn file_info(path: &Path) -> Result<serde_json::Value> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "vdb" => vdb_info(path),
        "nrrd" | "nhdr" => nrrd_info(path),
        _ => Err(Error::format(
            path,
            "unknown volume format (expected .vdb, .nrrd or .nhdr)",
        )),
    }
}
