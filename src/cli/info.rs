//! `brume info FILE [--json]`: what a volume file holds, in the spirit of OpenVDB's
//! `vdb_print -l` — per grid its name, value type, class, background, transform, voxel size,
//! index and world bounding boxes (`world_bbox_active`: the active voxels' centres, for framing
//! a camera; the brume `world bbox`: the stored bricks with the trilinear apron), active voxel count, brick and tile counts, value range and
//! memory once loaded into brume.

use anyhow::{Context, Result};
use brume::grid::{Grid, Storage};
use brume::vdb::{to_grid, Component, ValueType, VdbFile};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct InfoArgs {
    /// A `.vdb`, `.nrrd` or `.nhdr` file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn grid_stats(g: &Grid) -> serde_json::Value {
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

fn vdb_info(path: &std::path::Path) -> Result<serde_json::Value> {
    let file = VdbFile::open(path)?;
    let mut grids = Vec::new();
    for d in file.grids() {
        let name = d.display_name();
        let g = file
            .read_grid(&name)
            .with_context(|| format!("grid `{name}`"))?;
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

fn nrrd_info(path: &std::path::Path) -> Result<serde_json::Value> {
    let g = brume::grid::nrrd::load(path, "data")?;
    let mut s = grid_stats(&g);
    s["name"] = json!("data");
    s["index_bbox"] = json!(g.index_bbox().map(|(a, b)| [a.to_array(), b.to_array()]));
    s["voxel_size"] = json!(g.transform().voxel_size().to_array());
    s["active_voxels"] = json!(g.active_voxel_count());
    Ok(json!({ "file": path.display().to_string(), "format": "nrrd", "grids": [s] }))
}

fn print_text(v: &serde_json::Value) {
    println!(
        "{} ({})",
        v["file"].as_str().unwrap_or(""),
        v["format"].as_str().unwrap_or("")
    );
    if let Some(fv) = v.get("file_version") {
        println!(
            "  file version {fv}, library {}",
            v["library_version"].as_str().unwrap_or("?")
        );
    }
    for g in v["grids"].as_array().into_iter().flatten() {
        println!("  grid `{}`", g["name"].as_str().unwrap_or(""));
        for key in [
            "value_type",
            "saved_as_half",
            "class",
            "background",
            "map",
            "voxel_size",
            "index_bbox",
            "world_bbox_active",
            "active_voxels",
            "leaves",
            "instance_of",
            "index_to_world",
        ] {
            if let Some(x) = g.get(key) {
                if !x.is_null() {
                    println!("    {key:<16} {x}");
                }
            }
        }
        let stats: Vec<&serde_json::Value> = match g.get("brume") {
            Some(serde_json::Value::Array(a)) => a.iter().collect(),
            _ => vec![g],
        };
        for (i, s) in stats.iter().enumerate() {
            let label = if stats.len() > 1 {
                format!("brume[{i}]")
            } else {
                "brume".into()
            };
            println!(
                "    {label:<16} bricks {} tiles {} range [{}, {}] world bbox {} memory {} bytes ({:.2} bytes/active voxel)",
                s["bricks"], s["tiles"], s["min"], s["max"], s["world_bbox"], s["memory_bytes"],
                s["bytes_per_active_voxel"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
}

pub fn run(args: InfoArgs) -> Result<()> {
    let ext = args
        .file
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let v = match ext.as_str() {
        "vdb" => vdb_info(&args.file)?,
        "nrrd" | "nhdr" => nrrd_info(&args.file)?,
        _ => anyhow::bail!(
            "{}: unknown volume format (expected .vdb, .nrrd or .nhdr)",
            args.file.display()
        ),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_text(&v);
    }
    Ok(())
}
