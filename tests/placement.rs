//! Grid placement (`up_axis`, `scale`, `rotate`, `translate`) and `brume info`'s world box of the
//! active voxels.

mod common;

use brume::medium::Medium;
use glam::DVec3;
use std::path::Path;

fn density_transform(placement: &str) -> brume::grid::Transform {
    let text = format!(
        r#"[camera]
type = "perspective"
position = [0, 0, 5]
look_at = [0, 0, 0]
[grids.d]
type = "procedural"
field = {{ type = "gaussians", blobs = [{{ centre = [3, 3, 3], sigma = 1, weight = 1 }}] }}
bake = {{ min = [0, 0, 0], max = [7, 7, 7], resolution = [8, 8, 8] }}
{placement}
[[medium]]
type = "grid"
density = "d"
"#
    );
    let s = common::scenes::scene(&text);
    let Medium::Grid(g) = &s.media[0] else {
        panic!()
    };
    *g.density.transform()
}

#[test]
fn placement_moves_the_grid_in_the_world() {
    let plain = density_transform("");
    let v = DVec3::new(1.0, 2.0, 3.0);
    assert!((plain.index_to_world_point(v) - v).length() < 1e-12);
    // Z-up to Y-up: (x, y, z) ↦ (x, z, −y).
    let z = density_transform("up_axis = \"z\"");
    assert!((z.index_to_world_point(v) - DVec3::new(1.0, 3.0, -2.0)).length() < 1e-12);
    // Then scale 2, 90° about y ((x, y, z) ↦ (z, y, −x)), then translate.
    let all =
        density_transform("up_axis = \"z\"\nscale = 2\nrotate = [0, 90, 0]\ntranslate = [1, 2, 3]");
    let want = DVec3::new(-4.0, 6.0, -2.0) + DVec3::new(1.0, 2.0, 3.0);
    assert!(
        (all.index_to_world_point(v) - want).length() < 1e-12,
        "{:?}",
        all.index_to_world_point(v)
    );
    let xyz = density_transform("scale = [1, 2, 3]");
    assert!((xyz.index_to_world_point(v) - DVec3::new(1.0, 4.0, 9.0)).length() < 1e-12);
    for (bad, key) in [
        ("scale = 0", "grids.d.scale"),
        ("up_axis = \"w\"", "grids.d"),
        ("rotate = [0, 1]", "grids.d"),
    ] {
        let text = format!(
            "[camera]\ntype = \"perspective\"\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[grids.d]\ntype = \"procedural\"\nfield = {{ type = \"gaussians\", blobs = [{{ centre = [3, 3, 3], sigma = 1, weight = 1 }}] }}\nbake = {{ min = [0, 0, 0], max = [7, 7, 7], resolution = [8, 8, 8] }}\n{bad}\n"
        );
        let e = brume::scene::Scene::from_str(&text, Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && e.contains("p.toml:9"), "{bad}: {e}");
    }
}

#[test]
fn info_reports_the_world_box_of_the_active_voxels() {
    let vdb = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/data/smoke_plume.vdb");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_brume"))
        .args(["info", "--json"])
        .arg(&vdb)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let g = &v["grids"][0];
    let f = |x: &serde_json::Value| -> [[f64; 3]; 2] { serde_json::from_value(x.clone()).unwrap() };
    let active = f(&g["world_bbox_active"]);
    let bricks = f(&g["brume"][0]["world_bbox"]);
    let index: [[i32; 3]; 2] = serde_json::from_value(g["index_bbox"].clone()).unwrap();
    let voxel: [f64; 3] = serde_json::from_value(g["voxel_size"].clone()).unwrap();
    for a in 0..3 {
        // Inside the brick box, strictly (the brick box is padded), and as wide as the active
        // index box times the voxel size.
        assert!(
            active[0][a] > bricks[0][a] && active[1][a] < bricks[1][a],
            "{active:?} {bricks:?}"
        );
        let width = (index[1][a] - index[0][a]) as f64 * voxel[a];
        assert!((active[1][a] - active[0][a] - width).abs() < 1e-9 * width.max(1.0));
    }
    let text = std::process::Command::new(env!("CARGO_BIN_EXE_brume"))
        .arg("info")
        .arg(&vdb)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains("world_bbox_active"));
}
