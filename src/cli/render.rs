//! `brume render SCENE.toml|SCENE.pbrt [--pbrt-lenient] [-o OUT.exr] [--spp N] [--seed N] [--threads N]
//! [--time-limit SECONDS] [--preview OUT.png] [--max-memory SIZE] [--sanitize] [--quiet]
//! [--frames LIST] [--skip-missing] [--skip-existing] [--set KEY=VALUE]... [--resolution WxH]
//! [--crop x0,y0,x1,y1]`

use anyhow::{Context, Result};
use brume::film::{write_exr_window, write_png, ExrImage, ExrMeta};
use brume::render::{render, RenderOptions};
use brume::scene::frames::{self, FrameSpec};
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
    /// Render a sequence: `1-240`, `1-240:2` (every second frame), `1,5,9-12`. Frame patterns in
    /// the scene's file paths (`####`, `%04d`, `$F4`, `{frame:04}`) take each frame's number;
    /// each frame is written to the output path's pattern (default `NAME.####.exr`).
    #[arg(long, value_name = "LIST")]
    pub frames: Option<String>,
    /// Skip frames whose inputs are missing (listed at the end) instead of stopping.
    #[arg(long)]
    pub skip_missing: bool,
    /// Skip frames whose output already exists (continue a stopped sequence).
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
    /// pixels equal the full render's bit for bit (uniform sampling).
    #[arg(long, value_name = "x0,y0,x1,y1")]
    pub crop: Option<String>,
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
    check_flags(&args)?;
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
        let scene = load_pbrt(&args)?;
        let output = args
            .output
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{}.exr", scene.name)));
        let hash = fnv(&std::fs::read(&args.scene).unwrap_or_default());
        let preview = args.preview.clone();
        render_frame(&args, &scene, &output, preview.as_deref(), hash, stop)?;
        return Ok(());
    }
    let mut template = brume::scene::SceneTemplate::load(&args.scene)?;
    for s in &args.set {
        template.set(s)?;
    }
    if let Some(r) = &args.resolution {
        let (w, h) = parse_resolution(r)?;
        template.set(&format!("film.resolution=[{w}, {h}]"))?;
    }
    let (name, scene_output, scene_preview) = template.outputs();
    let default_frames = template.default_frames()?;
    let sequence = args.frames.is_some() || default_frames.frames().len() > 1;
    let frames = match &args.frames {
        Some(f) => FrameSpec::parse(f)?.frames(),
        None if sequence => default_frames.frames(),
        None => vec![default_frames.frames()[0]],
    };
    // Output paths: with a sequence, one per frame (NAME.####.exr unless a pattern is given).
    let out_pattern = args
        .output
        .clone()
        .or(scene_output)
        .unwrap_or_else(|| PathBuf::from(format!("{name}.exr")));
    let preview_pattern = args.preview.clone().or(scene_preview);
    let per_frame = |p: &std::path::Path, frame: i64| -> PathBuf {
        let s = p.to_string_lossy();
        let s = if sequence {
            frames::sequence_output(&s)
        } else {
            s.into_owned()
        };
        PathBuf::from(frames::expand_pattern(&s, frame))
    };
    let opts = brume::scene::LoadOptions {
        max_memory: args.max_memory,
        sanitize: args.sanitize,
    };
    let mut cache = brume::scene::GridCache::default();
    let mut missing: Vec<(i64, Vec<PathBuf>)> = Vec::new();
    let mut existing: Vec<i64> = Vec::new();
    let mut rendered = 0usize;
    for &frame in &frames {
        let output = per_frame(&out_pattern, frame);
        if args.skip_existing && output.exists() {
            existing.push(frame);
            if !args.quiet {
                println!("frame {frame}: {} exists, skipped", output.display());
            }
            continue;
        }
        let absent = template.missing_inputs(frame);
        if args.skip_missing && !absent.is_empty() {
            if !args.quiet {
                for (key, p) in &absent {
                    println!(
                        "frame {frame}: skipped: {} (`{key}`) does not exist",
                        p.display()
                    );
                }
            }
            missing.push((frame, absent.into_iter().map(|(_, p)| p).collect()));
            continue;
        }
        let (scene, report) = template.build_at(frame, &opts, &mut cache)?;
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
        let preview = preview_pattern.as_deref().map(|p| per_frame(p, frame));
        let hash = fnv(template.text_at(frame, 0.0)?.as_bytes());
        let r = render_frame(
            &args,
            &scene,
            &output,
            preview.as_deref(),
            hash,
            stop.clone(),
        );
        let interrupted = if sequence {
            r.with_context(|| format!("frame {frame}"))?
        } else {
            r?
        };
        rendered += 1;
        if interrupted && sequence {
            eprintln!(
                "stopped at frame {frame}; rerun with --skip-existing to continue the sequence"
            );
            break;
        }
    }
    if sequence && !args.quiet {
        println!(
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

/// FNV-1a of the scene text (recorded in checkpoints).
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
    let px = px.map(|x| x as u32);
    brume::render::crop_window(Some(px), width, height).with_context(|| format!("--crop `{c}`"))
}

fn check_flags(args: &RenderArgs) -> Result<()> {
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
    for a in &args.aov {
        anyhow::ensure!(
            ["depth", "albedo", "transmittance"].contains(&a.as_str()),
            "--aov: unknown AOV `{a}` (expected depth, albedo, transmittance)"
        );
    }
    if let Some(c) = args.checkpoint {
        anyhow::ensure!(
            c.is_finite() && c >= 0.0,
            "--checkpoint must be a number of seconds ≥ 0, got {c}"
        );
    }
    Ok(())
}

fn load_pbrt(args: &RenderArgs) -> Result<Scene> {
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
    Ok(scene)
}

/// Render one frame of `scene` to `output` (and `preview`); returns whether it stopped early.
fn render_frame(
    args: &RenderArgs,
    scene: &Scene,
    output: &std::path::Path,
    preview: Option<&std::path::Path>,
    scene_hash: u64,
    stop: Arc<AtomicBool>,
) -> Result<bool> {
    let output = output.to_path_buf();
    let preview = preview.map(|p| p.to_path_buf());
    if !args.aov.is_empty() {
        anyhow::ensure!(
            matches!(scene.integrator, brume::integrator::Integrator::Path(_)),
            "--aov needs integrator type = \"path\""
        );
        anyhow::ensure!(
            !args.resume,
            "--aov cannot be combined with --resume (checkpoints hold no AOVs)"
        );
    }
    let crop = match &args.crop {
        Some(c) => Some(parse_crop(c, scene.width, scene.height)?),
        None => None,
    };
    let mut ckpt_name = output.clone().into_os_string();
    ckpt_name.push(".checkpoint");
    let ckpt_path = PathBuf::from(ckpt_name);
    let spp = args.spp.unwrap_or(scene.spp);
    let seed = args.seed.unwrap_or(scene.seed);
    let resume = if args.resume {
        let (film, meta, lookups) = brume::film::read_checkpoint(&ckpt_path)
            .with_context(|| format!("--resume: reading {}", ckpt_path.display()))?;
        anyhow::ensure!(
            meta.scene_hash == scene_hash,
            "{}: the checkpoint was made from a different scene file",
            ckpt_path.display()
        );
        anyhow::ensure!(
            meta.total_spp == spp && meta.seed == seed,
            "{}: the checkpoint is for --spp {} --seed {}, not --spp {spp} --seed {seed}",
            ckpt_path.display(),
            meta.total_spp,
            meta.seed
        );
        Some((film, meta.done, lookups))
    } else {
        None
    };
    let opts = RenderOptions {
        spp,
        seed,
        threads: args.threads,
        time_limit: args.time_limit,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        stop: Some(stop),
        target_error: args.target_error,
        checkpoint: args.checkpoint.map(|_| ckpt_path.clone()),
        checkpoint_interval: args.checkpoint.unwrap_or(f64::INFINITY),
        scene_hash,
        resume,
        aovs: !args.aov.is_empty(),
        adaptive: args.adaptive,
        crop,
    };
    // A checkpoint that does not fit the render (size, adaptive or not) is refused by `render`.
    let out = match render(scene, &opts) {
        Err(e) if args.resume => {
            return Err(
                anyhow::Error::new(e).context(format!("--resume from {}", ckpt_path.display()))
            )
        }
        r => r?,
    };
    let (w, h) = (out.film.width as usize, out.film.height as usize);
    let rgba = out.film.rgba_f32();
    let channel = |i: usize| rgba.iter().map(|p| p[i]).collect::<Vec<f32>>();
    let [se_r, se_g, se_b] = out.film.std_error_planes();
    let aov = out.film.aov_means();
    let mut aov_channels: Vec<(String, Vec<f32>)> = Vec::new();
    for a in &args.aov {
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
    let err = out.film.error_summary();
    let scene_file = args
        .scene
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let img = ExrImage {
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
            ("brume/spp".into(), ExrMeta::Int(out.spp as i32)),
            ("brume/seed".into(), ExrMeta::Text(opts.seed.to_string())),
            ("brume/render_seconds".into(), ExrMeta::Float(out.seconds)),
            (
                "brume/version".into(),
                ExrMeta::Text(env!("CARGO_PKG_VERSION").into()),
            ),
            ("brume/scene".into(), ExrMeta::Text(scene_file)),
            ("brume/rel_rmse".into(), ExrMeta::Float(err.rel_rmse)),
            ("brume/frame".into(), ExrMeta::Int(scene.frame as i32)),
        ],
    };
    let window = crop.map(|c| brume::film::ExrWindow {
        origin: (c[0] as i32, c[1] as i32),
        display: (scene.width as usize, scene.height as usize),
    });
    write_exr_window(&img, window, &output)
        .with_context(|| format!("writing {}", output.display()))?;
    if out.spp >= spp && (args.checkpoint.is_some() || args.resume) {
        // The image is complete: the checkpoint has done its job.
        let _ = std::fs::remove_file(&ckpt_path);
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
    Ok(out.interrupted)
}
