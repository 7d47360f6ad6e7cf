//! `brume merge PARTS... -o FRAME.exr [--preview FRAME.png]`: add part files of one frame into
//! its image, bit-identical to a single render of all their samples.

use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Part files (`brume render --samples A..B --part`), in any order.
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
}

pub fn run(args: MergeArgs) -> Result<()> {
    for out in std::iter::once(&args.output).chain(&args.preview) {
        anyhow::ensure!(
            !args.parts.iter().any(|p| same_file(p, out)),
            "{} is one of the parts: refusing to overwrite it",
            out.display()
        );
    }
    let start = std::time::Instant::now();
    let m = brume::farm::merge::merge_parts(&args.parts).context("merging parts")?;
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
        img.attributes
            .push(("brume/frame".into(), brume::film::ExrMeta::Int(f as i32)));
    }
    brume::film::write_exr(&img, &args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(p) = &args.preview {
        let tone = m.header.tone.unwrap_or_default();
        brume::film::write_png(&m.film, &tone, p)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if !m.gaps.is_empty() {
        let gaps: Vec<String> = m.gaps.iter().map(|(a, b)| format!("{a}..{b}")).collect();
        eprintln!(
            "warning: the parts leave samples {} of {} unrendered: {} holds {} spp, not {}",
            gaps.join(", "),
            m.header.strata_spp,
            args.output.display(),
            m.spp,
            m.header.strata_spp
        );
    }
    if m.film.saturated() > 0 {
        eprintln!(
            "warning: {} sums saturated the film's range (radiance beyond ~7e19)",
            m.film.saturated()
        );
    }
    if !args.quiet {
        println!(
            "merged {} parts: {}×{}, {} spp{} in {:.2} s → {}",
            args.parts.len(),
            m.film.width,
            m.film.height,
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

/// Whether `a` and `b` name the same existing file (or the same path).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
