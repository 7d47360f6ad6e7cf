//! Scratch folders and small EXR maps for the tests.

use brume::math::Rgb;
use std::path::{Path, PathBuf};

/// A folder for this test process under the system's temporary directory (created if absent).
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("brume-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Write `texels` (row-major, top row first) as an RGB float EXR.
pub fn write_rgb_exr(path: &Path, w: usize, h: usize, texels: &[Rgb]) {
    let ch = |c: usize| texels.iter().map(|t| t[c] as f32).collect::<Vec<f32>>();
    let img = brume::film::ExrImage {
        width: w,
        height: h,
        channels: vec![
            ("R".into(), ch(0)),
            ("G".into(), ch(1)),
            ("B".into(), ch(2)),
        ],
        attributes: vec![],
    };
    brume::film::write_exr(&img, path).unwrap();
}
