//! Time per tentative collision, brume against pbrt-v4, on the grid-medium pbrt twin of the
//! bundled smoke (`scenes/pbrt/smoke.pbrt`).
//!
//! pbrt-v4's `--stats` counts the tentative collisions of its free flights: its volumetric
//! path tracer adds one to "Volume interactions" at every point the majorant walk samples,
//! before choosing absorption, scattering or a null collision. The tentative collisions of its
//! shadow rays (ratio tracking) are not counted. brume can walk pbrt's majorant grid (16³ equal
//! cells over the grid's box, `majorant = { mode = "uniform", merge = 0 }`) with pbrt's
//! roulette (`rr_threshold = 1`, from depth 1) and counts both kinds: its free flights per
//! camera ray, set against pbrt's, show how alike the two walk the medium, and its ratio of
//! shadow-ray to free-flight collisions completes pbrt's count. pbrt's time per tentative
//! collision is then its render time (start-up subtracted) over that total. brume's rows give
//! its own, with its defaults and with pbrt's majorant and roulette. Both are whole render
//! times per tentative collision (camera rays, surfaces and film included).
//!
//! `cargo run --release --example pbrt_collisions -- [DIVISOR [SPP [THREADS]]]` (default 4, 64
//! and 2: a 60×80 image). pbrt is found like `brume bench` finds it.

use brume::integrator::Integrator;
use brume::majorant::{DdaMode, RangeGrid, RangeParams};
use brume::medium::Medium;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume_bench::peer::pbrt::{find_pbrt, startup_seconds};
use brume_bench::peer::{prepare_pbrt_scene, PBRT_SCENES};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

/// A brume render's time and counts.
struct Run {
    seconds: f64,
    stats: brume::stats::Totals,
}

fn brume_run(scene: &Scene, spp: u32, threads: usize) -> Result<Run, Box<dyn std::error::Error>> {
    let out = render(
        scene,
        &RenderOptions {
            spp,
            seed: 3,
            threads: Some(threads),
            ..Default::default()
        },
    )?;
    Ok(Run {
        seconds: out.seconds,
        stats: out.stats,
    })
}

/// `scene` with pbrt-v4's majorant grid and roulette.
fn pbrt_like(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    if let Integrator::Path(p) = &mut s.integrator {
        p.rr_threshold = 1.0;
    }
    for m in &mut s.media {
        if let Medium::Grid(g) = m {
            let params = RangeParams {
                mode: DdaMode::Uniform,
                merge: 0.0,
                ..RangeParams::default()
            };
            g.ranges = Arc::new(RangeGrid::build(&g.density, params));
            g.loose = None;
        }
    }
    s
}

/// A counter from pbrt's `--stats` print-out (`name` at the start of a line, the number last).
fn stat(text: &str, name: &str) -> Option<f64> {
    text.lines()
        .find(|l| l.trim_start().starts_with(name))
        .and_then(|l| l.split_whitespace().last())
        .and_then(|v| v.parse().ok())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let divisor: u32 = args.get(1).map_or(Ok(4), |s| s.parse())?;
    let spp: u32 = args.get(2).map_or(Ok(64), |s| s.parse())?;
    let threads: usize = args.get(3).map_or(Ok(2), |s| s.parse())?;
    let exe = find_pbrt().ok_or("no pbrt binary found")?;
    let dir = std::env::temp_dir().join("brume_pbrt_collisions");
    std::fs::create_dir_all(&dir)?;
    let twin = PBRT_SCENES
        .iter()
        .find(|s| s.file.ends_with("smoke.pbrt"))
        .ok_or("no smoke twin")?;
    let (copy, scene) = prepare_pbrt_scene(twin, divisor, &dir)?;
    let cameras = (scene.width * scene.height) as f64 * spp as f64;
    println!(
        "{}×{} pixels, {spp} spp, {threads} threads",
        scene.width, scene.height
    );

    let startup = startup_seconds(&exe, &copy, &dir, threads)?;
    let start = Instant::now();
    let o = Command::new(&exe)
        .arg("--stats")
        .args([
            "--spp",
            &spp.to_string(),
            "--nthreads",
            &threads.to_string(),
        ])
        .arg("--outfile")
        .arg(dir.join("pbrt.exr"))
        .arg(&copy)
        .output()?;
    let pbrt_seconds = start.elapsed().as_secs_f64() - startup;
    if !o.status.success() {
        return Err(String::from_utf8_lossy(&o.stderr).into_owned().into());
    }
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    let volume = stat(&text, "Volume interactions").ok_or("no volume interactions in --stats")?;
    let surface = stat(&text, "Surface interactions").unwrap_or(0.0);

    let default = brume_run(&scene, spp, threads)?;
    let like = brume_run(&pbrt_like(&scene), spp, threads)?;
    let per = |x: u64| x as f64 / cameras;
    println!(
        "| renderer | seconds | medium vertices / camera ray | surface vertices / camera ray | \
         tentative collisions / camera ray (of free flights) | ns per tentative collision |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: |");
    for (name, r) in [
        ("brume, defaults", &default),
        ("brume, pbrt's majorant grid and roulette", &like),
    ] {
        let s = &r.stats;
        println!(
            "| {name} | {:.3} | {:.4} | {:.4} | {:.3} ({:.3}) | {:.1} |",
            r.seconds,
            per(s.scatterings),
            per(s.surface_events),
            per(s.collisions),
            per(s.flight_collisions),
            r.seconds * 1e9 / s.collisions as f64
        );
    }
    let (f, c) = (
        like.stats.flight_collisions as f64,
        like.stats.collisions as f64,
    );
    // pbrt's free flights as counted, its shadow rays in the proportion of brume's replay.
    let est = volume * c / f;
    println!(
        "| pbrt-v4 (start-up {startup:.3} s subtracted) | {pbrt_seconds:.3} | – | {:.4} | {:.3} ({:.3} counted) | {:.1} |",
        surface / cameras,
        est / cameras,
        volume / cameras,
        pbrt_seconds * 1e9 / est
    );
    println!(
        "free-flight σt/σmaj: brume defaults {:.3}, with pbrt's majorant grid {:.3}",
        default.stats.mean_tightness, like.stats.mean_tightness
    );
    Ok(())
}
