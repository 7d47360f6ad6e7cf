//! `brume slice FILE --grid NAME --axis x|y|z --index N [--contours v1,v2,...] [--colormap M]
//! [--range lo,hi] [--zoom Z] -o OUT.png`: a colour-mapped cross-section of a grid with contour
//! lines, to look at data before choosing a transfer function or an isovalue.
//!
//! FILE is a `.vdb`, a `.nrrd`/`.nhdr`, or a scene file (`.toml`) whose `[grids.NAME]` is loaded.
//! The image has `zoom` pixels per voxel (default: the largest that keeps the longer side
//! ≤ 1024, at most 16), +u to the right and +v up; colours come from the bilinear interpolant
//! through the colour map over `--range` (default: min..max of the slice). Contours are
//! marching-squares segments of the bilinear interpolant drawn with Wu's antialiased lines.

use anyhow::{bail, Context, Result};
use brume::grid::{Grid, Storage};
use brume::transfer::contour::marching_squares;
use brume::transfer::slice::{extract, Axis};
use brume::transfer::Colormap;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct SliceArgs {
    /// A .vdb, .nrrd / .nhdr or scene .toml file.
    pub file: PathBuf,
    /// The grid's name (in the VDB file or the scene's [grids]); NRRD files have one grid.
    #[arg(long)]
    pub grid: Option<String>,
    /// The slice's normal axis (index space): x, y or z.
    #[arg(long, default_value = "z")]
    pub axis: String,
    /// The voxel plane (default: the middle of the grid's box).
    #[arg(long)]
    pub index: Option<i32>,
    /// Contour levels, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub contours: Vec<f64>,
    /// grey, viridis, inferno or fire.
    #[arg(long, default_value = "viridis")]
    pub colormap: String,
    /// Colour-map range `lo,hi` (default: the slice's min..max).
    #[arg(long, value_delimiter = ',')]
    pub range: Vec<f64>,
    /// Pixels per voxel.
    #[arg(long)]
    pub zoom: Option<u32>,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
}

fn load(path: &Path, grid: Option<&str>) -> Result<Grid> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "vdb" => {
            let Some(name) = grid else {
                bail!("--grid NAME is needed for a VDB file")
            };
            brume::vdb::load_grid(path, name, Storage::F32)?
        }
        "nrrd" | "nhdr" => brume::grid::nrrd::load(path, grid.unwrap_or("nrrd"))?,
        "toml" => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let desc: brume::scene::desc::SceneDesc = brume::scene::parse_toml(path, &text)?;
            let name = match grid {
                Some(n) => n.to_string(),
                None if desc.grids.len() == 1 => {
                    desc.grids.keys().next().cloned().unwrap_or_default()
                }
                None => bail!(
                    "--grid NAME is needed: the scene has {} grids",
                    desc.grids.len()
                ),
            };
            let Some(src) = desc.grids.get(&name) else {
                bail!("{} has no [grids.{name}]", path.display())
            };
            brume::scene::load_grid(&name, src, path)?
        }
        _ => bail!(
            "{}: expected a .vdb, .nrrd, .nhdr or .toml file",
            path.display()
        ),
    })
}

/// Wu's antialiased line from `a` to `b` (pixel coordinates), blending `c` into `img`.
fn wu_line(img: &mut image::RgbImage, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let mut plot = |x: i64, y: i64, cov: f64| {
        if x >= 0 && y >= 0 && x < w && y < h {
            let p = img.get_pixel_mut(x as u32, y as u32);
            for k in 0..3 {
                p[k] = (p[k] as f64 * (1.0 - cov) + c[k] as f64 * cov).round() as u8;
            }
        }
    };
    let (mut x0, mut y0, mut x1, mut y1) = (a.0, a.1, b.0, b.1);
    let steep = (y1 - y0).abs() > (x1 - x0).abs();
    if steep {
        std::mem::swap(&mut x0, &mut y0);
        std::mem::swap(&mut x1, &mut y1);
    }
    if x0 > x1 {
        std::mem::swap(&mut x0, &mut x1);
        std::mem::swap(&mut y0, &mut y1);
    }
    let dx = x1 - x0;
    let grad = if dx == 0.0 { 0.0 } else { (y1 - y0) / dx };
    let xs = x0.round() as i64;
    let xe = x1.round() as i64;
    for x in xs..=xe {
        let y = y0 + grad * (x as f64 - x0);
        let yf = y.floor();
        let f = y - yf;
        let (px, py) = (x, yf as i64);
        if steep {
            plot(py, px, 1.0 - f);
            plot(py + 1, px, f);
        } else {
            plot(px, py, 1.0 - f);
            plot(px, py + 1, f);
        }
    }
}

pub fn run(args: SliceArgs) -> Result<()> {
    // The output is checked against every file the load read (a scene's grid files too).
    let (grid, mut read) = brume::input::record(|| load(&args.file, args.grid.as_deref()));
    let grid = grid?;
    read.push(args.file.clone());
    super::outputs::check_files(&read, &[("-o", &args.output, "png")])?;
    let axis = Axis::from_name(&args.axis)
        .with_context(|| format!("--axis must be x, y or z, got `{}`", args.axis))?;
    let map = Colormap::from_name(&args.colormap).with_context(|| {
        format!(
            "unknown colour map `{}` (grey, viridis, inferno, fire)",
            args.colormap
        )
    })?;
    let index = match args.index {
        Some(i) => i,
        None => {
            let (lo, hi) = grid.index_bbox().with_context(|| {
                format!(
                    "{}: grid `{}` is empty (no active voxels): give --index",
                    args.file.display(),
                    grid.name()
                )
            })?;
            let n = axis.axes().0;
            (lo[n] + hi[n]) / 2
        }
    };
    let slice = extract(&grid, axis, index)?;
    let (lo, hi) = match args.range.as_slice() {
        [] => slice.range().context("the slice has no finite values")?,
        [lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => (*lo, *hi),
        r => bail!("--range must be lo,hi with lo < hi, got {r:?}"),
    };
    let longest = slice.width.max(slice.height) as u32;
    let zoom = args
        .zoom
        .unwrap_or_else(|| (1024 / longest.max(1)).clamp(1, 16))
        .clamp(1, 64);
    let (w, h) = (slice.width as u32 * zoom, slice.height as u32 * zoom);
    if w as u64 * h as u64 > 1 << 28 {
        bail!("a {w}×{h} image is too large; lower --zoom");
    }
    let z = zoom as f64;
    // Pixel centre (px, py) ↔ sample coordinates (u, v) with v up.
    let to_uv = |px: f64, py: f64| ((px + 0.5) / z - 0.5, (h as f64 - py - 0.5) / z - 0.5);
    let to_px = |u: f64, v: f64| ((u + 0.5) * z - 0.5, h as f64 - (v + 0.5) * z - 0.5);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut img = image::RgbImage::from_fn(w, h, |px, py| {
        let (u, v) = to_uv(px as f64, py as f64);
        let c = map.display((slice.bilinear(u, v) - lo) / span);
        image::Rgb([c.x, c.y, c.z].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))
    });
    for &level in &args.contours {
        for [a, b] in marching_squares(&slice.values, slice.width, slice.height, level) {
            wu_line(&mut img, to_px(a.0, a.1), to_px(b.0, b.1), [255, 255, 255]);
        }
    }
    brume::film::write_with(&args.output, |w| {
        img.write_to(w, image::ImageFormat::Png)
            .map_err(|e| brume::Error::Image {
                path: args.output.clone(),
                message: e.to_string(),
            })
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    outln!(
        "{}: {} slice {index} of `{}`, {}×{} voxels, range {lo:.6}..{hi:.6}, {} contour levels → {}",
        args.file.display(),
        args.axis,
        grid.name(),
        slice.width,
        slice.height,
        args.contours.len(),
        args.output.display()
    );
    Ok(())
}
