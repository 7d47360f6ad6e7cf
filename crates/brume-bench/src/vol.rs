//! Mitsuba 3 `.vol` grid files: export a brume [`Grid`] so that Mitsuba's `gridvolume` holds
//! exactly the same density field, and read such files back (for tests).
//!
//! Layout (little-endian): the bytes `VOL`, the version byte 3, then `i32` encoding (1 =
//! float32), `i32` xres, yres, zres, channels (1 here), six `f32` for a bounding box
//! (xmin, ymin, zmin, xmax, ymax, zmax; Mitsuba ignores it unless `use_grid_bbox` is set; brume
//! writes the world box of the cube below), then `xres·yres·zres·channels` `f32`, x fastest,
//! then y, then z.
//!
//! Matching the fields: brume's voxel `(i, j, k)` sits at index point `(i, j, k)`, trilinear
//! between voxels, the background outside. Mitsuba's `gridvolume` is cell-centred over the unit
//! cube: cell `c` of `n` is at `(c + ½)/n`, trilinear between cell centres, clamped to the edge
//! cells beyond them. The export takes the index box `[lo, hi]` of the grid's nonzero voxels, pads it with one
//! voxel each side (values read from the grid there, i.e. the background, which must be 0) and
//! places Mitsuba's unit cube over the index box `[lo − 1.5, hi + 1.5]`: cell centres then fall
//! on brume's voxel positions, the two interpolants agree everywhere inside the cube, and both
//! are zero in the half-cell shell and outside. Parameters: the grid (any invertible affine
//! transform), a size limit of [`MAX_VALUES`] values.

use brume::grid::Grid;
use brume::{Error, Result};
use glam::{DVec3, IVec3};
use std::path::Path;

/// Largest number of values an exported or read `.vol` may hold (1 GiB of f32).
pub const MAX_VALUES: u64 = 1 << 28;

/// Header size in bytes: magic and version (4), five `i32` (20), six `f32` (24).
pub const HEADER_BYTES: usize = 48;

/// Where an exported grid sits.
#[derive(Clone, Debug, PartialEq)]
pub struct VolPlacement {
    /// Cells per axis of the `.vol` (the stored index box plus one padding voxel each side).
    pub dims: [u32; 3],
    /// Brume index of the `.vol`'s cell `(0, 0, 0)` (the low padding voxel, `lo − 1`).
    pub first_voxel: [i32; 3],
    /// Row-major 4×4 matrix taking Mitsuba's `cube` shape `[-1, 1]³` onto the world region of
    /// the unit cube of the grid volume (index box `[lo − 1.5, hi + 1.5]` mapped to world).
    pub cube_to_world: [[f64; 4]; 4],
    /// World axis-aligned box of that region (written into the header).
    pub world_min: [f64; 3],
    pub world_max: [f64; 3],
}

/// A `.vol` file's contents.
#[derive(Clone, Debug, PartialEq)]
pub struct VolFile {
    pub dims: [u32; 3],
    pub channels: u32,
    pub bbox: [f32; 6],
    /// `dims[0]·dims[1]·dims[2]·channels` values, x fastest.
    pub data: Vec<f32>,
}

impl VolFile {
    /// Value of cell `(x, y, z)`, channel 0; `None` outside.
    pub fn at(&self, x: u32, y: u32, z: u32) -> Option<f32> {
        let [nx, ny, nz] = self.dims;
        if x >= nx || y >= ny || z >= nz {
            return None;
        }
        let i = ((z as usize * ny as usize + y as usize) * nx as usize + x as usize)
            * self.channels as usize;
        self.data.get(i).copied()
    }
}

/// The inclusive index box of the voxels of `[lo, hi]` that differ from 0 (stored boxes are
/// brick-aligned; trimming keeps the file small). `None` when all are 0.
fn tight_box(grid: &Grid, lo: IVec3, hi: IVec3) -> Option<(IVec3, IVec3)> {
    let (mut a, mut b) = (IVec3::MAX, IVec3::MIN);
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let p = IVec3::new(x, y, z);
                if grid.value(p) != 0.0 {
                    a = a.min(p);
                    b = b.max(p);
                }
            }
        }
    }
    (a.x <= b.x).then_some((a, b))
}

/// Where the grid's nonzero voxels go and how large the `.vol` is.
pub fn placement(grid: &Grid) -> Result<VolPlacement> {
    let Some((lo, hi)) = grid.index_bbox() else {
        return Err(Error::Invalid(format!(
            "grid `{}` stores no voxels: nothing to export as .vol",
            grid.name()
        )));
    };
    if grid.background() != 0.0 {
        return Err(Error::Invalid(format!(
            "grid `{}` has background {}; a .vol export pads with zeros and needs background 0",
            grid.name(),
            grid.background()
        )));
    }
    let stored = (hi - lo).as_i64vec3() + 1;
    if stored.x as u64 * stored.y as u64 * stored.z as u64 > MAX_VALUES {
        return Err(Error::Invalid(format!(
            "grid `{}`: a stored box of {}×{}×{} voxels exceeds the .vol export limit of \
             {MAX_VALUES} values",
            grid.name(),
            stored.x,
            stored.y,
            stored.z
        )));
    }
    let (lo, hi) = tight_box(grid, lo, hi).ok_or_else(|| {
        Error::Invalid(format!(
            "grid `{}` holds only zeros: nothing to export as .vol",
            grid.name()
        ))
    })?;
    let first = lo - IVec3::ONE;
    let ext = (hi - lo).as_i64vec3() + 3;
    let count = ext.x as u64 * ext.y as u64 * ext.z as u64;
    if ext.min_element() < 1 || ext.max_element() > i32::MAX as i64 || count > MAX_VALUES {
        return Err(Error::Invalid(format!(
            "grid `{}`: a .vol of {}×{}×{} values exceeds the export limit of {MAX_VALUES}",
            grid.name(),
            ext.x,
            ext.y,
            ext.z
        )));
    }
    let dims = [ext.x as u32, ext.y as u32, ext.z as u32];
    let n = DVec3::new(ext.x as f64, ext.y as f64, ext.z as f64);
    let edge = lo.as_dvec3() - 1.5;
    let t = grid.transform().index_to_world();
    // cube x ∈ [-1, 1] → index p = edge + (x + 1)/2 · n → world A·p + b.
    let m = t.matrix3 * glam::DMat3::from_diagonal(n * 0.5);
    let c = t.transform_point3(edge + n * 0.5);
    let mut cube_to_world = [[0.0; 4]; 4];
    for (r, row) in cube_to_world.iter_mut().enumerate().take(3) {
        *row = [m.col(0)[r], m.col(1)[r], m.col(2)[r], c[r]];
    }
    cube_to_world[3] = [0.0, 0.0, 0.0, 1.0];
    let (mut wmin, mut wmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for i in 0..8 {
        let corner = DVec3::new(
            if i & 4 != 0 { 1.0 } else { -1.0 },
            if i & 2 != 0 { 1.0 } else { -1.0 },
            if i & 1 != 0 { 1.0 } else { -1.0 },
        );
        let w = c + m * corner;
        wmin = wmin.min(w);
        wmax = wmax.max(w);
    }
    Ok(VolPlacement {
        dims,
        first_voxel: first.to_array(),
        cube_to_world,
        world_min: wmin.to_array(),
        world_max: wmax.to_array(),
    })
}

/// The `.vol` bytes of `grid` (see the module docs) and where it sits.
pub fn vol_bytes(grid: &Grid) -> Result<(Vec<u8>, VolPlacement)> {
    let p = placement(grid)?;
    let [nx, ny, nz] = p.dims;
    let count = nx as usize * ny as usize * nz as usize;
    let mut out = Vec::with_capacity(HEADER_BYTES + 4 * count);
    out.extend_from_slice(b"VOL");
    out.push(3);
    for v in [1i32, nx as i32, ny as i32, nz as i32, 1] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in p.world_min.iter().chain(p.world_max.iter()) {
        out.extend_from_slice(&(*v as f32).to_le_bytes());
    }
    let f = IVec3::from_array(p.first_voxel);
    for z in 0..nz as i32 {
        for y in 0..ny as i32 {
            for x in 0..nx as i32 {
                let v = grid.value(f + IVec3::new(x, y, z));
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    Ok((out, p))
}

/// Write `grid` as a `.vol` file at `path`.
pub fn write_vol(grid: &Grid, path: &Path) -> Result<VolPlacement> {
    let (bytes, p) = vol_bytes(grid)?;
    std::fs::write(path, bytes).map_err(|e| Error::io(path, e))?;
    Ok(p)
}

fn le_i32(b: &[u8], at: usize) -> i32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[at..at + 4]);
    i32::from_le_bytes(a)
}

fn le_f32(b: &[u8], at: usize) -> f32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[at..at + 4]);
    f32::from_le_bytes(a)
}

/// Parse `.vol` bytes (float32 only); `path` names the file in errors.
pub fn parse_vol(bytes: &[u8], path: &Path) -> Result<VolFile> {
    if bytes.len() < HEADER_BYTES {
        return Err(Error::format(
            path,
            format!(
                "{} bytes: shorter than the {HEADER_BYTES}-byte .vol header",
                bytes.len()
            ),
        ));
    }
    if &bytes[0..3] != b"VOL" || bytes[3] != 3 {
        return Err(Error::format(
            path,
            "offset 0: expected the magic `VOL` and version 3",
        ));
    }
    let encoding = le_i32(bytes, 4);
    if encoding != 1 {
        return Err(Error::format(
            path,
            format!("offset 4: encoding {encoding}; only 1 (float32) is supported"),
        ));
    }
    let ints = [
        le_i32(bytes, 8),
        le_i32(bytes, 12),
        le_i32(bytes, 16),
        le_i32(bytes, 20),
    ];
    if ints.iter().any(|&v| v < 1) {
        return Err(Error::format(
            path,
            format!("offset 8: resolution and channels must be ≥ 1, found {ints:?}"),
        ));
    }
    let count = ints.iter().map(|&v| v as u64).product::<u64>();
    let expected = HEADER_BYTES as u64 + 4 * count;
    if count > MAX_VALUES || bytes.len() as u64 != expected {
        return Err(Error::format(
            path,
            format!(
                "{} bytes, but the header announces {count} values ({expected} bytes)",
                bytes.len()
            ),
        ));
    }
    let bbox = std::array::from_fn(|i| le_f32(bytes, 24 + 4 * i));
    let data = bytes[HEADER_BYTES..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(VolFile {
        dims: [ints[0] as u32, ints[1] as u32, ints[2] as u32],
        channels: ints[3] as u32,
        bbox,
        data,
    })
}

/// Read a `.vol` file.
pub fn read_vol(path: &Path) -> Result<VolFile> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_vol(&bytes, path)
}
