//! The Mitsuba 3 twin of a brume scene: translation of a restricted brume TOML scene into the
//! JSON job that `bench/peers/mitsuba_render.py` renders, and running that driver.
//!
//! What translates (anything else is an error naming the key): the `path` integrator
//! (`max_depth` and `rr_depth` become Mitsuba's `max_depth + 1` and `rr_depth + 1`: Mitsuba
//! counts path vertices including the camera's, brume counts scattering events), a
//! `perspective` camera (vertical `fov` → `fov_axis = "y"`), a black background, exactly one
//! medium — `homogeneous` in a `box` (σt = σa + σs, albedo σs/σt per channel, no emission) or
//! `grid` with a grey σt (σt·`scale` becomes the heterogeneous medium's `scale`, the density
//! grid its `gridvolume` through [`crate::vol`]) — with an isotropic or HG phase (same
//! sign convention: g > 0 forward), `directional` lights without an angular radius (travel
//! direction and irradiance on a perpendicular patch, as Mitsuba's `directional`) and constant
//! `environment` lights (Mitsuba's `constant` emitter), and no surfaces.

use brume::light::{DirectionalDesc, EnvironmentDesc};
use brume::medium::{GridDesc, HeightFogDesc, HomogeneousDesc, PbrtCloudDesc, RgbGridDesc};
use brume::scene::desc::{
    CameraDesc, IntegratorDesc, LightDesc, MediumDesc, PhaseDesc, SceneDesc, ShapeDesc,
};
use brume::{Error, Result};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A brume scene's Mitsuba twin.
#[derive(Clone, Debug)]
pub struct Twin {
    /// The job without `spp`, `seed`, `threads` and `output`; a grid medium names its `.vol`
    /// as `NAME.vol` (relative to the job file).
    pub job: Value,
    /// The `.vol` bytes of a grid medium.
    pub vol: Option<Vec<u8>>,
    /// brume's resolution for this twin.
    pub resolution: [u32; 2],
}

fn unsupported(file: &Path, key: &str, message: impl Into<String>) -> Error {
    Error::Scene {
        file: file.to_path_buf(),
        line: None,
        key: key.into(),
        message: format!("no Mitsuba twin: {}", message.into()),
    }
}

fn g_of(file: &Path, key: &str, p: &PhaseDesc) -> Result<f64> {
    match p {
        PhaseDesc::Isotropic => Ok(0.0),
        PhaseDesc::Hg { g } => Ok(*g),
        PhaseDesc::TwoLobeHg { .. } => Err(unsupported(file, key, "two-lobe HG")),
    }
}

/// σt and albedo per channel from σa, σs.
fn sigma_t_albedo(a: [f64; 3], s: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let t: [f64; 3] = std::array::from_fn(|c| a[c] + s[c]);
    let al = std::array::from_fn(|c| if t[c] > 0.0 { s[c] / t[c] } else { 0.0 });
    (t, al)
}

/// Translate the brume scene `file` into its Mitsuba twin at `resolution` (default: the
/// scene's own).
pub fn twin(file: &Path, resolution: Option<[u32; 2]>) -> Result<Twin> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
    let d: SceneDesc = brume::scene::parse_toml(file, &text)?;
    // Validate the scene as brume would first.
    brume::scene::Scene::from_str(&text, file)?;
    let name = d.name.clone().unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    let IntegratorDesc::Path {
        max_depth,
        rr_depth,
        gradient_shading,
        ..
    } = &d.integrator
    else {
        return Err(unsupported(
            file,
            "integrator",
            "needs the `path` integrator",
        ));
    };
    if gradient_shading.is_some() {
        return Err(unsupported(
            file,
            "integrator.gradient_shading",
            "brume only",
        ));
    }
    let CameraDesc::Perspective {
        position,
        look_at,
        up,
        fov,
        ..
    } = &d.camera
    else {
        return Err(unsupported(file, "camera", "needs a perspective camera"));
    };
    if d.background.color.0 != [0.0; 3] {
        return Err(unsupported(file, "background.color", "must be black"));
    }
    if !d.surfaces.is_empty() {
        return Err(unsupported(file, "surface", "surfaces are not translated"));
    }
    if d.media.len() != 1 {
        return Err(unsupported(file, "medium", "needs exactly one medium"));
    }
    let mut vol = None;
    let medium = match &d.media[0] {
        MediumDesc::Homogeneous(HomogeneousDesc {
            shape,
            sigma_a,
            sigma_s,
            emission,
            phase,
        }) => {
            let ShapeDesc::Cuboid { min, max } = shape else {
                return Err(unsupported(file, "medium[0].shape", "needs a box"));
            };
            if emission.0 != [0.0; 3] {
                return Err(unsupported(file, "medium[0].emission", "must be 0"));
            }
            if (0..3).any(|i| max[i] <= min[i]) {
                return Err(unsupported(file, "medium[0].shape", "the box is flat"));
            }
            let h: [f64; 3] = std::array::from_fn(|i| 0.5 * (max[i] - min[i]));
            let c: [f64; 3] = std::array::from_fn(|i| 0.5 * (max[i] + min[i]));
            let (t, al) = sigma_t_albedo(sigma_a.0, sigma_s.0);
            if t.iter().all(|&v| v <= 0.0) {
                return Err(unsupported(file, "medium[0]", "σa + σs is 0"));
            }
            json!({
                "type": "homogeneous",
                "to_world": [[h[0], 0.0, 0.0, c[0]], [0.0, h[1], 0.0, c[1]],
                             [0.0, 0.0, h[2], c[2]], [0.0, 0.0, 0.0, 1.0]],
                "sigma_t": t,
                "albedo": al,
                "g": g_of(file, "medium[0].phase", phase)?,
            })
        }
        MediumDesc::Grid(GridDesc {
            density,
            sigma_a,
            sigma_s,
            scale,
            phase,
            emission,
            ..
        }) => {
            if emission.is_some() {
                return Err(unsupported(file, "medium[0].emission", "must be absent"));
            }
            let (t, al) = sigma_t_albedo(sigma_a.0, sigma_s.0);
            if (1..3).any(|c| (t[c] - t[0]).abs() > 1e-9 * t[0].abs()) || t[0] <= 0.0 {
                return Err(unsupported(
                    file,
                    "medium[0]",
                    "σa + σs must be the same positive value in every channel",
                ));
            }
            let src = d.grids.get(density).ok_or_else(|| {
                unsupported(file, "medium[0].density", format!("no grid `{density}`"))
            })?;
            let grid = brume::scene::load_grid(density, src, file)?;
            if grid.value_range().0 < 0.0 {
                return Err(unsupported(
                    file,
                    "medium[0].density",
                    "negative densities (brume clamps them, Mitsuba would not)",
                ));
            }
            let (bytes, place) = crate::vol::vol_bytes(&grid)?;
            vol = Some(bytes);
            json!({
                "type": "grid",
                "to_world": place.cube_to_world,
                "vol": format!("{name}.vol"),
                "scale": t[0] * scale,
                "albedo": al,
                "g": g_of(file, "medium[0].phase", phase)?,
            })
        }
        MediumDesc::HeightFog(HeightFogDesc { .. }) => {
            return Err(unsupported(file, "medium[0]", "height fog"));
        }
        MediumDesc::RgbGrid(RgbGridDesc { .. }) => {
            return Err(unsupported(file, "medium[0]", "RGB grids"));
        }
        MediumDesc::PbrtCloud(PbrtCloudDesc { .. }) => {
            return Err(unsupported(file, "medium[0]", "pbrt's procedural cloud"));
        }
    };
    let mut lights = Vec::new();
    for (i, l) in d.lights.iter().enumerate() {
        match l {
            LightDesc::Directional(DirectionalDesc {
                direction,
                irradiance,
                angular_radius,
            }) => {
                if *angular_radius != 0.0 {
                    return Err(unsupported(
                        file,
                        &format!("light[{i}].angular_radius"),
                        "must be 0",
                    ));
                }
                lights.push(json!({"type": "directional", "direction": direction,
                                   "irradiance": irradiance.0}));
            }
            LightDesc::Environment(EnvironmentDesc {
                radiance,
                map: None,
                ..
            }) => lights.push(json!({"type": "constant", "radiance": radiance.0})),
            _ => {
                return Err(unsupported(
                    file,
                    &format!("light[{i}]"),
                    "only directional and constant environment lights",
                ))
            }
        }
    }
    let res = resolution.unwrap_or(d.film.resolution);
    Ok(Twin {
        job: json!({
            "name": name,
            "resolution": res,
            "max_depth": max_depth + 1,
            "rr_depth": rr_depth + 1,
            "camera": {"position": position, "look_at": look_at, "up": up, "fov_y": fov},
            "medium": medium,
            "lights": lights,
        }),
        vol,
        resolution: res,
    })
}

/// `job` completed with the render settings.
pub fn job_with(job: &Value, spp: u32, seed: u64, threads: Option<usize>, output: &str) -> Value {
    let mut j = job.clone();
    if let Some(o) = j.as_object_mut() {
        o.insert("spp".into(), json!(spp));
        o.insert("seed".into(), json!(seed));
        o.insert("threads".into(), json!(threads));
        o.insert("output".into(), json!(output));
    }
    j
}

/// Timing reported by the driver.
#[derive(Clone, Debug, PartialEq)]
pub struct MitsubaRun {
    pub load_seconds: f64,
    pub render_seconds: f64,
    pub threads: u64,
    pub version: String,
}

/// The driver script in the source tree.
pub fn driver_script() -> PathBuf {
    crate::source_root().join("bench/peers/mitsuba_render.py")
}

/// The Python interpreter (`BRUME_PYTHON`, default `python3`) when it imports Mitsuba 3 with
/// the `scalar_rgb` variant; otherwise why not.
pub fn find_mitsuba() -> std::result::Result<String, String> {
    let python = std::env::var("BRUME_PYTHON").unwrap_or_else(|_| "python3".into());
    let out = Command::new(&python)
        .args([
            "-c",
            "import mitsuba as mi; mi.set_variant('scalar_rgb'); print(mi.__version__)",
        ])
        .output();
    match out {
        Ok(o) if o.status.success() => Ok(python),
        Ok(_) => Err(format!(
            "`{python}` cannot import Mitsuba 3 with the scalar_rgb variant (`pip install mitsuba`)"
        )),
        Err(e) => Err(format!("cannot run `{python}`: {e}")),
    }
}

/// Write `job` to `dir/stem.json` and render it with the driver.
pub fn run(python: &str, dir: &Path, stem: &str, job: &Value) -> Result<MitsubaRun> {
    let path = dir.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(job)
        .map_err(|e| Error::Invalid(format!("cannot encode the Mitsuba job: {e}")))?;
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    let script = driver_script();
    let out = Command::new(python)
        .arg(&script)
        .arg(&path)
        .output()
        .map_err(|e| Error::io(&script, e))?;
    if !out.status.success() {
        return Err(Error::Invalid(format!(
            "{}: Mitsuba failed: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    let v: Value = serde_json::from_str(line).map_err(|e| {
        Error::Invalid(format!(
            "{}: unreadable driver output `{line}`: {e}",
            script.display()
        ))
    })?;
    let num = |k: &str| v.get(k).and_then(Value::as_f64);
    match (num("load_seconds"), num("render_seconds")) {
        (Some(load_seconds), Some(render_seconds)) => Ok(MitsubaRun {
            load_seconds,
            render_seconds,
            threads: v.get("threads").and_then(Value::as_u64).unwrap_or(0),
            version: v
                .get("mitsuba")
                .and_then(Value::as_str)
                .unwrap_or("?")
                .to_string(),
        }),
        _ => Err(Error::Invalid(format!(
            "{}: driver output lacks load_seconds/render_seconds: `{line}`",
            script.display()
        ))),
    }
}
