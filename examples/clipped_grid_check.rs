//! Check brume's clipping of pbrt grid media to their interface shapes against pbrt-v4:
//! `scenes/pbrt/clipped_grid.pbrt` (two uniformgrid media padded beyond a trianglemesh cube and
//! a sphere) rendered by brume and by pbrt-v4 (two seeds of half the samples each, for its
//! per-pixel variance). Prints, over all pixels and per class of pixel — *silhouette* (the
//! pixel's 5×5 sub-pixel rays both hit and miss a clip shape), *inside* (all hit one), *pad*
//! (none hits a shape, some cross a grid box `[p0, p1]`: an unclipped medium would show here),
//! *background* — the per-channel mean difference over its standard error, the mean per-pixel
//! |difference| against the mean noise σ (√(σa² + σb²)), and the z-score of the squared pixel
//! difference (|z| ≤ 5: agreement within noise).
//!
//! `cargo run --release --example clipped_grid_check -- [SPP [SCENE [OTHER.exr]]]` (default 1024
//! spp and the bundled scene; about 20 s on two cores). With `OTHER.exr` (e.g. an unclipped
//! render of the scene by an older brume with `--pbrt-lenient`) that image stands in for brume's
//! mean, with the per-pixel variance of brume's own render: how far from pbrt it is. pbrt is
//! found like `brume bench` finds it.

use brume::medium::Medium;
use brume::scene::Scene;
use brume_bench::peer::pbrt::{find_pbrt, run_pbrt};
use brume_bench::peer::{agreement, render_brume, Image};
use std::path::Path;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Class {
    Silhouette,
    Inside,
    Pad,
    Background,
}

fn classify(scene: &Scene, x: u32, y: u32) -> Class {
    let (mut hit, mut miss, mut pad) = (0, 0, 0);
    for a in 0..5 {
        for b in 0..5 {
            let fx = x as f64 + (a as f64 + 0.5) / 5.0;
            let fy = y as f64 + (b as f64 + 0.5) / 5.0;
            let ray = scene.camera.ray(fx, fy, scene.width, scene.height);
            let mut any = false;
            for m in &scene.media {
                let Medium::Grid(g) = m else { continue };
                if g.clip()
                    .is_some_and(|c| c.interval(&ray, 0.0, f64::INFINITY).is_some())
                {
                    any = true;
                }
                // The grid's [p0, p1]: index box [−½, n − ½]³.
                let (iray, _) = g.density.transform().world_ray_to_index(&ray);
                let (lo, hi) = g.density.index_bbox().unwrap();
                let b = brume::math::Aabb::new(lo.as_dvec3() - 0.5, hi.as_dvec3() + 0.5);
                if b.intersect(&iray, 0.0, f64::INFINITY).is_some() {
                    pad += 1;
                }
            }
            if any {
                hit += 1;
            } else {
                miss += 1;
            }
        }
    }
    match (hit, miss) {
        (0, _) if pad > 0 => Class::Pad,
        (0, _) => Class::Background,
        (_, 0) => Class::Inside,
        _ => Class::Silhouette,
    }
}

fn subset(img: &Image, keep: &[bool]) -> Image {
    let rgb: Vec<[f64; 3]> = img
        .rgb
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(v, _)| *v)
        .collect();
    let mut out = Image::new(rgb.len() as u32, 1);
    out.rgb = rgb;
    out
}

fn show(what: &str, a: &Image, va: &Image, b: &Image, vb: &Image) {
    let ag = agreement(a, va, b, vb);
    let (mut d, mut s) = (0.0, 0.0);
    for i in 0..a.rgb.len() {
        for c in 0..3 {
            d += (a.rgb[i][c] - b.rgb[i][c]).abs();
            s += (va.rgb[i][c] + vb.rgb[i][c]).sqrt();
        }
    }
    let n = (a.rgb.len() * 3).max(1) as f64;
    let (ma, mb) = (a.mean(), b.mean());
    println!(
        "{what:<12} {:>5} px  mean {:.5} vs {:.5} (G)  mean z R,G,B {:+.2} {:+.2} {:+.2}  mean |d| {:.5} vs noise σ {:.5} \
         (ratio {:.3}; 0.798 expected)  rmse {:.5} vs {:.5}  z px {:+.2}",
        a.rgb.len(),
        ma[1],
        mb[1],
        ag.mean_z[0],
        ag.mean_z[1],
        ag.mean_z[2],
        d / n,
        s / n,
        d / s.max(1e-300),
        ag.rmse,
        ag.expected,
        ag.z()
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let spp: u32 = args.get(1).map_or(Ok(1024), |s| s.parse())?;
    let file = match args.get(2) {
        Some(f) => std::path::PathBuf::from(f),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pbrt/clipped_grid.pbrt"),
    };
    let dir = std::env::temp_dir().join("brume_clipped_grid_check");
    std::fs::create_dir_all(&dir)?;
    let scene = Scene::load_pbrt(&file, false)?.scene;
    let (w, h) = (scene.width, scene.height);
    println!("{w}×{h} pixels, {spp} spp");
    let mut b = render_brume(&scene, spp, 11, None)?;
    if let Some(other) = args.get(3) {
        b.mean = Image::read_exr(Path::new(other))?;
        println!("brume's mean replaced by {other}");
    }
    let Some(exe) = find_pbrt() else {
        println!("no pbrt binary: comparison skipped");
        return Ok(());
    };
    let half = (spp / 2).max(1);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let p1 = run_pbrt(&exe, &file, &dir.join("p1.exr"), half, 1, threads, None)?.image;
    let p2 = run_pbrt(&exe, &file, &dir.join("p2.exr"), half, 2, threads, None)?.image;
    p1.check_size(&b.mean, "pbrt")?;
    let pm: Image = p1.zip(&p2, |x, y| 0.5 * (x + y));
    let pv: Image = p1.zip(&p2, |x, y| 0.25 * (x - y) * (x - y));
    let classes: Vec<Class> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| classify(&scene, x, y))
        .collect();
    show("all", &b.mean, &b.var, &pm, &pv);
    for c in [
        Class::Silhouette,
        Class::Inside,
        Class::Pad,
        Class::Background,
    ] {
        let keep: Vec<bool> = classes.iter().map(|k| *k == c).collect();
        if keep.iter().any(|k| *k) {
            show(
                &format!("{c:?}").to_lowercase(),
                &subset(&b.mean, &keep),
                &subset(&b.var, &keep),
                &subset(&pm, &keep),
                &subset(&pv, &keep),
            );
        }
    }
    Ok(())
}
