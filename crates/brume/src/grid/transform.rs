//! The index→world affine map of a grid, in double precision.
//!
//! Parameters: `index_to_world: DAffine3` (any invertible affine map; scale in world units per
//! voxel, e.g. metres). Voxel `(i, j, k)` sits at index-space point `(i, j, k)`.
//!
//! Ray convention ([`Transform::world_ray_to_index`]): the index-space ray keeps the *un-normalised*
//! image of the world direction, so one parameter `t` addresses the same point in both spaces:
//! `world_ray.at(t)` maps to `index_ray.o + t·index_ray.d`. Distances along the ray (free paths,
//! optical depths with world-space coefficients) therefore need no conversion.

use crate::math::Ray;
use crate::{Error, Result};
use glam::{DAffine3, DMat3, DVec3};

/// An invertible affine index→world map and its inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    index_to_world: DAffine3,
    world_to_index: DAffine3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            index_to_world: DAffine3::IDENTITY,
            world_to_index: DAffine3::IDENTITY,
        }
    }
}

fn affine_is_finite(a: &DAffine3) -> bool {
    a.matrix3.x_axis.is_finite()
        && a.matrix3.y_axis.is_finite()
        && a.matrix3.z_axis.is_finite()
        && a.translation.is_finite()
}

impl super::Grid {
    /// Move the grid in the world: its index→world map becomes `world ∘ index_to_world` (a
    /// scene's `up_axis`, `scale`, `rotate`, `translate`). An error when the result is singular.
    pub fn place(&mut self, world: DAffine3) -> Result<()> {
        self.transform = Transform::from_affine(world * self.transform.index_to_world)?;
        Ok(())
    }
}

impl Transform {
    /// A transform from an index→world affine map; an error when it is singular or not finite.
    pub fn from_affine(index_to_world: DAffine3) -> Result<Transform> {
        if !affine_is_finite(&index_to_world) {
            return Err(Error::Invalid(
                "grid transform has non-finite entries".into(),
            ));
        }
        let m = index_to_world.matrix3;
        let det = m.determinant();
        // Singular relative to the axis lengths (scale-free test).
        let scale = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
        if det == 0.0 || !det.is_finite() || scale == 0.0 || det.abs() <= 1e-12 * scale {
            return Err(Error::Invalid(format!(
                "grid transform is singular (determinant {det:e})"
            )));
        }
        // Far from the origin, f64 world positions are spaced by ulp(|t|): once that is a sizeable
        // part of a voxel, neighbouring voxels land on the same world position and the grid's
        // extent collapses (a grid translated by 1e17). Refuse below 1/1000 of a voxel.
        let t = index_to_world.translation.abs().max_element();
        let voxel = m
            .x_axis
            .length()
            .min(m.y_axis.length())
            .min(m.z_axis.length());
        let spacing = t * f64::EPSILON;
        if spacing > 1e-3 * voxel {
            return Err(Error::Invalid(format!(
                "grid transform translates by {t:e} with voxels of {voxel:e}: world positions \
                 there are {spacing:e} apart, too coarse to tell voxels apart (move the grid \
                 and the scene closer to the origin)"
            )));
        }
        let world_to_index = index_to_world.inverse();
        if !affine_is_finite(&world_to_index) {
            return Err(Error::Invalid(
                "grid transform inverse is not finite".into(),
            ));
        }
        Ok(Transform {
            index_to_world,
            world_to_index,
        })
    }

    /// Cubic voxels of edge `voxel_size` (world units), voxel (0,0,0) at `translation`.
    /// A non-positive or non-finite size falls back to 1.
    pub fn uniform(voxel_size: f64, translation: DVec3) -> Transform {
        let s = if voxel_size.is_finite() && voxel_size > 0.0 {
            voxel_size
        } else {
            1.0
        };
        let t = if translation.is_finite() {
            translation
        } else {
            DVec3::ZERO
        };
        let index_to_world =
            DAffine3::from_scale_rotation_translation(DVec3::splat(s), glam::DQuat::IDENTITY, t);
        Transform {
            index_to_world,
            world_to_index: index_to_world.inverse(),
        }
    }

    /// The index→world map.
    pub fn index_to_world(&self) -> &DAffine3 {
        &self.index_to_world
    }

    /// The world→index map.
    pub fn world_to_index(&self) -> &DAffine3 {
        &self.world_to_index
    }

    #[inline]
    pub fn world_to_index_point(&self, p: DVec3) -> DVec3 {
        self.world_to_index.transform_point3(p)
    }

    #[inline]
    pub fn world_to_index_vector(&self, v: DVec3) -> DVec3 {
        self.world_to_index.transform_vector3(v)
    }

    #[inline]
    pub fn index_to_world_point(&self, p: DVec3) -> DVec3 {
        self.index_to_world.transform_point3(p)
    }

    #[inline]
    pub fn index_to_world_vector(&self, v: DVec3) -> DVec3 {
        self.index_to_world.transform_vector3(v)
    }

    /// Lengths of the three index axes in world space (world units per voxel step).
    pub fn voxel_size(&self) -> DVec3 {
        let m = self.index_to_world.matrix3;
        DVec3::new(m.x_axis.length(), m.y_axis.length(), m.z_axis.length())
    }

    /// The linear part of the world→index map (its transpose maps index gradients to world).
    pub fn world_to_index_matrix(&self) -> DMat3 {
        self.world_to_index.matrix3
    }

    /// The world ray in index space, plus `scale` = |index direction| (index units per world
    /// unit along this ray). The index direction is deliberately *not* normalised: the same `t`
    /// addresses the same point in both spaces (see the module docs).
    #[inline]
    pub fn world_ray_to_index(&self, ray: &Ray) -> (Ray, f64) {
        let d = self.world_to_index_vector(ray.d);
        let o = self.world_to_index_point(ray.o);
        (Ray { o, d }, d.length())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singular_rejected_and_round_trip() {
        let sing = DAffine3::from_mat3(DMat3::from_cols(DVec3::X, DVec3::X, DVec3::Z));
        assert!(Transform::from_affine(sing).is_err());
        let mut nan = DAffine3::IDENTITY;
        nan.translation.x = f64::NAN;
        assert!(Transform::from_affine(nan).is_err());
        let a = DAffine3::from_mat3_translation(
            DMat3::from_cols(
                DVec3::new(0.5, 0.1, 0.0),
                DVec3::new(0.0, 0.25, 0.2),
                DVec3::new(0.3, 0.0, 2.0),
            ),
            DVec3::new(1.0, -2.0, 3.0),
        );
        let t = Transform::from_affine(a).unwrap();
        let p = DVec3::new(3.0, -7.0, 11.5);
        assert!((t.world_to_index_point(t.index_to_world_point(p)) - p).length() < 1e-12);
        let ray = Ray::new(DVec3::new(0.2, 0.3, 0.4), DVec3::new(1.0, 2.0, -0.5));
        let (ir, s) = t.world_ray_to_index(&ray);
        for tt in [0.0, 0.7, 3.1] {
            let w = ray.at(tt);
            let i = ir.o + ir.d * tt;
            assert!((t.index_to_world_point(i) - w).length() < 1e-12);
        }
        assert!((s - ir.d.length()).abs() < 1e-15);
        let u = Transform::uniform(0.25, DVec3::ONE);
        assert!((u.voxel_size() - DVec3::splat(0.25)).length() < 1e-15);
    }
}
