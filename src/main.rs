//! The `brume` command line.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// brume — a physically based renderer for fog, smoke, clouds, explosions and volume data.
#[derive(Parser)]
#[command(name = "brume", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a linear EXR (and optionally a PNG preview).
    Render(cli::render::RenderArgs),
    /// Describe the grids of a volume file (.vdb, .nrrd, .nhdr).
    Info(cli::info::InfoArgs),
    /// Print grid values at points read from stdin.
    Probe(cli::probe::ProbeArgs),
    /// A colour-mapped cross-section of a grid with contour lines, as a PNG.
    Slice(cli::slice::SliceArgs),
    /// Merge part files of a frame into its image, bit-identical to a single render.
    Merge(cli::merge::MergeArgs),
    /// Plan renders on a farm (Slurm, JSON task lists, shell scripts).
    #[command(subcommand)]
    Farm(cli::farm::FarmCommand),
    /// Benchmark settings that trade speed for accuracy; write a Markdown report with plots.
    Bench(cli::bench::BenchArgs),
    /// Run one benchmark scaling configuration and print its measures as JSON (internal).
    #[command(hide = true)]
    BenchChild(cli::bench::ChildArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args),
        Command::Info(args) => cli::info::run(args),
        Command::Probe(args) => cli::probe::run(args),
        Command::Slice(args) => cli::slice::run(args),
        Command::Merge(args) => cli::merge::run(args),
        Command::Farm(cmd) => cli::farm::run(cmd),
        Command::Bench(args) => cli::bench::run(args),
        Command::BenchChild(args) => cli::bench::child(args),
    };
    if std::env::var_os("BRUME_PEAK_RSS").is_some() {
        // For the memory tests: the peak resident set, as the kernel counts it.
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        if let Some(l) = status.lines().find(|l| l.starts_with("VmHWM:")) {
            eprintln!("peak RSS: {}", l.trim_start_matches("VmHWM:").trim());
        }
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that closed stdout (`brume probe ... | head -1`) is not an error to report.
        Err(e) if cli::stdout_closed(&e) => ExitCode::from(cli::BROKEN_PIPE_EXIT),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
