//! The benchmark suite behind `brume bench`: for each scene and each setting that trades speed
//! for accuracy, renders at increasing cost, compares with a converged reference (rendered once
//! and cached), and writes a Markdown report with tables and log–log plots.
//!
//! - [`setting`]: the varied settings as scene-file edits, and which studies apply to a scene;
//! - [`reference`]: cached references and the error measures (MSE with the reference's own
//!   noise subtracted, RMSE, relative RMSE);
//! - [`sweep`]: a ladder of sample counts per setting;
//! - [`scaling`]: grid resolution, image size and thread count;
//! - [`memory`]: grid/majorant bytes and process peak resident set;
//! - [`baseline`]: `benches/baseline.json` and `--compare`;
//! - [`plot`] and [`report`]: figures and Markdown;
//! - [`peer`]: other renderers (Mitsuba 3, pbrt-v4) on the same scenes;
//! - [`vol`]: Mitsuba's `.vol` grid format, for the peer scenes.
//!
//! Profiles ([`Profile`]): `full` (a quarter of each scene's resolution, ladders to 64 spp,
//! references at 1024 spp; about ten minutes on two cores) and `quick` (an eighth, ladders to
//! 8 spp; about a minute).

pub mod baseline;
pub mod memory;
pub mod peer;
pub mod plot;
pub mod reference;
pub mod report;
pub mod scaling;
pub mod setting;
pub mod sweep;
pub mod vol;

use brume::{Error, Result};

/// The repository this crate was built from (two folders above it): the bundled scenes, the
/// peers' driver scripts and `../shared/` are found from here.
pub fn source_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
use setting::Setting;
use std::path::{Path, PathBuf};
use sweep::{Ladder, Series};

/// A group of settings compared with each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Study {
    /// Transmittance estimators (and the closed form where it exists).
    Estimator,
    /// Majorant hierarchy on/off and its merge threshold.
    Majorant,
    /// f32 against f16 grid storage.
    Storage,
    /// Ray-marching step size (emission–absorption).
    Step,
    /// Path guiding against the scene as written.
    Guiding,
    /// Adaptive against uniform sampling.
    Adaptive,
}

impl Study {
    pub fn name(&self) -> &'static str {
        match self {
            Study::Estimator => "estimator",
            Study::Majorant => "majorant",
            Study::Storage => "storage",
            Study::Step => "step",
            Study::Guiding => "guiding",
            Study::Adaptive => "adaptive",
        }
    }
}

/// Resolutions, ladders and reference sample counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    pub name: &'static str,
    /// Each scene renders at its resolution divided by this (at least 16 pixels a side).
    pub divisor: u32,
    pub ladder: Vec<u32>,
    /// The adaptive study's ladder (adaptive sampling starts after a 16 spp floor).
    pub adaptive_ladder: Vec<u32>,
    /// Extra renders of both adaptive-study settings at the top of its ladder, other seeds.
    pub adaptive_repeats: u32,
    pub reference_spp: u32,
    /// Ray-marched (emission–absorption) scenes: ladder and reference spp.
    pub march_ladder: Vec<u32>,
    pub march_reference_spp: u32,
    /// The step of the ray-marching reference, voxels.
    pub march_reference_step: f64,
    /// Samples per pixel of the thread-count rows (enough that a row takes a fair fraction of a
    /// second: at 8 spp the rows took 0.04–0.1 s, too short to measure scaling).
    pub thread_spp: u32,
}

impl Profile {
    pub fn full() -> Profile {
        Profile {
            name: "full",
            divisor: 4,
            ladder: vec![1, 2, 4, 8, 16, 32, 64],
            adaptive_ladder: vec![32, 64, 128],
            adaptive_repeats: 3,
            reference_spp: 1024,
            march_ladder: vec![1, 2, 4, 8],
            march_reference_spp: 64,
            march_reference_step: 0.1,
            thread_spp: 64,
        }
    }

    pub fn quick() -> Profile {
        Profile {
            name: "quick",
            divisor: 8,
            ladder: vec![1, 2, 4, 8],
            adaptive_ladder: vec![32, 64],
            adaptive_repeats: 1,
            reference_spp: 256,
            march_ladder: vec![1, 2, 4],
            march_reference_spp: 32,
            march_reference_step: 0.2,
            thread_spp: 2,
        }
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub scenes: Vec<PathBuf>,
    /// References (`DIR/refs`) and scratch scene files (`DIR/scaling`).
    pub out_dir: PathBuf,
    /// The Markdown report; plots go to `images/bench/` beside it.
    pub report: PathBuf,
    pub profile: Profile,
    /// Worker threads of the sweeps (`None`: all cores).
    pub threads: Option<usize>,
    pub skip_peers: bool,
    /// Which peers the peer section runs.
    pub peers: peer::Peers,
    /// Only the peer section (no scene studies, scaling or baseline).
    pub peers_only: bool,
    /// Run the grid-resolution and image-size studies.
    pub scaling: bool,
    /// The executable to run scaling jobs in (`brume bench-child`); `None`: in this process.
    pub child_exe: Option<PathBuf>,
    /// Compare with this baseline.
    pub compare: Option<PathBuf>,
    /// Print progress lines to stderr.
    pub verbose: bool,
}

/// The reference a scene's series were measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceInfo {
    pub spp: u32,
    pub seconds: f64,
    /// Read from the cache (not rendered in this run).
    pub cached: bool,
    pub key: u64,
    /// The ray-marching step it used, when it is a fine-step reference.
    pub step: Option<f64>,
}

/// All results of one scene.
#[derive(Clone, Debug)]
pub struct SceneResult {
    pub name: String,
    /// The scene file's name (no folders).
    pub file: String,
    pub width: u32,
    pub height: u32,
    pub references: Vec<ReferenceInfo>,
    pub series: Vec<Series>,
    pub threads: Vec<scaling::ScalingRow>,
}

impl SceneResult {
    pub fn study(&self, s: Study) -> impl Iterator<Item = &Series> {
        self.series.iter().filter(move |x| x.study == s)
    }
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct BenchRun {
    pub scenes: Vec<SceneResult>,
    pub scaling: Vec<scaling::ScalingRow>,
    pub report: PathBuf,
    pub plots: Vec<PathBuf>,
    pub baseline: baseline::Baseline,
    /// The `--compare` table, when asked for.
    pub comparison: Option<String>,
}

impl BenchRun {
    /// Ratios against `other` (e.g. a baseline read from disk).
    pub fn compare_with(&self, other: &baseline::Baseline) -> String {
        let (ratios, missing) = baseline::compare(&self.baseline, other);
        baseline::format(&self.baseline, other, &ratios, &missing)
    }
}

fn scene_name(text: &str, path: &Path) -> String {
    text.parse::<toml_edit::DocumentMut>()
        .ok()
        .and_then(|d| d.get("name").and_then(|n| n.as_str()).map(String::from))
        .unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into())
        })
}

/// Run one scene's studies.
pub fn run_scene(path: &Path, opts: &BenchOptions) -> Result<SceneResult> {
    let log = |m: &str| {
        if opts.verbose {
            eprintln!("[bench] {m}");
        }
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let name = scene_name(&text, path);
    let base = brume::scene::Scene::from_str(&text, path)?;
    let p = &opts.profile;
    let d = p.divisor.max(1);
    let size = (
        (base.width / d).max(base.width.min(16)),
        (base.height / d).max(base.height.min(16)),
    );
    drop(base);
    let traits = setting::traits(&text)?;
    let march = traits.emission_absorption;
    let (ladder_spp, ref_spp) = if march {
        (p.march_ladder.clone(), p.march_reference_spp)
    } else {
        (p.ladder.clone(), p.reference_spp)
    };
    let refs_dir = opts.out_dir.join("refs");
    log(&format!(
        "{name}: {}×{}, reference {ref_spp} spp",
        size.0, size.1
    ));
    let mut references = Vec::new();
    let main_ref = reference::reference(&refs_dir, &text, path, size, ref_spp, opts.threads)?;
    references.push(ReferenceInfo {
        spp: main_ref.spp,
        seconds: main_ref.seconds,
        cached: main_ref.cached,
        key: main_ref.key,
        step: None,
    });
    log(&format!(
        "{name}: reference {} ({:.1} s)",
        if main_ref.cached {
            "cached"
        } else {
            "rendered"
        },
        main_ref.seconds
    ));
    let mut fine_ref = None;
    let mut series = Vec::new();
    for (study, settings) in setting::studies(&traits) {
        for s in settings {
            let r = if s.shares_reference() {
                &main_ref
            } else {
                if fine_ref.is_none() {
                    let step = p.march_reference_step;
                    let fine_text = setting::apply(&text, Setting::Step(step))?;
                    let r = reference::reference(
                        &refs_dir,
                        &fine_text,
                        path,
                        size,
                        ref_spp,
                        opts.threads,
                    )?;
                    log(&format!(
                        "{name}: step {step} reference {} ({:.1} s)",
                        if r.cached { "cached" } else { "rendered" },
                        r.seconds
                    ));
                    references.push(ReferenceInfo {
                        spp: r.spp,
                        seconds: r.seconds,
                        cached: r.cached,
                        key: r.key,
                        step: Some(step),
                    });
                    fine_ref = Some(r);
                }
                fine_ref.as_ref().unwrap_or(&main_ref)
            };
            let spps = if study == Study::Adaptive {
                &p.adaptive_ladder
            } else {
                &ladder_spp
            };
            let ladder = Ladder {
                source: path,
                size,
                spps,
                threads: opts.threads,
                repeats: if matches!(study, Study::Adaptive | Study::Guiding) {
                    p.adaptive_repeats
                } else {
                    0
                },
            };
            let prefix = format!("{name} {}", study.name());
            let slog = |m: &str| log(&format!("{prefix}: {m}"));
            series.push(sweep::run_series(&text, study, s, &ladder, r, &slog)?);
        }
    }
    let max_threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let threads = scaling::threads(&name, &text, path, size, p.thread_spp, max_threads)?;
    Ok(SceneResult {
        name,
        file: path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        width: size.0,
        height: size.1,
        references,
        series,
        threads,
    })
}

fn peer_options(opts: &BenchOptions) -> peer::PeerOptions {
    peer::PeerOptions {
        out_dir: opts.out_dir.join("peers"),
        quick: opts.profile.name == "quick",
        threads: opts.threads,
        peers: opts.peers,
    }
}

/// `--peers-only`: the peer section alone, as the whole report.
fn peers_only(opts: &BenchOptions) -> Result<BenchRun> {
    let section = peer::peer_section(&peer_options(opts))?;
    let md = format!(
        "# brume peer benchmark ({} profile)\n\n{}",
        opts.profile.name, section.markdown
    );
    if let Some(dir) = opts.report.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
    }
    brume::film::write_atomically(&opts.report, |tmp| {
        std::fs::write(tmp, &md).map_err(|e| Error::io(tmp, e))
    })?;
    Ok(BenchRun {
        scenes: Vec::new(),
        scaling: Vec::new(),
        report: opts.report.clone(),
        plots: Vec::new(),
        baseline: baseline::from_results(opts.profile.name, &[]),
        comparison: None,
    })
}

/// Run everything `opts` asks for and write the report and its plots.
pub fn run(opts: &BenchOptions) -> Result<BenchRun> {
    let log = |m: &str| {
        if opts.verbose {
            eprintln!("[bench] {m}");
        }
    };
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::io(&opts.out_dir, e))?;
    if opts.peers_only {
        return peers_only(opts);
    }
    let mut scenes = Vec::new();
    for path in &opts.scenes {
        scenes.push(run_scene(path, opts)?);
    }
    let scaling = if opts.scaling {
        scaling::run(
            &opts.out_dir.join("scaling"),
            opts.profile.name == "quick",
            opts.threads,
            opts.child_exe.as_deref(),
            &|m| log(&format!("scaling: {m}")),
        )?
    } else {
        Vec::new()
    };
    let peers = if opts.skip_peers {
        None
    } else {
        log("peers");
        let section = peer::peer_section(&peer_options(opts));
        Some(match section {
            Ok(s) => s.markdown,
            Err(e) => format!("## Peer renderers\n\nThe peer comparison failed: {e}\n"),
        })
    };
    let baseline = baseline::from_results(opts.profile.name, &scenes);
    let comparison = match &opts.compare {
        Some(path) => {
            let b = baseline::read(path)?;
            let (ratios, missing) = baseline::compare(&baseline, &b);
            Some(baseline::format(&baseline, &b, &ratios, &missing))
        }
        None => None,
    };
    let mut run = BenchRun {
        scenes,
        scaling,
        report: opts.report.clone(),
        plots: Vec::new(),
        baseline,
        comparison,
    };
    let images = opts
        .report
        .parent()
        .unwrap_or(Path::new("."))
        .join("images")
        .join("bench");
    run.plots = report::figures(&run, &images)?;
    let md = report::markdown(&run, opts, peers.as_deref(), &images)?;
    brume::film::write_atomically(&opts.report, |tmp| {
        std::fs::write(tmp, &md).map_err(|e| Error::io(tmp, e))
    })?;
    log(&format!("report written ({} plots)", run.plots.len()));
    Ok(run)
}
