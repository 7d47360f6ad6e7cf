//! Raw and NRRD readers: round trips through temporary files, every type and byte order, gzip,
//! detached headers, and error messages.

use brume::grid::nrrd;
use brume::grid::raw::{Endian, RawDesc, ScalarKind};
use glam::{DVec3, IVec3};
use std::io::Write;
use std::path::PathBuf;

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-grid-io-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const DIMS: [usize; 3] = [5, 3, 9];

/// Test values representable in every type: 0..=100 with a pattern.
fn value(x: usize, y: usize, z: usize) -> f64 {
    ((x * 7 + y * 13 + z * 3) % 101) as f64
}

fn encode(kind: ScalarKind, endian: Endian) -> Vec<u8> {
    let mut out = Vec::new();
    for z in 0..DIMS[2] {
        for y in 0..DIMS[1] {
            for x in 0..DIMS[0] {
                let v = value(x, y, z);
                let le = endian == Endian::Little;
                macro_rules! put {
                    ($e:expr) => {
                        out.extend_from_slice(&if le {
                            $e.to_le_bytes()
                        } else {
                            $e.to_be_bytes()
                        })
                    };
                }
                match kind {
                    ScalarKind::U8 => out.push(v as u8),
                    ScalarKind::I8 => out.push((v as i8 - 50) as u8),
                    ScalarKind::U16 => put!(v as u16 * 600),
                    ScalarKind::I16 => put!(v as i16 * -300),
                    ScalarKind::U32 => put!(v as u32 * 70000),
                    ScalarKind::I32 => put!(v as i32 * -70000),
                    ScalarKind::F32 => put!(v as f32 * 0.25),
                    ScalarKind::F64 => put!(v * -0.5),
                }
            }
        }
    }
    out
}

fn expected(kind: ScalarKind, v: f64) -> f32 {
    (match kind {
        ScalarKind::U8 => v,
        ScalarKind::I8 => v - 50.0,
        ScalarKind::U16 => v * 600.0,
        ScalarKind::I16 => v * -300.0,
        ScalarKind::U32 => v * 70000.0,
        ScalarKind::I32 => v * -70000.0,
        ScalarKind::F32 => v * 0.25,
        ScalarKind::F64 => v * -0.5,
    }) as f32
}

const KINDS: [(ScalarKind, &str); 8] = [
    (ScalarKind::U8, "uchar"),
    (ScalarKind::I8, "signed char"),
    (ScalarKind::U16, "ushort"),
    (ScalarKind::I16, "short"),
    (ScalarKind::U32, "uint"),
    (ScalarKind::I32, "int"),
    (ScalarKind::F32, "float"),
    (ScalarKind::F64, "double"),
];

fn check_grid(g: &brume::grid::Grid, kind: ScalarKind) {
    for z in 0..DIMS[2] {
        for y in 0..DIMS[1] {
            for x in 0..DIMS[0] {
                let got = g.value(IVec3::new(x as i32, y as i32, z as i32));
                assert_eq!(
                    got,
                    expected(kind, value(x, y, z)),
                    "{kind:?} at {x},{y},{z}"
                );
            }
        }
    }
}

#[test]
fn raw_round_trips_every_type_and_endianness() {
    let dir = tmp_dir("raw");
    for (kind, _) in KINDS {
        for endian in [Endian::Little, Endian::Big] {
            let path = dir.join(format!("{kind:?}-{endian:?}.raw"));
            let mut bytes = vec![0xAB; 16];
            bytes.extend(encode(kind, endian));
            std::fs::write(&path, &bytes).unwrap();
            let desc = RawDesc {
                path: path.clone(),
                dims: DIMS,
                kind,
                endian,
                spacing: [0.5, 1.0, 2.0],
                origin: [1.0, 2.0, 3.0],
                header_bytes: 16,
            };
            let g = desc.load("scan").unwrap();
            check_grid(&g, kind);
            let w = g
                .transform()
                .index_to_world_point(DVec3::new(2.0, 1.0, 3.0));
            assert!((w - DVec3::new(2.0, 3.0, 9.0)).length() < 1e-12);
            // One byte short: the message names the file and both sizes.
            std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
            let e = desc.load("scan").unwrap_err().to_string();
            let want = 16 + DIMS.iter().product::<usize>() * kind.size();
            assert!(e.contains(&path.display().to_string()), "{e}");
            assert!(e.contains(&format!("needs {want} bytes")), "{e}");
            assert!(e.contains(&format!("file has {}", want - 1)), "{e}");
        }
    }
    let bad = RawDesc {
        path: dir.join("none.raw"),
        dims: [0, 1, 1],
        kind: ScalarKind::U8,
        endian: Endian::Little,
        spacing: [1.0; 3],
        origin: [0.0; 3],
        header_bytes: 0,
    };
    assert!(bad.load("x").is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

fn header(type_name: &str, endian: &str, encoding: &str, extra: &str) -> String {
    format!(
        "NRRD0004\n# comment\ntype: {type_name}\ndimension: 3\nsizes: {} {} {}\nendian: {endian}\n\
         encoding: {encoding}\nspace: left-posterior-superior\n\
         space directions: (0.5,0,0) (0,0.25,0) (0,0.1,2)\nspace origin: (1,2,3)\nkey:=value\n{extra}",
        DIMS[0], DIMS[1], DIMS[2]
    )
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

#[test]
fn nrrd_attached_detached_raw_and_gzip() {
    let dir = tmp_dir("nrrd");
    for (kind, tname) in KINDS {
        for (endian, ename) in [(Endian::Little, "little"), (Endian::Big, "big")] {
            let data = encode(kind, endian);
            for gz in [false, true] {
                let enc = if gz { "gzip" } else { "raw" };
                let payload = if gz { gzip(&data) } else { data.clone() };
                // Attached.
                let p = dir.join(format!("{kind:?}-{ename}-{enc}.nrrd"));
                let mut f = header(tname, ename, enc, "\n").into_bytes();
                f.extend_from_slice(&payload);
                std::fs::write(&p, &f).unwrap();
                let g = nrrd::load(&p, "n").unwrap();
                check_grid(&g, kind);
                let w = g
                    .transform()
                    .index_to_world_point(DVec3::new(2.0, 1.0, 3.0));
                assert!((w - DVec3::new(2.0, 2.55, 9.0)).length() < 1e-12, "{w}");
                // Detached, data file relative to the header.
                let sub = dir.join("d");
                std::fs::create_dir_all(&sub).unwrap();
                let dname = format!("{kind:?}-{ename}.{enc}");
                std::fs::write(sub.join(&dname), &payload).unwrap();
                let h = dir.join(format!("{kind:?}-{ename}-{enc}.nhdr"));
                std::fs::write(
                    &h,
                    header(tname, ename, enc, &format!("data file: d/{dname}\n")),
                )
                .unwrap();
                check_grid(&nrrd::load(&h, "n").unwrap(), kind);
            }
        }
    }
    // ASCII with spacings and a line skip.
    let mut text = String::from("skip me\n");
    for z in 0..DIMS[2] {
        for y in 0..DIMS[1] {
            for x in 0..DIMS[0] {
                text += &format!("{} ", value(x, y, z));
            }
        }
    }
    let p = dir.join("a.nrrd");
    let h = format!(
        "NRRD0001\ntype: uchar\ndimension: 3\nsizes: 5 3 9\nspacings: 2 nan 3\nencoding: ascii\nline skip: 1\n\n{text}"
    );
    std::fs::write(&p, h).unwrap();
    let g = nrrd::load(&p, "a").unwrap();
    check_grid(&g, ScalarKind::U8);
    assert!((g.transform().voxel_size() - DVec3::new(2.0, 1.0, 3.0)).length() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nrrd_errors_name_file_and_line() {
    let dir = tmp_dir("nrrd-err");
    let cases: [(&str, String, &str); 6] = [
        (
            "badline",
            "NRRD0004\ntype: float\ndimension 3\n\n".into(),
            "line 3",
        ),
        (
            "badtype",
            "NRRD0004\ntype: quaternion\n\n".into(),
            "line 2: field `type`",
        ),
        (
            "badsizes",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 x 4\n\n".into(),
            "line 4: field `sizes`",
        ),
        ("magic", "PNG\n".into(), "line 1"),
        (
            "short",
            format!("{}\n{}", header("float", "little", "raw", ""), "abcd"),
            "needs 540 bytes",
        ),
        (
            "gzshort",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 3 9\nencoding: gzip\n\n".into(),
            "gzip",
        ),
    ];
    for (name, content, want) in cases {
        let p = dir.join(format!("{name}.nrrd"));
        let mut bytes = content.into_bytes();
        if name == "gzshort" {
            bytes.extend(gzip(&[1, 2, 3]));
        }
        std::fs::write(&p, bytes).unwrap();
        let e = nrrd::load(&p, "e").unwrap_err().to_string();
        assert!(
            e.contains(&p.display().to_string()) && e.contains(want),
            "{name}: {e}"
        );
    }
    // Garbage bytes never panic.
    let mut s = 12345u64;
    for i in 0..200 {
        let mut b =
            b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\n".to_vec();
        for _ in 0..(i % 64) {
            s = brume::sampler::mix64(s);
            b.push(s as u8);
        }
        let cut = (s as usize) % b.len();
        let p = dir.join("fuzz.nrrd");
        std::fs::write(&p, &b[..cut.max(1)]).unwrap();
        let _ = nrrd::load(&p, "f");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
