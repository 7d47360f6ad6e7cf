//! pbrt-v4 shapes → brume surfaces. `"interface"` shapes only bound media and are not drawn;
//! `"diffuse"` shapes become Lambert surfaces with the material's reflectance: a sphere stays a
//! sphere, every triangle a bounded [`Geometry::Triangle`], every bilinear patch two triangles
//! (`p00 p10 p11`, `p00 p11 p01`) — exact for planar patches; a curved patch is an error
//! (flattened with a warning in lenient mode).

use super::Issues;
use crate::math::Vec3;
use crate::pbrt::{PbrtGeometry, PbrtMaterial, PbrtScene};
use crate::shape::Sphere;
use crate::surface::{Geometry, Surface};
use crate::Result;

/// Distance of `q[3]` from the plane of the other three, relative to the patch size.
fn non_planarity(q: &[Vec3; 4]) -> f64 {
    let n = (q[1] - q[0]).cross(q[2] - q[0]);
    let size = (q[3] - q[0])
        .length()
        .max((q[2] - q[1]).length())
        .max(1e-300);
    match n.try_normalize() {
        Some(n) => (q[3] - q[0]).dot(n).abs() / size,
        None => 0.0,
    }
}

/// The drawn surfaces of the scene.
pub(crate) fn surfaces(ir: &PbrtScene, issues: &mut Issues) -> Result<Vec<Surface>> {
    let mut out = Vec::new();
    for s in &ir.shapes {
        let PbrtMaterial::Diffuse(albedo) = s.material else {
            continue;
        };
        let albedo = albedo.clamp(Vec3::ZERO, Vec3::ONE);
        let mut tri = |p0: Vec3, p1: Vec3, p2: Vec3| {
            out.push(Surface {
                geometry: Geometry::Triangle { p0, p1, p2 },
                albedo,
            })
        };
        match &s.geometry {
            PbrtGeometry::Sphere { center, radius, .. } => out.push(Surface {
                geometry: Geometry::Sphere(Sphere {
                    center: *center,
                    radius: *radius,
                }),
                albedo,
            }),
            PbrtGeometry::Triangles(ts) => {
                for t in ts {
                    tri(t[0], t[1], t[2]);
                }
            }
            PbrtGeometry::Quads(qs) => {
                let mut curved = false;
                for q in qs {
                    curved |= non_planarity(q) > 1e-6;
                    tri(q[0], q[1], q[3]);
                    tri(q[0], q[3], q[2]);
                }
                if curved {
                    issues.unsupported(
                        &s.location,
                        "a curved bilinear patch is not supported (brume draws planar patches as two triangles)",
                    )?;
                }
            }
        }
    }
    Ok(out)
}
