//! A checkpoint is trusted only when it is intact and belongs to the render being resumed: a
//! flipped bit, an out-of-range ("NaN") sum, an edited pass count, a truncated file, another
//! brume version or a changed input file (a grid, a pbrt `Include`) is refused on `--resume`
//! with an error naming the file, and neither the checkpoint nor the output is touched.

mod common;
use common::child::{brume, stderr, tmpdir};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Output;

/// A 4³ u8 raw grid scene reading `grid.raw` (next to it).
const SCENE: &str = r#"
[integrator]
type = "path"
[camera]
type = "perspective"
position = [0.5, 0.5, 3]
look_at = [0.5, 0.5, 0.5]
[film]
resolution = [10, 8]
[grids.density]
type = "raw"
file = "grid.raw"
dims = [4, 4, 4]
kind = "u8"
spacing = [0.25, 0.25, 0.25]
[[medium]]
type = "grid"
density = "density"
scale = 0.02
sigma_s = 2.0
sigma_a = 0.5
[[light]]
type = "directional"
direction = [-1, -1, -1]
irradiance = 2.0
"#;

/// Start `scene` and stop it at once with a checkpoint; returns (output, checkpoint).
fn stopped_render(scene: &Path) -> (PathBuf, PathBuf) {
    let out = scene.with_file_name("o.exr");
    let o = brume()
        .arg("render")
        .arg(scene)
        .args(["--spp", "40", "--seed", "3", "--time-limit", "0.000001"])
        .args(["--checkpoint", "1000", "--quiet", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let ckpt = PathBuf::from(format!("{}.checkpoint", out.display()));
    assert!(ckpt.exists(), "no checkpoint written");
    (out, ckpt)
}

fn resume(scene: &Path, out: &Path) -> Output {
    brume()
        .arg("render")
        .arg(scene)
        .args(["--spp", "40", "--seed", "3", "--resume", "--quiet", "-o"])
        .arg(out)
        .output()
        .unwrap()
}

/// A film file's parts: header JSON and the decompressed payload.
fn open(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let hlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[16..16 + hlen]).unwrap();
    let at = 16 + hlen;
    let plen = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[at + 8..at + 8 + plen])
        .read_to_end(&mut raw)
        .unwrap();
    (header, raw)
}

/// The film file with `header` and `raw`, sealed again (what a deliberate edit looks like).
fn close(bytes: &[u8], header: &serde_json::Value, raw: &[u8]) -> Vec<u8> {
    let json = serde_json::to_vec(header).unwrap();
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(raw).unwrap();
    let payload = z.finish().unwrap();
    let mut out = bytes[..12].to_vec();
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&[0; 16]);
    brume::film::filmfile::reseal(&mut out);
    out
}

#[test]
fn a_corrupted_checkpoint_is_refused_on_resume() {
    let d = tmpdir("corrupt");
    let scene = d.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    std::fs::write(d.join("grid.raw"), (0..64u8).collect::<Vec<_>>()).unwrap();
    let (out, ckpt) = stopped_render(&scene);
    let good = std::fs::read(&ckpt).unwrap();
    let (header, raw) = open(&good);
    let done = header["done"].as_u64().unwrap();
    assert!(
        done < 40,
        "the render was to stop early, it did {done} passes"
    );

    let refused = |bytes: &[u8], expect: &str, what: &str| {
        std::fs::write(&ckpt, bytes).unwrap();
        std::fs::write(&out, b"previous image").unwrap();
        let o = resume(&scene, &out);
        assert!(!o.status.success(), "{what}: resumed");
        let e = stderr(&o);
        assert!(e.contains(expect), "{what}: {e}");
        assert!(e.contains("o.exr.checkpoint"), "{what}: names no file: {e}");
        assert_eq!(
            std::fs::read(&ckpt).unwrap(),
            bytes,
            "{what}: checkpoint changed"
        );
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"previous image",
            "{what}: output"
        );
    };
    // Flipped bits: in the magic-adjacent header, the JSON, the payload and the seal.
    for at in [9, 20, good.len() / 2, good.len() - 40, good.len() - 1] {
        let mut b = good.clone();
        b[at] ^= 0x04;
        refused(&b, "checksum", &format!("bit at {at}"));
    }
    refused(&good[..good.len() - 100], "checksum", "truncated");
    refused(
        &good[..20],
        "not a brume checkpoint",
        "truncated to 20 bytes",
    );
    // A sum no film can hold (what a NaN or an overflow becomes), behind a valid seal.
    let mut r = raw.clone();
    r[4..20].copy_from_slice(&i128::MAX.to_le_bytes());
    refused(
        &close(&good, &header, &r),
        "fixed-point range",
        "sum out of range",
    );
    let mut r = raw.clone();
    r[20..36].copy_from_slice(&i128::MIN.to_le_bytes());
    refused(
        &close(&good, &header, &r),
        "fixed-point range",
        "negative extreme",
    );
    // A raised or lowered pass count: alone, and with the sample range to match.
    for d2 in [done + 1, done.saturating_sub(1)] {
        if d2 == done {
            continue;
        }
        let mut h = header.clone();
        h["done"] = d2.into();
        refused(
            &close(&good, &h, &raw),
            "passes done",
            &format!("done {d2}"),
        );
        h["samples"] = serde_json::json!([0, d2]);
        refused(
            &close(&good, &h, &raw),
            "sample counts do not match",
            &format!("done and samples {d2}"),
        );
    }
    // One pixel's count changed.
    let mut r = raw.clone();
    r[0..4].copy_from_slice(&(done as u32 + 1).to_le_bytes());
    refused(
        &close(&good, &header, &r),
        "sample counts do not match",
        "pixel count",
    );
    // Another brume version.
    let mut h = header.clone();
    h["brume_version"] = "0.0.1".into();
    refused(&close(&good, &h, &raw), "brume 0.0.1", "version");

    // The editor itself is faithful: re-sealing unchanged contents resumes to the full image.
    std::fs::write(&ckpt, close(&good, &header, &raw)).unwrap();
    let o = resume(&scene, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = brume::film::read_exr(&out).unwrap();
    assert!(matches!(
        img.attribute("brume/spp"),
        Some(brume::film::ExrMeta::Int(40))
    ));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn resume_notices_a_changed_grid_file() {
    let d = tmpdir("grid");
    let scene = d.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let grid = d.join("grid.raw");
    std::fs::write(&grid, (0..64u8).collect::<Vec<_>>()).unwrap();
    let (out, ckpt) = stopped_render(&scene);
    let before = std::fs::read(&ckpt).unwrap();
    // The same size, one voxel denser: only the contents tell.
    let mut data: Vec<u8> = (0..64u8).collect();
    data[37] += 100;
    std::fs::write(&grid, &data).unwrap();
    let o = resume(&scene, &out);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("grid.raw") && e.contains("changed"), "{e}");
    assert_eq!(std::fs::read(&ckpt).unwrap(), before);
    // Restored, it resumes.
    std::fs::write(&grid, (0..64u8).collect::<Vec<_>>()).unwrap();
    let o = resume(&scene, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    // The scene file itself is an input too.
    let (out, _) = stopped_render(&scene);
    std::fs::write(&scene, SCENE.replace("sigma_a = 0.5", "sigma_a = 0.6")).unwrap();
    let e = stderr(&resume(&scene, &out));
    assert!(e.contains("s.toml") && e.contains("changed"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn resume_notices_a_changed_pbrt_include() {
    let d = tmpdir("pbrt");
    let main = d.join("main.pbrt");
    std::fs::write(
        &main,
        r#"LookAt 0 0 4  0 0 0  0 1 0
Camera "perspective" "float fov" [ 40 ]
Film "rgb" "integer xresolution" [ 10 ] "integer yresolution" [ 8 ]
Sampler "independent" "integer pixelsamples" 40
Integrator "volpath" "integer maxdepth" [ 4 ]
WorldBegin
LightSource "distant" "point3 from" [ 2 3 1 ] "point3 to" [ 0 0 0 ] "rgb L" [ 2 2 2 ]
Include "medium.pbrt"
AttributeBegin
  MediumInterface "fog" ""
  Material "interface"
  Shape "sphere" "float radius" 1
AttributeEnd
"#,
    )
    .unwrap();
    let medium = |sa: f64| {
        format!(
            "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n    \"rgb sigma_a\" [ {sa} {sa} {sa} ] \"rgb sigma_s\" [ 1 1 1 ]\n"
        )
    };
    std::fs::write(d.join("medium.pbrt"), medium(0.1)).unwrap();
    let (out, ckpt) = stopped_render(&main);
    let before = std::fs::read(&ckpt).unwrap();
    std::fs::write(d.join("medium.pbrt"), medium(0.9)).unwrap();
    let o = resume(&main, &out);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("medium.pbrt") && e.contains("changed"), "{e}");
    assert_eq!(std::fs::read(&ckpt).unwrap(), before);
    std::fs::remove_dir_all(&d).ok();
}
