//! Fuzz the whole pipeline of the bundled TOML scenes with extreme numbers: the first byte
//! picks a scene; each following pair of bytes picks one of its numeric literals and a value to
//! put there (±1e308, ±0, nan, inf, 4294967295, 2⁶⁴−1, the smallest subnormal, …; `0xff` takes
//! the next 8 bytes as an f64). The film is first shrunk to 4×4 (grid bakes to 8³) so a render
//! is cheap; the scene is then parsed, validated, built under a 64 MiB budget and rendered at
//! 1 spp on one thread with a 1 s time limit. It must give an error or an image whose every
//! pixel is finite — never a panic, an abort or a hang.
#![no_main]
use brume::render::{render, RenderOptions};
use brume::scene::{load_str_with, LoadOptions};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

#[path = "../../tests/common/literals.rs"]
mod literals;
use literals::numbers;

macro_rules! scenes {
    ($($p:literal),* $(,)?) => {
        [$((concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/", $p),
            include_str!(concat!("../../scenes/", $p)))),*]
    };
}

/// Every bundled TOML scene: (the path its relative data paths resolve against, its text).
const SCENES: [(&str, &str); 13] = scenes![
    "fog.toml",
    "cloud.toml",
    "explosion.toml",
    "glow.toml",
    "smoke.toml",
    "plume_sequence.toml",
    "viz_blobs_iso.toml",
    "viz_blobs_xray.toml",
    "viz_phantom_ea.toml",
    "viz_phantom_mip.toml",
    "pbrt/fog_box.toml",
    "bench/mitsuba_cube.toml",
    "bench/mitsuba_grid.toml",
];

const EXTREMES: [&str; 30] = [
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "0",
    "-0",
    "-0.0",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "-4294967295",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "2147483648",
    "65536",
    "1e-308",
    "5e-324",
    "-5e-324",
    "1e-45",
    "1e17",
    "1e100",
    "-1e100",
    "1e-12",
    "-1",
    "1",
    "0.5",
    "\"1e308\"",
];

/// The scene with its film at 4×4 and every grid bake at 8 per axis.
fn shrink(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("resolution = [") {
        let (head, tail) = rest.split_at(i + "resolution = [".len());
        out += head;
        let end = tail.find(']').unwrap_or(0);
        let n = tail[..end].split(',').count();
        out += &vec![if n == 2 { "4" } else { "8" }; n].join(", ");
        rest = &tail[end..];
    }
    out + rest
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, mut rest)) = data.split_first() else {
        return;
    };
    let (path, text) = SCENES[pick as usize % SCENES.len()];
    let text = shrink(text);
    let spans = numbers(&text);
    // (literal, replacement), at most 8 of them, the last choice for a literal winning.
    let mut edits: Vec<(usize, String)> = Vec::new();
    while edits.len() < 8 && rest.len() >= 2 {
        let (which, choice) = (rest[0] as usize % spans.len(), rest[1]);
        rest = &rest[2..];
        let value = if choice == 0xff && rest.len() >= 8 {
            let v = f64::from_le_bytes(rest[..8].try_into().unwrap_or([0; 8]));
            rest = &rest[8..];
            match v {
                v if v.is_nan() => "nan".to_string(),
                v if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.to_string(),
                v => format!("{v:e}"),
            }
        } else {
            EXTREMES[choice as usize % EXTREMES.len()].to_string()
        };
        edits.retain(|(w, _)| *w != which);
        edits.push((which, value));
    }
    edits.sort_by_key(|(w, _)| std::cmp::Reverse(*w));
    let mut mutated = text.clone();
    for (w, v) in &edits {
        let (a, b) = spans[*w];
        mutated.replace_range(a..b, v);
    }
    let opts = LoadOptions {
        max_memory: Some(64 << 20),
        sanitize: pick & 0x80 != 0,
    };
    let Ok((scene, _report)) = load_str_with(&mutated, Path::new(path), &opts) else {
        return;
    };
    let ropts = RenderOptions {
        spp: 1,
        seed: 1,
        threads: Some(1),
        time_limit: Some(1.0),
        ..Default::default()
    };
    if let Ok(out) = render(&scene, &ropts) {
        let f = &out.film;
        for y in 0..f.height {
            for x in 0..f.width {
                let (rgb, alpha) = f.mean(x, y);
                assert!(
                    rgb.is_finite() && alpha.is_finite(),
                    "pixel ({x}, {y}) = {rgb:?}, alpha {alpha}"
                );
            }
        }
    }
});
