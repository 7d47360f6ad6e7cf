//! `brume render SCENE.toml|SCENE.pbrt [--pbrt-lenient] [-o OUT.exr] [--spp N] [--seed N] [--threads N]
//! [--time-limit SECONDS] [--preview OUT.png] [--max-memory SIZE] [--sanitize] [--quiet]`

use anyhow::{Context, Result};
use brume::film::{write_exr, write_png, ExrImage, ExrMeta};
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file: brume TOML, or pbrt-v4 when its extension is `.pbrt`.
    pub scene: PathBuf,
    /// For `.pbrt` scenes: turn unsupported directives, parameters and features into warnings
    /// (printed one per line) instead of errors.
    #[arg(long)]
    pub pbrt_lenient: bool,
    /// Output EXR (default: the scene's `render.output`, else NAME.exr in the current folder).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel (overrides `render.spp`).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Random seed (overrides `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Stop at a whole-pass boundary before this many seconds have passed; the EXR header
    /// records the spp reached.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Also write a tone-mapped PNG preview here (overrides `render.preview`).
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// Render until the estimated relative RMSE of the image is at most E (e.g. 0.01), or
    /// until --spp / --time-limit, whichever comes first.
    #[arg(long, value_name = "E")]
    pub target_error: Option<f64>,
    /// Every SECONDS, write the accumulated state to OUT.exr.checkpoint (atomically, at a pass
    /// boundary); it is also written when the render stops early and removed when it completes.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint: Option<f64>,
    /// Continue from OUT.exr.checkpoint: the result is bit-identical to an uninterrupted render
    /// with the same scene, --spp and --seed.
    #[arg(long)]
    pub resume: bool,
    /// Compositing AOVs to add as EXR layers, comma-separated: depth (first scattering event or
    /// surface along the camera ray, world units; NaN where none), albedo (single-scattering
    /// albedo there), transmittance (to the background). Path integrator only.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub aov: Vec<String>,
    /// After a floor of 16 spp everywhere, spend the rest of the budget (spp × pixels samples)
    /// on the pixels with the highest estimated relative error. The EXR's `brume/spp` is then the
    /// mean samples per pixel. Slightly biased (see docs/scene-format.md).
    #[arg(long)]
    pub adaptive: bool,
    /// Memory budget for all grids and the film, e.g. 512M, 2G or a number of bytes (binary
    /// multiples). A grid or film whose estimated size does not fit is refused before it is
    /// allocated. Default: the scene's `render.max_memory`, else the machine's RAM.
    #[arg(long, value_name = "SIZE", value_parser = parse_max_memory)]
    pub max_memory: Option<u64>,
    /// Replace NaN, ±Inf and (for media) negative grid values by 0 instead of refusing the
    /// grid; the counts replaced are printed.
    #[arg(long)]
    pub sanitize: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
    /// Render only samples A..B (A inclusive, B exclusive, B ≤ --spp) of every pixel, for a
    /// part of a frame on a farm; needs --part.
    #[arg(long, value_name = "A..B", value_parser = parse_samples)]
    pub samples: Option<(u32, u32)>,
    /// Write the exact sums to this part file instead of an image (`brume merge` combines
    /// parts bit-identically).
    #[arg(long, value_name = "OUT.brpart")]
    pub part: Option<PathBuf>,
    /// The frame to render (recorded in a part file). Scenes without frame patterns are the
    /// same in every frame; only a single frame number is accepted here.
    #[arg(long, value_name = "F")]
    pub frames: Option<i64>,
}

/// `A..B` as a sample range.
fn parse_samples(s: &str) -> std::result::Result<(u32, u32), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("expected A..B (e.g. 0..64), got `{s}`"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|e| format!("`{t}` in `{s}`: {e}"))
    };
    let (a, b) = (num(a)?, num(b)?);
    if a >= b {
        return Err(format!("`{s}`: the range is empty (need A < B)"));
    }
    Ok((a, b))
}

fn parse_max_memory(s: &str) -> std::result::Result<u64, String> {
    brume::grid::budget::parse_size(s)
}

/// Install a Ctrl-C handler that sets `flag` (first press) and exits (second press).
fn install_interrupt(flag: Arc<AtomicBool>) {
    let presses = AtomicU32::new(0);
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) == 0 {
            eprintln!("\ninterrupted: finishing the current pass and writing the image (press again to abort)");
            flag.store(true, Ordering::SeqCst);
        } else {
            std::process::exit(130);
        }
    });
}

pub fn run(args: RenderArgs) -> Result<()> {
    let (scene, files) = brume::inputs::record(|| load_scene(&args));
    let scene = scene?;
    let inputs = brume::inputs::hash_files(&files).context("hashing the scene's input files")?;
    run_scene(args, scene, inputs)
}

/// The image-changing options besides spp and seed, for the scene hash.
fn settings(args: &RenderArgs) -> String {
    format!(
        "sanitize={} pbrt_lenient={}",
        args.sanitize, args.pbrt_lenient
    )
}

fn load_scene(args: &RenderArgs) -> Result<Scene> {
    let is_pbrt = args
        .scene
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pbrt"));
    let scene = if is_pbrt {
        // A pbrt-v4 file holds its grids inline, so its text bounds what parsing allocates:
        // check the text first, then the built grids and the film, against one budget.
        let mut budget = args.max_memory.map_or_else(
            brume::grid::budget::MemoryBudget::system_default,
            brume::grid::budget::MemoryBudget::new,
        );
        let text = std::fs::metadata(&args.scene).map_or(0, |m| m.len());
        budget.check(&format!("{}: the scene text", args.scene.display()), text)?;
        let loaded = Scene::load_pbrt(&args.scene, args.pbrt_lenient)?;
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        let scene = loaded.scene;
        let grids = brume::bench::memory::data_bytes(&scene) as u64;
        budget.check(
            &format!("{}: the media's grids", args.scene.display()),
            grids,
        )?;
        budget.commit(grids);
        budget.check(
            &format!("{}: the film", args.scene.display()),
            brume::grid::budget::film_bytes(scene.width, scene.height, !args.aov.is_empty()),
        )?;
        scene
    } else {
        let opts = brume::scene::LoadOptions {
            max_memory: args.max_memory,
            sanitize: args.sanitize,
        };
        let (scene, report) = brume::scene::load_with(&args.scene, &opts)?;
        for g in &report.grids {
            if g.sanitized.total() > 0 {
                eprintln!(
                    "note: grid `{}`: sanitised {} values to 0: {}",
                    g.name,
                    g.sanitized.total(),
                    g.sanitized.describe()
                );
            }
        }
        if !args.aov.is_empty() {
            // The film was budgeted without AOVs; add what they need.
            let extra = brume::grid::budget::film_bytes(scene.width, scene.height, true)
                - brume::grid::budget::film_bytes(scene.width, scene.height, false);
            let mut b = brume::grid::budget::MemoryBudget::new(report.budget_limit);
            b.commit(report.budget_used);
            b.check("the film's AOVs", extra)?;
        }
        scene
    };
    Ok(scene)
}

fn run_scene(args: RenderArgs, scene: Scene, inputs: Vec<brume::inputs::InputFile>) -> Result<()> {
    if let Some(t) = args.time_limit {
        anyhow::ensure!(
            t.is_finite() && t > 0.0,
            "--time-limit must be a positive number of seconds, got {t}"
        );
    }
    if let Some(e) = args.target_error {
        anyhow::ensure!(
            e.is_finite() && e > 0.0,
            "--target-error must be a positive number, got {e}"
        );
    }
    if let Some(0) = args.spp {
        anyhow::bail!("--spp must be ≥ 1");
    }
    if let Some(0) = args.threads {
        anyhow::bail!("--threads must be ≥ 1");
    }
    let output = args
        .output
        .clone()
        .or_else(|| scene.output.clone())
        .unwrap_or_else(|| PathBuf::from(format!("{}.exr", scene.name)));
    let preview = args.preview.clone().or_else(|| scene.preview.clone());
    for a in &args.aov {
        anyhow::ensure!(
            ["depth", "albedo", "transmittance"].contains(&a.as_str()),
            "--aov: unknown AOV `{a}` (expected depth, albedo, transmittance)"
        );
    }
    if !args.aov.is_empty() {
        anyhow::ensure!(
            matches!(scene.integrator, brume::integrator::Integrator::Path(_)),
            "--aov needs integrator type = \"path\""
        );
    }
    if args.samples.is_some() || args.part.is_some() {
        anyhow::ensure!(
            args.part.is_some(),
            "--samples renders a part of a frame: give --part OUT.brpart to write it"
        );
        for (set, flag) in [
            (args.adaptive, "--adaptive"),
            (args.resume, "--resume"),
            (args.checkpoint.is_some(), "--checkpoint"),
            (args.target_error.is_some(), "--target-error"),
            (args.output.is_some(), "-o"),
            (args.preview.is_some(), "--preview"),
        ] {
            anyhow::ensure!(
                !set,
                "--part cannot be combined with {flag} (a part holds a fixed sample range; \
                 `brume merge` writes the image)"
            );
        }
    }

    if let Some(c) = args.checkpoint {
        anyhow::ensure!(
            c.is_finite() && c >= 0.0,
            "--checkpoint must be a number of seconds ≥ 0, got {c}"
        );
    }
    let scene_hash = brume::inputs::scene_hash(&inputs, &settings(&args));
    let mut ckpt_name = output.clone().into_os_string();
    ckpt_name.push(".checkpoint");
    let ckpt_path = PathBuf::from(ckpt_name);
    let spp = args.spp.unwrap_or(scene.spp);
    let seed = args.seed.unwrap_or(scene.seed);
    let mut strata_spp = None;
    let resume = if args.resume {
        let (film, meta, lookups) = brume::film::read_checkpoint(&ckpt_path)
            .with_context(|| format!("--resume: reading {}", ckpt_path.display()))?;
        meta.check_version(&ckpt_path)?;
        if let Some(why) = brume::inputs::changed(&meta.inputs, &inputs) {
            anyhow::bail!(
                "{}: the checkpoint does not belong to this scene: {why}",
                ckpt_path.display()
            );
        }
        anyhow::ensure!(
            meta.scene_hash == scene_hash,
            "{}: the checkpoint was made with other options ({})",
            ckpt_path.display(),
            settings(&args)
        );
        anyhow::ensure!(
            meta.seed == seed,
            "{}: the checkpoint is for --seed {}, not --seed {seed}",
            ckpt_path.display(),
            meta.seed
        );
        anyhow::ensure!(
            meta.done <= spp,
            "{}: the checkpoint already holds {} spp, more than --spp {spp}",
            ckpt_path.display(),
            meta.done
        );
        anyhow::ensure!(
            meta.aovs != args.aov.is_empty(),
            "{}: the checkpoint was rendered {} AOVs: resume it {} --aov",
            ckpt_path.display(),
            if meta.aovs { "with" } else { "without" },
            if meta.aovs {
                "with the same"
            } else {
                "without"
            }
        );
        if spp != meta.strata_spp && !args.quiet {
            eprintln!(
                "note: continuing a {}-spp render to {spp} spp: the samples keep its {}-sample \
                 strata layout (a valid image, not bit-identical to a fresh --spp {spp} render)",
                meta.strata_spp, meta.strata_spp
            );
        }
        strata_spp = Some(meta.strata_spp);
        Some((film, meta.done, lookups))
    } else {
        None
    };
    let stop = Arc::new(AtomicBool::new(false));
    install_interrupt(stop.clone());
    let opts = RenderOptions {
        spp,
        seed,
        threads: args.threads,
        time_limit: args.time_limit,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        stop: Some(stop),
        target_error: args.target_error,
        // Resuming keeps checkpointing to the same file (every minute unless told otherwise).
        checkpoint: (args.checkpoint.is_some() || args.resume).then(|| ckpt_path.clone()),
        checkpoint_interval: args.checkpoint.unwrap_or(if args.resume {
            60.0
        } else {
            f64::INFINITY
        }),
        scene_hash,
        resume,
        aovs: !args.aov.is_empty(),
        adaptive: args.adaptive,
        samples: args.samples,
        strata_spp,
        inputs: inputs.clone(),
    };
    if let Some(part) = &args.part {
        return write_part(&args, &scene, &opts, inputs, part);
    }
    // A checkpoint that does not fit the render (size, adaptive or not) is refused by `render`.
    let out = match render(&scene, &opts) {
        Err(e) if args.resume => {
            return Err(
                anyhow::Error::new(e).context(format!("--resume from {}", ckpt_path.display()))
            )
        }
        r => r?,
    };
    let scene_file = args
        .scene
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let img = exr_image(
        &out.film,
        &args.aov,
        out.spp,
        opts.seed,
        out.seconds,
        scene_file,
    );
    write_exr(&img, &output).with_context(|| format!("writing {}", output.display()))?;
    finish_render(&args, &scene, &out, spp, &output, preview, &ckpt_path)
}

/// The EXR of a film: mean RGBA, the error layer, the AOVs named in `aovs`, and the header
/// attributes (`brume/spp` = `spp`). A merge of parts writes its image with this too.
pub fn exr_image(
    film: &brume::film::Film,
    aovs: &[String],
    spp: u32,
    seed: u64,
    seconds: f64,
    scene_file: String,
) -> ExrImage {
    let (w, h) = (film.width as usize, film.height as usize);
    let rgba = film.rgba_f32();
    let channel = |i: usize| rgba.iter().map(|p| p[i]).collect::<Vec<f32>>();
    let [se_r, se_g, se_b] = film.std_error_planes();
    let aov = film.aov_means();
    let mut aov_channels: Vec<(String, Vec<f32>)> = Vec::new();
    for a in aovs {
        match a.as_str() {
            "depth" => {
                aov_channels.push(("depth.Z".into(), aov.iter().map(|v| v.0 as f32).collect()))
            }
            "albedo" | "transmittance" => {
                for (k, c) in ["R", "G", "B"].iter().enumerate() {
                    let data = aov
                        .iter()
                        .map(|v| (if a == "albedo" { v.1 } else { v.2 })[k] as f32)
                        .collect();
                    aov_channels.push((format!("{a}.{c}"), data));
                }
            }
            _ => {}
        }
    }
    let err = film.error_summary();
    ExrImage {
        width: w,
        height: h,
        channels: vec![
            ("R".into(), channel(0)),
            ("G".into(), channel(1)),
            ("B".into(), channel(2)),
            ("A".into(), channel(3)),
            ("stderr.R".into(), se_r),
            ("stderr.G".into(), se_g),
            ("stderr.B".into(), se_b),
        ]
        .into_iter()
        .chain(aov_channels)
        .collect(),
        attributes: vec![
            ("brume/spp".into(), ExrMeta::Int(spp as i32)),
            ("brume/seed".into(), ExrMeta::Text(seed.to_string())),
            ("brume/render_seconds".into(), ExrMeta::Float(seconds)),
            (
                "brume/version".into(),
                ExrMeta::Text(env!("CARGO_PKG_VERSION").into()),
            ),
            ("brume/scene".into(), ExrMeta::Text(scene_file)),
            ("brume/rel_rmse".into(), ExrMeta::Float(err.rel_rmse)),
        ],
    }
}

/// Render a part of a frame (samples `opts.samples`, default all) and write its exact sums.
fn write_part(
    args: &RenderArgs,
    scene: &Scene,
    opts: &RenderOptions,
    inputs: Vec<brume::inputs::InputFile>,
    part: &std::path::Path,
) -> Result<()> {
    let out = render(scene, opts)?;
    let (a, b) = opts.samples.unwrap_or((0, opts.spp));
    let end = a + out.spp;
    let header = brume::film::FilmHeader {
        kind: brume::film::FileKind::Part,
        brume_version: env!("CARGO_PKG_VERSION").into(),
        width: scene.width,
        height: scene.height,
        window: [0, 0, scene.width, scene.height],
        seed: opts.seed,
        strata_spp: opts.spp,
        samples: [a, end],
        done: out.spp,
        scene_hash: opts.scene_hash,
        inputs,
        frame: args.frames,
        scene_file: args
            .scene
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        tone: Some(scene.tone),
        aov_layers: args.aov.clone(),
        seconds: out.seconds,
        total_samples: 0,
        aovs: opts.aovs,
        adaptive: false,
    };
    brume::film::write_film_file(part, &header, &out.film, None)
        .with_context(|| format!("writing {}", part.display()))?;
    if end < b {
        eprintln!(
            "warning: stopped early: {} holds samples {a}..{end}, not {a}..{b}",
            part.display()
        );
    }
    if out.nonfinite > 0 {
        eprintln!(
            "warning: {} samples were NaN or infinite and were discarded",
            out.nonfinite
        );
    }
    if !args.quiet {
        println!(
            "{}: {}×{}, samples {a}..{end} of {}, {:.2} s → {}",
            scene.name,
            scene.width,
            scene.height,
            opts.spp,
            out.seconds,
            part.display()
        );
    }
    Ok(())
}

fn finish_render(
    args: &RenderArgs,
    scene: &Scene,
    out: &brume::render::RenderOutput,
    spp: u32,
    output: &std::path::Path,
    preview: Option<PathBuf>,
    ckpt_path: &std::path::Path,
) -> Result<()> {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let err = out.film.error_summary();
    if out.spp >= spp && (args.checkpoint.is_some() || args.resume) {
        // The image is complete: the checkpoint has done its job.
        let _ = std::fs::remove_file(ckpt_path);
    }
    if let Some(p) = &preview {
        write_png(&out.film, &scene.tone, p).with_context(|| format!("writing {}", p.display()))?;
    }
    if out.nonfinite > 0 {
        eprintln!(
            "warning: {} samples were NaN or infinite and were discarded",
            out.nonfinite
        );
    }
    if out.stats.violations > 0 {
        eprintln!(
            "warning: density above the majorant at {} tentative collisions (worst σt/σmaj = {:.4}); \
             handled without bias, but the bound is wrong",
            out.stats.violations, out.stats.worst_violation
        );
    }
    for m in &scene.media {
        if let brume::medium::Medium::Grid(g) = m {
            if g.ranges_widened > 0 {
                eprintln!(
                    "warning: grid `{}`: {} majorant ranges were too narrow and were widened",
                    g.density.name(),
                    g.ranges_widened
                );
            }
        }
    }
    if matches!(
        scene.camera,
        brume::camera::Camera::RadianceMeter { .. } | brume::camera::Camera::IrradianceMeter { .. }
    ) {
        let (m, _) = out.film.mean(0, 0);
        let se = out.film.std_error(0, 0);
        let what = if matches!(scene.camera, brume::camera::Camera::IrradianceMeter { .. }) {
            "irradiance"
        } else {
            "radiance"
        };
        println!(
            "{what}: R {:.6} ± {:.6}  G {:.6} ± {:.6}  B {:.6} ± {:.6}  (± one standard error, {} samples)",
            m.x, se.x, m.y, se.y, m.z, se.z, out.spp
        );
    }
    if !args.quiet {
        let stopped = if out.interrupted {
            " (stopped early)"
        } else {
            ""
        };
        println!(
            "{}: {}×{}, {} spp{}, {:.2} s, {:.2} Msamples/s → {}{}",
            scene.name,
            w,
            h,
            out.spp,
            stopped,
            out.seconds,
            out.samples as f64 / out.seconds.max(1e-9) / 1e6,
            output.display(),
            preview
                .map(|p| format!(", {}", p.display()))
                .unwrap_or_default()
        );
        if err.rel_rmse.is_nan() {
            println!("  estimated relative RMSE: n/a (needs at least 2 spp)");
        } else {
            println!(
                "  estimated relative RMSE {:.4} over the image, {:.4} over the {} pixels that see a medium or surface{}",
                err.rel_rmse,
                err.rel_rmse_medium,
                err.medium_pixels,
                match args.target_error {
                    Some(t) if out.reached_target => format!(" (target {t} reached)"),
                    Some(t) => format!(" (target {t} not reached)"),
                    None => String::new(),
                }
            );
        }
        if out.stats.collisions > 0 {
            println!(
                "  {:.1} medium lookups per sample, {:.1} tentative collisions per sample, mean σt/σmaj {:.3}",
                out.stats.lookups as f64 / out.samples.max(1) as f64,
                out.stats.collisions as f64 / out.samples.max(1) as f64,
                out.stats.mean_tightness
            );
        }
    }
    Ok(())
}
