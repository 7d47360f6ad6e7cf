//! pbrt-v4 named media → brume media, each over the region its `MediumInterface` shapes enclose.
//!
//! Regions. A medium named as the *inside* of shapes lives inside them: a sphere (normal
//! outward) becomes a brume sphere region; a triangle or bilinear mesh (one shape, or all the
//! mesh shapes naming that inside together) becomes a brume box when it is a closed,
//! axis-aligned box in world space with outward normals, else a brume convex mesh region
//! ([`ConvexMesh`]) when it is closed, convex and outward; anything else (a non-convex mesh
//! among them: its inside is several intervals along a ray) is an error naming the shape, its
//! line and why. A medium enclosed by no shape — the camera's medium, or one named only as
//! an outside or by a light — fills all space (`Shape::Everywhere`); brume media are not clipped
//! by the shapes inside them (their coefficients add), which is reported as a warning.
//!
//! Kinds:
//! - `homogeneous`: σa·scale, σs·scale, Le, HG `g` (isotropic when 0), one brume medium per
//!   region;
//! - `uniformgrid`: a brume [`Grid`] whose voxel `(i, j, k)` sits at pbrt's sample position
//!   `p0 + (p1 − p0)·((i, j, k) + ½)/n` (medium space, then `medium_to_world`), background 0.
//!   pbrt-v4's `SampledGrid::Lookup` interpolates trilinearly between those sample positions and
//!   reads 0 outside `[0, n)`, so inside `[p0, p1]` brume's vertex-centred lookup is the same
//!   function. Residual difference: pbrt clips the medium to `[p0, p1]`, brume's grid also has
//!   the fading half-cell shell outside it (zero when the boundary samples are zero). A box
//!   `[p0, p1]` reaching beyond the shape that bounds it (a grid padded by a voxel inside a
//!   `trianglemesh` cube) is clipped to that shape, as pbrt-v4 clips it: the brume medium gets
//!   the shape as its clip region ([`GridMedium::with_clip`]: each ray's interval is clipped to
//!   the shape), one brume medium per bounding shape the box meets; a box inside its shape is
//!   not clipped, and one that meets none of its shapes is ignored with a warning. Emission:
//!   pbrt-v4 stores a constant
//!   `Lescale` as a 1×1×1 grid — a tent, 1 at the box centre and ½ per axis on its faces — and
//!   brume reproduces it exactly with a 1×1×1 emission grid; per-voxel `Lescale` maps to an
//!   emission grid likewise. A temperature grid maps to brume's normalised blackbody with
//!   pbrt's 100 K cutoff, weighted by the same `Lescale` grid (tent or per voxel), as pbrt-v4
//!   does;
//! - `rgbgrid`: a brume [`RgbGridMedium`] of up to nine scalar grids (σa, σs, Le per channel)
//!   placed like `uniformgrid` (sample `(i, j, k)` at `p0 + (p1 − p0)·((i, j, k) + ½)/n`, zero
//!   outside the samples, trilinear in between: pbrt's `SampledGrid::Lookup`), and clipped
//!   exactly to `[p0, p1]` (index box `[−½, n − ½]³`), so unlike `uniformgrid` there is no shell
//!   outside the box; a box reaching beyond the shape that bounds it is clipped to that shape
//!   too, as `uniformgrid` is ([`RgbGridMedium::with_region`]). σ = `scale`·rgb (pbrt's
//!   `RGBUnboundedSpectrum` reproduces its RGB); an
//!   absent `sigma_a` or `sigma_s` is the constant 1·`scale` inside the box, as in pbrt-v4.
//!   `Le` is an `RGBIlluminantSpectrum` that pbrt-v4 does *not* divide by its photometric
//!   value (unlike `homogeneous`/`uniformgrid`), so its `cie1931` sensor records
//!   `Lescale·CIE_Y_integral·rgb` ≈ 106.857·`Lescale`·rgb: brume uses that radiance; no emission
//!   when `Lescale` ≤ 0. Majorants: per-channel brick ranges of each grid, summed per channel.
//! - `cloud`: a brume [`CloudMedium`] — pbrt-v4's noise density evaluated at every lookup, in the
//!   box `[p0, p1]` of medium space (the region shapes are not used); σ = density·rgb (pbrt's
//!   cloud reads no `scale`, so `scale` is reported as an unused parameter).
//! - `nanovdb`: an error (convert NanoVDB files to `.vdb`).

use super::{located, Issues};
use crate::grid::{Grid, Transform};
use crate::majorant::RangeParams;
use crate::math::{Aabb, Rgb, Vec3};
use crate::medium::{
    BlackbodyTable, Channel, ClipBox, CloudMedium, Coefficients, GridEmission, GridMedium,
    Homogeneous, Medium, RgbEmission, RgbGridMedium,
};
use crate::pbrt::{GridDims, LeScale, PbrtGeometry, PbrtMedium, PbrtMediumKind, PbrtScene};
use crate::phase::{Hg, Isotropic, Phase};
use crate::shape::{ConvexMesh, Cuboid, Shape, Sphere};
use crate::Result;
use glam::{DAffine3, DMat3, DMat4, DVec4};
use std::sync::Arc;

/// pbrt-v4's emission cutoff for blackbody media (kelvin).
const BLACKBODY_CUTOFF: f64 = 100.0;

/// pbrt-v4's `CIE_Y_integral`: the luminance ∫ȳ·D65 of its colour space's (normalised) D65, which
/// its `cie1931` sensor (imaging ratio 1) records for an un-normalised `RGBIlluminantSpectrum`
/// of RGB (1, 1, 1).
pub const PBRT_CIE_Y_INTEGRAL: f64 = 106.856895;

fn phase(g: f64, loc: &str) -> Result<Phase> {
    if g == 0.0 {
        return Ok(Phase::Isotropic(Isotropic));
    }
    Ok(Phase::HenyeyGreenstein(
        Hg::new(g).map_err(|e| located(loc, e.to_string()))?,
    ))
}

/// A polygon of a mesh (3 or 4 vertices in order) with its orientation normal.
struct Face {
    verts: Vec<Vec3>,
    normal: Vec3,
    area: f64,
}

fn faces(g: &PbrtGeometry) -> Vec<Face> {
    match g {
        PbrtGeometry::Sphere { .. } => Vec::new(),
        PbrtGeometry::Triangles(ts) => ts
            .iter()
            .map(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                Face {
                    verts: t.to_vec(),
                    normal: n,
                    area: 0.5 * n.length(),
                }
            })
            .collect(),
        PbrtGeometry::Quads(qs) => qs
            .iter()
            .map(|q| {
                let n = (q[1] - q[0]).cross(q[2] - q[0]);
                Face {
                    verts: vec![q[0], q[1], q[3], q[2]],
                    normal: n,
                    area: 0.5 * (q[3] - q[0]).cross(q[2] - q[1]).length(),
                }
            })
            .collect(),
    }
}

/// The box that `faces` close, when they are an axis-aligned box with outward normals;
/// otherwise why not.
fn closed_box(faces: &[Face]) -> std::result::Result<Aabb, String> {
    let mut lo = Vec3::splat(f64::INFINITY);
    let mut hi = Vec3::splat(f64::NEG_INFINITY);
    for v in faces.iter().flat_map(|f| f.verts.iter()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let ext = hi - lo;
    if !(ext.is_finite() && ext.min_element() > 0.0) {
        return Err("its vertices do not span a box with a non-zero volume".into());
    }
    let tol = 1e-6 * ext.max_element();
    // Area per side: index 2·axis + (0 = min side, 1 = max side).
    let mut area = [0.0f64; 6];
    for f in faces {
        let side = (0..3).find_map(|k| {
            if f.verts.iter().all(|v| (v[k] - lo[k]).abs() <= tol) {
                Some((k, 0))
            } else if f.verts.iter().all(|v| (v[k] - hi[k]).abs() <= tol) {
                Some((k, 1))
            } else {
                None
            }
        });
        let Some((k, s)) = side else {
            return Err(
                "a face does not lie on a side of its bounding box (not an axis-aligned box)"
                    .into(),
            );
        };
        let n = f.normal;
        let len = n.length();
        if len.is_nan() || len <= 0.0 || n[k].abs() < (1.0 - 1e-6) * len {
            return Err("a face is degenerate or not axis-aligned".into());
        }
        let outward = if s == 1 { n[k] > 0.0 } else { n[k] < 0.0 };
        if !outward {
            return Err(
                "a face's normal points into the box (the medium would be outside it; brume's box regions hold the medium inside)"
                    .into(),
            );
        }
        area[2 * k + s] += f.area;
    }
    for (i, a) in area.iter().enumerate() {
        let k = i / 2;
        let want = ext[(k + 1) % 3] * ext[(k + 2) % 3];
        if (a - want).abs() > 1e-6 * want {
            return Err(format!(
                "it is not closed: its faces cover {a} of the {want} of one side of its bounding box"
            ));
        }
    }
    Ok(Aabb::new(lo, hi))
}

/// The regions enclosing medium `name` (empty: none encloses it).
fn regions(ir: &PbrtScene, name: &str) -> Result<Vec<Shape>> {
    let mut out = Vec::new();
    let mut pool: Vec<Face> = Vec::new();
    let mut pool_loc: Option<&str> = None;
    for s in ir
        .shapes
        .iter()
        .filter(|s| s.inside.as_deref() == Some(name))
    {
        match &s.geometry {
            PbrtGeometry::Sphere {
                center,
                radius,
                inward_normal,
            } => {
                if *inward_normal {
                    return Err(located(
                        &s.location,
                        format!("medium \"{name}\" is inside a sphere with reversed orientation, i.e. outside the sphere; brume can't hold a medium outside a sphere"),
                    ));
                }
                out.push(Shape::Sphere(Sphere {
                    center: *center,
                    radius: *radius,
                }));
            }
            g => {
                let f = faces(g);
                match mesh_region(&f) {
                    Ok(r) => out.push(r),
                    Err(_) => {
                        pool_loc.get_or_insert(&s.location);
                        pool.extend(f);
                    }
                }
            }
        }
    }
    if let Some(loc) = pool_loc {
        match mesh_region(&pool) {
            Ok(r) => out.push(r),
            Err(why) => {
                return Err(located(
                    loc,
                    format!(
                        "the mesh bounding medium \"{name}\" can't be a brume region (a box or a \
                         closed convex mesh, with outward normals): {why}"
                    ),
                ))
            }
        }
    }
    Ok(out)
}

/// The region `faces` close: a box when they are an axis-aligned one, else a convex mesh;
/// otherwise why neither.
fn mesh_region(faces: &[Face]) -> std::result::Result<Shape, String> {
    let box_why = match closed_box(faces) {
        Ok(b) => return Ok(Shape::Cuboid(Cuboid { aabb: b })),
        Err(why) => why,
    };
    let triangles: Vec<[Vec3; 3]> = faces
        .iter()
        .flat_map(|f| (2..f.verts.len()).map(|k| [f.verts[0], f.verts[k - 1], f.verts[k]]))
        .collect();
    match ConvexMesh::from_triangles(&triangles) {
        Ok(m) => Ok(Shape::Convex(Arc::new(m))),
        // An inward box: say so in the box's terms.
        Err(_) if box_why.contains("points into the box") => Err(box_why),
        Err(why) => Err(why),
    }
}

fn affine(m: &DMat4, loc: &str) -> Result<DAffine3> {
    if m.row(3) != DVec4::new(0.0, 0.0, 0.0, 1.0) {
        return Err(located(loc, "the medium's transform is projective"));
    }
    Ok(DAffine3::from_mat4(*m))
}

/// Index → world map of a pbrt-v4 grid: sample `i` at `p0 + (p1 − p0)·(i + ½)/n`.
pub fn grid_transform(
    dims: &GridDims,
    n: [usize; 3],
    medium_to_world: &DMat4,
    loc: &str,
) -> Result<Transform> {
    let cell = (dims.p1 - dims.p0) / Vec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
    let index_to_medium = DAffine3 {
        matrix3: DMat3::from_diagonal(cell),
        translation: dims.p0 + cell * 0.5,
    };
    let m = affine(medium_to_world, loc)? * index_to_medium;
    Transform::from_affine(m).map_err(|e| located(loc, e.to_string()))
}

/// The shapes a grid medium's box `[p0, p1]` (medium space, under `medium_to_world`) must be
/// clipped to, as pbrt-v4 clips the medium to its interface shape: none when the box lies inside
/// one of `regions` (all eight corners inside a convex region put the whole box inside it) or
/// none bounds it; otherwise every region whose bounds meet the box's world bounds (empty: the
/// box meets none of them, nothing of the medium is visible).
fn clip_shapes(dims: &GridDims, medium_to_world: &DMat4, regions: &[Shape]) -> Option<Vec<Shape>> {
    if regions.is_empty() {
        return None;
    }
    let m = DAffine3::from_mat4(*medium_to_world);
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            let pick = |bit: usize, a: f64, b: f64| if i >> bit & 1 == 0 { a } else { b };
            m.transform_point3(Vec3::new(
                pick(0, dims.p0.x, dims.p1.x),
                pick(1, dims.p0.y, dims.p1.y),
                pick(2, dims.p0.z, dims.p1.z),
            ))
        })
        .collect();
    let inside = |r: &Shape, p: Vec3| match r {
        Shape::Everywhere => true,
        // A relative tolerance: a box that touches its shape is inside it.
        Shape::Cuboid(c) => {
            let tol = 1e-9 * (c.aabb.max - c.aabb.min).max_element().max(1e-300);
            p.cmpge(c.aabb.min - tol).all() && p.cmple(c.aabb.max + tol).all()
        }
        Shape::Sphere(s) => (p - s.center).length() <= s.radius * (1.0 + 1e-9),
        Shape::Convex(c) => c.contains(p),
    };
    if regions
        .iter()
        .any(|r| corners.iter().all(|&p| inside(r, p)))
    {
        return None;
    }
    let (lo, hi) = corners.iter().fold(
        (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    Some(
        regions
            .iter()
            .filter(|r| {
                let b = r.bounds();
                lo.max(b.min).cmple(hi.min(b.max)).all()
            })
            .cloned()
            .collect(),
    )
}

/// The warning for a grid medium whose box meets none of the shapes that bound it.
fn unseen_message(loc: &str, name: &str) -> String {
    format!(
        "{loc}: medium \"{name}\": its grid box p0/p1 does not meet the shape that bounds it \
         (MediumInterface), so nothing of it is visible (as in pbrt-v4); ignored"
    )
}

fn dense(name: &str, n: [usize; 3], data: &[f32], t: Transform, loc: &str) -> Result<Arc<Grid>> {
    Grid::from_dense(name, n, data, t, 0.0)
        .map(Arc::new)
        .map_err(|e| located(loc, e.to_string()))
}

/// The brume media for one pbrt medium (none when unsupported in lenient mode or unused).
fn translate_one(ir: &PbrtScene, m: &PbrtMedium, issues: &mut Issues) -> Result<Vec<Medium>> {
    let loc = m.location.as_str();
    let name = &m.name;
    let used_loosely = ir.camera_medium.as_deref() == Some(name.as_str())
        || ir.shapes.iter().any(|s| s.outside.as_deref() == Some(name))
        || ir.lights.iter().any(|l| match l {
            crate::pbrt::PbrtLight::Point { medium, .. }
            | crate::pbrt::PbrtLight::Spot { medium, .. } => medium.as_deref() == Some(name),
            _ => false,
        });
    match &m.kind {
        PbrtMediumKind::Homogeneous {
            sigma_a,
            sigma_s,
            scale,
            g,
            le,
        } => {
            let mut shapes = regions(ir, name)?;
            if shapes.is_empty() {
                if !used_loosely {
                    issues.warn(format!("{loc}: medium \"{name}\" is never used; ignored"));
                    return Ok(Vec::new());
                }
                shapes.push(Shape::Everywhere);
                for s in ir.shapes.iter().filter(|s| {
                    s.outside.as_deref() == Some(name) && s.inside.as_deref() != Some(name)
                }) {
                    issues.warn(format!(
                        "{}: brume media are not clipped by shapes: medium \"{name}\" (everywhere) also fills the inside of this shape",
                        s.location
                    ));
                }
            }
            let coeffs = Coefficients {
                sigma_a: *sigma_a * *scale,
                sigma_s: *sigma_s * *scale,
                emission: *le,
            };
            let ph = phase(*g, loc)?;
            Ok(shapes
                .into_iter()
                .map(|shape| {
                    Medium::Homogeneous(Homogeneous {
                        shape,
                        coeffs,
                        phase: ph,
                    })
                })
                .collect())
        }
        PbrtMediumKind::UniformGrid {
            dims,
            density,
            sigma_a,
            sigma_s,
            scale,
            g,
            le,
            le_scale,
            temperature,
            temperature_offset,
            temperature_scale,
        } => {
            let clips = clip_shapes(dims, &m.medium_to_world, &regions(ir, name)?);
            if clips.as_ref().is_some_and(|c| c.is_empty()) {
                issues.warn(unseen_message(loc, name));
                return Ok(Vec::new());
            }
            let n = [dims.nx, dims.ny, dims.nz];
            let t = grid_transform(dims, n, &m.medium_to_world, loc)?;
            let grid = dense(name, n, density, t, loc)?;
            // pbrt-v4 weighs grid emission (Le or blackbody) by its `Lescale` grid; a constant
            // `Lescale` is a 1×1×1 grid: a tent, 1 at the box centre, ½ per axis on its faces.
            let le_scale_grid = || -> Result<Arc<Grid>> {
                match le_scale {
                    LeScale::Constant(c) => {
                        let t1 = grid_transform(dims, [1, 1, 1], &m.medium_to_world, loc)?;
                        dense(&format!("{name}.Lescale"), [1, 1, 1], &[*c as f32], t1, loc)
                    }
                    LeScale::Grid(v) => dense(&format!("{name}.Lescale"), n, v, t, loc),
                }
            };
            let emission = if let Some(temp) = temperature {
                GridEmission::Blackbody {
                    grid: dense(&format!("{name}.temperature"), n, temp, t, loc)?,
                    scale: 1.0,
                    offset: *temperature_offset,
                    temperature_scale: *temperature_scale,
                    cutoff: BLACKBODY_CUTOFF,
                    table: BlackbodyTable::shared(true),
                    weight: Some(le_scale_grid()?),
                }
            } else if *le != Rgb::ZERO {
                GridEmission::Grid {
                    grid: le_scale_grid()?,
                    scale: *le,
                }
            } else {
                GridEmission::None
            };
            let medium = GridMedium::new(
                grid,
                RangeParams::default(),
                *sigma_a * *scale,
                *sigma_s * *scale,
                emission,
                phase(*g, loc)?,
            );
            // Clipped to each shape it reaches beyond (one brume medium per shape, sharing the
            // grid and its majorants).
            Ok(match clips {
                None => vec![Medium::Grid(medium)],
                Some(shapes) => shapes
                    .into_iter()
                    .map(|c| Medium::Grid(medium.clone().with_clip(c)))
                    .collect(),
            })
        }
        PbrtMediumKind::RgbGrid {
            dims,
            sigma_a,
            sigma_s,
            le,
            le_scale,
            scale,
            g,
        } => {
            let clips = clip_shapes(dims, &m.medium_to_world, &regions(ir, name)?);
            if clips.as_ref().is_some_and(|c| c.is_empty()) {
                issues.warn(unseen_message(loc, name));
                return Ok(Vec::new());
            }
            let n = [dims.nx, dims.ny, dims.nz];
            let t = grid_transform(dims, n, &m.medium_to_world, loc)?;
            let channel_grids = |v: &[[f32; 3]], what: &str| -> Result<[Arc<Grid>; 3]> {
                let mut out = Vec::with_capacity(3);
                for (c, cn) in ["r", "g", "b"].iter().enumerate() {
                    let data: Vec<f32> = v.iter().map(|x| x[c]).collect();
                    out.push(dense(&format!("{name}.{what}.{cn}"), n, &data, t, loc)?);
                }
                out.try_into()
                    .map_err(|_| located(loc, "internal: three channels expected"))
            };
            // pbrt-v4: an absent σ grid is the constant 1 (times `scale`) inside [p0, p1].
            let channels = |v: &Option<Vec<[f32; 3]>>, what: &str| -> Result<[Channel; 3]> {
                Ok(match v {
                    None => std::array::from_fn(|_| Channel::Constant(1.0)),
                    Some(v) => {
                        channel_grids(v, what)?.map(|g| Channel::grid(g, RangeParams::default()))
                    }
                })
            };
            let emission = match le {
                Some(v) if *le_scale > 0.0 => Some(RgbEmission {
                    grids: channel_grids(v, "Le")?,
                    scale: Rgb::splat(*le_scale * PBRT_CIE_Y_INTEGRAL),
                }),
                _ => None,
            };
            let clip = ClipBox {
                transform: t,
                lo: Vec3::splat(-0.5),
                hi: Vec3::new(n[0] as f64, n[1] as f64, n[2] as f64) - 0.5,
            };
            let medium = RgbGridMedium::new(
                channels(sigma_a, "sigma_a")?,
                channels(sigma_s, "sigma_s")?,
                *scale,
                emission,
                phase(*g, loc)?,
                Some(clip),
            )
            .map_err(|e| located(loc, format!("medium \"{name}\": {e}")))?;
            Ok(match clips {
                None => vec![Medium::RgbGrid(medium)],
                Some(shapes) => shapes
                    .into_iter()
                    .map(|c| Medium::RgbGrid(medium.clone().with_region(c)))
                    .collect(),
            })
        }
        PbrtMediumKind::Cloud {
            p0,
            p1,
            density,
            wispiness,
            frequency,
            sigma_a,
            sigma_s,
            scale: _,
            g,
        } => {
            regions(ir, name)?;
            let medium = CloudMedium::new(
                *p0,
                *p1,
                *density,
                *wispiness,
                *frequency,
                *sigma_a,
                *sigma_s,
                phase(*g, loc)?,
                affine(&m.medium_to_world, loc)?,
            )
            .map_err(|e| located(loc, format!("medium \"{name}\": {e}")))?;
            Ok(vec![Medium::Cloud(medium)])
        }
        PbrtMediumKind::NanoVdb { .. } => {
            issues.unsupported(
                loc,
                format!("medium \"{name}\": NanoVDB media are not supported; convert to .vdb"),
            )?;
            Ok(Vec::new())
        }
    }
}

/// Every brume medium of the scene, in the IR's order.
pub(crate) fn media(ir: &PbrtScene, issues: &mut Issues) -> Result<Vec<Medium>> {
    let mut out = Vec::new();
    for m in &ir.media {
        let one = translate_one(ir, m, issues)?;
        if let Some(message) = one.iter().find_map(crate::medium::unresolvable) {
            return Err(located(
                &m.location,
                format!("medium \"{}\": {message}", m.name),
            ));
        }
        out.extend(one);
    }
    Ok(out)
}
