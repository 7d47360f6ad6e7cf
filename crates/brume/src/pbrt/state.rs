//! The graphics state pbrt-v4 keeps while reading a scene, and its transform constructors.
//!
//! Transform directives post-multiply the current transformation matrix (CTM):
//! `CTM ← CTM · T`, so the transform written *last* is applied to points *first*
//! (`Translate 1 0 0` then `Scale 2 2 2` maps a point p to `2p + (1, 0, 0)`). `Transform` and
//! `ConcatTransform` read their 16 numbers in column-major order (pbrt-v4 transposes the
//! row-major matrix it reads), so the translation is numbers 13–15.

use super::ir::PbrtMaterial;
use super::lexer::Loc;
use crate::math::Vec3;
use glam::{DMat3, DMat4, DVec4};

/// The material selected for following shapes.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialSel {
    Direct(PbrtMaterial),
    /// `NamedMaterial "name"`, resolved when the scene ends (definitions may come later).
    Named(String, Loc),
}

/// What `AttributeBegin` saves and `AttributeEnd` restores.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphicsState {
    pub ctm: DMat4,
    pub reverse_orientation: bool,
    pub material: MaterialSel,
    pub inside: Option<String>,
    pub outside: Option<String>,
}

impl Default for GraphicsState {
    fn default() -> Self {
        GraphicsState {
            ctm: DMat4::IDENTITY,
            reverse_orientation: false,
            material: MaterialSel::Direct(PbrtMaterial::Diffuse(Vec3::splat(0.5))),
            inside: None,
            outside: None,
        }
    }
}

/// `Translate dx dy dz`.
pub fn translate(d: Vec3) -> DMat4 {
    DMat4::from_translation(d)
}

/// `Scale sx sy sz`.
pub fn scale(s: Vec3) -> DMat4 {
    DMat4::from_scale(s)
}

/// `Rotate angle x y z`: right-handed rotation by `angle` degrees about the axis (normalised;
/// `None` for a zero axis).
pub fn rotate(angle_deg: f64, axis: Vec3) -> Option<DMat4> {
    let a = axis.try_normalize()?;
    Some(DMat4::from_axis_angle(a, angle_deg.to_radians()))
}

/// pbrt-v4's `LookAt(eye, look, up)`: the *camera-from-world* matrix of a camera at `eye`
/// looking at `look`, whose camera space has +z = view direction, +x = `normalize(up) × dir`
/// (left-handed), +y = `dir × x`. `None` when degenerate.
pub fn look_at(eye: Vec3, look: Vec3, up: Vec3) -> Option<DMat4> {
    let dir = (look - eye).try_normalize()?;
    let right = up.try_normalize()?.cross(dir).try_normalize()?;
    let new_up = dir.cross(right);
    let world_from_camera = DMat4::from_cols(
        right.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        eye.extend(1.0),
    );
    Some(world_from_camera.inverse())
}

/// A matrix from 16 numbers in pbrt's file order (column-major, see the module docs).
pub fn from_pbrt16(m: &[f64; 16]) -> DMat4 {
    DMat4::from_cols_array(m)
}

/// Whether `m` is affine and invertible with finite entries.
pub fn is_valid(m: &DMat4) -> bool {
    m.is_finite() && m.row(3) == DVec4::new(0.0, 0.0, 0.0, 1.0) && m.determinant().abs() > 1e-300
}

/// The linear 3×3 part.
pub fn linear(m: &DMat4) -> DMat3 {
    DMat3::from_mat4(*m)
}

/// Whether the linear part swaps handedness (negative determinant).
pub fn swaps_handedness(m: &DMat4) -> bool {
    linear(m).determinant() < 0.0
}

/// `Some(s)` when the linear part is `s · R` with `R` orthogonal (a similarity), within a
/// relative tolerance of 1e-6.
pub fn similarity_scale(m: &DMat4) -> Option<f64> {
    let l = linear(m);
    let s = l.x_axis.length();
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let tol = 1e-6 * s * s;
    let cols = [l.x_axis, l.y_axis, l.z_axis];
    for i in 0..3 {
        for j in 0..3 {
            let want = if i == j { s * s } else { 0.0 };
            if (cols[i].dot(cols[j]) - want).abs() > tol {
                return None;
            }
        }
    }
    Some(s)
}

/// Transform a normal by the inverse transpose of `m`'s linear part.
pub fn transform_normal(m: &DMat4, n: Vec3) -> Vec3 {
    linear(m).inverse().transpose() * n
}
