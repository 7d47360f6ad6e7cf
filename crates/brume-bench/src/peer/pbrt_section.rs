//! The pbrt-v4 part of the peer section: when a `pbrt` binary is found ([`find_pbrt`]), render
//! each of [`PBRT_SCENES`] with it and with brume's pbrt front end — the same `.pbrt` file, at a
//! reduced resolution written into a copy — and measure efficiency as in [`super::efficiency`].
//!
//! Parameters per scene ([`PbrtBenchScene`]): the file (relative to the source tree), the
//! resolution divisor and the sample counts, full and `--quick`; the grid twin whose `Include`
//! file the bench writes beside the copy (`smoke.pbrt`'s density, too large to commit).
//! pbrt renders spectrally (4 wavelengths per sample, RGB albedos upsampled), brume in RGB: the
//! agreement columns show whether that matters on a scene.
//!
//! Re-run just this part: `brume bench --peers-only pbrt` (`--quick` for about a minute).

use super::efficiency::{self, measure, Plan};
use super::pbrt::{find_pbrt, run_pbrt, startup_seconds, with_resolution};
use super::pbrt_grid::{twin_text, GridTwin, SMOKE_TWIN};
use super::{render_brume_with, PeerOptions};
use brume::scene::Scene;
use brume::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One scene of the pbrt comparison.
pub struct PbrtBenchScene {
    pub file: &'static str,
    /// Full-profile resolution divisor; `--quick` doubles it. The full profile takes about four
    /// minutes on two cores (the procedural cloud is the slowest to evaluate).
    pub divisor: u32,
    pub reference_spp: u32,
    pub ladder: &'static [u32],
    pub quick_reference_spp: u32,
    pub quick_ladder: &'static [u32],
    /// A grid medium written beside the copy (the file `Include`s it).
    pub twin: Option<&'static GridTwin>,
}

/// The scenes both renderers read. Sample counts are powers of two (pbrt's `zsobol` sampler).
pub const PBRT_SCENES: [PbrtBenchScene; 3] = [
    PbrtBenchScene {
        file: "scenes/pbrt/fog_box.pbrt",
        divisor: 4,
        reference_spp: 1024,
        ladder: &[16, 64, 256],
        quick_reference_spp: 256,
        quick_ladder: &[16, 64],
        twin: None,
    },
    PbrtBenchScene {
        file: "scenes/pbrt/cloud.pbrt",
        divisor: 2,
        reference_spp: 512,
        ladder: &[16, 64, 128],
        quick_reference_spp: 128,
        quick_ladder: &[16, 32],
        twin: None,
    },
    PbrtBenchScene {
        file: "scenes/pbrt/smoke.pbrt",
        divisor: 4,
        reference_spp: 512,
        ladder: &[16, 64, 256],
        quick_reference_spp: 256,
        quick_ladder: &[16, 64],
        twin: Some(&SMOKE_TWIN),
    },
];

fn root() -> PathBuf {
    crate::source_root()
}

/// Copy `s`'s file into `dir` at its resolution divided by `divisor` (and write its grid twin
/// beside it); returns the copy's path and the scene brume loaded from it.
pub fn prepare_pbrt_scene(
    s: &PbrtBenchScene,
    divisor: u32,
    dir: &Path,
) -> Result<(PathBuf, Scene)> {
    let src = root().join(s.file);
    let text = std::fs::read_to_string(&src).map_err(|e| Error::io(&src, e))?;
    let name = src
        .file_name()
        .ok_or_else(|| Error::Invalid(format!("{}: no file name", s.file)))?;
    let copy = dir.join(name);
    if let Some(t) = s.twin {
        let p = dir.join(t.include);
        std::fs::write(&p, twin_text(t, &root())?).map_err(|e| Error::io(&p, e))?;
    }
    std::fs::write(&copy, &text).map_err(|e| Error::io(&copy, e))?;
    let full = Scene::load_pbrt(&copy, false)?.scene;
    let (w, h) = (
        (full.width / divisor).max(1),
        (full.height / divisor).max(1),
    );
    drop(full);
    let small = with_resolution(&text, w, h, s.file)?;
    std::fs::write(&copy, small).map_err(|e| Error::io(&copy, e))?;
    Ok((copy.clone(), Scene::load_pbrt(&copy, false)?.scene))
}

/// Append the pbrt part (or its "skipped" line) to `md`.
pub(crate) fn pbrt_part(opts: &PeerOptions, threads: usize, md: &mut String) -> Result<()> {
    let _ = writeln!(md, "### pbrt-v4\n");
    let Some(exe) = find_pbrt() else {
        let _ = writeln!(
            md,
            "Skipped: no pbrt binary ($BRUME_PBRT, PATH, ../shared/bin/pbrt).\n"
        );
        return Ok(());
    };
    let dir = opts.out_dir.join("peer_pbrt");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut ms = Vec::new();
    for s in &PBRT_SCENES {
        let (divisor, plan) = if opts.quick {
            (
                2 * s.divisor,
                Plan {
                    reference_spp: s.quick_reference_spp,
                    ladder: s.quick_ladder.to_vec(),
                    adaptive: true,
                    top_repeats: 1,
                },
            )
        } else {
            (
                s.divisor,
                Plan {
                    reference_spp: s.reference_spp,
                    ladder: s.ladder.to_vec(),
                    adaptive: true,
                    top_repeats: 3,
                },
            )
        };
        let (copy, scene) = prepare_pbrt_scene(s, divisor, &dir)?;
        let stem = copy
            .file_stem()
            .map_or("scene".into(), |f| f.to_string_lossy().into_owned());
        let startup = startup_seconds(&exe, &copy, &dir, threads)?;
        // Wall-clock seconds of each ladder render.
        let mut walls = Vec::new();
        let mut m = measure(
            &format!("{stem}.pbrt"),
            &plan,
            |spp, seed, adaptive| render_brume_with(&scene, spp, seed, Some(threads), adaptive),
            |spp, seed| {
                let out = dir.join(format!("{stem}_{spp}_{seed}.exr"));
                let shot = run_pbrt(&exe, &copy, &out, spp, seed, threads, None)?;
                walls.push(shot.wall_seconds);
                Ok((shot.image, (shot.wall_seconds - startup).max(1e-3)))
            },
        )?;
        // The top rung's fastest wall-clock time, the one its seconds count.
        let top = plan.top_repeats.max(1) as usize;
        let wall = walls
            .iter()
            .rev()
            .take(top)
            .copied()
            .fold(f64::INFINITY, f64::min);
        let wall = if wall.is_finite() { wall } else { 0.0 };
        m.note = format!(
            "pbrt start-up {startup:.3} s (median of three 1-spp one-pixel runs: parse, build, \
             write), subtracted from its wall-clock; top rung {wall:.3} s wall, counted \
             {:.3} s.",
            (wall - startup).max(1e-3),
        );
        ms.push(m);
    }
    let _ = writeln!(
        md,
        "`{}` (pbrt-v4, `volpath`, `zsobol` sampler, spectral) and brume's pbrt front end \
         (RGB, path tracer, Russian roulette after depth 1 like pbrt, on throughputs below \
         0.25 where pbrt's is 1) on the same files, at the listed resolution, {threads} \
         thread(s) each. brume's seconds are its render time; \
         pbrt's are its wall-clock time less its start-up, measured per scene (pbrt runs \
         with `--quiet`: its progress bar held every exit to the next multiple of 250 ms).\n",
        exe.file_name()
            .map_or("pbrt".into(), |f| f.to_string_lossy())
    );
    md.push_str(&efficiency::method("pbrt", opts.quick));
    md.push('\n');
    efficiency::tables("pbrt", &ms, md);
    Ok(())
}
