//! Building the immutable scene from a validated description.

use super::desc::*;
use super::Scene;
use crate::camera::Camera;
use crate::film::ToneSettings;
use crate::grid::array::Arrays;
use crate::grid::budget::{film_bytes, MemoryBudget};
use crate::grid::policy::{BadValues, Loaded, Requirement, ValuePolicy};
use crate::grid::Grid;
use crate::integrator::{EmissionAbsorption, Integrator, PathTracer};
use crate::light::environment::EnvMap;
use crate::light::Light;
use crate::math::{Rgb, Vec3};
use crate::medium::{
    BlackbodyTable, Coefficients, GridEmission, GridMedium, HeightFog, Homogeneous, Medium,
};
use crate::phase::Phase;
use crate::tracking::TransmittanceOptions;
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

/// Read an equirectangular environment map from an EXR file (R, G, B channels, or Y).
pub fn load_env_map(path: &Path) -> Result<EnvMap> {
    EnvMap::load(path, Default::default())
}

/// Load one grid source (paths resolved against the scene file): every value accepted, no
/// budget beyond the machine's RAM.
pub fn load_grid(name: &str, src: &GridSourceDesc, scene_file: &Path) -> Result<Grid> {
    let mut budget = MemoryBudget::system_default();
    Ok(load_grid_checked(
        name,
        src,
        scene_file,
        Requirement::Any,
        false,
        "data",
        &mut budget,
    )?
    .grid)
}

/// How a scene is loaded: the memory budget and whether every grid is sanitised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Bytes for all grids and the film (`--max-memory`); overrides `render.max_memory`;
    /// default the machine's RAM.
    pub max_memory: Option<u64>,
    /// Sanitise every grid (`--sanitize`), as `sanitize = true` on each grid source.
    pub sanitize: bool,
}

/// One loaded grid.
#[derive(Clone, Debug, PartialEq)]
pub struct GridReport {
    pub name: String,
    /// Heap bytes of the grid.
    pub bytes: u64,
    /// The estimate checked against the budget before it was built.
    pub estimate: u64,
    /// Values replaced by 0.
    pub sanitized: BadValues,
}

/// What loading a scene did.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadReport {
    /// The grids loaded, in load order.
    pub grids: Vec<GridReport>,
    /// The budget's limit and the bytes committed to it (grids and the film).
    pub budget_limit: u64,
    pub budget_used: u64,
    /// Things that render but are probably not what was meant (an emission grid that is empty).
    pub warnings: Vec<String>,
}

/// Load one grid source with a value requirement (`sanitize` replaces violations), the use it
/// serves (for messages) and a memory budget.
pub fn load_grid_checked(
    name: &str,
    src: &GridSourceDesc,
    scene_file: &Path,
    requirement: Requirement,
    sanitize: bool,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    let policy = |own: bool| ValuePolicy::new(requirement, sanitize || own);
    let mut loaded = load_source(name, src, scene_file, policy, purpose, budget)?;
    let place = src.placement();
    if !place.is_identity() {
        loaded.grid.place(place.affine())?;
    }
    Ok(loaded)
}

fn load_source(
    name: &str,
    src: &GridSourceDesc,
    scene_file: &Path,
    policy: impl Fn(bool) -> ValuePolicy,
    purpose: &str,
    budget: &mut MemoryBudget,
) -> Result<Loaded> {
    match src {
        GridSourceDesc::Procedural {
            field,
            bake,
            sanitize,
            ..
        } => crate::grid::procedural::bake_checked(
            name,
            field,
            bake,
            policy(*sanitize),
            purpose,
            budget,
        ),
        GridSourceDesc::Raw {
            file,
            dims,
            kind,
            endian,
            spacing,
            origin,
            header_bytes,
            storage,
            sanitize,
            ..
        } => crate::grid::raw::RawDesc {
            path: resolve(scene_file, file),
            dims: *dims,
            kind: *kind,
            endian: *endian,
            spacing: *spacing,
            origin: *origin,
            header_bytes: *header_bytes,
        }
        .load_checked(name, *storage, policy(*sanitize), purpose, budget),
        GridSourceDesc::Nrrd {
            file,
            storage,
            sanitize,
            ..
        } => crate::grid::nrrd::load_checked(
            &resolve(scene_file, file),
            name,
            *storage,
            policy(*sanitize),
            purpose,
            budget,
        ),
        GridSourceDesc::Array {
            data,
            origin,
            spacing,
            storage,
            sanitize,
            ..
        } => crate::grid::array::load_checked(
            name,
            data,
            *origin,
            *spacing,
            *storage,
            policy(*sanitize),
            purpose,
            scene_file,
            budget,
        ),
        GridSourceDesc::Vdb {
            file,
            grid,
            storage,
            sanitize,
            ..
        } => crate::vdb::load_grid_checked(
            &resolve(scene_file, file),
            grid.as_deref().unwrap_or(name),
            *storage,
            policy(*sanitize),
            purpose,
            budget,
        ),
    }
}

/// What each grid is used for: the strictest requirement over its uses and a description.
fn grid_uses(d: &SceneDesc) -> HashMap<String, (Requirement, String)> {
    let mut uses: HashMap<String, (Requirement, String)> = HashMap::new();
    let rank = |r: Requirement| match r {
        Requirement::Any => 0,
        Requirement::Finite => 1,
        Requirement::NonNegative => 2,
    };
    let mut add = |name: &str, req: Requirement, what: String| {
        let e = uses
            .entry(name.to_string())
            .or_insert((Requirement::Any, String::new()));
        if rank(req) > rank(e.0) {
            e.0 = req;
        }
        e.1 = if e.1.is_empty() {
            what
        } else {
            format!("{} and {what}", e.1)
        };
    };
    for (i, m) in d.media.iter().enumerate() {
        if let MediumDesc::Grid(GridDesc {
            density,
            emission,
            velocity,
            ..
        }) = m
        {
            if let Some(VelocityDesc::Split(names)) = velocity {
                for n in names {
                    add(n, Requirement::Finite, format!("medium[{i}] velocity"));
                }
            }
            add(
                density,
                Requirement::NonNegative,
                format!("medium[{i}] density"),
            );
            match emission {
                Some(EmissionDesc::Grid { grid, .. }) => add(
                    grid,
                    Requirement::NonNegative,
                    format!("medium[{i}] emission"),
                ),
                Some(EmissionDesc::Blackbody { temperature, .. }) => add(
                    temperature,
                    Requirement::NonNegative,
                    format!("medium[{i}] temperature"),
                ),
                _ => {}
            }
        }
    }
    if let Some(v) = &d.volume {
        add(&v.grid, Requirement::Finite, "[volume] data".to_string());
    }
    uses
}

/// Resolve `p` against the folder of the scene file.
pub fn resolve(scene_file: &Path, p: &Path) -> std::path::PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scene_file.parent().unwrap_or(Path::new("")).join(p)
    }
}

/// Read, validate and build the scene in `path` with `opts`; also returns what loading did.
pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<(Scene, LoadReport)> {
    crate::input::note(path);
    let text = crate::input::read_regular_text(path, super::MAX_SCENE_BYTES)?;
    load_str_with(&text, path, opts)
}

/// [`load_with`] for TOML `text` as if it were the file `path`.
/// (`[[animate]]` values and frame patterns take the first frame of `render.frames`, else 1.)
pub fn load_str_with(text: &str, path: &Path, opts: &LoadOptions) -> Result<(Scene, LoadReport)> {
    load_str_with_arrays(text, path, opts, &Arrays::new())
}

/// [`load_str_with`] with in-memory arrays for the scene's `type = "array"` grid sources
/// (attached after parsing, before validation; see [`crate::grid::array`]).
pub fn load_str_with_arrays(
    text: &str,
    path: &Path,
    opts: &LoadOptions,
    arrays: &Arrays,
) -> Result<(Scene, LoadReport)> {
    super::SceneTemplate::from_str(text, path)?
        .with_arrays(arrays.clone())
        .build_still(opts, &mut GridCache::default())
}

/// Attach the in-memory arrays of `desc`'s `type = "array"` grid sources (`text`: the scene as
/// written, for the error's line).
pub(crate) fn attach_arrays(
    desc: &mut SceneDesc,
    arrays: &Arrays,
    path: &Path,
    text: &str,
) -> Result<()> {
    for (name, src) in desc.grids.iter_mut() {
        if let GridSourceDesc::Array { data, .. } = src {
            let key = format!("grids.{name}.data");
            data.array = Some(arrays.get(&data.key).cloned().ok_or_else(|| Error::Scene {
                file: path.to_path_buf(),
                line: super::line_of_key(text, &key),
                key,
                message: format!("no in-memory array `{}` was given", data.key),
            })?);
        }
    }
    Ok(())
}

/// A build error on a scene key gets the key's line in `text` (build errors know the key only).
pub fn with_line(e: Error, text: &str) -> Error {
    match e {
        Error::Scene {
            file,
            line: None,
            key,
            message,
        } => Error::Scene {
            line: super::line_of_key(text, &key),
            file,
            key,
            message,
        },
        e => e,
    }
}

/// Grids kept from one build to the next (a sequence's frames): a grid whose source is the same
/// (same file after frame-pattern expansion, same settings) is not loaded again. After each
/// build only the grids that build used are kept, so a sequence holds one frame's grids.
#[derive(Debug, Default)]
pub struct GridCache {
    /// Each grid with its report and the files its load read (noted again when it is reused,
    /// so every frame records its inputs, see [`crate::input`]).
    grids: HashMap<String, (Arc<Grid>, GridReport, Vec<std::path::PathBuf>)>,
    used: std::collections::HashSet<String>,
    /// Grids loaded (not taken from the cache) so far.
    pub loads: usize,
    /// Grids taken from the cache so far.
    pub hits: usize,
}

impl GridCache {
    fn key(name: &str, src: &GridSourceDesc, req: Requirement, sanitize: bool) -> String {
        format!("{name}\u{0}{src:?}\u{0}{req:?}\u{0}{sanitize}")
    }

    /// Forget the grids the last build did not use.
    fn prune(&mut self) {
        let used = std::mem::take(&mut self.used);
        self.grids.retain(|k, _| used.contains(k));
    }
}

/// Loads a build's grids: each once per build, against the build's memory budget, taken from
/// the cache when an earlier build (a sequence's previous frame) loaded the same source.
pub(crate) struct GridLoader<'a> {
    d: &'a SceneDesc,
    uses: HashMap<String, (Requirement, String)>,
    file: &'a Path,
    opts: &'a LoadOptions,
    cache: &'a mut GridCache,
    budget: MemoryBudget,
    reports: Vec<GridReport>,
    /// This build's grids by cache key.
    grids: HashMap<String, Arc<Grid>>,
}

impl<'a> GridLoader<'a> {
    fn scene_err(&self, key: String, message: String) -> Error {
        Error::Scene {
            file: self.file.to_path_buf(),
            line: None,
            key,
            message,
        }
    }

    /// The source and use of grid table `name` (`key`: the scene key naming it, for errors).
    fn source(
        &self,
        name: &str,
        key: &str,
    ) -> Result<(&'a GridSourceDesc, Requirement, String, String)> {
        let d: &'a SceneDesc = self.d;
        let src = d
            .grids
            .get(name)
            .ok_or_else(|| self.scene_err(key.to_string(), format!("no grid named `{name}`")))?;
        let (req, purpose) = self
            .uses
            .get(name)
            .cloned()
            .unwrap_or((Requirement::Any, "data".to_string()));
        let cache_key = GridCache::key(name, src, req, self.opts.sanitize);
        Ok((src, req, purpose, cache_key))
    }

    /// Take `cache_key` from this build or the cache (committing its bytes to the budget);
    /// `None` when neither holds it.
    fn reuse(&mut self, name: &str, cache_key: &str) -> Result<Option<Arc<Grid>>> {
        if let Some(g) = self.grids.get(cache_key) {
            return Ok(Some(g.clone()));
        }
        let Some((g, report, files)) = self.cache.grids.get(cache_key) else {
            return Ok(None);
        };
        for f in files {
            crate::input::note(f);
        }
        // Kept from the previous frame: it still counts against this frame's budget.
        let (g, report) = (g.clone(), report.clone());
        self.budget
            .check(&format!("grid `{}`", report.name), report.bytes)
            .map_err(|e| self.scene_err(format!("grids.{name}"), e.to_string()))?;
        self.budget.commit(report.bytes);
        self.reports.push(report);
        self.cache.used.insert(cache_key.to_string());
        self.grids.insert(cache_key.to_string(), g.clone());
        Ok(Some(g))
    }

    /// Keep a freshly loaded grid in this build and the cache.
    fn keep(
        &mut self,
        cache_key: String,
        loaded: Loaded,
        name: String,
        files: Vec<std::path::PathBuf>,
    ) -> Arc<Grid> {
        let report = GridReport {
            name,
            bytes: loaded.grid.memory_bytes() as u64,
            estimate: loaded.estimate,
            sanitized: loaded.sanitized,
        };
        self.reports.push(report.clone());
        let g = Arc::new(loaded.grid);
        self.cache
            .grids
            .insert(cache_key.clone(), (g.clone(), report, files));
        self.cache.used.insert(cache_key.clone());
        self.grids.insert(cache_key, g.clone());
        g
    }

    /// Grid table `name` (`key`: the scene key naming it, for errors).
    pub(crate) fn get(&mut self, name: &str, key: String) -> Result<Arc<Grid>> {
        let (src, req, purpose, cache_key) = self.source(name, &key)?;
        if let Some(g) = self.reuse(name, &cache_key)? {
            self.cache.hits += 1;
            return Ok(g);
        }
        let (file, sanitize) = (self.file, self.opts.sanitize);
        let budget = &mut self.budget;
        let (loaded, files) = crate::input::record(|| {
            load_grid_checked(name, src, file, req, sanitize, &purpose, budget)
        });
        let loaded = loaded.map_err(|e| match e {
            // A missing or unreadable file names the scene key that names it.
            e @ Error::Io { .. } => self.scene_err(format!("grids.{name}.file"), e.to_string()),
            e @ Error::Format { .. } => e,
            e => self.scene_err(format!("grids.{name}"), e.to_string()),
        })?;
        self.cache.loads += 1;
        Ok(self.keep(cache_key, loaded, name.to_string(), files))
    }

    /// The three component grids of the vector grid table `name` (a velocity), read together
    /// by `read` (given the source, the value policy and the budget) and cached like any grid:
    /// loaded once while its source does not change. Counts one load (or one hit).
    pub(crate) fn components(
        &mut self,
        name: &str,
        key: &str,
        read: impl FnOnce(&GridSourceDesc, bool, &mut MemoryBudget) -> Result<[Loaded; 3]>,
    ) -> Result<[Arc<Grid>; 3]> {
        let (src, _, _, base) = self.source(name, key)?;
        let keys: [String; 3] = std::array::from_fn(|c| format!("{base}\u{0}component {c}"));
        if keys
            .iter()
            .all(|k| self.grids.contains_key(k) || self.cache.grids.contains_key(k))
        {
            let mut out = Vec::with_capacity(3);
            for k in &keys {
                out.push(self.reuse(name, k)?.expect("present"));
            }
            self.cache.hits += 1;
            return Ok(out.try_into().expect("three components"));
        }
        let sanitize = self.opts.sanitize;
        let budget = &mut self.budget;
        let (loaded, files) = crate::input::record(|| read(src, sanitize, budget));
        let loaded = loaded.map_err(|e| match e {
            e @ Error::Io { .. } => self.scene_err(format!("grids.{name}.file"), e.to_string()),
            e @ Error::Format { .. } | e @ Error::Scene { .. } => e,
            e => self.scene_err(format!("grids.{name}"), e.to_string()),
        })?;
        self.cache.loads += 1;
        let mut out = Vec::with_capacity(3);
        for ((k, l), axis) in keys.into_iter().zip(loaded).zip(["x", "y", "z"]) {
            out.push(self.keep(k, l, format!("{name}.{axis}"), files.clone()));
        }
        Ok(out.try_into().expect("three components"))
    }
}

/// Builds the scene: grids are checked against the policy of their use and, with the film,
/// against one memory budget; unchanged grids are taken from `cache`, and this build's grids
/// are left in it.
/// `at_times`: the scene at the shutter's tabulated times (keyframed motion within
/// the shutter, see [`super::motion`]; empty when nothing is keyframed).
pub fn build_cached_at(
    d: SceneDesc,
    at_times: &[(f64, SceneDesc)],
    file: &Path,
    opts: &LoadOptions,
    cache: &mut GridCache,
) -> Result<(Scene, LoadReport)> {
    let out = build_inner(d, at_times, file, opts, cache);
    cache.prune();
    out
}

fn build_inner(
    mut d: SceneDesc,
    at_times: &[(f64, SceneDesc)],
    file: &Path,
    opts: &LoadOptions,
    cache: &mut GridCache,
) -> Result<(Scene, LoadReport)> {
    // Values keyframed within the shutter; the media are built to bound all of them.
    let values = super::motion::shutter_values(&mut d, at_times);
    let limit = match opts.max_memory {
        Some(b) => Some(b),
        None => match &d.render.max_memory {
            Some(m) => Some(m.bytes().map_err(|e| Error::Scene {
                file: file.to_path_buf(),
                line: None,
                key: "render.max_memory".into(),
                message: e,
            })?),
            None => None,
        },
    };
    let budget = limit.map_or_else(MemoryBudget::system_default, MemoryBudget::new);
    let uses = grid_uses(&d);
    let camera = d.camera.build(file)?;
    let meter = matches!(
        camera,
        Camera::RadianceMeter { .. } | Camera::IrradianceMeter { .. }
    );
    let viz_desc = d.integrator.clone();
    let integrator = match viz_desc.clone() {
        IntegratorDesc::EmissionAbsorption { .. }
        | IntegratorDesc::Isosurface { .. }
        | IntegratorDesc::Xray { .. }
        | IntegratorDesc::Mip { .. } => {
            // The visualisation integrators replace this below (`build_viz`).
            Integrator::EmissionAbsorption(EmissionAbsorption::default())
        }
        IntegratorDesc::Path {
            max_depth,
            rr_depth,
            rr_threshold,
            transmittance,
            closed_form,
            environment_nee,
            guiding,
            gradient_shading,
        } => Integrator::Path(PathTracer {
            max_depth,
            rr_depth,
            rr_threshold,
            transmittance: TransmittanceOptions {
                estimator: transmittance,
                closed_form,
                ..Default::default()
            },
            gradient_shading: gradient_shading.map(|g| crate::integrator::GradientShading {
                weight: g.weight,
                scale: g.scale,
            }),
            environment_nee,
            guiding,
            guide: None,
        }),
    };
    let scene_err = |key: String, message: String| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key,
        message,
    };
    let mut loader = GridLoader {
        d: &d,
        uses,
        file,
        opts,
        cache,
        budget,
        reports: Vec::new(),
        grids: HashMap::new(),
    };
    let mut media = Vec::with_capacity(d.media.len());
    for (i, m) in d.media.iter().enumerate() {
        let ph = |p: &PhaseDesc| {
            p.build()
                .map_err(|e| scene_err(format!("medium[{i}].phase"), e.to_string()))
        };
        media.push(match m {
            MediumDesc::Homogeneous(HomogeneousDesc {
                shape: s,
                sigma_a,
                sigma_s,
                emission,
                phase: p,
            }) => Medium::Homogeneous(Homogeneous {
                shape: s.build(),
                coeffs: Coefficients {
                    sigma_a: Rgb::from(*sigma_a),
                    sigma_s: Rgb::from(*sigma_s),
                    emission: Rgb::from(*emission),
                },
                phase: ph(p)?,
            }),
            MediumDesc::Grid(GridDesc {
                density,
                sigma_a,
                sigma_s,
                scale,
                phase: p,
                emission,
                majorant,
                ..
            }) => {
                let grid = loader.get(density, format!("medium[{i}].density"))?;
                let emission = match emission {
                    None => GridEmission::None,
                    Some(EmissionDesc::Constant { radiance }) => {
                        GridEmission::Constant(Rgb::from(*radiance))
                    }
                    Some(EmissionDesc::Grid { grid, scale }) => GridEmission::Grid {
                        grid: loader.get(grid, format!("medium[{i}].emission.grid"))?,
                        scale: Rgb::from(*scale),
                    },
                    Some(EmissionDesc::Blackbody {
                        temperature,
                        scale,
                        offset,
                        temperature_scale,
                        cutoff,
                        normalized,
                    }) => GridEmission::Blackbody {
                        grid: loader
                            .get(temperature, format!("medium[{i}].emission.temperature"))?,
                        scale: *scale,
                        offset: *offset,
                        temperature_scale: *temperature_scale,
                        cutoff: *cutoff,
                        table: BlackbodyTable::shared(*normalized),
                        weight: None,
                    },
                };
                Medium::Grid(GridMedium::new(
                    grid,
                    *majorant,
                    Rgb::from(*sigma_a) * *scale,
                    Rgb::from(*sigma_s) * *scale,
                    emission,
                    ph(p)?,
                ))
            }
            MediumDesc::HeightFog(HeightFogDesc {
                density,
                falloff,
                ground,
                sigma_a,
                sigma_s,
                phase: p,
            }) => Medium::HeightFog(HeightFog {
                density: *density,
                falloff: *falloff,
                ground: *ground,
                sigma_a: Rgb::from(*sigma_a),
                sigma_s: Rgb::from(*sigma_s),
                phase: ph(p)?,
            }),
            MediumDesc::RgbGrid(RgbGridDesc { .. })
            | MediumDesc::PbrtCloud(PbrtCloudDesc { .. }) => build_pbrt_medium(
                i,
                m,
                ph(m.phase())?,
                &mut |n: &str, k: String| loader.get(n, k),
                file,
            )?,
        });
    }
    let shutter = super::motion::attach(&d, at_times, &camera, &mut media, &mut loader, file)?;
    check_resolvable(&d, &media, file)?;
    let integrator = build_viz(
        &d,
        viz_desc,
        integrator,
        &media,
        file,
        &mut |n: &str, k: String| loader.get(n, k),
    )?;
    let GridLoader {
        mut budget,
        reports,
        ..
    } = loader;
    let (width, height) = if meter {
        (1, 1)
    } else {
        (d.film.resolution[0], d.film.resolution[1])
    };
    let film = film_bytes(width, height, false);
    budget
        .check(&format!("the {width}×{height} film"), film)
        .map_err(|e| scene_err("film.resolution".into(), e.to_string()))?;
    budget.commit(film);
    let mut lights = Vec::with_capacity(d.lights.len());
    for (i, l) in d.lights.iter().enumerate() {
        let LightDesc::Environment(env) = l else {
            lights.extend(l.build_analytic());
            continue;
        };
        lights.push({
            let map = match &env.map {
                None => None,
                Some(p) => {
                    let path = resolve(file, p);
                    let key = format!("light[{i}].map");
                    // Counted against the budget from its header, before decoding.
                    let bytes = crate::light::env_map_bytes(&path)
                        .map_err(|e| scene_err(key.clone(), e.to_string()))?;
                    budget
                        .check(&format!("the environment map {}", path.display()), bytes)
                        .map_err(|e| scene_err(key.clone(), e.to_string()))?;
                    budget.commit(bytes);
                    Some(Arc::new(
                        EnvMap::load(&path, env.mapping)
                            .map_err(|e| scene_err(key, e.to_string()))?,
                    ))
                }
            };
            Light::Environment(env.build(map))
        });
    }
    let surfaces: Vec<crate::surface::Surface> =
        d.surfaces.iter().map(SurfaceDesc::build).collect();
    let name = d.name.clone().unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    let mut warnings = Vec::new();
    for (i, m) in media.iter().enumerate() {
        let Medium::Grid(g) = m else { continue };
        // The largest value that emits, and the bound it must exceed.
        let (key, grid, hot, above) = match &g.emission {
            GridEmission::Grid { grid, .. } => ("emission.grid", grid, grid.value_range().1, 0.0),
            GridEmission::Blackbody {
                grid,
                offset,
                temperature_scale,
                cutoff,
                ..
            } => {
                let (lo, hi) = grid.value_range();
                let t = ((lo as f64 - offset) * temperature_scale)
                    .max((hi as f64 - offset) * temperature_scale);
                (
                    "emission.temperature",
                    grid,
                    t as f32,
                    cutoff.max(0.0) as f32,
                )
            }
            _ => continue,
        };
        if grid.index_bbox().is_none() || hot.is_nan() || hot <= above {
            warnings.push(format!(
                "{}: key `medium[{i}].{key}`: grid `{}` has no value that emits (none above \
                 {above}{}): this medium emits nothing",
                file.display(),
                grid.name(),
                if matches!(g.emission, GridEmission::Blackbody { .. }) {
                    " K after offset and temperature_scale"
                } else {
                    ""
                }
            ));
        }
    }
    let shutter = shutter.map(|s| super::motion::Shutter { values, ..s });
    let report = LoadReport {
        grids: reports,
        budget_limit: budget.limit(),
        budget_used: budget.used(),
        warnings,
    };
    let scene = Scene {
        name,
        source: file.to_path_buf(),
        width,
        height,
        spp: d.render.spp,
        seed: d.render.seed,
        // Outputs are relative to the current folder (inputs to the scene file's folder), so a
        // scene never writes into its own folder by surprise.
        output: d.render.output.clone(),
        preview: d.render.preview.clone(),
        camera,
        integrator,
        media,
        lights,
        surface_groups: crate::surface::groups(&surfaces),
        surfaces,
        background: Rgb::from(d.background.color),
        tone: ToneSettings {
            exposure: d.film.exposure,
            tonemap: d.film.tonemap,
        },
        frame: 1,
        shutter,
    };
    Ok((scene, report))
}

/// Refuse a medium too dense for f64 tracking ([`crate::medium::unresolvable`]), naming the key
/// that sets its density: the larger of `sigma_a`, `sigma_s` (the grid for a grid medium, whose
/// values and size set the optical depth too; `scale` for an RGB grid).
fn check_resolvable(d: &SceneDesc, media: &[Medium], file: &Path) -> Result<()> {
    for (i, (desc, m)) in d.media.iter().zip(media).enumerate() {
        let Some(message) = crate::medium::unresolvable(m) else {
            continue;
        };
        let larger = |a: &RgbDesc, s: &RgbDesc| {
            let top = |c: &RgbDesc| c.0.iter().copied().fold(0.0, f64::max);
            if top(a) > top(s) {
                "sigma_a"
            } else {
                "sigma_s"
            }
        };
        let key = match desc {
            MediumDesc::Homogeneous(HomogeneousDesc {
                sigma_a, sigma_s, ..
            })
            | MediumDesc::HeightFog(HeightFogDesc {
                sigma_a, sigma_s, ..
            })
            | MediumDesc::PbrtCloud(PbrtCloudDesc {
                sigma_a, sigma_s, ..
            }) => larger(sigma_a, sigma_s),
            MediumDesc::Grid(GridDesc { .. }) => "density",
            MediumDesc::RgbGrid(RgbGridDesc { .. }) => "scale",
        };
        return Err(Error::Scene {
            file: file.to_path_buf(),
            line: None,
            key: format!("medium[{i}].{key}"),
            message,
        });
    }
    Ok(())
}

/// The phase description of the media built by [`build_pbrt_medium`].
/// `rgb_grid` and `pbrt_cloud` media (the pbrt-v4 kinds).
fn build_pbrt_medium(
    i: usize,
    m: &MediumDesc,
    ph: Phase,
    get_grid: &mut impl FnMut(&str, String) -> Result<Arc<Grid>>,
    file: &Path,
) -> Result<Medium> {
    use crate::medium::{Channel, CloudMedium, RgbEmission, RgbGridMedium};
    let err = |key: &str, e: Error| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: format!("medium[{i}].{key}"),
        message: e.to_string(),
    };
    match m {
        MediumDesc::RgbGrid(RgbGridDesc {
            sigma_a,
            sigma_s,
            scale,
            emission,
            majorant,
            ..
        }) => {
            let mut grids3 = |names: &[String; 3], key: &str| -> Result<[Arc<Grid>; 3]> {
                Ok([
                    get_grid(&names[0], format!("medium[{i}].{key}"))?,
                    get_grid(&names[1], format!("medium[{i}].{key}"))?,
                    get_grid(&names[2], format!("medium[{i}].{key}"))?,
                ])
            };
            let mut channels = |names: &Option<[String; 3]>, key: &str| -> Result<[Channel; 3]> {
                Ok(match names {
                    None => std::array::from_fn(|_| Channel::Constant(0.0)),
                    Some(n) => grids3(n, key)?.map(|g| Channel::grid(g, *majorant)),
                })
            };
            let sa = channels(sigma_a, "sigma_a")?;
            let ss = channels(sigma_s, "sigma_s")?;
            let emission = match emission {
                None => None,
                Some(e) => Some(RgbEmission {
                    grids: grids3(&e.grids, "emission.grids")?,
                    scale: Rgb::from(e.scale),
                }),
            };
            RgbGridMedium::new(sa, ss, *scale, emission, ph, None)
                .map(Medium::RgbGrid)
                .map_err(|e| err("type", e))
        }
        MediumDesc::PbrtCloud(PbrtCloudDesc {
            p0,
            p1,
            density,
            wispiness,
            frequency,
            sigma_a,
            sigma_s,
            translate,
            stretch,
            ..
        }) => {
            let to_world = glam::DAffine3::from_scale_rotation_translation(
                v3(*stretch),
                glam::DQuat::IDENTITY,
                v3(*translate),
            );
            CloudMedium::new(
                v3(*p0),
                v3(*p1),
                *density,
                *wispiness,
                *frequency,
                Rgb::from(*sigma_a),
                Rgb::from(*sigma_s),
                ph,
                to_world,
            )
            .map(Medium::Cloud)
            .map_err(|e| err("type", e))
        }
        _ => Err(err(
            "type",
            Error::Invalid("not an rgb_grid or pbrt_cloud medium".into()),
        )),
    }
}

fn shading_of(s: &Option<ShadingDesc>) -> Option<crate::integrator::Shading> {
    s.as_ref().map(|s| crate::integrator::Shading {
        ambient: s.ambient,
        diffuse: s.diffuse,
        specular: s.specular,
        shininess: s.shininess,
    })
}

/// The transfer function of `[volume]` (files resolved against the scene file).
fn transfer_of(t: &TransferDesc, file: &Path) -> Result<crate::transfer::TransferFunction> {
    use crate::transfer::TransferFunction;
    let err = |key: &str, e: crate::transfer::PointError| Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: format!("volume.transfer.{key}[{}]", e.index),
        message: e.message,
    };
    if let Some(p) = &t.points {
        return TransferFunction::from_rows(p).map_err(|e| err("points", e));
    }
    if let Some(f) = &t.file {
        return crate::transfer::file::load(&resolve(file, f));
    }
    let map = t.colormap.unwrap_or_default();
    let [lo, hi] = t.range.unwrap_or([0.0, 1.0]);
    TransferFunction::from_colormap(map, lo, hi, t.opacity.as_deref().unwrap_or(&[]))
        .map_err(|e| err("opacity", e))
}

/// The visualisation integrators, which need the `[volume]` grid; emission–absorption over grid
/// media becomes the ray marcher (homogeneous-only scenes keep the exact integrator).
fn build_viz(
    d: &SceneDesc,
    desc: IntegratorDesc,
    built: Integrator,
    media: &[Medium],
    file: &Path,
    get_grid: &mut impl FnMut(&str, String) -> Result<Arc<Grid>>,
) -> Result<Integrator> {
    use crate::integrator::{Isosurface, Isovalue, Mip, RayMarch, Volume, Xray};
    let mut volume = |with_transfer: bool| -> Result<Option<Volume>> {
        let Some(v) = &d.volume else { return Ok(None) };
        let grid = get_grid(&v.grid, "volume.grid".into())?;
        let transfer = match (&v.transfer, with_transfer) {
            (Some(t), true) => Some(transfer_of(t, file)?),
            _ => None,
        };
        Ok(Some(Volume::new(grid, transfer)))
    };
    let missing = || Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: "volume".into(),
        message: "this integrator needs a [volume] table".into(),
    };
    Ok(match desc {
        IntegratorDesc::EmissionAbsorption {
            step,
            epsilon,
            shading,
            shadows,
        } => {
            let vol = volume(true)?;
            let homogeneous = media.iter().all(|m| matches!(m, Medium::Homogeneous(_)));
            if vol.is_none() && homogeneous {
                built
            } else {
                let r = RayMarch {
                    step,
                    epsilon,
                    shading: shading_of(&shading),
                    shadows,
                    volume: vol,
                };
                r.check_samples(media).map_err(|message| Error::Scene {
                    file: file.to_path_buf(),
                    line: None,
                    key: "integrator.step".into(),
                    message,
                })?;
                Integrator::RayMarch(r)
            }
        }
        IntegratorDesc::Path { .. } => built,
        IntegratorDesc::Isosurface {
            isovalues,
            shading,
            shadows,
        } => Integrator::Isosurface(Isosurface {
            isovalues: isovalues
                .iter()
                .map(|h| Isovalue {
                    value: h.value,
                    color: Rgb::from(h.color),
                })
                .collect(),
            shading: shading_of(&shading).unwrap_or_default(),
            shadows,
            volume: volume(false)?.ok_or_else(missing)?,
        }),
        IntegratorDesc::Xray {
            window,
            colormap,
            beer_lambert,
        } => Integrator::Xray(Xray {
            window: window.unwrap_or([0.0, 1.0]),
            colormap,
            beer_lambert,
            volume: volume(false)?.ok_or_else(missing)?,
        }),
        IntegratorDesc::Mip { window, colormap } => {
            let vol = volume(false)?.ok_or_else(missing)?;
            let (lo, hi) = vol.grid.value_range();
            let auto = if hi > lo {
                [lo as f64, hi as f64]
            } else {
                [lo as f64, lo as f64 + 1.0]
            };
            Integrator::Mip(Mip {
                window: window.unwrap_or(auto),
                colormap,
                volume: vol,
            })
        }
    })
}
