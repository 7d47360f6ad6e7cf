//! Volume-averaged majorant tightness ∫σ / ∫σmaj for block majorants of edge 1, 2, 4, 8, 16 voxels.
use brume::grid::Storage;
use glam::IVec3;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let g = brume::vdb::load_grid(std::path::Path::new(&a[1]), &a[2], Storage::F32).unwrap();
    let (lo, hi) = g.index_bbox().unwrap();
    let lo = lo - 1;
    for b in [1, 2, 4, 8, 16, 32] {
        let mut num = 0.0f64;
        let mut den = 0.0f64;
        let mut z = lo.z;
        while z <= hi.z {
            let mut y = lo.y;
            while y <= hi.y {
                let mut x = lo.x;
                while x <= hi.x {
                    let mut mx = f32::NEG_INFINITY;
                    let mut s = 0.0f64;
                    for i in 0..b {
                        for j in 0..b {
                            for k in 0..b {
                                let c = IVec3::new(x + i, y + j, z + k);
                                let v = g.corners(c);
                                for q in v {
                                    mx = mx.max(q.max(0.0));
                                }
                                s += v.iter().map(|q| q.max(0.0) as f64).sum::<f64>() / 8.0;
                            }
                        }
                    }
                    num += s;
                    den += mx as f64 * (b * b * b) as f64;
                    x += b;
                }
                y += b;
            }
            z += b;
        }
        println!("block {b:2}: tightness {:.3}", num / den);
    }
}
