//! Write a scalar grid of a `.vdb` file as a pbrt-v4 `uniformgrid` medium (an `Include`-able
//! statement with its interface box), placed so pbrt and brume see the same density function
//! (see `brume_bench::peer::uniformgrid_text`).
//!
//! - `cargo run --release --example vdb_to_pbrt -- --smoke-twin` writes
//!   `scenes/pbrt/smoke_density.pbrt`, the medium `scenes/pbrt/smoke.pbrt` includes (1.2 MB,
//!   not committed; `brume bench` writes its own copy);
//! - `... -- FILE.vdb GRID MEDIUM_NAME OUT.pbrt [PBRT_PARAM ...]` converts any grid; the
//!   remaining arguments are the medium's other pbrt parameters, one per argument, e.g.
//!   `'"rgb sigma_a" [ 1 1 1 ]' '"rgb sigma_s" [ 9 9 9 ]' '"float g" 0.3'`.

use brume::grid::Storage;
use brume_bench::peer::{smoke_density_text, uniformgrid_text, SMOKE_TWIN};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--smoke-twin") {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let out = root.join("scenes/pbrt").join(SMOKE_TWIN.include);
        let text = smoke_density_text(root)?;
        std::fs::write(&out, text).map_err(|e| format!("{}: {e}", out.display()))?;
        eprintln!("wrote {}", out.display());
        return Ok(());
    }
    let [_, vdb, grid, name, out, params @ ..] = args.as_slice() else {
        return Err(
            "usage: vdb_to_pbrt --smoke-twin | FILE.vdb GRID MEDIUM_NAME OUT.pbrt [PBRT_PARAM ...]"
                .into(),
        );
    };
    let g = brume::vdb::load_grid(vdb.as_ref(), grid, Storage::F32)
        .map_err(|e| format!("{vdb}: {e}"))?;
    let text = uniformgrid_text(&g, name, &params.join("\n"))?;
    let head = format!(
        "# The grid \"{grid}\" of {} as pbrt-v4 medium \"{name}\" (examples/vdb_to_pbrt.rs).\n",
        Path::new(vdb)
            .file_name()
            .map_or(vdb.clone(), |f| f.to_string_lossy().into_owned())
    );
    std::fs::write(out, head + &text).map_err(|e| format!("{out}: {e}"))?;
    Ok(())
}
