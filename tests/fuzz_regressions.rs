//! Inputs the fuzz targets (`fuzz/`, see `fuzz/README.md`) found to crash or hang brume, one
//! test per class, each reduced to a few bytes or one scene edit: every one must now give a
//! clear error (or an image), never a panic.

use brume::film::filmfile::{read_film_bytes, reseal, write_film_file, FileKind, FilmHeader};
use brume::film::Film;
use std::io::{Read, Write};
use std::path::Path;

/// A valid 1×1 film file with one sample (as `--checkpoint` writes it).
fn film_file() -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("brume-fuzzreg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("one.ckpt");
    let mut film = Film::new(1, 1);
    film.add(0, 0, brume::film::SampleValue::default());
    let header = FilmHeader {
        kind: FileKind::Checkpoint,
        brume_version: env!("CARGO_PKG_VERSION").into(),
        build_id: brume::film::filmfile::BUILD_ID.into(),
        build_commit: brume::film::filmfile::BUILD_COMMIT.into(),
        width: 1,
        height: 1,
        window: [0, 0, 1, 1],
        frame_size: None,
        seed: 1,
        strata_spp: 1,
        samples: [0, 1],
        done: 1,
        scene_hash: 0,
        inputs: Vec::new(),
        frame: None,
        scene_file: String::new(),
        tone: None,
        aov_layers: Vec::new(),
        seconds: 0.0,
        total_samples: 0,
        aovs: false,
        adaptive: false,
    };
    write_film_file(&path, &header, &film, None).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

/// The header (as JSON) and the uncompressed payload of a film file.
fn open(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let hlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[16..16 + hlen]).unwrap();
    let at = 16 + hlen;
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[at + 8..bytes.len() - 16])
        .read_to_end(&mut raw)
        .unwrap();
    (header, raw)
}

/// A sealed film file with `header` and `raw`.
fn close(header: &serde_json::Value, raw: &[u8]) -> Vec<u8> {
    let json = serde_json::to_vec(header).unwrap();
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(raw).unwrap();
    let payload = z.finish().unwrap();
    let mut out = b"BRUMEFLM".to_vec();
    out.extend_from_slice(&brume::film::filmfile::FORMAT.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&[0; 16]);
    reseal(&mut out);
    out
}

fn read_err(bytes: &[u8]) -> String {
    match read_film_bytes(Path::new("fuzz.ckpt"), bytes) {
        Ok((h, ..)) => panic!("accepted a {}×{} film", h.width, h.height),
        Err(e) => e.to_string(),
    }
}

#[test]
fn film_file_sizes_that_overflow_are_refused() {
    let good = film_file();
    let (header, raw) = open(&good);
    assert!(read_film_bytes(Path::new("fuzz.ckpt"), &good).is_ok());
    // checkpoint_read: a payload length of 2⁶⁴ − 1 overflowed the file-size check.
    let mut b = good.clone();
    let hlen = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    b[16 + hlen..24 + hlen].copy_from_slice(&u64::MAX.to_le_bytes());
    reseal(&mut b);
    let e = read_err(&b);
    assert!(
        e.contains("fuzz.ckpt") && e.contains("payload length"),
        "{e}"
    );
    // A 2³¹ × 2³¹ film needs 2⁶² × 436 payload bytes, which wraps to 0 in 64 bits: with an
    // empty payload it passed the size check and then allocated 2⁶² pixels (an abort).
    let mut h = header.clone();
    h["width"] = (1u64 << 31).into();
    h["height"] = (1u64 << 31).into();
    h["total_samples"] = 0.into();
    let e = read_err(&close(&h, &[]));
    assert!(e.contains("cannot be held"), "{e}");
    // The largest resolution the header can state, with the 1×1 payload: a size mismatch.
    h["width"] = u32::MAX.into();
    h["height"] = 1.into();
    let e = read_err(&close(&h, &raw));
    assert!(e.contains("payload holds"), "{e}");
}

/// Runs `f` on a thread and fails the test if it takes longer than `secs` (a hang).
fn bounded<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("{what}: not done after {secs} s (a hang)"))
}

/// A bundled scene's text with `from` replaced by `to`, and its path.
fn bundled(name: &str, from: &str, to: &str) -> (String, std::path::PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{name} has no `{from}`");
    (text.replacen(from, to, 1), path)
}

#[test]
fn an_absurd_velocity_is_refused_instead_of_dilating_forever() {
    // scene_extremes: `velocity_scale = -4294967295` in plume_sequence.toml moves the density by
    // ~10¹⁰ voxels over the shutter; the brick-level dilation of its majorant then looped over
    // (2k+1)³ offsets with k ~ 10⁹ per brick (and an i32 overflow), so the build never ended.
    let (text, path) = bundled(
        "plume_sequence.toml",
        "velocity_scale = 4.0",
        "velocity_scale = -4294967295",
    );
    let r = bounded(120, "building the scene", move || {
        let opts = brume::scene::LoadOptions {
            max_memory: Some(256 << 20),
            sanitize: false,
        };
        brume::scene::load_str_with(&text, &path, &opts).map(|_| ())
    });
    let e = r
        .expect_err("a displacement of 10¹⁰ voxels cannot be bounded")
        .to_string();
    assert!(
        e.contains("plume_sequence.toml") && e.contains("velocity_scale") && e.contains("voxels"),
        "{e}"
    );
    // The scene as bundled still builds (its motion is modest).
    let (text, path) = bundled(
        "plume_sequence.toml",
        "velocity_scale = 4.0",
        "velocity_scale = 4.0",
    );
    bounded(120, "building the scene", move || {
        brume::scene::load_str_with(&text, &path, &brume::scene::LoadOptions::default()).map(|_| ())
    })
    .unwrap();
}

#[test]
fn procedural_noise_at_huge_coordinates_stays_in_range() {
    // scene_extremes: `frequency = 9223372036854775807` in cloud.toml's noise put the lattice
    // at i64::MAX, where the next lattice point overflowed (a panic with overflow checks, as in
    // debug and fuzz builds). The noise must stay a finite value in [−1, 1] at any point.
    use brume::grid::procedural::value_noise;
    use glam::DVec3;
    for p in [
        DVec3::splat(9.2e18),
        DVec3::splat(-9.3e18),
        DVec3::new(1e300, -1e300, 0.5),
        DVec3::splat(f64::MAX),
    ] {
        let v = value_noise(7, p);
        assert!(v.is_finite() && (-1.0..=1.0).contains(&v), "{p}: {v}");
    }
    // The bundled scene with that frequency builds.
    let (text, path) = bundled(
        "cloud.toml",
        "frequency = 0.8",
        "frequency = 9223372036854775807",
    );
    let opts = brume::scene::LoadOptions {
        max_memory: Some(64 << 20),
        sanitize: false,
    };
    let text = text.replace("resolution = [110, 56, 80]", "resolution = [8, 8, 8]");
    bounded(120, "building the scene", move || {
        brume::scene::load_str_with(&text, &path, &opts).map(|_| ())
    })
    .unwrap();
}

#[test]
fn a_long_shutter_dilates_the_majorant_in_linear_time() {
    // scene_extremes: plume_sequence.toml with `shutter = [-0.25, 4294967295]` and
    // `fps = 4294967295` moves the density by hundreds of voxels over the shutter; the
    // voxel-level max filter of the motion-blur majorant scanned the whole window for every
    // voxel (O(n·r): 10¹⁰ steps for a 2²⁶-voxel padded box), so the build did not end for
    // minutes. A sliding-window maximum makes it O(n).
    let (text, path) = bundled("plume_sequence.toml", "fps = 24", "fps = 4294967295");
    let text = text.replace("shutter = [-0.25, 0.25]", "shutter = [-0.25, 4294967295]");
    let r = bounded(60, "building the scene", move || {
        let opts = brume::scene::LoadOptions {
            max_memory: Some(256 << 20),
            sanitize: false,
        };
        brume::scene::load_str_with(&text, &path, &opts).map(|_| ())
    });
    r.unwrap();
}

/// A small EXR file (4×4, R G B) whose header claims a `w`×`h` data window (`exr_env` found a
/// 2.5 KB file claiming 536870944×24 pixels).
fn exr_claiming(dir: &Path, w: i32, h: i32) -> std::path::PathBuf {
    let path = dir.join(format!("claim-{w}x{h}.exr"));
    let img = brume::film::ExrImage {
        width: 4,
        height: 4,
        channels: ["R", "G", "B"]
            .iter()
            .map(|c| (c.to_string(), vec![0.5f32; 16]))
            .collect(),
        attributes: Vec::new(),
    };
    brume::film::write_exr(&img, &path).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let key = b"dataWindow\0box2i\0";
    let at = bytes
        .windows(key.len())
        .position(|k| k == key)
        .expect("a dataWindow attribute")
        + key.len()
        + 4;
    for (i, v) in [0, 0, w - 1, h - 1].iter().enumerate() {
        bytes[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
    }
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn an_exr_header_claiming_more_than_the_machine_holds_is_refused_before_decoding() {
    let dir = std::env::temp_dir().join(format!("brume-fuzzreg-exr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 2²⁹ × 2²⁰ pixels of three channels: about 13 PB decoded, beyond any machine. Before the
    // fix the decoder allocated it from the header and the process aborted.
    let path = exr_claiming(&dir, 1 << 29, 1 << 20);
    let p = path.clone();
    let e = bounded(60, "load_env_map", move || {
        brume::scene::load_env_map(&p).err().map(|e| e.to_string())
    })
    .expect("a map that cannot fit is refused");
    assert!(
        e.contains("claim-") && e.contains("needs an estimated") && e.contains("memory"),
        "{e}"
    );
    let p = path.clone();
    let e = bounded(60, "read_exr", move || {
        brume::film::read_exr(&p).err().map(|e| e.to_string())
    })
    .expect("an image that cannot fit is refused");
    assert!(
        e.contains("the EXR image") && e.contains("claim-") && e.contains("needs an estimated"),
        "{e}"
    );
    // The estimate a scene checks against its budget says so too.
    let bytes = brume::light::env_map_bytes(&path).unwrap();
    assert!(bytes >= (1u64 << 49) * 96, "{bytes}");
    std::fs::remove_dir_all(&dir).unwrap();
}
