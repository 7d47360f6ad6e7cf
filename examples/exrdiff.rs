//! Compare two EXR files channel by channel: `cargo run --release --example exrdiff A.exr B.exr`.
//!
//! Prints, per channel, how many samples differ, the largest absolute and relative difference
//! and the mean squared difference (an image's MSE against a reference); exits 0 when every
//! channel is bit-identical (the check behind "identical image" claims for speed-ups), 1
//! otherwise. Attributes (render time, brume's version) are ignored.

use brume::film::read_exr;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        eprintln!("usage: exrdiff A.exr B.exr");
        return ExitCode::from(2);
    };
    let (ia, ib) = match (read_exr(Path::new(a)), read_exr(Path::new(b))) {
        (Ok(x), Ok(y)) => (x, y),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("exrdiff: {e}");
            return ExitCode::from(2);
        }
    };
    if (ia.width, ia.height) != (ib.width, ib.height) {
        println!(
            "sizes differ: {}×{} and {}×{}",
            ia.width, ia.height, ib.width, ib.height
        );
        return ExitCode::from(1);
    }
    let mut same = true;
    for (name, va) in &ia.channels {
        let Some(vb) = ib.channel(name) else {
            println!("{name}: only in {a}");
            same = false;
            continue;
        };
        let mut differ = 0usize;
        let (mut abs, mut rel, mut sq) = (0.0f64, 0.0f64, 0.0f64);
        for (&x, &y) in va.iter().zip(vb) {
            sq += (x as f64 - y as f64).powi(2);
            if x.to_bits() != y.to_bits() {
                differ += 1;
                let d = (x as f64 - y as f64).abs();
                abs = abs.max(d);
                rel = rel.max(d / (x.abs().max(y.abs()) as f64).max(1e-30));
            }
        }
        same &= differ == 0;
        println!(
            "{name}: {differ} of {} samples differ, max |Δ| {abs:.3e}, max relative {rel:.3e}, \
             mean squared difference {:.4e}",
            va.len(),
            sq / va.len().max(1) as f64
        );
    }
    for (name, _) in &ib.channels {
        if ia.channel(name).is_none() {
            println!("{name}: only in {b}");
            same = false;
        }
    }
    if same {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
