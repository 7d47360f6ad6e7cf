//! The pbrt-v4 part of the peer section: when a `pbrt` binary is on PATH (or named by
//! `BRUME_PBRT`), render `scenes/pbrt/fog_box.pbrt` with it and with brume's pbrt front end,
//! and compare them like the Mitsuba twins. pbrt's seconds are the wall-clock time of the
//! process (including parsing and writing, which it does not report apart); it renders
//! spectrally, brume in RGB, so small colour differences are expected.

use super::{compare, render_brume, tables, Image, PeerOptions, Shot};
use crate::scene::Scene;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The scene both render.
pub const PBRT_SCENE: &str = "scenes/pbrt/fog_box.pbrt";

/// The `pbrt` executable: `BRUME_PBRT`, else the first `pbrt` on PATH.
pub fn find_pbrt() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BRUME_PBRT") {
        let p = PathBuf::from(p);
        return p.is_file().then_some(p);
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("pbrt"))
        .find(|p| p.is_file())
}

fn run_pbrt(
    exe: &Path,
    scene: &Path,
    out: &Path,
    spp: u32,
    seed: u64,
    threads: usize,
) -> Result<Shot> {
    let start = Instant::now();
    let o = Command::new(exe)
        .arg("--quiet")
        .arg("--outfile")
        .arg(out)
        .arg("--spp")
        .arg(spp.to_string())
        .arg("--seed")
        .arg(seed.to_string())
        .arg("--nthreads")
        .arg(threads.to_string())
        .arg(scene)
        .output()
        .map_err(|e| Error::io(exe, e))?;
    let seconds = start.elapsed().as_secs_f64();
    if !o.status.success() {
        return Err(Error::Invalid(format!(
            "{}: pbrt failed on {}: {}",
            exe.display(),
            scene.display(),
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    Ok(Shot {
        image: Image::read_exr(out)?,
        seconds,
    })
}

/// Append the pbrt paragraph (or its "skipped" line) to `md`.
pub(crate) fn pbrt_part(opts: &PeerOptions, threads: usize, md: &mut String) -> Result<()> {
    let _ = writeln!(md, "### pbrt-v4\n");
    let Some(exe) = find_pbrt() else {
        let _ = writeln!(md, "Skipped: no pbrt binary on PATH.\n");
        return Ok(());
    };
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(PBRT_SCENE);
    let loaded = Scene::load_pbrt(&file, false)?;
    let scene = loaded.scene;
    let dir = opts.out_dir.join("peer_pbrt");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let (converged, ladder): ((u32, u32), Vec<u32>) = if opts.quick {
        ((32, 16), vec![4, 8])
    } else {
        ((256, 128), vec![4, 16, 64])
    };
    let c = compare(
        "fog_box.pbrt",
        [scene.width, scene.height],
        converged,
        &ladder,
        |spp, seed| render_brume(&scene, spp, seed, Some(threads)),
        |spp, seed| {
            let out = dir.join(format!("fog_box_{spp}_{seed}.exr"));
            run_pbrt(&exe, &file, &out, spp, seed, threads)
        },
    )?;
    let _ = writeln!(
        md,
        "`{}` and brume's pbrt front end on `{PBRT_SCENE}` ({threads} thread(s) each; pbrt's \
         seconds are its whole process, brume's render time only; pbrt renders spectrally).\n",
        exe.display()
    );
    tables("pbrt", &[c], md);
    Ok(())
}
