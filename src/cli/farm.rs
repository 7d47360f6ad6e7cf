//! `brume farm plan SCENE --frames 1-240 --split 4 [--tiles CxR] [--spp N] --format
//! slurm|json|shell`: the tasks that render a frame range in parts (sample ranges, tiles, or
//! both) on a farm and merge each frame
//! ([`brume::farm::plan`]).

use anyhow::{Context, Result};
use brume::farm::plan::{self, slurm::SlurmOptions, PlanOptions};
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand)]
pub enum FarmCommand {
    /// Plan the tasks of a farm render (print or submit them).
    Plan(PlanArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A bash script that submits a Slurm job array and dependent merges.
    Slurm,
    /// The task list as JSON, for any farm manager.
    Json,
    /// A shell script that runs every task in sequence on this machine.
    Shell,
}

#[derive(clap::Args)]
pub struct PlanArgs {
    /// The scene file (brume TOML or pbrt-v4).
    pub scene: PathBuf,
    /// Frames: `7`, `1-240`, `1-240:2` (every 2nd), comma-separated lists (as `brume render
    /// --frames`). Each render task gets `--frames F` (`--frames=F` when F is negative).
    /// Without it: the scene's single image.
    #[arg(long, value_name = "SPEC")]
    pub frames: Option<String>,
    /// Parts per frame (each renders a share of the samples).
    #[arg(long, default_value_t = 1)]
    pub split: u32,
    /// Cut each frame into `C×R` tiles (columns × rows, e.g. `4x2`), each rendered with
    /// `--crop` (and split into --split sample ranges); a frame's merge places the tiles.
    #[arg(long, value_name = "CxR", value_parser = parse_tiles)]
    pub tiles: Option<[u32; 2]>,
    /// Samples per pixel (default: the scene's).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Seed (default: the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    #[arg(long, value_enum, default_value_t = Format::Slurm)]
    pub format: Format,
    /// Folder for parts/, frames/ and logs/ (default: farm-NAME in the current folder).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Also write a PNG preview per frame.
    #[arg(long)]
    pub preview: bool,
    /// The brume binary the nodes run (default: this one).
    #[arg(long, value_name = "PATH")]
    pub brume: Option<PathBuf>,
    /// Threads per render task (default: --cpus-per-task, else all the task sees).
    #[arg(long)]
    pub threads: Option<u32>,
    /// AOVs for every frame (as `brume render --aov`).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub aov: Vec<String>,
    /// Write the plan here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Slurm: submit the plan now (runs sbatch) and print the job ids.
    #[arg(long)]
    pub submit: bool,
    /// Slurm partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm time limit per task (e.g. 2:00:00).
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// Slurm CPUs per task.
    #[arg(long, value_name = "N")]
    pub cpus_per_task: Option<u32>,
    /// Slurm memory per task (e.g. 8G).
    #[arg(long, value_name = "SIZE")]
    pub mem: Option<String>,
    /// Slurm: the most render tasks running at once (≥ 1).
    #[arg(long, value_name = "N")]
    pub throttle: Option<u32>,
    /// Extra attempts of a failed task (at most 100).
    #[arg(long, default_value_t = 2)]
    pub retries: u32,
}

pub fn run(cmd: FarmCommand) -> Result<()> {
    match cmd {
        FarmCommand::Plan(args) => plan_cmd(args),
    }
}

/// `--tiles CxR`: columns × rows, each ≥ 1.
fn parse_tiles(s: &str) -> std::result::Result<[u32; 2], String> {
    let err = || format!("`{s}`: expected columns x rows, e.g. 4x2 (each ≥ 1)");
    let (c, r) = s.split_once(['x', 'X', '×']).ok_or_else(err)?;
    let c: u32 = c.trim().parse().map_err(|_| err())?;
    let r: u32 = r.trim().parse().map_err(|_| err())?;
    if c == 0 || r == 0 {
        return Err(err());
    }
    Ok([c, r])
}

fn absolute(p: &Path) -> Result<PathBuf> {
    Ok(if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()?.join(p)
    })
}

/// The frames of a `--frames` spec (the same parser as `brume render --frames`).
fn frames_of(spec: &str) -> Result<Vec<i64>> {
    Ok(brume::scene::frames::FrameSpec::parse(spec)?.frames())
}

fn plan_cmd(args: PlanArgs) -> Result<()> {
    let scene_path = args
        .scene
        .canonicalize()
        .with_context(|| format!("{}", args.scene.display()))?;
    let is_pbrt = scene_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pbrt"));
    let (scene, inputs) = brume::input::record(|| {
        if is_pbrt {
            brume::scene::Scene::load_pbrt(&scene_path, false).map(|l| l.scene)
        } else {
            brume::scene::Scene::load(&scene_path)
        }
    });
    let scene = scene.with_context(|| format!("loading {}", scene_path.display()))?;
    let inputs: Vec<PathBuf> = inputs.iter().map(|p| absolute(p)).collect::<Result<_>>()?;
    let out_dir = absolute(
        &args
            .out_dir
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("farm-{}", scene.name))),
    )?;
    let brume = match &args.brume {
        Some(b) => absolute(b)?,
        None => std::env::current_exe().context("locating this brume binary")?,
    };
    let mut render_args = Vec::new();
    if !args.aov.is_empty() {
        render_args.extend(plan::flag("--aov", args.aov.join(",")));
    }
    let opts = PlanOptions {
        scene: scene_path.clone(),
        name: scene.name.clone(),
        frames: args.frames.as_deref().map(frames_of).transpose()?,
        split: args.split,
        tiles: args.tiles.unwrap_or([1, 1]),
        resolution: [scene.width, scene.height],
        spp: args.spp.unwrap_or(scene.spp),
        // The seed is pinned in every command, so a plan says exactly what it renders.
        seed: Some(args.seed.unwrap_or(scene.seed)),
        out_dir,
        brume,
        preview: args.preview,
        threads: args.threads.or(args.cpus_per_task),
        render_args,
    };
    let plan = plan::plan(&opts, &inputs)?;
    let text = match args.format {
        Format::Json => plan::json::write(&plan),
        Format::Shell => plan::shell::write(&plan),
        Format::Slurm => plan::slurm::write(
            &plan,
            &SlurmOptions {
                partition: args.partition.clone(),
                time: args.time.clone(),
                cpus_per_task: args.cpus_per_task,
                mem: args.mem.clone(),
                throttle: args.throttle,
                retries: args.retries,
                job_name: format!("brume-{}", scene.name),
            },
        )?,
    };
    if args.submit {
        anyhow::ensure!(
            args.format == Format::Slurm,
            "--submit needs --format slurm (other managers take the JSON)"
        );
        let script = args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(&plan.out_dir).join("submit-slurm.sh"));
        write_text(&script, &text)?;
        let out = std::process::Command::new("bash")
            .arg(&script)
            .output()
            .with_context(|| format!("running {}", script.display()))?;
        print!("{}", String::from_utf8_lossy(&out.stdout));
        anyhow::ensure!(
            out.status.success(),
            "submitting {} failed (is Slurm's sbatch on PATH?): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return Ok(());
    }
    match &args.out {
        Some(p) => write_text(p, &text)?,
        None => print!("{text}"),
    }
    Ok(())
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    brume::film::write_atomically(path, |tmp| {
        std::fs::write(tmp, text).map_err(|e| brume::Error::io(tmp, e))
    })
    .with_context(|| format!("writing {}", path.display()))
}
