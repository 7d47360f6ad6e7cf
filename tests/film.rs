//! EXR round trip, header attributes and atomic writes.

use brume::film::{read_exr, write_exr, ExrImage, ExrMeta};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brume-film-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn exr_round_trip_keeps_values_and_header() {
    let dir = tmp("rt");
    let path = dir.join("img.exr");
    let (w, h) = (7, 5);
    let ch = |k: f32| {
        (0..w * h)
            .map(|i| i as f32 * k - 3.0 + 1e-7 * k)
            .collect::<Vec<f32>>()
    };
    let img = ExrImage {
        width: w,
        height: h,
        channels: vec![
            ("R".into(), ch(1.5)),
            ("G".into(), ch(-0.25)),
            ("B".into(), ch(1e6)),
            ("A".into(), ch(0.01)),
        ],
        attributes: vec![
            ("brume/scene".into(), ExrMeta::Text("x.toml".into())),
            ("brume/spp".into(), ExrMeta::Int(64)),
            ("brume/render_seconds".into(), ExrMeta::Float(1.25)),
        ],
    };
    write_exr(&img, &path).unwrap();
    let back = read_exr(&path).unwrap();
    assert_eq!((back.width, back.height), (w, h));
    for (name, data) in &img.channels {
        assert_eq!(
            back.channel(name).unwrap(),
            data.as_slice(),
            "channel {name}"
        );
    }
    for (k, v) in &img.attributes {
        assert_eq!(back.attribute(k), Some(v), "attribute {k}");
    }
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn a_failed_write_keeps_the_previous_file() {
    let dir = tmp("atomic");
    let path = dir.join("img.exr");
    std::fs::write(&path, b"previous").unwrap();
    let bad = ExrImage {
        width: 2,
        height: 2,
        channels: vec![("R".into(), vec![0.0; 3])],
        attributes: vec![],
    };
    assert!(write_exr(&bad, &path).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"previous");
}
