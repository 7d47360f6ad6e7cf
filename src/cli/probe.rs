//! `brume probe FILE --grid NAME [--world]`: read points from stdin, one per line, and print one
//! value per line. Index mode (`i j k` integers): the voxel's value as OpenVDB reports it (active
//! or inactive; tiles; the background outside). World mode (`x y z`): the trilinear value at that
//! world position, as brume renders it. Vector grids print three numbers.

use anyhow::{bail, Context, Result};
use brume::grid::Storage;
use brume::vdb::{to_grid, Component, Value, ValueType, VdbFile};
use std::io::{BufRead, Write};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ProbeArgs {
    /// A `.vdb` file.
    pub file: PathBuf,
    /// The grid to probe.
    #[arg(long)]
    pub grid: String,
    /// Points are world-space `x y z` (trilinear values) instead of index-space `i j k`.
    #[arg(long)]
    pub world: bool,
}

fn numbers<T: std::str::FromStr>(line: &str, n: usize) -> Option<Vec<T>> {
    let v: Vec<T> = line
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect::<Option<_>>()?;
    (v.len() == n).then_some(v)
}

pub fn run(args: ProbeArgs) -> Result<()> {
    let file = VdbFile::open(&args.file)?;
    let g = file.read_grid(&args.grid)?;
    let vector = matches!(g.value_type, ValueType::Vec3s | ValueType::Vec3d);
    let grids = if args.world {
        let comps: Vec<Component> = if vector {
            (0..3).map(Component::Axis).collect()
        } else {
            vec![Component::Scalar]
        };
        comps
            .into_iter()
            .map(|c| to_grid(&g, c, Storage::F32))
            .collect::<brume::Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout());
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if args.world {
            let Some(p) = numbers::<f64>(t, 3) else {
                bail!(
                    "stdin line {}: expected three numbers `x y z`, got `{t}`",
                    n + 1
                );
            };
            let p = glam::DVec3::new(p[0], p[1], p[2]);
            let vals: Vec<String> = grids
                .iter()
                .map(|gr| format!("{}", gr.sample_world(p)))
                .collect();
            writeln!(out, "{}", vals.join(" "))?;
        } else {
            let Some(p) = numbers::<i32>(t, 3) else {
                bail!(
                    "stdin line {}: expected three integers `i j k`, got `{t}`",
                    n + 1
                );
            };
            let (v, _) = g.value(glam::IVec3::new(p[0], p[1], p[2]));
            match v {
                Value::Vec3(a) => writeln!(out, "{} {} {}", a[0], a[1], a[2])?,
                v => writeln!(out, "{v}")?,
            }
        }
    }
    Ok(())
}
