//! `Shape` (`sphere`, `trianglemesh`, `bilinearmesh`; `plymesh` is an error naming its file),
//! `Material` / `MakeNamedMaterial` (`interface`, `diffuse`), and object instancing.
//!
//! - `sphere`: `radius` (1); `zmin`, `zmax`, `phimax` only at their full-sphere defaults. The
//!   CTM must be a similarity (rotation, uniform scale, translation).
//! - `trianglemesh`: `P` (point3, required), `indices` (integer triples; may be omitted for
//!   exactly 3 points), `N` (normal3 per vertex), `uv` (point2 per vertex), `S`, `faceIndices`
//!   (checked, otherwise unused).
//! - `bilinearmesh`: `P`, `indices` (quadruples `p00 p10 p01 p11`; may be omitted for exactly 4
//!   points), `N`, `uv`, `faceIndices`.
//! - `diffuse`: `reflectance` (albedo spectrum, default 0.5). `interface`: no parameters.
//!
//! Orientation follows pbrt-v4: a shape's normal is flipped when `ReverseOrientation` XOR "the
//! CTM swaps handedness"; with per-vertex `N`, the geometric normal is instead turned towards
//! the (transformed, reverse-orientation-flipped) shading normal. The result is baked into the
//! vertex order (see [`PbrtGeometry`]). `ObjectInstance` applies its CTM to the shapes recorded
//! between `ObjectBegin` and `ObjectEnd` (world = CTM_instance · CTM_definition · p); a
//! handedness-swapping instance transform keeps pbrt's (normal-transformed) orientation.

use super::ir::{PbrtGeometry, PbrtMaterial, PbrtShape};
use super::lexer::Loc;
use super::params::{ParamSet, ParamType, Values};
use super::parser::{ObjectDef, Parser};
use super::spectra::{albedo_rgb, get_spectrum};
use super::state::{self, MaterialSel};
use crate::math::{Rgb, Vec3};
use crate::Result;
use glam::DMat4;
use std::collections::HashMap;

/// A shape whose material may still be a name.
#[derive(Clone, Debug)]
pub struct PendingShape {
    pub geometry: PbrtGeometry,
    pub material: MaterialSel,
    pub inside: Option<String>,
    pub outside: Option<String>,
    pub loc: Loc,
}

impl PendingShape {
    /// Resolve a named material.
    pub fn resolve(self, named: &HashMap<String, PbrtMaterial>) -> Result<PbrtShape> {
        let material = match self.material {
            MaterialSel::Direct(m) => m,
            MaterialSel::Named(n, l) => *named
                .get(&n)
                .ok_or_else(|| l.error(format!("NamedMaterial \"{n}\" is not defined")))?,
        };
        Ok(PbrtShape {
            geometry: self.geometry,
            material,
            inside: self.inside,
            outside: self.outside,
            location: self.loc.to_string(),
        })
    }
}

/// Apply an instance transform (see the module docs).
fn transform_geometry(g: &PbrtGeometry, m: &DMat4, loc: &Loc) -> Result<PbrtGeometry> {
    let swap = state::swaps_handedness(m);
    Ok(match g {
        PbrtGeometry::Sphere {
            center,
            radius,
            inward_normal,
        } => {
            let s = state::similarity_scale(m).ok_or_else(|| {
                loc.error("ObjectInstance: a sphere's transform must be a similarity")
            })?;
            PbrtGeometry::Sphere {
                center: m.transform_point3(*center),
                radius: radius * s,
                inward_normal: *inward_normal,
            }
        }
        PbrtGeometry::Triangles(t) => PbrtGeometry::Triangles(
            t.iter()
                .map(|t| {
                    let p = t.map(|p| m.transform_point3(p));
                    if swap {
                        [p[0], p[2], p[1]]
                    } else {
                        p
                    }
                })
                .collect(),
        ),
        PbrtGeometry::Quads(q) => PbrtGeometry::Quads(
            q.iter()
                .map(|q| {
                    let p = q.map(|p| m.transform_point3(p));
                    if swap {
                        [p[0], p[2], p[1], p[3]]
                    } else {
                        p
                    }
                })
                .collect(),
        ),
    })
}

fn vertex_array(ps: &ParamSet, name: &str, ty: ParamType, per: usize, n: usize) -> Result<usize> {
    let Some(p) = ps.lookup(name) else {
        return Ok(0);
    };
    let Values::Nums(v) = &p.values else {
        return Err(p
            .loc
            .error(format!("{}: `{name}` must be numeric", ps.owner)));
    };
    if p.ty != ty {
        return Err(p.loc.error(format!(
            "parameter `{name}` of {} must be {}, found \"{} {name}\"",
            ps.owner,
            ty.name(),
            p.ty.name()
        )));
    }
    if v.len() / per != n {
        return Err(p.loc.error(format!(
            "{}: `{name}` has {} entries but `P` has {n} points",
            ps.owner,
            v.len() / per
        )));
    }
    Ok(n)
}

/// Indices of a mesh with `k` vertices per face and `n` points.
fn indices(ps: &ParamSet, k: usize, n: usize) -> Result<Vec<usize>> {
    let idx = ps.ints("indices")?;
    if idx.is_empty() {
        if n == k {
            return Ok((0..k).collect());
        }
        return Err(ps.loc.error(format!(
            "{}: `indices` required (P has {n} points, not {k})",
            ps.owner
        )));
    }
    if idx.len() % k != 0 {
        return Err(ps.loc.error(format!(
            "{}: {} indices is not a multiple of {k}",
            ps.owner,
            idx.len()
        )));
    }
    idx.iter()
        .map(|&i| {
            if i >= 0 && (i as usize) < n {
                Ok(i as usize)
            } else {
                Err(ps.loc.error(format!(
                    "{}: index {i} out of range (P has {n} points)",
                    ps.owner
                )))
            }
        })
        .collect()
}

impl Parser {
    /// `Material` / `MakeNamedMaterial`.
    pub fn material_directive(
        &mut self,
        dir: &str,
        arg: String,
        ps: ParamSet,
        loc: &Loc,
    ) -> Result<()> {
        let ty = if dir == "Material" {
            arg.clone()
        } else {
            ps.string("type")?.ok_or_else(|| {
                loc.error(format!(
                    "MakeNamedMaterial \"{arg}\": no \"string type\" given"
                ))
            })?
        };
        let mat = match ty.as_str() {
            "interface" => Some(PbrtMaterial::Interface),
            "diffuse" => Some(PbrtMaterial::Diffuse(
                match get_spectrum(&ps, "reflectance")? {
                    Some((s, l)) => albedo_rgb(&s, &l, &format!("{}: `reflectance`", ps.owner))?,
                    None => Rgb::splat(0.5),
                },
            )),
            other => {
                ps.take_unused();
                self.unsupported(
                    loc,
                    format!("{dir}: material type \"{other}\" is not supported"),
                )?;
                None
            }
        };
        ps.finish(self.lenient, &mut self.warnings)?;
        let mat = mat.unwrap_or(PbrtMaterial::Diffuse(Rgb::splat(0.5)));
        if dir == "Material" {
            self.gs.material = MaterialSel::Direct(mat);
        } else if self.named_materials.insert(arg.clone(), mat).is_some() {
            return Err(loc.error(format!("MakeNamedMaterial: \"{arg}\" redefined")));
        }
        Ok(())
    }

    /// `Shape "type" params`.
    pub fn shape(&mut self, ty: &str, ps: ParamSet, loc: &Loc) -> Result<()> {
        let ctm = self.gs.ctm;
        if !state::is_valid(&ctm) {
            return Err(loc.error("Shape: the current transform is not invertible"));
        }
        let flip = self.gs.reverse_orientation ^ state::swaps_handedness(&ctm);
        let geometry = match ty {
            "sphere" => {
                let r = ps.float("radius", 1.0)?;
                if r <= 0.0 {
                    return Err(
                        loc.error(format!("Shape \"sphere\": radius must be > 0, found {r}"))
                    );
                }
                let full = ps.float("zmin", -r)? <= -r
                    && ps.float("zmax", r)? >= r
                    && ps.float("phimax", 360.0)? >= 360.0;
                if !full {
                    return Err(loc.error(
                        "Shape \"sphere\": partial spheres (zmin/zmax/phimax) are not supported",
                    ));
                }
                let s = state::similarity_scale(&ctm).ok_or_else(|| {
                    loc.error("Shape \"sphere\": the transform must be rotation, uniform scale and translation")
                })?;
                PbrtGeometry::Sphere {
                    center: ctm.transform_point3(Vec3::ZERO),
                    radius: r * s,
                    inward_normal: flip,
                }
            }
            "trianglemesh" | "bilinearmesh" => {
                let k = if ty == "trianglemesh" { 3 } else { 4 };
                let p = ps.vec3s("P", &[ParamType::Point3])?;
                if p.is_empty() {
                    return Err(loc.error(format!("Shape \"{ty}\": `P` is required")));
                }
                let idx = indices(&ps, k, p.len())?;
                let nn = vertex_array(&ps, "N", ParamType::Normal3, 3, p.len())?;
                let normals = if nn > 0 {
                    ps.vec3s("N", &[ParamType::Normal3])?
                } else {
                    Vec::new()
                };
                vertex_array(&ps, "uv", ParamType::Point2, 2, p.len())?;
                if k == 3 {
                    vertex_array(&ps, "S", ParamType::Vector3, 3, p.len())?;
                }
                let faces = ps.ints("faceIndices")?;
                if !faces.is_empty() && faces.len() != idx.len() / k {
                    return Err(loc.error(format!(
                        "Shape \"{ty}\": `faceIndices` needs one entry per face"
                    )));
                }
                let wp: Vec<Vec3> = p.iter().map(|&q| ctm.transform_point3(q)).collect();
                let wn: Vec<Vec3> = normals
                    .iter()
                    .map(|&n| {
                        let n = state::transform_normal(&ctm, n);
                        if self.gs.reverse_orientation {
                            -n
                        } else {
                            n
                        }
                    })
                    .collect();
                let face_flip = |f: &[usize], natural: Vec3| -> bool {
                    if wn.is_empty() {
                        flip
                    } else {
                        let ns: Vec3 = f.iter().map(|&i| wn[i]).sum();
                        natural.dot(ns) < 0.0
                    }
                };
                if k == 3 {
                    PbrtGeometry::Triangles(
                        idx.chunks_exact(3)
                            .map(|f| {
                                let t = [wp[f[0]], wp[f[1]], wp[f[2]]];
                                let natural = (t[1] - t[0]).cross(t[2] - t[0]);
                                if face_flip(f, natural) {
                                    [t[0], t[2], t[1]]
                                } else {
                                    t
                                }
                            })
                            .collect(),
                    )
                } else {
                    PbrtGeometry::Quads(
                        idx.chunks_exact(4)
                            .map(|f| {
                                let q = [wp[f[0]], wp[f[1]], wp[f[2]], wp[f[3]]];
                                let natural = (q[1] - q[0]).cross(q[2] - q[0]);
                                if face_flip(f, natural) {
                                    [q[0], q[2], q[1], q[3]]
                                } else {
                                    q
                                }
                            })
                            .collect(),
                    )
                }
            }
            "plymesh" => {
                let f = ps.string("filename")?.unwrap_or_default();
                ps.take_unused();
                return self.unsupported(
                    loc,
                    format!("Shape \"plymesh\" (file \"{f}\") is not supported; convert it to a trianglemesh"),
                );
            }
            other => {
                ps.take_unused();
                return self.unsupported(loc, format!("Shape \"{other}\" is not supported"));
            }
        };
        ps.finish(self.lenient, &mut self.warnings)?;
        let shape = PendingShape {
            geometry,
            material: self.gs.material.clone(),
            inside: self.gs.inside.clone(),
            outside: self.gs.outside.clone(),
            loc: loc.clone(),
        };
        match &mut self.current_object {
            Some(o) => o.shapes.push(shape),
            None => self.shapes.push(shape),
        }
        Ok(())
    }

    /// `ObjectBegin "name"` (also saves the graphics state, as pbrt-v4 does).
    pub fn object_begin(&mut self, name: String, loc: &Loc) -> Result<()> {
        if let Some(o) = &self.current_object {
            return Err(loc.error(format!(
                "ObjectBegin \"{name}\" inside ObjectBegin \"{}\" at {}",
                o.name, o.loc
            )));
        }
        self.stack
            .push((self.gs.clone(), loc.clone(), "ObjectBegin"));
        self.current_object = Some(ObjectDef {
            name,
            loc: loc.clone(),
            shapes: Vec::new(),
        });
        Ok(())
    }

    /// `ObjectEnd`.
    pub fn object_end(&mut self, loc: &Loc) -> Result<()> {
        let Some(o) = self.current_object.take() else {
            return Err(loc.error("ObjectEnd without matching ObjectBegin"));
        };
        match self.stack.pop() {
            Some((g, _, "ObjectBegin")) => self.gs = g,
            Some((_, l, what)) => {
                return Err(loc.error(format!("ObjectEnd does not match the {what} at {l}")))
            }
            None => return Err(loc.error("ObjectEnd without matching ObjectBegin")),
        }
        if self.objects.insert(o.name.clone(), o.shapes).is_some() {
            return Err(loc.error(format!("ObjectBegin: object \"{}\" redefined", o.name)));
        }
        Ok(())
    }

    /// `ObjectInstance "name"`.
    pub fn object_instance(&mut self, name: &str, loc: &Loc) -> Result<()> {
        if self.current_object.is_some() {
            return Err(loc.error("ObjectInstance inside ObjectBegin/ObjectEnd is not supported"));
        }
        let Some(shapes) = self.objects.get(name) else {
            return Err(loc.error(format!("ObjectInstance: object \"{name}\" is not defined")));
        };
        let m = self.gs.ctm;
        if !state::is_valid(&m) {
            return Err(loc.error("ObjectInstance: the current transform is not invertible"));
        }
        let mut out = Vec::with_capacity(shapes.len());
        for s in shapes {
            out.push(PendingShape {
                geometry: transform_geometry(&s.geometry, &m, loc)?,
                ..s.clone()
            });
        }
        self.shapes.extend(out);
        Ok(())
    }
}
