//! `brume info FILE [--json]`: what a volume file holds, in the spirit of OpenVDB's
//! `vdb_print -l` — per grid its name, value type, class, background, transform, voxel size,
//! index and world bounding boxes (`world_bbox_active`: the active voxels' centres, for framing
//! a camera; the brume `world bbox`: the stored bricks with the trilinear apron), active voxel
//! count, brick and tile counts, value range and memory once loaded into brume.

use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct InfoArgs {
    /// A `.vdb`, `.nrrd` or `.nhdr` file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn print_text(v: &serde_json::Value) {
    outln!(
        "{} ({})",
        v["file"].as_str().unwrap_or(""),
        v["format"].as_str().unwrap_or("")
    );
    if let Some(fv) = v.get("file_version") {
        outln!(
            "  file version {fv}, library {}",
            v["library_version"].as_str().unwrap_or("?")
        );
    }
    for g in v["grids"].as_array().into_iter().flatten() {
        outln!("  grid `{}`", g["name"].as_str().unwrap_or(""));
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
                    outln!("    {key:<16} {x}");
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
            outln!(
                "    {label:<16} bricks {} tiles {} range [{}, {}] world bbox {} memory {} bytes ({:.2} bytes/active voxel)",
                s["bricks"], s["tiles"], s["min"], s["max"], s["world_bbox"], s["memory_bytes"],
                s["bytes_per_active_voxel"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
}

pub fn run(args: InfoArgs) -> Result<()> {
    let v = brume::vdb::info::file_info(&args.file)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_text(&v);
    }
    Ok(())
}
