//! Motion blur in a scene: the camera shutter, the camera over the shutter, and the motion of
//! grid media (velocity grids, keyframed placement). The lookup, its bias and the conservative
//! majorants are in [`crate::grid::velocity`].
//!
//! Each camera sample draws a time `t` in `[open, close]` (frames, relative to the frame being
//! rendered; stratified over a pixel's samples, from a stream of its own so that a shutter adds
//! no change to the other random numbers). Keyframed values (`[[animate]]`) are evaluated at
//! nine times across the shutter and interpolated linearly between them: the camera (its rays'
//! origins and directions) and each grid medium's density placement (`translate`, `rotate`,
//! `scale`, `up_axis`).
//!
//! Parameters:
//! - `[camera] shutter` (`[open, close]`, frames, `open ≤ close`, default none: no motion
//!   blur), on perspective and orthographic cameras. A centred 180° shutter is `[-0.25, 0.25]`.
//! - `[camera] fps` (f64 > 0, default 24): frames per second, for velocities per second.
//! - `[[medium]] velocity` (grid media, default none): `"NAME"`, a `[grids.NAME]` VDB table
//!   whose grid holds vectors (class `staggered` is read as Blender's MAC grid), or — when the
//!   file has no such grid — its split grids `NAME.x`, `NAME.y`, `NAME.z` (Houdini); or
//!   `["vx", "vy", "vz"]`, three scalar grid tables of any type. Vectors are in the file's
//!   world directions; the velocity table's placement turns them.
//! - `velocity_scale` (f64, finite, default 1): multiplies the velocity.
//! - `velocity_units` (`"second"`, the default, or `"frame"`).
//!
//! ```toml
//! [camera]
//! type = "perspective"
//! position = [0, 1, 6]
//! look_at = [0, 1, 0]
//! shutter = [-0.25, 0.25]
//! fps = 24
//! [grids.density]
//! type = "vdb"
//! file = "plume.####.vdb"
//! [grids.vel]
//! type = "vdb"
//! file = "plume.####.vdb"
//! [[medium]]
//! type = "grid"
//! density = "density"
//! velocity = "vel"
//! ```

use super::build::{resolve, GridLoader};
use super::desc::{CameraDesc, GridSourceDesc, MediumDesc, SceneDesc, VelocityDesc, VelocityUnits};
use crate::camera::Camera;
use crate::grid::budget::MemoryBudget;
use crate::grid::policy::{Loaded, Requirement, ValuePolicy};
use crate::grid::velocity::{dilate, Motion, Velocity};
use crate::grid::Grid;
use crate::math::Ray;
use crate::medium::Medium;
use crate::{Error, Result};
use glam::DMat3;
use std::path::Path;
use std::sync::Arc;

/// Keyframed values are evaluated at this many times across the shutter.
pub const SHUTTER_STEPS: usize = 9;

/// The camera shutter of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Shutter {
    pub open: f64,
    pub close: f64,
    /// The camera at increasing shutter times; one entry when it does not move.
    pub cameras: Vec<(f64, Camera)>,
}

impl Shutter {
    /// The shutter time at `u ∈ [0, 1)`.
    #[inline]
    pub fn time(&self, u: f64) -> f64 {
        self.open + (self.close - self.open) * u
    }

    /// The camera ray through film position `(fx, fy)` at shutter time `t`: the cameras at the
    /// neighbouring tabulated times, origins and directions interpolated linearly.
    #[inline]
    pub fn ray(&self, t: f64, fx: f64, fy: f64, width: u32, height: u32) -> Ray {
        let c = &self.cameras;
        if c.len() == 1 {
            return c[0].1.ray(fx, fy, width, height);
        }
        let i = c.partition_point(|(ti, _)| *ti <= t).clamp(1, c.len() - 1);
        let ((t0, a), (t1, b)) = (&c[i - 1], &c[i]);
        let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (ra, rb) = (a.ray(fx, fy, width, height), b.ray(fx, fy, width, height));
        Ray::new(ra.o.lerp(rb.o, f), ra.d.lerp(rb.d, f))
    }
}

/// The shutter and fps of a camera description (`None` without a shutter).
pub fn shutter_of(c: &CameraDesc) -> Option<([f64; 2], f64)> {
    match c {
        CameraDesc::Perspective { shutter, fps, .. }
        | CameraDesc::Orthographic { shutter, fps, .. } => shutter.map(|s| (s, *fps)),
        CameraDesc::RadianceMeter { .. } | CameraDesc::IrradianceMeter { .. } => None,
    }
}

/// The shutter times at which keyframed values are tabulated.
pub fn shutter_times(s: [f64; 2]) -> Vec<f64> {
    if s[0] == s[1] {
        return vec![s[0]];
    }
    (0..SHUTTER_STEPS)
        .map(|i| s[0] + (s[1] - s[0]) * i as f64 / (SHUTTER_STEPS - 1) as f64)
        .collect()
}

/// Set up motion blur: the shutter (with the camera over it, from `at_times`, the scene at the
/// tabulated shutter times — empty when nothing is keyframed) and, for each grid medium that
/// moves, its [`Motion`] and dilated majorants.
pub(crate) fn attach(
    d: &SceneDesc,
    at_times: &[(f64, SceneDesc)],
    camera: &Camera,
    media: &mut [Medium],
    loader: &mut GridLoader,
    file: &Path,
) -> Result<Option<Shutter>> {
    let Some(([open, close], fps)) = shutter_of(&d.camera) else {
        return Ok(None);
    };
    let mut cameras = vec![(open, *camera)];
    if !at_times.is_empty() {
        let table = at_times
            .iter()
            .map(|(t, dt)| Ok((*t, super::build::build_camera(&dt.camera, file)?)))
            .collect::<Result<Vec<_>>>()?;
        if table.iter().any(|(_, c)| c != camera) {
            cameras = table;
        }
    }
    for (i, m) in d.media.iter().enumerate() {
        let MediumDesc::Grid {
            density,
            velocity,
            velocity_scale,
            velocity_units,
            majorant,
            ..
        } = m
        else {
            continue;
        };
        let velocity = match velocity {
            None => None,
            Some(v) => Some(load_velocity(d, i, v, loader, file)?),
        };
        let per_frame = match velocity_units {
            VelocityUnits::Second => velocity_scale / fps,
            VelocityUnits::Frame => *velocity_scale,
        };
        let place = |desc: &SceneDesc| desc.grids.get(density).map(|g| g.placement().affine());
        let here = place(d);
        let mut transforms = Vec::new();
        if at_times.iter().any(|(_, dt)| place(dt) != here) {
            if let Some(p) = here {
                for (t, dt) in at_times {
                    let pt = place(dt).unwrap_or(p);
                    transforms.push((*t, p * pt.inverse()));
                }
            }
        }
        let motion = Motion {
            velocity,
            per_frame,
            transforms,
        };
        let Medium::Grid(g) = &mut media[i] else {
            continue;
        };
        let bound = motion.displacement_bound([open, close], &g.density.world_bbox());
        if Motion::is_still(bound) || !bound.is_finite() {
            if !bound.is_finite() {
                return Err(Error::Scene {
                    file: file.to_path_buf(),
                    line: None,
                    key: format!("medium[{i}].velocity"),
                    message: "the velocity is not finite".into(),
                });
            }
            continue;
        }
        let dilated = dilate(&g.density, bound);
        *g = g.clone().with_motion(motion, &dilated, *majorant);
    }
    Ok(Some(Shutter {
        open,
        close,
        cameras,
    }))
}

/// The velocity of medium `i`: three component grids and the map to world directions. Every
/// component goes through the build's [`GridLoader`]: the memory budget and the sequence's grid
/// cache (a velocity file without a frame pattern is read once for the whole sequence).
fn load_velocity(
    d: &SceneDesc,
    i: usize,
    v: &VelocityDesc,
    loader: &mut GridLoader,
    file: &Path,
) -> Result<Velocity> {
    let key = format!("medium[{i}].velocity");
    let linear = |name: &str| {
        d.grids
            .get(name)
            .map_or(DMat3::IDENTITY, |g| g.placement().affine().matrix3)
    };
    match v {
        VelocityDesc::Split(names) => {
            let mut comps = Vec::with_capacity(3);
            for (c, n) in names.iter().enumerate() {
                comps.push(loader.get(n, format!("{key}[{c}]"))?);
            }
            let components: [Arc<Grid>; 3] = comps.try_into().expect("three components");
            Ok(Velocity {
                components,
                linear: linear(&names[0]),
            })
        }
        VelocityDesc::One(name) => {
            let components = loader.components(name, &key, |src, sanitize_all, budget| {
                read_vdb_velocity(name, src, &key, file, sanitize_all, budget)
            })?;
            Ok(Velocity {
                components,
                linear: linear(name),
            })
        }
    }
}

/// Read the vector grid of the VDB table `name` (a Vec3 grid, Blender's staggered one, or
/// Houdini's split `NAME.x`, `NAME.y`, `NAME.z`) as three placed scalar grids, each checked
/// against `budget` before it is built.
fn read_vdb_velocity(
    name: &str,
    src: &GridSourceDesc,
    key: &str,
    file: &Path,
    sanitize_all: bool,
    budget: &mut MemoryBudget,
) -> Result<[Loaded; 3]> {
    let err = |message: String| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: key.to_string(),
        message,
    };
    let GridSourceDesc::Vdb {
        file: f,
        grid,
        storage,
        sanitize,
        ..
    } = src
    else {
        return Err(err(format!(
            "`{name}` is not a VDB grid holding vectors; give three scalar component \
             grids instead: velocity = [\"vx\", \"vy\", \"vz\"]"
        )));
    };
    let path = resolve(file, f);
    let mut vf = crate::vdb::VdbFile::open(&path)?;
    let gname = grid.as_deref().unwrap_or(name);
    let has = |n: &str| vf.grids().iter().any(|g| g.name == n);
    let policy = ValuePolicy::new(Requirement::Finite, *sanitize || sanitize_all);
    let purpose = "velocity";
    let mut comps: Vec<Loaded> = Vec::with_capacity(3);
    if has(gname) {
        vf.set_memory_budget(budget.remaining());
        let g = vf.read_grid(gname)?;
        if !matches!(
            g.value_type,
            crate::vdb::ValueType::Vec3s | crate::vdb::ValueType::Vec3d
        ) {
            return Err(err(format!(
                "grid `{gname}` of {} holds scalars, not vectors; name three component \
                 grids: velocity = [\"vx\", \"vy\", \"vz\"]",
                path.display()
            )));
        }
        let staggered = g.class == "staggered";
        for c in 0..3 {
            let mut comp = crate::vdb::to_grid_checked(
                &g,
                crate::vdb::Component::Axis(c),
                *storage,
                &path,
                policy,
                purpose,
                budget,
            )?;
            if staggered {
                Velocity::offset_component(&mut comp.grid, Velocity::staggered_offset(c))?;
            }
            comps.push(comp);
        }
    } else if ["x", "y", "z"].iter().all(|a| has(&format!("{gname}.{a}"))) {
        for a in ["x", "y", "z"] {
            let n = format!("{gname}.{a}");
            vf.set_memory_budget(budget.remaining());
            let g = vf.read_grid(&n)?;
            comps.push(crate::vdb::to_grid_checked(
                &g,
                crate::vdb::Component::Scalar,
                *storage,
                &path,
                policy,
                purpose,
                budget,
            )?);
        }
    } else {
        return Err(err(format!(
            "{} has no grid `{gname}` nor `{gname}.x`, `{gname}.y`, `{gname}.z`",
            path.display()
        )));
    }
    let place = src.placement();
    if !place.is_identity() {
        for l in &mut comps {
            l.grid.place(place.affine())?;
        }
    }
    Ok(comps.try_into().ok().expect("three components"))
}
