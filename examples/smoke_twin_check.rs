//! Check the pbrt-v4 twin of the bundled smoke: `scenes/smoke.toml` rendered by brume,
//! `scenes/pbrt/smoke.pbrt` rendered by brume's pbrt front end and by pbrt-v4 (two seeds, for
//! its per-pixel variance), all at the same reduced resolution; prints, for each pair, the
//! per-channel mean difference over its standard error and the z-score of the squared pixel
//! difference (|z| ≤ 5: agreement within noise).
//!
//! `cargo run --release --example smoke_twin_check -- [DIVISOR [SPP]]` (default 4 and 1024: a
//! 60×80 image; about a minute on two cores). pbrt is found like `brume bench` finds it.

use brume::scene::Scene;
use brume_bench::peer::pbrt::{find_pbrt, run_pbrt};
use brume_bench::peer::{
    agreement, prepare_pbrt_scene, render_brume, Agreement, Image, PBRT_SCENES,
};
use std::path::Path;

fn show(what: &str, a: &Agreement) {
    println!(
        "{what:<34} mean ratio {:.4} {:.4} {:.4}  z R,G,B {:+.2} {:+.2} {:+.2}  z px {:+.2}",
        a.mean_ratio[0],
        a.mean_ratio[1],
        a.mean_ratio[2],
        a.mean_z[0],
        a.mean_z[1],
        a.mean_z[2],
        a.z()
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let divisor: u32 = args.get(1).map_or(Ok(4), |s| s.parse())?;
    let spp: u32 = args.get(2).map_or(Ok(1024), |s| s.parse())?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join("brume_smoke_twin_check");
    std::fs::create_dir_all(&dir)?;
    let twin = PBRT_SCENES
        .iter()
        .find(|s| s.file.ends_with("smoke.pbrt"))
        .ok_or("no smoke twin")?;
    let (copy, from_pbrt) = prepare_pbrt_scene(twin, divisor, &dir)?;
    let mut toml = Scene::load(&root.join("scenes/smoke.toml"))?;
    toml.width = from_pbrt.width;
    toml.height = from_pbrt.height;
    println!("{}×{} pixels, {spp} spp", toml.width, toml.height);
    let a = render_brume(&toml, spp, 11, None)?;
    let b = render_brume(&from_pbrt, spp, 12, None)?;
    show(
        "brume smoke.toml vs brume smoke.pbrt",
        &agreement(&a.mean, &a.var, &b.mean, &b.var),
    );
    let Some(exe) = find_pbrt() else {
        println!("no pbrt binary: pbrt comparisons skipped");
        return Ok(());
    };
    let half = (spp / 2).max(1);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let p1 = run_pbrt(&exe, &copy, &dir.join("p1.exr"), half, 1, threads, None)?.image;
    let p2 = run_pbrt(&exe, &copy, &dir.join("p2.exr"), half, 2, threads, None)?.image;
    let pm: Image = p1.zip(&p2, |x, y| 0.5 * (x + y));
    let pv: Image = p1.zip(&p2, |x, y| 0.25 * (x - y) * (x - y));
    show(
        "brume smoke.pbrt vs pbrt smoke.pbrt",
        &agreement(&b.mean, &b.var, &pm, &pv),
    );
    show(
        "brume smoke.toml vs pbrt smoke.pbrt",
        &agreement(&a.mean, &a.var, &pm, &pv),
    );
    Ok(())
}
