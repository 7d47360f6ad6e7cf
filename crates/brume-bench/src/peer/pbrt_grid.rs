//! A brume scalar grid written as a pbrt-v4 `uniformgrid` medium, so pbrt and brume's pbrt front
//! end see the same density function (the grid-medium pbrt twins of the benchmark, e.g.
//! `scenes/pbrt/smoke_density.pbrt`, made by `examples/vdb_to_pbrt.rs`).
//!
//! Placement. brume holds value `(i, j, k)` at index position `(i, j, k)` (vertex-centred) with
//! the background outside; pbrt-v4's `uniformgrid` puts sample `(i, j, k)` at
//! `p0 + (p1 − p0)·((i, j, k) + ½)/n` in medium space (cell-centred), interpolates trilinearly
//! and reads 0 outside the samples, and clips the medium to `[p0, p1]`. The writer takes the
//! smallest index box `[lo, hi]` holding every nonzero value, pads it with one layer of zeros on
//! each side (`n = hi − lo + 3` samples per axis) and sets medium space = brume's index space
//! with `p0 = lo − 1.5`, `p1 = hi + 1.5`, so sample `s` sits at index `lo − 1 + s`: the two
//! trilinear fields coincide everywhere (both are 0 beyond the zero layer, where pbrt's clip
//! box ends half a voxel further out). The grid's index→world map becomes a `ConcatTransform`
//! (column-major, as pbrt reads it) inside the statement's `AttributeBegin`, and the medium's
//! enclosing interface box is the same `[p0, p1]` under it (it must be axis-aligned in world
//! space for brume: a grid without rotation).
//!
//! Parameters: the grid (background must be 0: pbrt reads 0 outside), the medium's name, and
//! the rest of the `MakeNamedMedium` parameter list as pbrt text (σa, σs, scale, g, ...).
//! Values are written with 8 significant digits (within an ulp of the f32 value).
//!
//! The smoke twin ([`SMOKE_TWIN`], [`smoke_density_text`]): the density of
//! `scenes/data/smoke_plume.vdb` as written is 1.2 MB of text, so it is not committed; the
//! bench writes it next to its copy of `scenes/pbrt/smoke.pbrt`, and
//! `cargo run --release --example vdb_to_pbrt -- --smoke-twin` writes
//! `scenes/pbrt/smoke_density.pbrt` (ignored by git) for rendering the twin by hand.

use brume::grid::{Grid, Storage};
use brume::{Error, Result};
use glam::{DMat4, IVec3};
use std::fmt::Write as _;
use std::path::Path;

/// A grid medium of a `.vdb` file made into a pbrt-v4 `Include` file.
pub struct GridTwin {
    /// The `.vdb` file, relative to the source tree.
    pub vdb: &'static str,
    pub grid: &'static str,
    /// The pbrt medium name the scene's interface refers to.
    pub medium: &'static str,
    /// The `Include` file name, beside the twin scene.
    pub include: &'static str,
    /// The other `MakeNamedMedium` parameters, one per line.
    pub params: &'static str,
}

/// `scenes/pbrt/smoke.pbrt`'s medium: `scenes/smoke.toml`'s grid, σs 9, σa 1, HG g 0.3.
pub const SMOKE_TWIN: GridTwin = GridTwin {
    vdb: "scenes/data/smoke_plume.vdb",
    grid: "density",
    medium: "smoke",
    include: "smoke_density.pbrt",
    params:
        "\"rgb sigma_a\" [ 1 1 1 ]\n\"rgb sigma_s\" [ 9 9 9 ]\n\"float scale\" 1\n\"float g\" 0.3",
};

/// The `Include` text of `twin`, its `.vdb` read from under `root`.
pub fn twin_text(twin: &GridTwin, root: &Path) -> Result<String> {
    let vdb = root.join(twin.vdb);
    let g = brume::vdb::load_grid(&vdb, twin.grid, Storage::F32)?;
    let head = format!(
        "# The grid \"{}\" of {} as pbrt-v4 medium \"{}\" (brume::bench::peer::twin_text).\n",
        twin.grid, twin.vdb, twin.medium
    );
    Ok(head + &uniformgrid_text(&g, twin.medium, twin.params)?)
}

/// [`twin_text`] of [`SMOKE_TWIN`].
pub fn smoke_density_text(root: &Path) -> Result<String> {
    twin_text(&SMOKE_TWIN, root)
}

/// The smallest inclusive index box holding every value ≠ 0, `None` for an all-zero grid.
pub fn nonzero_bbox(grid: &Grid) -> Option<(IVec3, IVec3)> {
    let (lo, hi) = grid.index_bbox()?;
    let mut b: Option<(IVec3, IVec3)> = None;
    for k in lo.z..=hi.z {
        for j in lo.y..=hi.y {
            for i in lo.x..=hi.x {
                let p = IVec3::new(i, j, k);
                if grid.value(p) != 0.0 {
                    b = Some(match b {
                        None => (p, p),
                        Some((a, c)) => (a.min(p), c.max(p)),
                    });
                }
            }
        }
    }
    b
}

fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.7e}");
    // Trim the mantissa's trailing zeros: "1.2500000e-1" → "1.25e-1".
    match s.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            if e == "0" {
                m.to_string()
            } else {
                format!("{m}e{e}")
            }
        }
        None => s,
    }
}

/// The pbrt-v4 text: `AttributeBegin`, the grid's transform, `MakeNamedMedium NAME
/// "uniformgrid"` with the padded density and `params`, its interface box, `AttributeEnd`.
pub fn uniformgrid_text(grid: &Grid, name: &str, params: &str) -> Result<String> {
    if grid.background() != 0.0 {
        return Err(Error::Invalid(format!(
            "grid \"{}\": background {} ≠ 0 (pbrt's uniformgrid reads 0 outside its samples)",
            grid.name(),
            grid.background()
        )));
    }
    let Some((lo, hi)) = nonzero_bbox(grid) else {
        return Err(Error::Invalid(format!(
            "grid \"{}\" holds no nonzero value",
            grid.name()
        )));
    };
    let n = hi - lo + IVec3::splat(3);
    let p0 = lo.as_dvec3() - 1.5;
    let p1 = hi.as_dvec3() + 1.5;
    let m = DMat4::from(*grid.transform().index_to_world());
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Grid \"{}\": nonzero index box {:?}..={:?} padded by one zero layer; medium space = \
         the grid's index space (written by brume::bench::peer::uniformgrid_text).",
        grid.name(),
        lo.to_array(),
        hi.to_array()
    );
    let _ = writeln!(t, "AttributeBegin");
    let cols: Vec<String> = m.to_cols_array().iter().map(|&v| number(v)).collect();
    let _ = writeln!(t, "  ConcatTransform [ {} ]", cols.join(" "));
    let _ = writeln!(
        t,
        "  MakeNamedMedium \"{name}\" \"string type\" \"uniformgrid\""
    );
    for line in params.lines().filter(|l| !l.trim().is_empty()) {
        let _ = writeln!(t, "    {}", line.trim());
    }
    let _ = writeln!(
        t,
        "    \"integer nx\" {} \"integer ny\" {} \"integer nz\" {}",
        n.x, n.y, n.z
    );
    let _ = writeln!(
        t,
        "    \"point3 p0\" [ {} {} {} ] \"point3 p1\" [ {} {} {} ]",
        p0.x, p0.y, p0.z, p1.x, p1.y, p1.z
    );
    let _ = write!(t, "    \"float density\" [");
    let mut count = 0usize;
    for k in 0..n.z {
        for j in 0..n.y {
            for i in 0..n.x {
                let v = grid.value(lo - IVec3::ONE + IVec3::new(i, j, k));
                if count % 16 == 0 {
                    let _ = write!(t, "\n     ");
                }
                let _ = write!(t, " {}", number(v as f64));
                count += 1;
            }
        }
    }
    let _ = writeln!(t, "\n    ]");
    let _ = writeln!(t, "  MediumInterface \"{name}\" \"\"");
    let _ = writeln!(t, "  Material \"interface\"");
    let (a, b) = (p0, p1);
    let _ = writeln!(
        t,
        "  Shape \"trianglemesh\"\n    \"point3 P\" [ {} {} {}  {} {} {}  {} {} {}  {} {} {}\n                 \
         {} {} {}  {} {} {}  {} {} {}  {} {} {} ]",
        a.x, a.y, a.z, b.x, a.y, a.z, b.x, b.y, a.z, a.x, b.y, a.z, //
        a.x, a.y, b.z, b.x, a.y, b.z, b.x, b.y, b.z, a.x, b.y, b.z
    );
    let _ = writeln!(
        t,
        "    \"integer indices\" [ 0 3 2  0 2 1  4 5 6  4 6 7  0 4 7  0 7 3\n                        \
         1 2 6  1 6 5  0 1 5  0 5 4  3 7 6  3 6 2 ]"
    );
    let _ = writeln!(t, "AttributeEnd");
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use brume::grid::Transform;
    use glam::DVec3;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(0.125), "1.25e-1");
        assert_eq!(number(-2.5), "-2.5");
        let v = 0.123_456_79_f32;
        let back: f32 = number(v as f64).parse().unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn pads_the_nonzero_box_with_zeros() {
        let mut data = vec![0.0f32; 4 * 4 * 4];
        data[1 + 4 * 2 + 16] = 0.5; // (1, 2, 1)
        data[2 + 4 * (2 + 4 * 2)] = 0.25; // (2, 2, 2)
        let g = Grid::from_dense(
            "d",
            [4, 4, 4],
            &data,
            Transform::uniform(0.5, DVec3::ZERO),
            0.0,
        )
        .unwrap();
        assert_eq!(
            nonzero_bbox(&g),
            Some((IVec3::new(1, 2, 1), IVec3::new(2, 2, 2)))
        );
        let t = uniformgrid_text(&g, "m", "\"float g\" 0.3").unwrap();
        assert!(
            t.contains("\"integer nx\" 4 \"integer ny\" 3 \"integer nz\" 4"),
            "{t}"
        );
        assert!(t.contains("\"point3 p0\" [ -0.5 0.5 -0.5 ] \"point3 p1\" [ 3.5 3.5 3.5 ]"));
        assert!(t.contains("ConcatTransform [ 5e-1 0 0 0 0 5e-1 0 0 0 0 5e-1 0 0 0 0 1 ]"));
        assert!(t.contains("\"float g\" 0.3"));
    }
}
