//! `brume bench [SCENES...] [--out DIR] [--quick] [--report FILE] [--compare [FILE]]
//! [--write-baseline FILE] [--skip-peers] [--peers-only [all|pbrt|mitsuba]] [--threads N]`, and the hidden `brume bench-child`
//! that runs one scaling configuration in a fresh process.

use anyhow::{Context, Result};
use brume_bench::{self as bench, BenchOptions, Profile};
use std::path::{Path, PathBuf};

/// The scenes benchmarked when none are named.
const BUNDLED: [&str; 5] = ["smoke", "cloud", "fog", "explosion", "viz_phantom_ea"];

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files (default: the bundled smoke, cloud, fog, explosion and viz_phantom_ea).
    pub scenes: Vec<PathBuf>,
    /// Folder for cached references and scratch files.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// About a minute instead of about fifteen: smaller images, shorter ladders, smaller grids.
    #[arg(long)]
    pub quick: bool,
    /// The Markdown report (default DIR/benchmarks.md); plots go to images/bench/ beside it.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Print current/baseline ratios (default benches/baseline.json); below 1 is a regression.
    /// Write `--compare=FILE` (or put the flag after the scenes) so a scene is not taken for FILE.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "benches/baseline.json")]
    pub compare: Option<PathBuf>,
    /// Write this run's numbers as a baseline.
    #[arg(long, value_name = "FILE")]
    pub write_baseline: Option<PathBuf>,
    /// Leave out the peer renderers.
    #[arg(long)]
    pub skip_peers: bool,
    /// Run only the peer section (pbrt-v4 and/or Mitsuba 3 against brume), as the whole report.
    #[arg(long, value_enum, value_name = "PEER", num_args = 0..=1, default_missing_value = "all")]
    pub peers_only: Option<PeerChoice>,
    /// Skip the grid-resolution and image-size scaling studies.
    #[arg(long)]
    pub skip_scaling: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The peers `--peers-only` runs.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PeerChoice {
    All,
    Pbrt,
    Mitsuba,
}

#[derive(clap::Args)]
pub struct ChildArgs {
    pub scene: PathBuf,
    #[arg(long)]
    pub width: u32,
    #[arg(long)]
    pub height: u32,
    #[arg(long)]
    pub spp: u32,
    #[arg(long)]
    pub threads: Option<usize>,
}

fn bundled(name: &str) -> PathBuf {
    let local = Path::new("scenes").join(format!("{name}.toml"));
    if local.exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"))
}

pub fn run(args: BenchArgs) -> Result<()> {
    let scenes = if args.scenes.is_empty() {
        BUNDLED.iter().map(|n| bundled(n)).collect()
    } else {
        args.scenes
    };
    let report = args
        .report
        .unwrap_or_else(|| args.out.join("benchmarks.md"));
    let opts = BenchOptions {
        scenes,
        out_dir: args.out,
        report,
        profile: if args.quick {
            Profile::quick()
        } else {
            Profile::full()
        },
        threads: args.threads,
        skip_peers: args.skip_peers,
        peers: match args.peers_only {
            None | Some(PeerChoice::All) => bench::peer::Peers::All,
            Some(PeerChoice::Pbrt) => bench::peer::Peers::Pbrt,
            Some(PeerChoice::Mitsuba) => bench::peer::Peers::Mitsuba,
        },
        peers_only: args.peers_only.is_some(),
        scaling: !args.skip_scaling,
        child_exe: std::env::current_exe().ok(),
        compare: args.compare,
        verbose: true,
    };
    let run = bench::run(&opts).context("benchmark failed")?;
    if let Some(c) = &run.comparison {
        outln!("current ÷ baseline:\n\n{c}");
    }
    if let Some(path) = &args.write_baseline {
        bench::baseline::write(path, &run.baseline)
            .with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("baseline written to {}", path.display());
    }
    eprintln!(
        "report: {} ({} plots)",
        run.report.display(),
        run.plots.len()
    );
    Ok(())
}

pub fn child(args: ChildArgs) -> Result<()> {
    let r = bench::scaling::run_here(&bench::scaling::Job {
        scene: args.scene,
        width: args.width,
        height: args.height,
        spp: args.spp,
        threads: args.threads,
    })?;
    outln!("{}", serde_json::to_string(&r)?);
    Ok(())
}
