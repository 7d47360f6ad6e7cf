//! Running pbrt-v4 for the peer section: finding the binary, rendering a scene at a given spp and
//! seed, and timing it honestly.
//!
//! Timing. pbrt does not report its render time apart from parsing, scene construction (BVH,
//! medium majorant grids) and image output. The section therefore measures pbrt's *start-up*
//! separately: the same scene rendered at 1 spp over a single pixel (`--pixelbounds 0,1,0,1`),
//! the median of three runs, which is everything but the sampling. A shot's seconds are its
//! wall-clock time less that start-up (brume's are its render time without scene loading).
//! pbrt runs with `--quiet`: its progress reporter's thread wakes every 250 ms and the process
//! waits for that wake before it exits, which put every render's wall-clock on the next multiple
//! of 250 ms (a 64-spp 40×25 `fog_box` took 0.25 s with the bar, 0.11 s with `--quiet`; 0.125 s
//! too much on average, against pbrt).
//!
//! Resolution. pbrt has no command-line resolution, so [`with_resolution`] rewrites the `Film`'s
//! `xresolution`/`yresolution` in a copy of the scene text; both renderers read that copy.

use super::Image;
use brume::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The `pbrt` executable: `BRUME_PBRT`, else the first `pbrt` on PATH, else `../shared/bin/pbrt`
/// beside the source tree.
pub fn find_pbrt() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BRUME_PBRT") {
        let p = PathBuf::from(p);
        return p.is_file().then_some(p);
    }
    let on_path = std::env::var_os("PATH").and_then(|path| {
        std::env::split_paths(&path)
            .map(|d| d.join("pbrt"))
            .find(|p| p.is_file())
    });
    on_path.or_else(|| {
        let shared = crate::source_root().join("../shared/bin/pbrt");
        shared.is_file().then_some(shared)
    })
}

/// One pbrt render.
pub struct PbrtShot {
    pub image: Image,
    /// Wall-clock seconds of the whole process.
    pub wall_seconds: f64,
}

/// Render `scene` with pbrt into `out` (EXR). `pixel_bounds`: only those pixels (`x0,x1,y0,y1`).
pub fn run_pbrt(
    exe: &Path,
    scene: &Path,
    out: &Path,
    spp: u32,
    seed: u64,
    threads: usize,
    pixel_bounds: Option<[u32; 4]>,
) -> Result<PbrtShot> {
    let mut cmd = Command::new(exe);
    cmd.arg("--quiet")
        .arg("--outfile")
        .arg(out)
        .arg("--spp")
        .arg(spp.to_string())
        .arg("--seed")
        .arg(seed.to_string())
        .arg("--nthreads")
        .arg(threads.to_string());
    if let Some(b) = pixel_bounds {
        cmd.arg("--pixelbounds")
            .arg(format!("{},{},{},{}", b[0], b[1], b[2], b[3]));
    }
    cmd.arg(scene);
    let start = Instant::now();
    let o = cmd.output().map_err(|e| Error::io(exe, e))?;
    let wall_seconds = start.elapsed().as_secs_f64();
    if !o.status.success() {
        return Err(Error::Invalid(format!(
            "{}: pbrt failed on {}: {}",
            exe.display(),
            scene.display(),
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    Ok(PbrtShot {
        image: Image::read_exr(out)?,
        wall_seconds,
    })
}

/// pbrt's start-up on `scene`: the median wall-clock time of three 1-spp renders of one pixel.
pub fn startup_seconds(exe: &Path, scene: &Path, dir: &Path, threads: usize) -> Result<f64> {
    let out = dir.join("startup.exr");
    let mut t = Vec::new();
    for seed in 0..3 {
        t.push(run_pbrt(exe, scene, &out, 1, seed, threads, Some([0, 1, 0, 1]))?.wall_seconds);
    }
    t.sort_by(f64::total_cmp);
    Ok(t[1])
}

/// `text` with the `Film`'s `"integer xresolution"` and `"integer yresolution"` set to `w`, `h`
/// (bracketed or bare values); an error naming `what` when either is missing.
pub fn with_resolution(text: &str, w: u32, h: u32, what: &str) -> Result<String> {
    let mut s = text.to_string();
    for (key, v) in [
        ("\"integer xresolution\"", w),
        ("\"integer yresolution\"", h),
    ] {
        let Some(at) = s.find(key) else {
            return Err(Error::Invalid(format!("{what}: the Film has no {key}")));
        };
        let rest_at = at + key.len();
        let rest = &s[rest_at..];
        let lead = rest.len() - rest.trim_start().len();
        let body = rest.trim_start();
        let (len, bracketed) = if body.starts_with('[') {
            match body.find(']') {
                Some(e) => (e + 1, true),
                None => return Err(Error::Invalid(format!("{what}: unclosed [ after {key}"))),
            }
        } else {
            (
                body.find(|c: char| !c.is_ascii_digit())
                    .unwrap_or(body.len()),
                false,
            )
        };
        let value = if bracketed {
            format!("[ {v} ]")
        } else {
            v.to_string()
        };
        s.replace_range(rest_at + lead..rest_at + lead + len, &value);
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolution_is_rewritten_in_either_form() {
        let t = "Film \"rgb\" \"integer xresolution\" [ 240 ] \"integer yresolution\" 320\n";
        let r = with_resolution(t, 60, 80, "t").unwrap();
        assert_eq!(
            r,
            "Film \"rgb\" \"integer xresolution\" [ 60 ] \"integer yresolution\" 80\n"
        );
        assert!(with_resolution("Film \"rgb\"", 1, 1, "t").is_err());
    }
}
