//! Grid transforms: the OpenVDB map types and their index→world affine matrix.
//!
//! Supported maps (all stored as f64): `UniformScaleMap`, `ScaleMap` (scale),
//! `UniformScaleTranslateMap`, `ScaleTranslateMap` (translation, scale), `TranslationMap`,
//! `AffineMap` and `UnitaryMap` (a 4×4 row-major matrix, row 3 = translation). The derived
//! fields stored after a scale (voxel size, inverse scale, …) are read and checked for finiteness
//! but not trusted. `NonlinearFrustumMap` is parsed (so errors can describe it) but rejected as
//! unsupported: it is not affine. OpenVDB puts voxel (i,j,k)'s centre at index (i,j,k).

use super::cursor::Cursor;
use crate::Result;
use glam::{DAffine3, DMat3, DVec3};

/// Which map a grid uses, with its primary parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum MapKind {
    UniformScale {
        scale: f64,
    },
    Scale {
        scale: [f64; 3],
    },
    UniformScaleTranslate {
        scale: f64,
        translation: [f64; 3],
    },
    ScaleTranslate {
        scale: [f64; 3],
        translation: [f64; 3],
    },
    Translation {
        translation: [f64; 3],
    },
    /// Row-major 4×4 matrix; a point is a row vector multiplied from the left.
    Affine {
        matrix: [[f64; 4]; 4],
    },
    /// A rotation stored as an affine matrix (row-major, as `Affine`).
    Unitary {
        matrix: [[f64; 4]; 4],
    },
}

impl MapKind {
    /// The OpenVDB name of this map type.
    pub fn type_name(&self) -> &'static str {
        match self {
            MapKind::UniformScale { .. } => "UniformScaleMap",
            MapKind::Scale { .. } => "ScaleMap",
            MapKind::UniformScaleTranslate { .. } => "UniformScaleTranslateMap",
            MapKind::ScaleTranslate { .. } => "ScaleTranslateMap",
            MapKind::Translation { .. } => "TranslationMap",
            MapKind::Affine { .. } => "AffineMap",
            MapKind::Unitary { .. } => "UnitaryMap",
        }
    }

    /// The index→world transform: `world = M · (i, j, k) + t`.
    pub fn index_to_world(&self) -> DAffine3 {
        let diag = |s: [f64; 3], t: [f64; 3]| {
            DAffine3::from_mat3_translation(DMat3::from_diagonal(DVec3::from(s)), DVec3::from(t))
        };
        match self {
            MapKind::UniformScale { scale } => diag([*scale; 3], [0.0; 3]),
            MapKind::Scale { scale } => diag(*scale, [0.0; 3]),
            MapKind::UniformScaleTranslate { scale, translation } => {
                diag([*scale; 3], *translation)
            }
            MapKind::ScaleTranslate { scale, translation } => diag(*scale, *translation),
            MapKind::Translation { translation } => diag([1.0; 3], *translation),
            MapKind::Affine { matrix } | MapKind::Unitary { matrix } => {
                // Row r of the row-major matrix is the image of index axis r.
                let row = |r: usize| DVec3::new(matrix[r][0], matrix[r][1], matrix[r][2]);
                DAffine3::from_mat3_translation(DMat3::from_cols(row(0), row(1), row(2)), row(3))
            }
        }
    }

    /// Reads a transform (`string map_type` + fields) at the cursor.
    pub(crate) fn read(c: &mut Cursor<'_>) -> Result<MapKind> {
        let at = c.offset();
        let name = c.string("transform map type")?;
        let map = read_fields(c, &name, at)?;
        let m = map.index_to_world();
        let finite = m.matrix3.is_finite() && m.translation.is_finite();
        if !finite {
            return Err(c.err_at(at, format!("{name} has non-finite parameters")));
        }
        if m.matrix3.determinant() == 0.0 {
            return Err(c.err_at(at, format!("{name} is singular (zero scale)")));
        }
        Ok(map)
    }
}

fn read_scale_block(c: &mut Cursor<'_>) -> Result<[f64; 3]> {
    let scale = c.vec3d("map scale")?;
    // voxel_size, scale_inverse, inv_scale_sqr, inv_twice_scale: derived, not trusted.
    for _ in 0..4 {
        c.vec3d("map derived scale field")?;
    }
    Ok(scale)
}

fn read_mat4(c: &mut Cursor<'_>) -> Result<[[f64; 4]; 4]> {
    let mut m = [[0.0; 4]; 4];
    for row in &mut m {
        for v in row.iter_mut() {
            *v = c.f64("map matrix")?;
        }
    }
    Ok(m)
}

fn read_fields(c: &mut Cursor<'_>, name: &str, at: u64) -> Result<MapKind> {
    Ok(match name {
        "UniformScaleMap" => MapKind::UniformScale {
            scale: read_scale_block(c)?[0],
        },
        "ScaleMap" => MapKind::Scale {
            scale: read_scale_block(c)?,
        },
        "UniformScaleTranslateMap" => {
            let translation = c.vec3d("map translation")?;
            MapKind::UniformScaleTranslate {
                scale: read_scale_block(c)?[0],
                translation,
            }
        }
        "ScaleTranslateMap" => {
            let translation = c.vec3d("map translation")?;
            MapKind::ScaleTranslate {
                scale: read_scale_block(c)?,
                translation,
            }
        }
        "TranslationMap" => MapKind::Translation {
            translation: c.vec3d("map translation")?,
        },
        "AffineMap" => MapKind::Affine {
            matrix: read_mat4(c)?,
        },
        "UnitaryMap" => MapKind::Unitary {
            matrix: read_mat4(c)?,
        },
        "NonlinearFrustumMap" => {
            let lo = c.vec3d("frustum bbox min")?;
            let hi = c.vec3d("frustum bbox max")?;
            let taper = c.f64("frustum taper")?;
            let depth = c.f64("frustum depth")?;
            return Err(c.err_at(
                at,
                format!(
                    "unsupported transform NonlinearFrustumMap (bbox {lo:?}..{hi:?}, taper {taper}, \
                     depth {depth}): frustum grids are not affine; resample them to a linear transform"
                ),
            ));
        }
        other => {
            return Err(c.err_at(at, format!("unknown transform map type {other:?}")));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn name(b: &mut Vec<u8>, s: &str) {
        b.extend((s.len() as u32).to_le_bytes());
        b.extend(s.as_bytes());
    }

    #[test]
    fn affine_is_row_vector_times_matrix() {
        let mut b = Vec::new();
        name(&mut b, "AffineMap");
        let m = [
            [0.0, 2.0, 0.0, 0.0],
            [-3.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 4.0, 0.0],
            [1.0, 2.0, 3.0, 1.0],
        ];
        for r in m {
            for v in r {
                b.extend(f64::to_le_bytes(v));
            }
        }
        let p = Path::new("t");
        let map = MapKind::read(&mut Cursor::new(p, &b, 0)).unwrap();
        let w = map
            .index_to_world()
            .transform_point3(DVec3::new(1.0, 1.0, 1.0));
        // (1,1,1)·M + t = (0-3+0, 2+0+0, 4) + (1,2,3)
        assert_eq!(w, DVec3::new(-2.0, 4.0, 7.0));
    }

    #[test]
    fn translation_and_unitary() {
        let p = Path::new("t");
        let mut b = Vec::new();
        name(&mut b, "TranslationMap");
        for v in [1.0f64, -2.0, 3.5] {
            b.extend(v.to_le_bytes());
        }
        let map = MapKind::read(&mut Cursor::new(p, &b, 0)).unwrap();
        let w = map
            .index_to_world()
            .transform_point3(DVec3::new(1.0, 1.0, 1.0));
        assert_eq!(w, DVec3::new(2.0, -1.0, 4.5));
        // A 90° rotation about z: index x goes to world y.
        let mut b = Vec::new();
        name(&mut b, "UnitaryMap");
        let m: [[f64; 4]; 4] = [
            [0.0, 1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for v in m.iter().flatten() {
            b.extend(v.to_le_bytes());
        }
        let map = MapKind::read(&mut Cursor::new(p, &b, 0)).unwrap();
        assert_eq!(map.type_name(), "UnitaryMap");
        let w = map
            .index_to_world()
            .transform_point3(DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(w, DVec3::new(0.0, 1.0, 0.0));
    }

    #[test]
    fn unknown_and_zero_scale_rejected() {
        let p = Path::new("t");
        let mut b = Vec::new();
        name(&mut b, "FancyMap");
        assert!(MapKind::read(&mut Cursor::new(p, &b, 0)).is_err());
        let mut b = Vec::new();
        name(&mut b, "UniformScaleMap");
        b.extend([0u8; 120]);
        let e = MapKind::read(&mut Cursor::new(p, &b, 0)).unwrap_err();
        assert!(e.to_string().contains("singular"), "{e}");
    }
}
