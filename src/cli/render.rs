//! `brume render SCENE.toml|SCENE.pbrt [--pbrt-lenient] [-o OUT.exr] [--spp N] [--seed N] [--threads N]
//! [--time-limit SECONDS] [--preview OUT.png] [--max-memory SIZE] [--sanitize] [--quiet]
//! [--frames LIST] [--skip-missing] [--skip-existing] [--set KEY=VALUE]... [--resolution WxH]
//! [--crop x0,y0,x1,y1] [--samples A..B --part OUT.brpart]`

use anyhow::{Context, Result};
use brume::film::{write_exr_window, write_png, ExrImage, ExrMeta};
use brume::render::{render, RenderOptions};
use brume::scene::frames::{self, FrameSpec};
use brume::scene::{Scene, SceneTemplate};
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
    /// Stop before this many seconds have passed: at a pass boundary when the next pass would
    /// not fit, else within one tile (that unfinished pass is discarded). The EXR header records
    /// the spp reached (and `brume/complete` = 0). In a sequence, each frame has its own limit.
    /// Path-guiding training counts: stopped during it, the image has no samples.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Also write a tone-mapped PNG preview here (overrides `render.preview`).
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// Render until the estimated relative RMSE over the pixels that see a medium or surface is
    /// at most E (e.g. 0.01), or until --spp / --time-limit, whichever comes first. Without
    /// --spp there is no sample cap (the scene's spp is not used).
    #[arg(long, value_name = "E")]
    pub target_error: Option<f64>,
    /// Every SECONDS, write the accumulated state to OUT.exr.checkpoint (atomically, at a pass
    /// boundary); it is also written when the render stops or completes (and kept, so a
    /// finished render can be continued with `--resume --spp N`).
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint: Option<f64>,
    /// Continue from OUT.exr.checkpoint (and keep checkpointing to it): the result is
    /// bit-identical to an uninterrupted render with the same scene, --spp and --seed; a higher
    /// --spp continues it to more samples.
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
    /// Render a sequence: `1-240`, `1-240:2` (every second frame), `1,5,9-12`. Frame patterns in
    /// the scene's file paths (`####`, `%04d`, `$F4`, `{frame:04}`) take each frame's number;
    /// each frame is written to the output path's pattern (default `NAME.####.exr`). With
    /// --part: exactly one frame, recorded in the part file.
    #[arg(long, value_name = "LIST")]
    pub frames: Option<String>,
    /// Skip frames whose inputs are missing (listed at the end) instead of stopping.
    #[arg(long)]
    pub skip_missing: bool,
    /// Skip frames whose output already exists (continue a stopped sequence), except a frame
    /// that was stopped early (its EXR's `brume/complete` is 0: Ctrl-C or --time-limit), which
    /// is rendered again.
    #[arg(long)]
    pub skip_existing: bool,
    /// Override a scene value: `--set camera.fov=30`, `--set light[0].direction=[0,-1,0]`,
    /// `--set integrator.type=path` (repeatable; checked like the file's own values).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Image size `WxH` (same as `--set film.resolution=[W,H]`).
    #[arg(long, value_name = "WxH")]
    pub resolution: Option<String>,
    /// Render only the window `x0,y0,x1,y1`: pixels (x1, y1 exclusive), or fractions of the
    /// image when every number is ≤ 1. The EXR's data window places it in the full frame; its
    /// pixels equal the full render's bit for bit (uniform sampling). With --part: a tile of
    /// the frame, which `brume merge` places by its window.
    #[arg(long, value_name = "x0,y0,x1,y1")]
    pub crop: Option<String>,
}

/// What one frame of a render writes, and what identifies it.
struct Shot {
    /// The frame number when a frame was asked for (`--frames`, a sequence); `None` otherwise.
    frame: Option<i64>,
    output: PathBuf,
    preview: Option<PathBuf>,
    /// A hash of the frame's scene document (after `--set`, `[[animate]]` and frame patterns),
    /// part of the render's identity beside its input files.
    document: u64,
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

/// The checkpoint interval when resuming without --checkpoint.
const RESUME_CHECKPOINT_SECONDS: f64 = 300.0;

fn parse_max_memory(s: &str) -> std::result::Result<u64, String> {
    brume::grid::budget::parse_size(s)
}

/// Install a Ctrl-C handler that sets `flag` (first press) and exits (second press).
fn install_interrupt(flag: Arc<AtomicBool>) {
    let presses = AtomicU32::new(0);
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) == 0 {
            eprintln!("\ninterrupted: stopping within a tile, discarding the unfinished pass and writing the image (press again to abort)");
            flag.store(true, Ordering::SeqCst);
        } else {
            std::process::exit(130);
        }
    });
}

pub fn run(args: RenderArgs) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    install_interrupt(stop.clone());
    let is_pbrt = args
        .scene
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pbrt"));
    if is_pbrt {
        anyhow::ensure!(
            args.frames.is_none() && args.set.is_empty() && args.resolution.is_none(),
            "--frames, --set and --resolution apply to brume TOML scenes, not pbrt-v4 files"
        );
        let (loaded, files) = brume::input::record(|| load_pbrt(&args));
        let (scene, budget) = loaded?;
        let inputs = brume::input::hash_files(&files).context("hashing the scene's input files")?;
        let output = args
            .output
            .clone()
            .or_else(|| scene.output.clone())
            .unwrap_or_else(|| PathBuf::from(format!("{}.exr", scene.name)));
        // With -o, the scene's preview is written only when --preview asks for one.
        let preview = match (&args.preview, &args.output) {
            (Some(p), _) => Some(p.clone()),
            (None, Some(_)) => None,
            (None, None) => scene.preview.clone(),
        };
        let shot = Shot {
            frame: None,
            output,
            preview,
            document: 0,
        };
        run_scene(&args, scene, budget, inputs, shot, stop)?;
        return Ok(());
    }
    let (template, scene_files) = brume::input::record(|| -> Result<SceneTemplate> {
        let mut template = SceneTemplate::load(&args.scene)?;
        for s in &args.set {
            template.set(s)?;
        }
        if let Some(r) = &args.resolution {
            let (w, h) = parse_resolution(r)?;
            template.set(&format!("film.resolution=[{w}, {h}]"))?;
        }
        Ok(template)
    });
    let template = template?;
    let (name, scene_output, scene_preview) = template.outputs();
    let default_frames = template.default_frames()?;
    let sequence = args.frames.is_some() || default_frames.frames().len() > 1;
    let frames = match &args.frames {
        Some(f) => FrameSpec::parse(f)?.frames(),
        None if sequence => default_frames.frames(),
        None => vec![default_frames.frames()[0]],
    };
    if args.part.is_some() {
        anyhow::ensure!(
            frames.len() == 1,
            "--part holds one frame: give --frames F (one frame), not {} frames",
            frames.len()
        );
    }
    // Output paths: with several frames, one per frame (NAME.####.exr unless a pattern is
    // given); frame patterns in a path take the frame's number.
    let out_pattern = args
        .output
        .clone()
        .or(scene_output)
        .unwrap_or_else(|| PathBuf::from(format!("{name}.exr")));
    // With -o, the scene's preview is written only when --preview asks for one.
    let preview_pattern = match (&args.preview, &args.output) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(_)) => None,
        (None, None) => scene_preview,
    };
    let per_frame = |p: &std::path::Path, frame: i64| -> Result<PathBuf> {
        let s = p.to_string_lossy();
        // One frame (`--frames F`, a farm task) is written to the path as given.
        let s = if frames.len() > 1 {
            frames::sequence_output(&s)
        } else {
            s.into_owned()
        };
        Ok(PathBuf::from(frames::expand_pattern(&s, frame)?))
    };
    let opts = brume::scene::LoadOptions {
        max_memory: args.max_memory,
        sanitize: args.sanitize,
    };
    let mut cache = brume::scene::GridCache::default();
    let mut missing: Vec<(i64, Vec<PathBuf>)> = Vec::new();
    let mut existing: Vec<i64> = Vec::new();
    let mut rendered = 0usize;
    // Frames the time limit cut (each frame has its own --time-limit).
    let mut cut: Vec<i64> = Vec::new();
    for &frame in &frames {
        let output = per_frame(&out_pattern, frame)?;
        if args.skip_existing && output.exists() {
            // A frame cut by Ctrl-C or --time-limit (`brume/complete` = 0) is rendered again.
            match finished(&output) {
                Ok(()) => {
                    existing.push(frame);
                    if !args.quiet {
                        outln!("frame {frame}: {} exists, skipped", output.display());
                    }
                    continue;
                }
                Err(why) => {
                    if !args.quiet {
                        outln!(
                            "frame {frame}: {} exists but {why}: rendering it again",
                            output.display()
                        );
                    }
                }
            }
        }
        let absent = template.missing_inputs(frame);
        if args.skip_missing && !absent.is_empty() {
            if !args.quiet {
                for (key, p) in &absent {
                    outln!(
                        "frame {frame}: skipped: {} (`{key}`) does not exist",
                        p.display()
                    );
                }
            }
            missing.push((frame, absent.into_iter().map(|(_, p)| p).collect()));
            continue;
        }
        let r = (|| -> Result<bool> {
            let (built, files) =
                brume::input::record(|| template.build_at(frame, &opts, &mut cache));
            let (scene, report) = built?;
            let budget = toml_budget(&args, &scene, &report)?;
            let mut all = scene_files.clone();
            all.extend(files.into_iter().filter(|f| !scene_files.contains(f)));
            let inputs =
                brume::input::hash_files(&all).context("hashing the scene's input files")?;
            let text = template.text_at(frame, 0.0)?;
            let shot = Shot {
                frame: (sequence || args.frames.is_some()).then_some(frame),
                output,
                preview: preview_pattern
                    .as_deref()
                    .map(|p| per_frame(p, frame))
                    .transpose()?,
                document: fnv(text.as_bytes()),
            };
            run_scene(&args, scene, budget, inputs, shot, stop.clone())
        })();
        let interrupted = if sequence {
            r.with_context(|| format!("frame {frame}"))?
        } else {
            r?
        };
        rendered += 1;
        // A stop (Ctrl-C) ends the sequence; the time limit ends only the frame.
        if interrupted && sequence && stop.load(Ordering::SeqCst) {
            eprintln!(
                "stopped at frame {frame}; rerun with --skip-existing to continue the sequence \
                 (it renders frame {frame} again)"
            );
            break;
        }
        if interrupted {
            cut.push(frame);
        }
    }
    if sequence && !cut.is_empty() {
        let list: Vec<String> = cut.iter().map(|f| f.to_string()).collect();
        eprintln!(
            "note: --time-limit stopped {} of the frames early (each frame has its own limit; \
             written with the samples reached, brume/complete = 0): {}",
            cut.len(),
            list.join(", ")
        );
    }
    if sequence && !args.quiet {
        outln!(
            "{rendered} of {} frames rendered{}{}",
            frames.len(),
            if existing.is_empty() {
                String::new()
            } else {
                format!(", {} already written", existing.len())
            },
            if missing.is_empty() {
                String::new()
            } else {
                format!(", {} skipped for missing inputs", missing.len())
            }
        );
    }
    if !missing.is_empty() {
        eprintln!("skipped frames (missing inputs):");
        for (f, paths) in &missing {
            let list: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            eprintln!("  {f}: {}", list.join(", "));
        }
    }
    Ok(())
}

/// For `--skip-existing`: `Err(why)` when the output at `path` is a brume EXR that was stopped
/// early (its `brume/complete` is 0: Ctrl-C or `--time-limit`), to be rendered again; `Ok` for
/// any other existing file (a finished frame, or a file brume cannot tell about), skipped.
fn finished(path: &std::path::Path) -> std::result::Result<(), String> {
    let Ok(attrs) = brume::film::read_exr_attributes(path) else {
        return Ok(());
    };
    match attrs.iter().find(|(k, _)| k == "brume/complete") {
        Some((_, ExrMeta::Int(0))) => Err(format!(
            "is unfinished (stopped early at {} spp)",
            match attrs.iter().find(|(k, _)| k == "brume/spp") {
                Some((_, ExrMeta::Int(n))) => n.to_string(),
                _ => "?".into(),
            }
        )),
        _ => Ok(()),
    }
}

/// FNV-1a of `bytes` (the frame's scene document, part of the scene hash).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `WxH`, e.g. `640x480`.
fn parse_resolution(r: &str) -> Result<(u32, u32)> {
    let bad = || anyhow::anyhow!("--resolution `{r}`: expected WIDTHxHEIGHT, e.g. 640x480");
    let (w, h) = r.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    anyhow::ensure!(
        w > 0 && h > 0,
        "--resolution `{r}`: width and height must be ≥ 1"
    );
    Ok((w, h))
}

/// `--crop x0,y0,x1,y1`: pixels (x1, y1 exclusive), or fractions of the image when every number
/// is at most 1 (pbrt's `--cropwindow`: pixels ⌈x0·W⌉ .. ⌈x1·W⌉).
fn parse_crop(c: &str, width: u32, height: u32) -> Result<[u32; 4]> {
    let v: Vec<f64> = c
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--crop `{c}`: expected four numbers x0,y0,x1,y1"))?;
    anyhow::ensure!(
        v.len() == 4 && v.iter().all(|x| x.is_finite() && *x >= 0.0),
        "--crop `{c}`: expected four numbers ≥ 0: x0,y0,x1,y1"
    );
    let px = if v.iter().all(|&x| x <= 1.0) {
        let (w, h) = (width as f64, height as f64);
        [
            (v[0] * w).ceil(),
            (v[1] * h).ceil(),
            (v[2] * w).ceil(),
            (v[3] * h).ceil(),
        ]
    } else {
        anyhow::ensure!(
            v.iter().all(|x| x.fract() == 0.0),
            "--crop `{c}`: pixel bounds must be whole numbers (or give fractions, all ≤ 1)"
        );
        [v[0], v[1], v[2], v[3]]
    };
    let px = px.map(|x| x.min(u32::MAX as f64) as u32);
    brume::render::crop_window(Some(px), width, height).with_context(|| format!("--crop `{c}`"))
}

/// The image-changing options besides spp and seed, for the scene hash.
fn settings(args: &RenderArgs) -> String {
    format!(
        "sanitize={} pbrt_lenient={}",
        args.sanitize, args.pbrt_lenient
    )
}

fn load_pbrt(args: &RenderArgs) -> Result<(Scene, brume::grid::budget::MemoryBudget)> {
    // A pbrt-v4 file holds its grids inline, so its text bounds what parsing allocates:
    // check the text first, then the built grids and the film, against one budget.
    let mut budget = args.max_memory.map_or_else(
        brume::grid::budget::MemoryBudget::system_default,
        brume::grid::budget::MemoryBudget::new,
    );
    // Parsing holds tokens and parameter lists (about 60 bytes per byte of text): the file
    // and every file it includes are checked against the budget before each is read.
    let loaded = brume::scene::pbrt::load_within(&args.scene, args.pbrt_lenient, Some(&budget))?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let scene = loaded.scene;
    let grids = brume::scene::data_bytes(&scene) as u64;
    budget.check(
        &format!("{}: the media's grids", args.scene.display()),
        grids,
    )?;
    budget.commit(grids);
    let film = brume::grid::budget::film_bytes(scene.width, scene.height, !args.aov.is_empty());
    budget.check(&format!("{}: the film", args.scene.display()), film)?;
    budget.commit(film);
    Ok((scene, budget))
}

/// The warnings of a TOML scene's build, and the memory budget it leaves (with the AOVs' film).
fn toml_budget(
    args: &RenderArgs,
    scene: &Scene,
    report: &brume::scene::LoadReport,
) -> Result<brume::grid::budget::MemoryBudget> {
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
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
    let mut b = brume::grid::budget::MemoryBudget::new(report.budget_limit);
    b.commit(report.budget_used);
    if !args.aov.is_empty() {
        // The film was budgeted without AOVs; add what they need.
        let extra = brume::grid::budget::film_bytes(scene.width, scene.height, true)
            - brume::grid::budget::film_bytes(scene.width, scene.height, false);
        b.check("the film's AOVs", extra)?;
        b.commit(extra);
    }
    Ok(b)
}

/// Render one frame; returns whether it stopped early.
fn run_scene(
    args: &RenderArgs,
    scene: Scene,
    budget: brume::grid::budget::MemoryBudget,
    inputs: Vec<brume::input::InputFile>,
    shot: Shot,
    stop: Arc<AtomicBool>,
) -> Result<bool> {
    for m in &scene.media {
        if let brume::medium::Medium::Grid(g) = m {
            if let Some(l) = g.loose {
                eprintln!(
                    "warning: grid `{}`: the majorant is loose in {} bricks even at 2-voxel cells \
                     (worst: the brick at index {:?}, up to {:.3e} null collisions per crossing): \
                     {}",
                    g.density.name(),
                    l.count,
                    l.worst_brick.to_array(),
                    l.worst,
                    if g.motion.is_some() {
                        format!(
                            "the medium moves, so tracking will be slow there, and walks beyond \
                             {} tentative collisions are cut",
                            brume::tracking::MAX_TENTATIVE
                        )
                    } else {
                        "rays there are bounded voxel by voxel from the field (slower there)"
                            .to_string()
                    }
                );
            }
        }
    }
    // Checkpoints (written with --checkpoint, and when resuming) hold a serialised copy of the
    // film's sums while they are written or read.
    let checkpointing = args.checkpoint.is_some() || args.resume;
    if checkpointing {
        budget.check(
            "the checkpoint buffer",
            brume::grid::budget::checkpoint_bytes(scene.width, scene.height),
        )?;
    }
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
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = args.threads.map(|t| {
        if t > cores {
            eprintln!(
                "note: --threads {t}: using {cores}, the cores available (more cannot go faster; \
                 the image does not depend on it)"
            );
        }
        t.min(cores)
    });
    let Shot {
        frame,
        output,
        preview,
        document,
    } = shot;
    let crop = match &args.crop {
        Some(c) => Some(parse_crop(c, scene.width, scene.height)?),
        None => None,
    };
    {
        // A part is the only file a part render writes; the inputs are what this frame read.
        let mut outs: Vec<(&str, &std::path::Path, &str)> = match &args.part {
            Some(part) => vec![("--part", part, "brpart")],
            None => vec![("the output", &output, "exr")],
        };
        if let (Some(p), None) = (&preview, &args.part) {
            outs.push(("the preview", p, "png"));
        }
        let read: Vec<PathBuf> = inputs.iter().map(|i| PathBuf::from(&i.path)).collect();
        super::outputs::check(&args.scene, &read, &outs)?;
    }
    for a in &args.aov {
        anyhow::ensure!(
            brume::film::layers::AOV_NAMES.contains(&a.as_str()),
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
            (args.skip_existing, "--skip-existing"),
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
    let scene_hash = brume::input::scene_hash(
        &inputs,
        &format!("{} document={document:016x}", settings(args)),
    );
    let mut ckpt_name = output.clone().into_os_string();
    ckpt_name.push(".checkpoint");
    let ckpt_path = PathBuf::from(ckpt_name);
    // With --target-error, the sample count is a cap only when the user gives one: the scene's
    // default spp is not a target's limit (--time-limit and Ctrl-C still are).
    let spp = match (args.spp, args.target_error) {
        (Some(n), _) => n,
        (None, Some(_)) => u32::MAX,
        (None, None) => scene.spp,
    };
    let seed = args.seed.unwrap_or(scene.seed);
    let mut strata_spp = None;
    let resume = if args.resume {
        let (film, meta, lookups) = brume::film::read_checkpoint(&ckpt_path)
            .with_context(|| format!("--resume: reading {}", ckpt_path.display()))?;
        meta.check_version(&ckpt_path)?;
        meta.check_build(&ckpt_path)?;
        // The pixels it holds: the same crop window of a frame of the same size.
        let window = brume::render::crop_window(crop, scene.width, scene.height)?;
        let frame_size = [scene.width, scene.height];
        if meta.window != window || meta.frame() != frame_size {
            let show = |w: [u32; 4], f: [u32; 2]| {
                format!(
                    "{},{}..{},{} of a {}×{} frame",
                    w[0], w[1], w[2], w[3], f[0], f[1]
                )
            };
            anyhow::bail!(
                "{}: the checkpoint holds pixels {}, but this render is of pixels {}: resume it \
                 with the same --crop and resolution",
                ckpt_path.display(),
                show(meta.window, meta.frame()),
                show(window, frame_size)
            );
        }
        if let Some(why) = brume::input::changed(&meta.inputs, &inputs) {
            anyhow::bail!(
                "{}: the checkpoint does not belong to this scene: {why}",
                ckpt_path.display()
            );
        }
        anyhow::ensure!(
            meta.scene_hash == scene_hash,
            "{}: the checkpoint was made with other options ({})",
            ckpt_path.display(),
            settings(args)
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
    let opts = RenderOptions {
        spp,
        seed,
        threads,
        time_limit: args.time_limit,
        progress: (!args.quiet && std::io::stderr().is_terminal()).then(super::progress::bar),
        stop: Some(stop),
        target_error: args.target_error,
        // Resuming keeps checkpointing to the same file (when stopped again, and every
        // RESUME_CHECKPOINT_SECONDS unless --checkpoint says otherwise).
        checkpoint: checkpointing.then(|| ckpt_path.clone()),
        checkpoint_interval: args.checkpoint.unwrap_or(if args.resume {
            RESUME_CHECKPOINT_SECONDS
        } else {
            f64::INFINITY
        }),
        scene_hash,
        resume,
        aovs: !args.aov.is_empty(),
        adaptive: args.adaptive,
        crop,
        progress_spp: None,
        samples: args.samples,
        strata_spp,
        inputs: inputs.clone(),
    };
    if let Some(part) = &args.part {
        return write_part(args, &scene, &opts, inputs, part, frame);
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
    let mut img = exr_image(
        &out.film,
        &args.aov,
        out.spp,
        opts.seed,
        out.seconds,
        scene_file,
    );
    // The frame number, when a frame was asked for (a merge of its parts writes the same).
    if let Some(f) = frame {
        let f = i32::try_from(f).with_context(|| {
            format!("frame {f}: outside the 32-bit frame numbers the EXR records")
        })?;
        img.attributes.push(("brume/frame".into(), ExrMeta::Int(f)));
    }
    // Whether the render took every sample it was asked for (or reached --target-error):
    // `--skip-existing` skips only complete frames.
    img.attributes.push((
        "brume/complete".into(),
        ExrMeta::Int(i32::from(!out.interrupted)),
    ));
    img.attributes.push((
        "brume/build".into(),
        ExrMeta::Text(brume::film::filmfile::describe_build(
            brume::film::filmfile::BUILD_ID,
            brume::film::filmfile::BUILD_COMMIT,
        )),
    ));
    // A crop is written with the EXR data window that places it in the full frame.
    let window = crop.map(|c| brume::film::ExrWindow {
        origin: (c[0] as i32, c[1] as i32),
        display: (scene.width as usize, scene.height as usize),
    });
    write_exr_window(&img, window, &output)
        .with_context(|| format!("writing {}", output.display()))?;
    finish_render(args, &scene, &out, spp, &output, preview, &ckpt_path)?;
    Ok(out.interrupted)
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
    let meta = brume::film::layers::ImageMeta {
        spp,
        seed,
        seconds,
        scene: scene_file,
    };
    brume::film::layers::to_exr(film, aovs, &meta)
}

/// Render a part of a frame (samples `opts.samples`, default all) and write its exact sums.
fn write_part(
    args: &RenderArgs,
    scene: &Scene,
    opts: &RenderOptions,
    inputs: Vec<brume::input::InputFile>,
    part: &std::path::Path,
    frame: Option<i64>,
) -> Result<bool> {
    let out = render(scene, opts)?;
    let (a, b) = opts.samples.unwrap_or((0, opts.spp));
    let end = a + out.spp;
    let header = brume::film::FilmHeader {
        kind: brume::film::FileKind::Part,
        brume_version: env!("CARGO_PKG_VERSION").into(),
        build_id: brume::film::filmfile::BUILD_ID.into(),
        build_commit: brume::film::filmfile::BUILD_COMMIT.into(),
        width: scene.width,
        height: scene.height,
        // A crop's part is a tile of the frame: `brume merge` places it by its window.
        window: brume::render::crop_window(opts.crop, scene.width, scene.height)?,
        frame_size: Some([scene.width, scene.height]),
        seed: opts.seed,
        strata_spp: opts.spp,
        samples: [a, end],
        done: out.spp,
        scene_hash: opts.scene_hash,
        inputs,
        frame,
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
            "{}: {}×{}{}, samples {a}..{end} of {}, {:.2} s → {}",
            scene.name,
            scene.width,
            scene.height,
            opts.crop
                .map(|c| format!(" (crop {},{},{},{})", c[0], c[1], c[2], c[3]))
                .unwrap_or_default(),
            opts.spp,
            out.seconds,
            part.display()
        );
    }
    Ok(out.interrupted)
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
    let checkpointing = args.checkpoint.is_some() || args.resume;
    let (w, h) = (out.film.width as usize, out.film.height as usize);
    let err = out.film.error_summary();
    if out.spp >= spp && checkpointing && !args.quiet {
        // The image is complete; its checkpoint is kept so it can be continued.
        eprintln!(
            "note: {} kept: `--resume --spp N` continues this render to N spp; delete it when done",
            ckpt_path.display()
        );
    }
    if let Some(p) = &preview {
        write_png(&out.film, &scene.tone, p).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(paths) = out.guide_cut {
        eprintln!(
            "warning: stopped while training the path guide ({paths} of {} training paths): no \
             pass was rendered, the image has {} spp",
            brume::guide::TRAINING_PATHS,
            out.spp
        );
    } else if out.interrupted && out.spp == 0 {
        eprintln!(
            "warning: stopped during the first pass, which was discarded: the image has no samples"
        );
    }
    // The film's exact sums hold magnitudes up to ~7e19 (far below f32's 3.4e38): beyond that a
    // sum saturates at the edge of the range (counted), so the image is finite but clamped there.
    if out.film.saturated() > 0 {
        eprintln!(
            "warning: {} sums saturated the film's range (radiance beyond ~7e19): those pixels are \
             clamped in {}; scale the emission or lights down",
            out.film.saturated(),
            output.display()
        );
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
    if out.stats.cut_walks > 0 {
        eprintln!(
            "warning: {} free flights or transmittance estimates were cut at {} tentative collisions \
             and ended as if absorbed (the image is darker there): the majorant is far too loose \
             for the distance (see the build warnings)",
            out.stats.cut_walks,
            brume::tracking::MAX_TENTATIVE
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
        outln!(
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
        outln!(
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
            outln!("  estimated relative RMSE: n/a (needs at least 2 spp)");
        } else {
            outln!(
                "  estimated relative RMSE {:.4} over the image, {:.4} over the {} pixels that see a medium or surface{}",
                err.rel_rmse,
                err.rel_rmse_medium,
                err.medium_pixels,
                match args.target_error {
                    Some(t) if out.reached_target && err.medium_pixels > 0 => {
                        format!(" (target {t} reached over those pixels)")
                    }
                    Some(t) if out.reached_target => format!(" (target {t} reached)"),
                    Some(t) if err.medium_pixels > 0 => {
                        format!(" (target {t} not reached over those pixels)")
                    }
                    Some(t) => format!(" (target {t} not reached)"),
                    None => String::new(),
                }
            );
        }
        if out.stats.collisions > 0 {
            outln!(
                "  {:.1} medium lookups per sample, {:.1} tentative collisions per sample, mean σt/σmaj {:.3} (free flights)",
                out.stats.lookups as f64 / out.samples.max(1) as f64,
                out.stats.collisions as f64 / out.samples.max(1) as f64,
                out.stats.mean_tightness
            );
        }
    }
    Ok(())
}
