//! The benchmark report: figures (error against time per study and scene, scaling) and the
//! Markdown text with its tables.

use super::plot::{log_log, Line, Plot};
use super::scaling::ScalingRow;
use super::sweep::{fit_loglog, Series};
use super::{BenchOptions, BenchRun, SceneResult, Study};
use brume::Result;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const PLOT_SIZE: (u32, u32) = (720, 480);

/// `x` with three significant digits (plain notation between 0.001 and 10⁶).
pub fn sig(x: f64) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

fn plot_name(scene: &str, study: Study) -> String {
    format!("{scene}-{}.png", study.name())
}

const STUDIES: [Study; 6] = [
    Study::Estimator,
    Study::Majorant,
    Study::Storage,
    Study::Step,
    Study::Guiding,
    Study::Adaptive,
];

/// Draw every figure of the report into `dir`; the files written.
pub fn figures(run: &BenchRun, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for s in &run.scenes {
        for study in STUDIES {
            let lines: Vec<Line> = s
                .study(study)
                .map(|series| Line {
                    label: series.label.clone(),
                    points: series
                        .points
                        .iter()
                        .map(|p| (p.seconds, p.rel_rmse))
                        .collect(),
                })
                .collect();
            if lines.is_empty() {
                continue;
            }
            let path = dir.join(plot_name(&s.name, study));
            let title = format!("{}: {} (error against time)", s.name, study.name());
            log_log(
                &path,
                &Plot {
                    title: &title,
                    x_desc: "render seconds",
                    y_desc: "relative RMSE",
                    lines: &lines,
                },
                PLOT_SIZE,
            )?;
            out.push(path);
        }
    }
    for (study, file, x_desc) in [
        (
            "grid resolution",
            "scaling-grid.png",
            "voxels (resolution³)",
        ),
        ("image size", "scaling-image.png", "pixels"),
    ] {
        let rows: Vec<&ScalingRow> = run.scaling.iter().filter(|r| r.study == study).collect();
        if rows.is_empty() {
            continue;
        }
        let mut lines = vec![
            Line {
                label: "render seconds".into(),
                points: rows
                    .iter()
                    .map(|r| (r.x, r.result.render_seconds))
                    .collect(),
            },
            Line {
                label: "grid + majorant MB".into(),
                points: rows
                    .iter()
                    .map(|r| (r.x, r.result.data_bytes as f64 / 1e6))
                    .collect(),
            },
        ];
        if study == "grid resolution" {
            lines.insert(
                0,
                Line {
                    label: "build seconds".into(),
                    points: rows.iter().map(|r| (r.x, r.result.build_seconds)).collect(),
                },
            );
        }
        if rows.iter().all(|r| r.result.peak_rss_kib.is_some()) {
            lines.push(Line {
                label: "peak RSS MB".into(),
                points: rows
                    .iter()
                    .map(|r| (r.x, r.result.peak_rss_kib.unwrap_or(0) as f64 * 1.024e-3))
                    .collect(),
            });
        }
        let path = dir.join(file);
        let title = format!("scaling: {study}");
        log_log(
            &path,
            &Plot {
                title: &title,
                x_desc,
                y_desc: "seconds or MB",
                lines: &lines,
            },
            PLOT_SIZE,
        )?;
        out.push(path);
    }
    Ok(out)
}

fn rel_link(report: &Path, images: &Path, file: &str) -> String {
    let base = report.parent().unwrap_or(Path::new(""));
    let rel = images.strip_prefix(base).unwrap_or(images);
    let mut s: String = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/");
    if !s.is_empty() {
        s.push('/');
    }
    s + file
}

fn series_table(md: &mut String, series: &[&Series]) {
    let _ = writeln!(
        md,
        "| setting | spp | seconds | samples/s | RMSE | rel. RMSE | lookups/sample | mean σt/σmaj | efficiency 1/(MSE·s) | grid + majorant MB |"
    );
    let _ = writeln!(
        md,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for s in series {
        let p = s.last();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.label,
            p.spp,
            sig(p.seconds),
            sig(p.samples_per_second()),
            sig(p.rmse),
            sig(p.rel_rmse),
            counted(p.lookups_per_sample),
            counted(p.tightness),
            sig(p.efficiency()),
            sig(s.data_bytes as f64 / 1e6)
        );
    }
    // The whole ladder: relative RMSE and seconds per sample count.
    let Some(first) = series.first() else {
        return;
    };
    let _ = write!(md, "\nrel. RMSE / seconds by spp:\n\n| setting |");
    for p in &first.points {
        let _ = write!(md, " {} spp |", p.spp);
    }
    let _ = write!(md, "\n| --- |");
    for _ in &first.points {
        let _ = write!(md, " ---: |");
    }
    md.push('\n');
    for s in series {
        let _ = write!(md, "| {} |", s.label);
        for p in &s.points {
            let _ = write!(md, " {} / {} |", sig(p.rel_rmse), sig(p.seconds));
        }
        md.push('\n');
    }
    md.push('\n');
}

/// Adaptive against uniform at equal time, at the top of the adaptive ladder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSummary {
    pub spp: u32,
    /// Renders of each setting at the top of the ladder (the ladder's own and the repeats).
    pub runs: usize,
    /// Means over those runs.
    pub uniform_seconds: f64,
    pub uniform_rmse: f64,
    pub adaptive_seconds: f64,
    pub adaptive_rmse: f64,
    /// Image RMSE: adaptive ÷ uniform at the adaptive run's seconds (geometric mean over the
    /// adaptive runs), and the standard error of that mean as a factor (1.02 = ±2 %).
    pub rmse_ratio: f64,
    pub rmse_ratio_se: f64,
    /// Uniform seconds to the adaptive run's image RMSE ÷ the adaptive seconds (geometric mean).
    pub time_ratio: f64,
    /// The same two for the per-pixel relative RMSE.
    pub rel_ratio: f64,
    pub rel_ratio_se: f64,
    pub rel_time_ratio: f64,
}

/// The adaptive study of one scene: a power law through every uniform run (the ladder and its
/// repeats) gives uniform's error at any time; each adaptive run at the top of the ladder is
/// compared with it at its own seconds.
pub fn adaptive_summary(s: &SceneResult) -> Option<AdaptiveSummary> {
    use super::sweep::RunPoint;
    let uniform = s.study(Study::Adaptive).find(|x| x.label == "default")?;
    let adaptive = s.study(Study::Adaptive).find(|x| x.label == "adaptive")?;
    let top = |x: &super::sweep::Series| -> Vec<RunPoint> {
        x.runs_at(x.points.len().saturating_sub(1))
            .copied()
            .collect()
    };
    let (u_top, a_top) = (top(uniform), top(adaptive));
    let mean = |v: &[RunPoint], f: fn(&RunPoint) -> f64| {
        v.iter().map(f).sum::<f64>() / v.len().max(1) as f64
    };
    // (geometric mean error ratio, its standard error as a factor, geometric mean time ratio)
    let ratios = |err: fn(&RunPoint) -> f64| -> Option<(f64, f64, f64)> {
        let pts: Vec<(f64, f64)> = uniform
            .points
            .iter()
            .chain(&uniform.repeats)
            .map(|p| (p.seconds, err(p)))
            .collect();
        let (a, b) = fit_loglog(&pts)?;
        let logs: Vec<f64> = a_top
            .iter()
            .map(|p| (err(p) / (a + b * p.seconds.ln()).exp()).ln())
            .collect();
        let m = logs.len() as f64;
        let mu = logs.iter().sum::<f64>() / m;
        let se = if logs.len() > 1 {
            (logs.iter().map(|l| (l - mu).powi(2)).sum::<f64>() / (m - 1.0) / m).sqrt()
        } else {
            f64::NAN
        };
        // err = exp(a + b ln t) ⇒ uniform reaches the ratio r·err(t) at t·r^(1/b).
        let time = if b < 0.0 { (mu / b).exp() } else { f64::NAN };
        Some((mu.exp(), se.exp(), time))
    };
    let (rmse_ratio, rmse_ratio_se, time_ratio) = ratios(|p| p.rmse)?;
    let (rel_ratio, rel_ratio_se, rel_time_ratio) = ratios(|p| p.pixel_rel_rmse)?;
    Some(AdaptiveSummary {
        spp: adaptive.last().spp,
        runs: a_top.len(),
        uniform_seconds: mean(&u_top, |p| p.seconds),
        uniform_rmse: mean(&u_top, |p| p.rmse),
        adaptive_seconds: mean(&a_top, |p| p.seconds),
        adaptive_rmse: mean(&a_top, |p| p.rmse),
        rmse_ratio,
        rmse_ratio_se,
        time_ratio,
        rel_ratio,
        rel_ratio_se,
        rel_time_ratio,
    })
}

/// The guiding study of one scene at the top of its ladder: [runs, MSE ratio, time ratio,
/// efficiency ratio], guided ÷ unguided, each side the mean over its runs there.
pub fn guiding_summary(s: &SceneResult) -> Option<[f64; 4]> {
    let mean = |label: &str, f: fn(&super::sweep::RunPoint) -> f64| -> Option<(f64, usize)> {
        let x = s.study(Study::Guiding).find(|x| x.label == label)?;
        let v: Vec<f64> = x.runs_at(x.points.len().checked_sub(1)?).map(f).collect();
        (!v.is_empty()).then(|| (v.iter().sum::<f64>() / v.len() as f64, v.len()))
    };
    let (mse_off, runs) = mean("default", |p| p.mse)?;
    let (mse_on, _) = mean("guiding", |p| p.mse)?;
    let (t_off, _) = mean("default", |p| p.seconds)?;
    let (t_on, _) = mean("guiding", |p| p.seconds)?;
    let (mse, time) = (mse_on / mse_off, t_on / t_off);
    Some([runs as f64, mse, time, 1.0 / (mse * time)])
}

/// Estimated ÷ true per-pixel relative RMSE in the adaptive study, per rung of its ladder:
/// uniform and adaptive cells alternating, each the mean over the runs at that rung.
pub fn estimate_check(s: &SceneResult) -> Option<Vec<String>> {
    let uniform = s.study(Study::Adaptive).find(|x| x.label == "default")?;
    let adaptive = s.study(Study::Adaptive).find(|x| x.label == "adaptive")?;
    let mut cells = Vec::new();
    for i in 0..uniform.points.len() {
        for series in [uniform, adaptive] {
            let ratios: Vec<f64> = series
                .runs_at(i)
                .filter(|q| q.pixel_rel_rmse > 0.0)
                .map(|q| q.estimated_rel_rmse / q.pixel_rel_rmse)
                .collect();
            cells.push(if ratios.is_empty() {
                "–".into()
            } else {
                sig(ratios.iter().sum::<f64>() / ratios.len() as f64)
            });
        }
    }
    Some(cells)
}

/// The scenes `brume bench` runs when none are named.
const DEFAULT_SCENES: [&str; 5] = [
    "smoke.toml",
    "cloud.toml",
    "fog.toml",
    "explosion.toml",
    "viz_phantom_ea.toml",
];

/// `path` relative to the current folder when it lies inside it, else as given (so a report
/// names no machine-specific folder for the usual relative arguments).
fn shown(path: &Path) -> String {
    let cwd = std::env::current_dir().ok();
    let rel = cwd
        .as_deref()
        .and_then(|c| path.strip_prefix(c).ok())
        .unwrap_or(path);
    rel.display().to_string()
}

/// The command line that made this run, from its options (the scenes only when they are not
/// the default set).
fn command_line(opts: &BenchOptions, scenes: &[&str]) -> String {
    let mut cmd = String::from("cargo run --release -- bench");
    if scenes != DEFAULT_SCENES {
        for s in &opts.scenes {
            cmd += &format!(" {}", shown(s));
        }
    }
    if opts.profile.name == "quick" {
        cmd += " --quick";
    }
    if opts.skip_peers {
        cmd += " --skip-peers";
    }
    if opts.peers_only {
        cmd += match opts.peers {
            super::peer::Peers::All => " --peers-only",
            super::peer::Peers::Pbrt => " --peers-only pbrt",
            super::peer::Peers::Mitsuba => " --peers-only mitsuba",
        };
    }
    if !opts.scaling {
        cmd += " --skip-scaling";
    }
    if let Some(t) = opts.threads {
        cmd += &format!(" --threads {t}");
    }
    if let Some(c) = &opts.compare {
        cmd += &format!(" --compare={}", shown(c));
    }
    cmd += &format!(
        " --out {} --report {}",
        shown(&opts.out_dir),
        shown(&opts.report)
    );
    cmd
}

/// The Markdown report.
pub fn markdown(
    run: &BenchRun,
    opts: &BenchOptions,
    peers: Option<&str>,
    images: &Path,
) -> Result<String> {
    let p = &opts.profile;
    let mut md = String::new();
    let _ = writeln!(md, "# brume benchmarks\n");
    let scenes: Vec<&str> = run.scenes.iter().map(|s| s.file.as_str()).collect();
    let _ = writeln!(
        md,
        "Made by one command, `{}` (profile `{}`, scenes {}; `--quick` gives a one-minute \
         version). References are cached in `{}`, so a second run only re-renders what \
         changed.\n",
        command_line(opts, &scenes),
        p.name,
        scenes
            .iter()
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", "),
        shown(&opts.out_dir.join("refs"))
    );
    let _ = writeln!(md, "## How to read it\n");
    let _ = writeln!(
        md,
        "- **Timings come from a noisy two-core machine shared with other jobs.** Seconds, samples \
         per second and efficiency move by tens of per cent between runs; compare settings within \
         one table (they ran minutes apart), not across reports or machines.\n\
         - **Machine-independent facts**: the errors at a given sample count (images are \
         bit-identical for a scene, seed and sample count whatever the machine or thread count), \
         density lookups per sample, mean σt/σmaj, grid and majorant bytes, and the ratios of \
         lookups between majorant settings.\n\
         - Each scene renders at 1/{} of its resolution (at least 16 pixels a side). A ladder of \
         sample counts ({} spp; ray-marched scenes {} spp; adaptive {} spp) is rendered per \
         setting, each run a separate render with its own seed.\n\
         - The **reference** is the same scene at {} spp (ray-marched scenes: {} spp) with an \
         independent seed, rendered once and cached, keyed by a hash of the scene text, the \
         resolution and the sample count. Estimator, majorant, f32 storage and thread count do \
         not change the expected image, so they share it. **f16 storage is measured against the \
         f32 reference on purpose**: its error includes the quantisation bias. The ray-marching \
         step study is measured against a step-{} reference, so its error includes the step's \
         bias.\n\
         - **MSE** is the mean over pixels and RGB channels of (image − reference)², minus the \
         reference's own estimated variance (from its 8 batch means), so a finite reference does \
         not flatten the curves. RMSE = √MSE; **relative RMSE** = √(MSE / mean reference²). \
         **Efficiency** = 1/(MSE · seconds): higher is better, and it compares estimators at equal \
         time (for an unbiased estimator MSE·seconds is constant along its ladder).\n\
         - Plots: relative RMSE against render seconds on log–log axes, one line per setting; \
         an unbiased estimator falls along a line of slope −½, a biased one (f16, a coarse \
         step) flattens at its bias. Lower-left is better.\n\
         - Memory: *grid + majorant MB* counts the heap bytes of the scene's grids and majorant \
         hierarchies from the data structures themselves (exact, per configuration). The scaling \
         rows also give the peak resident set of a fresh child process per row (`VmHWM`).\n",
        p.divisor,
        join(&p.ladder),
        join(&p.march_ladder),
        join(&p.adaptive_ladder),
        p.reference_spp,
        p.march_reference_spp,
        p.march_reference_step
    );

    // Majorant tightness.
    let tight: Vec<&SceneResult> = run
        .scenes
        .iter()
        .filter(|s| s.study(Study::Majorant).next().is_some())
        .collect();
    if !tight.is_empty() {
        let _ = writeln!(
            md,
            "## Majorant tightness: brick hierarchy against a uniform 16³ grid and one global majorant\n"
        );
        let _ = writeln!(
            md,
            "Top of the ladder. *lookups ratio* and *time ratio* are global ÷ this setting: how \
             many times more density lookups (machine-independent) and seconds one global \
             majorant costs. *uniform 16³* is the majorant grid pbrt-v4's grid media walk: 16 \
             equal cells a side over the grid's box, each bounding the interpolant over it, \
             walked cell by cell (no merging).\n"
        );
        let _ = writeln!(
            md,
            "| scene | setting | lookups/sample | mean σt/σmaj | seconds | lookups ratio | time ratio | rel. RMSE |"
        );
        let _ = writeln!(
            md,
            "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        for s in &tight {
            let global = s.study(Study::Majorant).find(|x| x.label == "global");
            for x in s.study(Study::Majorant) {
                let p = x.last();
                let (lr, tr) = match global {
                    Some(g) => (
                        g.last().lookups_per_sample / p.lookups_per_sample,
                        g.last().seconds / p.seconds,
                    ),
                    None => (f64::NAN, f64::NAN),
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {} | {} |",
                    s.name,
                    x.label,
                    sig(p.lookups_per_sample),
                    sig(p.tightness),
                    sig(p.seconds),
                    sig(lr),
                    sig(tr),
                    sig(p.rel_rmse)
                );
            }
        }
        md.push('\n');
    }

    // Adaptive sampling.
    let adaptive: Vec<(&SceneResult, AdaptiveSummary)> = run
        .scenes
        .iter()
        .filter_map(|s| adaptive_summary(s).map(|a| (s, a)))
        .collect();
    if !adaptive.is_empty() {
        let _ = writeln!(
            md,
            "## Adaptive sampling against uniform at equal time
"
        );
        let _ = writeln!(
            md,
            "Top of the adaptive ladder (same mean spp for both), rendered {} times per setting \
             with different seeds. A power law through all of uniform's runs gives its error at \
             any time; an *error ratio* is adaptive ÷ uniform at the adaptive run's seconds \
             (below 1: adaptive wins; geometric mean over the runs ± its standard error), a *time \
             ratio* is the uniform seconds needed to reach the adaptive run's error ÷ the \
             adaptive seconds (above 1: adaptive wins). Two error measures: the image RMSE (all \
             pixels weigh by their absolute error) and the per-pixel relative RMSE, √(mean |x − \
             ref|²/(|ref|² + 10⁻⁴)), which is the measure `--adaptive` allocates samples to \
             minimise (Neyman allocation with a lookup-based cost per sample) and the one \
             `--target-error` estimates. Adaptive sampling decides per pixel from the pixel's own \
             samples, which biases it slightly; the errors here include that bias.\n",
            adaptive[0].1.runs
        );
        let _ = writeln!(
            md,
            "| scene | spp | uniform s | uniform RMSE | adaptive s | adaptive RMSE | RMSE ratio at equal time | time ratio at equal RMSE | rel. RMSE ratio at equal time | time ratio at equal rel. RMSE |"
        );
        let _ = writeln!(
            md,
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        let pm = |r: f64, se: f64| {
            if se.is_finite() {
                format!("{} ± {:.1} %", sig(r), 100.0 * (se - 1.0))
            } else {
                sig(r)
            }
        };
        for (s, a) in &adaptive {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                s.name,
                a.spp,
                sig(a.uniform_seconds),
                sig(a.uniform_rmse),
                sig(a.adaptive_seconds),
                sig(a.adaptive_rmse),
                pm(a.rmse_ratio, a.rmse_ratio_se),
                sig(a.time_ratio),
                pm(a.rel_ratio, a.rel_ratio_se),
                sig(a.rel_time_ratio)
            );
        }
        let wins = adaptive.iter().filter(|(_, a)| a.rmse_ratio < 1.0).count();
        let wins_rel = adaptive.iter().filter(|(_, a)| a.rel_ratio < 1.0).count();
        let _ = writeln!(
            md,
            "\nAt equal time adaptive sampling reached a lower image RMSE on {wins} of {n} scenes \
             and a lower per-pixel relative RMSE on {wins_rel} of {n}.\n",
            n = adaptive.len()
        );
    }

    // The error estimate against the truth.
    let checks: Vec<(&SceneResult, Vec<String>)> = run
        .scenes
        .iter()
        .filter_map(|s| estimate_check(s).map(|c| (s, c)))
        .collect();
    if !checks.is_empty() {
        let _ = writeln!(
            md,
            "## The error estimate against the truth
"
        );
        let _ = writeln!(
            md,
            "Every image carries an estimate of its own error (the EXR's `brume/rel_rmse`, the \
             summary line, what `--target-error` stops on): the per-pixel relative RMSE from \
             batch standard errors over a neighbourhood brightness. Here it is divided by the \
             true per-pixel relative RMSE against the reference (1: exact; mean over the runs at \
             each sample count of the adaptive study).\n"
        );
        let spps = &opts.profile.adaptive_ladder;
        let head: Vec<String> = spps
            .iter()
            .map(|n| format!("uniform {n} spp | adaptive {n} spp"))
            .collect();
        let _ = writeln!(md, "| scene | {} |", head.join(" | "));
        let _ = writeln!(md, "| --- |{}", " ---: |".repeat(2 * spps.len()));
        for (s, cells) in &checks {
            let _ = writeln!(md, "| {} | {} |", s.name, cells.join(" | "));
        }
        md.push('\n');
    }

    // Estimators.
    let est: Vec<&SceneResult> = run
        .scenes
        .iter()
        .filter(|s| s.study(Study::Estimator).next().is_some())
        .collect();
    if !est.is_empty() {
        let _ = writeln!(md, "## Transmittance estimators at equal time\n");
        let _ = writeln!(
            md,
            "Efficiency at the top of the ladder, relative to ratio tracking (above 1: better \
             than ratio tracking at equal time).\n"
        );
        let _ = writeln!(
            md,
            "| scene | estimator | efficiency ÷ ratio | lookups/sample |"
        );
        let _ = writeln!(md, "| --- | --- | ---: | ---: |");
        for s in &est {
            let ratio = s
                .study(Study::Estimator)
                .find(|x| x.label == "ratio")
                .map(|x| x.last().efficiency());
            for x in s.study(Study::Estimator) {
                let p = x.last();
                let r = ratio.map_or(f64::NAN, |r| p.efficiency() / r);
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} |",
                    s.name,
                    x.label,
                    sig(r),
                    sig(p.lookups_per_sample)
                );
            }
        }
        md.push('\n');
    }

    // Path guiding.
    let guided: Vec<(&SceneResult, [f64; 4])> = run
        .scenes
        .iter()
        .filter_map(|s| Some((s, guiding_summary(s)?)))
        .collect();
    if !guided.is_empty() {
        let _ = writeln!(md, "## Path guiding at equal time\n");
        let _ = writeln!(
            md,
            "`guiding = true` against the scene as written, at the top of the ladder (mean MSE \
             and mean seconds over that rung's runs, each setting with the same seeds): the MSE \
             at equal samples, the time (the guide's training included) and the efficiency \
             1/(MSE·seconds) (above 1: guiding is better at equal time).\n"
        );
        let _ = writeln!(
            md,
            "| scene | runs | MSE ÷ unguided | time ÷ unguided | efficiency ÷ unguided |"
        );
        let _ = writeln!(md, "| --- | ---: | ---: | ---: | ---: |");
        for (s, [runs, mse, time, eff]) in &guided {
            let _ = writeln!(
                md,
                "| {} | {runs} | {} | {} | {} |",
                s.name,
                sig(*mse),
                sig(*time),
                sig(*eff)
            );
        }
        md.push('\n');
    }

    // Per scene.
    let _ = writeln!(md, "## Scenes\n");
    for s in &run.scenes {
        let _ = writeln!(
            md,
            "### {} (`{}`, {}×{})\n",
            s.name, s.file, s.width, s.height
        );
        for r in &s.references {
            let _ = writeln!(
                md,
                "Reference{}: {} spp, {} s to render, key `{:016x}`.\n",
                r.step.map(|st| format!(" (step {st})")).unwrap_or_default(),
                r.spp,
                sig(r.seconds),
                r.key
            );
        }
        for study in STUDIES {
            let series: Vec<&Series> = s.study(study).collect();
            if series.is_empty() {
                continue;
            }
            let _ = writeln!(md, "#### {}\n", study.name());
            let link = rel_link(&opts.report, images, &plot_name(&s.name, study));
            let _ = writeln!(md, "![{}: {}]({link})\n", s.name, study.name());
            if study == Study::Storage {
                let _ = writeln!(
                    md,
                    "f16 and f32 runs use the same seeds, so the difference between their errors \
                     is the quantisation bias (against the f32 reference) plus the rare path that \
                     takes another turn; the memory column shows what f16 saves.\n"
                );
            }
            series_table(&mut md, &series);
        }
        if !s.threads.is_empty() {
            let _ = writeln!(md, "#### threads\n");
            let _ = writeln!(md, "| threads | spp | seconds | samples/s | speed-up |");
            let _ = writeln!(md, "| ---: | ---: | ---: | ---: | ---: |");
            let one = s.threads[0].result.render_seconds;
            for r in &s.threads {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} |",
                    r.parameter,
                    r.spp,
                    sig(r.result.render_seconds),
                    sig(r.samples_per_second()),
                    sig(one / r.result.render_seconds)
                );
            }
            md.push('\n');
        }
    }

    if !run.scaling.is_empty() {
        let _ = writeln!(md, "## Scaling\n");
        let _ = writeln!(
            md,
            "A procedural cloud (`src/bench/scaling.rs`) baked at doubling \
             resolutions and rendered at 80×50; then the image size doubling at a fixed grid. \
             Build = parse, bake and majorant construction. Peak RSS is the peak resident set of \
             the process that ran the row ({}).\n",
            if opts.child_exe.is_some() {
                "a fresh child process per row"
            } else {
                "this process, so it only grows"
            }
        );
        for (study, file) in [
            ("grid resolution", "scaling-grid.png"),
            ("image size", "scaling-image.png"),
        ] {
            let rows: Vec<&ScalingRow> = run.scaling.iter().filter(|r| r.study == study).collect();
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(md, "### {study}\n");
            let _ = writeln!(
                md,
                "![scaling: {study}]({})\n",
                rel_link(&opts.report, images, file)
            );
            let _ = writeln!(
                md,
                "| {study} | spp | build s | render s | samples/s | lookups/sample | grid + majorant MB | peak RSS MB |"
            );
            let _ = writeln!(
                md,
                "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
            );
            for r in rows {
                let j = &r.result;
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.parameter,
                    r.spp,
                    sig(j.build_seconds),
                    sig(j.render_seconds),
                    sig(r.samples_per_second()),
                    sig(j.lookups as f64 / j.samples.max(1) as f64),
                    sig(j.data_bytes as f64 / 1e6),
                    j.peak_rss_kib
                        .map_or("–".into(), |k| sig(k as f64 * 1.024e-3))
                );
            }
            md.push('\n');
        }
    }

    if let Some(peers) = peers {
        let _ = writeln!(md, "{peers}");
    }
    if let Some(c) = &run.comparison {
        let _ = writeln!(md, "## Against the baseline\n\ncurrent ÷ baseline:\n\n{c}");
    }
    Ok(md)
}

/// A work counter: "–" when nothing was counted (integrators that do not count lookups).
fn counted(x: f64) -> String {
    if x > 0.0 {
        sig(x)
    } else {
        "–".into()
    }
}

fn join(v: &[u32]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Profile;

    #[test]
    fn the_report_names_the_command_line_that_made_it() {
        let mut opts = BenchOptions {
            scenes: DEFAULT_SCENES
                .iter()
                .map(|s| Path::new("scenes").join(s))
                .collect(),
            out_dir: PathBuf::from("bench-out"),
            report: PathBuf::from("docs/benchmarks.md"),
            profile: Profile::full(),
            threads: None,
            skip_peers: false,
            peers: crate::peer::Peers::All,
            peers_only: false,
            scaling: true,
            child_exe: None,
            compare: None,
            verbose: false,
        };
        assert_eq!(
            command_line(&opts, &DEFAULT_SCENES),
            "cargo run --release -- bench --out bench-out --report docs/benchmarks.md"
        );
        opts.scenes = vec![PathBuf::from("scenes/fog.toml")];
        opts.profile = Profile::quick();
        opts.skip_peers = true;
        opts.scaling = false;
        opts.threads = Some(2);
        opts.out_dir = PathBuf::from("o");
        opts.report = PathBuf::from("o/r.md");
        assert_eq!(
            command_line(&opts, &["fog.toml"]),
            "cargo run --release -- bench scenes/fog.toml --quick --skip-peers --skip-scaling \
             --threads 2 --out o --report o/r.md"
        );
    }
}
