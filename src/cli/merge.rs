//! `brume merge PARTS... -o FRAME.exr [--preview FRAME.png]`: add part files of one frame
//! (sample ranges, tiles, or both) into its image, bit-identical to a single render of all their
//! samples; tiles that leave part of the frame uncovered give the EXR data window they cover.

use anyhow::{Context, Result};
use brume::farm::merge;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Part files (`brume render --samples A..B [--crop TILE] --part`), in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged EXR.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write a tone-mapped PNG preview (the scene's exposure and tone curve).
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// No summary line.
    #[arg(short, long)]
    pub quiet: bool,
    /// Memory budget for the merged film, e.g. 512M, 2G or a number of bytes (binary
    /// multiples); checked before it is allocated. Default: the machine's RAM.
    #[arg(long, value_name = "SIZE", value_parser = brume::grid::budget::parse_size)]
    pub max_memory: Option<u64>,
}

pub fn run(args: MergeArgs) -> Result<()> {
    for out in std::iter::once(&args.output).chain(&args.preview) {
        anyhow::ensure!(
            !args.parts.iter().any(|p| same_file(p, out)),
            "{} is one of the parts: refusing to overwrite it",
            out.display()
        );
    }
    // Every output is checked as `brume render` checks its own: against the files the parts
    // were rendered from (the scene and what it read, as each part recorded them), and against
    // each other.
    let mut outs: Vec<(&str, &std::path::Path, &str)> = vec![("-o", &args.output, "exr")];
    if let Some(p) = &args.preview {
        outs.push(("--preview", p, "png"));
    }
    super::outputs::check_files(&recorded_inputs(&args.parts), &outs)?;
    let start = std::time::Instant::now();
    let budget = args.max_memory.map_or_else(
        brume::grid::budget::MemoryBudget::system_default,
        brume::grid::budget::MemoryBudget::new,
    );
    let m = merge::merge_parts_within(&args.parts, &budget).context("merging parts")?;
    let scene_file = m.header.scene_file.clone();
    let mut img = super::render::exr_image(
        &m.film,
        &m.header.aov_layers,
        m.spp,
        m.header.seed,
        m.seconds,
        scene_file,
    );
    // As `brume render --frames F` writes it.
    if let Some(f) = m.header.frame {
        let f = i32::try_from(f).map_err(|_| {
            anyhow::anyhow!(
                "{}: frame {f} is outside the 32-bit frame numbers the EXR records (corrupt or \
                 edited)",
                args.parts[0].display()
            )
        })?;
        img.attributes
            .push(("brume/frame".into(), brume::film::ExrMeta::Int(f)));
    }
    // Complete when every pixel of its data window holds every sample, as a render (or a
    // crop's) that was not stopped early (what `--skip-existing` skips).
    let complete = !m.uncovered.iter().any(|c| inside(&m.window, c))
        && m.regions.iter().all(|r| r.gaps.is_empty());
    img.attributes.push((
        "brume/complete".into(),
        brume::film::ExrMeta::Int(i32::from(complete)),
    ));
    img.attributes.push((
        "brume/build".into(),
        brume::film::ExrMeta::Text(m.header.build()),
    ));
    // Tiles that leave part of the frame uncovered: the data window of what they cover.
    let full = m.window == [0, 0, m.frame_size[0], m.frame_size[1]];
    let window = (!full).then_some(brume::film::ExrWindow {
        origin: (m.window[0] as i32, m.window[1] as i32),
        display: (m.frame_size[0] as usize, m.frame_size[1] as usize),
    });
    brume::film::write_exr_window(&img, window, &args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(p) = &args.preview {
        let tone = m.header.tone.unwrap_or_default();
        brume::film::write_png(&m.film, &tone, p)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let strata = m.header.strata_spp;
    let list = |g: &[(u32, u32)]| {
        g.iter()
            .map(|(a, b)| format!("{a}..{b}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if m.uniform_ranges().is_some() {
        if let Some(r) = m.regions.first().filter(|r| !r.gaps.is_empty()) {
            eprintln!(
                "warning: the parts leave samples {} of {strata} unrendered: {} holds {} spp, \
                 not {strata}",
                list(&r.gaps),
                args.output.display(),
                r.spp,
            );
        }
    } else {
        for r in m.regions.iter().filter(|r| !r.gaps.is_empty()) {
            eprintln!(
                "warning: the parts leave samples {} of {strata} unrendered in pixels {} \
                 (x0,y0..x1,y1): {} holds {} spp there, not {strata}",
                list(&r.gaps),
                merge::show(&r.window),
                args.output.display(),
                r.spp,
            );
        }
    }
    if !m.uncovered.is_empty() {
        let shown: Vec<String> = m.uncovered.iter().take(8).map(merge::show).collect();
        let missing: u64 = m
            .uncovered
            .iter()
            .map(|w| (w[2] - w[0]) as u64 * (w[3] - w[1]) as u64)
            .sum();
        eprintln!(
            "warning: the tiles leave {missing} of the {}×{} frame's pixels uncovered ({}{}): \
             {} holds the data window {} of the frame{}",
            m.frame_size[0],
            m.frame_size[1],
            shown.join("; "),
            if m.uncovered.len() > 8 { "; …" } else { "" },
            args.output.display(),
            merge::show(&m.window),
            if m.uncovered.iter().any(|c| inside(&m.window, c)) {
                " (uncovered pixels inside it are transparent black, with no samples)"
            } else {
                ""
            }
        );
    }
    if m.saturated > 0 {
        eprintln!(
            "warning: {} sums saturated the film's range (radiance beyond ~7e19)",
            m.saturated
        );
    }
    if !args.quiet {
        println!(
            "merged {} parts: {}×{}{}, {} spp{} in {:.2} s → {}",
            args.parts.len(),
            m.film.width,
            m.film.height,
            if full {
                String::new()
            } else {
                format!(
                    " at {},{} of {}×{}",
                    m.window[0], m.window[1], m.frame_size[0], m.frame_size[1]
                )
            },
            m.spp,
            m.header
                .frame
                .map(|f| format!(", frame {f}"))
                .unwrap_or_default(),
            start.elapsed().as_secs_f64(),
            args.output.display()
        );
    }
    Ok(())
}

/// Whether `inner` lies inside `outer`.
fn inside(outer: &merge::Window, inner: &merge::Window) -> bool {
    outer[0] <= inner[0] && outer[1] <= inner[1] && inner[2] <= outer[2] && inner[3] <= outer[3]
}

/// Whether `a` and `b` name the same file (one path, a symbolic or a hard link).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    super::outputs::same_file(a, b)
}

/// The input files the parts recorded (read from their headers; a part whose header does not
/// read is left to the merge to report). A relative path is relative to the folder its render
/// ran in, which is not known here: it is taken both from the current folder and from the part
/// file's folder.
fn recorded_inputs(parts: &[PathBuf]) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    for part in parts {
        let Ok(header) = brume::film::filmfile::read_film_header(part) else {
            continue;
        };
        let dir = part.parent().unwrap_or(std::path::Path::new(""));
        for input in &header.inputs {
            let p = PathBuf::from(&input.path);
            let found = if p.is_absolute() {
                vec![p]
            } else {
                vec![dir.join(&p), p]
            };
            for f in found {
                if !out.contains(&f) {
                    out.push(f);
                }
            }
        }
    }
    out
}
