//! Cost of the majorant walk alone: random index-space rays through a scene's first grid medium,
//! walked whole (as a shadow ray is). Run under `valgrind --tool=cachegrind` and divide the
//! instructions by the printed step count; `iter` uses the `Segments` iterator, `walk` the
//! internal walk.
//!
//! `cargo run --release --example walk_cost -- scenes/smoke.toml walk 200000`
use glam::DVec3;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = brume::scene::Scene::load(std::path::Path::new(&a[1])).unwrap();
    let mode = a.get(2).map(String::as_str).unwrap_or("walk");
    let n: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let brume::medium::Medium::Grid(g) = &scene.media[0] else {
        panic!("the first medium is not a grid")
    };
    let (lo, hi) = g.density.index_bbox().unwrap();
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3() + 1.0);
    let (c, r) = ((lo + hi) * 0.5, (hi - lo).length());
    let mut s = 0x9e3779b97f4a7c15u64;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut segs, mut tau, mut steps) = (0u64, 0.0f64, 0u64);
    for _ in 0..n {
        let z = 2.0 * u() - 1.0;
        let phi = std::f64::consts::TAU * u();
        let rho = (1.0 - z * z).sqrt();
        let o = c + DVec3::new(rho * phi.cos(), rho * phi.sin(), z) * r;
        let target = lo + (hi - lo) * DVec3::new(u(), u(), u());
        let d = (target - o).normalize();
        let mut w = g.ranges.segments(o, d, 0.0, 2.0 * r);
        match mode {
            "iter" => {
                for x in w.by_ref() {
                    segs += 1;
                    tau += x.max as f64 * (x.t1 - x.t0);
                }
                steps += w.steps() as u64;
            }
            _ => {
                w.walk(|x| {
                    segs += 1;
                    tau += x.max as f64 * (x.t1 - x.t0);
                    true
                });
            }
        }
    }
    println!("{n} rays, {segs} segments, {steps} steps (iter only), τ {tau:.6e}");
}
