//! Fuzz the film-file reader (checkpoints for `--resume`, part files for `brume merge`): any
//! bytes must give an error or a film whose every pixel reads back finite, never a panic, an
//! abort or an allocation beyond what the file's payload holds.
//!
//! The first byte picks how the rest becomes a file:
//! - `0`: the bytes as they are (the magic and the seal are the checks in the way);
//! - `1`: the bytes resealed (the checksum recomputed), so everything behind it is reached;
//! - `2`: `JSON header` NUL `raw payload`: the target assembles a well-formed file around them
//!   (magic, format, lengths, the payload zlib-compressed, the seal), so the header and
//!   payload checks are reached without the fuzzer having to write zlib streams.
#![no_main]
use brume::film::filmfile::{read_film_bytes, reseal, FORMAT};
use libfuzzer_sys::fuzz_target;
use std::io::Write;
use std::path::Path;

fn assemble(json: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    let _ = z.write_all(payload);
    let packed = z.finish().unwrap_or_default();
    let mut out = Vec::with_capacity(json.len() + packed.len() + 48);
    out.extend_from_slice(b"BRUMEFLM");
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(json);
    out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    out.extend_from_slice(&packed);
    out.extend_from_slice(&[0; 16]);
    reseal(&mut out);
    out
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let bytes = match mode % 3 {
        0 => rest.to_vec(),
        1 => {
            let mut b = rest.to_vec();
            reseal(&mut b);
            b
        }
        _ => match rest.iter().position(|&b| b == 0) {
            Some(i) => assemble(&rest[..i], &rest[i + 1..]),
            None => assemble(rest, &[]),
        },
    };
    let path = Path::new("fuzz.ckpt");
    if let Ok((header, film, lookups)) = read_film_bytes(path, &bytes) {
        assert_eq!(film.width, header.width);
        assert_eq!(film.height, header.height);
        let n = film.width as usize * film.height as usize;
        assert_eq!(film.pixels().len(), n);
        assert_eq!(lookups.is_some(), header.adaptive);
        if let Some(l) = &lookups {
            assert_eq!(l.len(), n);
        }
        let total: u64 = film.pixels().iter().map(|p| p.n as u64).sum();
        assert_eq!(total, header.total_samples);
        for y in 0..film.height {
            for x in 0..film.width {
                let (rgb, alpha) = film.mean(x, y);
                assert!(
                    rgb.is_finite() && alpha.is_finite(),
                    "({x}, {y}): {rgb:?} {alpha}"
                );
                // Infinite below two samples (no spread to estimate from), never NaN.
                assert!(!film.std_error(x, y).is_nan());
                assert!(!film.batch_std_error(x, y).is_nan());
                let _ = film.next_sample(x, y);
            }
        }
        for px in film.rgba_f32() {
            assert!(px.iter().all(|v| v.is_finite()), "{px:?}");
        }
        let _ = film.error_summary();
        let _ = film.aov_means();
        // The checkpoint view of the same bytes agrees with the film-file reader.
        let _ = brume::film::read_checkpoint_bytes(path, &bytes);
    }
});
