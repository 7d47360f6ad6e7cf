//! The settings a benchmark varies, applied as edits of the scene file's TOML (so every variant
//! goes through the same parse → validate → build path as a user's scene).
//!
//! Each [`Setting`] either leaves the expected image unchanged (estimator, majorant, f32
//! storage, threads — they share one reference), changes it slightly on purpose (f16 storage:
//! quantised data, measured against the f32 reference so its error includes that bias), or
//! changes it (ray-marching step: measured against a fine-step reference, see
//! [`crate::reference`]).

use brume::grid::Storage;
use brume::majorant::DdaMode;
use brume::tracking::Estimator;
use brume::{Error, Result};
use toml_edit::{value, DocumentMut, Item, Table};

/// One benchmark variant of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setting {
    /// The scene as written.
    Default,
    /// `integrator.transmittance` with `closed_form = false` (so the estimator is really used).
    Estimator(Estimator),
    /// `closed_form = true`: exact transmittance where every medium on the ray has one.
    ClosedForm,
    /// Ratio tracking (`closed_form = false`) with `environment_nee = true`: the constant sky
    /// light-sampled as well, against the first row's sky gathered by escaping rays only.
    EnvironmentNee,
    /// Ratio tracking (`closed_form = false`) with `rr_threshold = 1`: the classic roulette,
    /// which also ends paths right after a dark surface, against the first row's default.
    ClassicRoulette,
    /// Every grid medium's `majorant = { mode, merge }` (`uniform`: 16³ cells, pbrt-v4's).
    Majorant { mode: DdaMode, merge: f32 },
    /// Every grid source's `storage`.
    Storage(Storage),
    /// `integrator.step` (emission–absorption ray marching), voxels.
    Step(f64),
    /// `RenderOptions::adaptive`.
    Adaptive,
    /// `integrator.guiding = true`: a trained guide for medium scattering directions.
    Guiding,
}

impl Setting {
    /// A short label for tables, plots and baseline keys.
    pub fn label(&self) -> String {
        match self {
            Setting::Default => "default".into(),
            Setting::Estimator(e) => estimator_name(*e).into(),
            Setting::ClosedForm => "closed_form".into(),
            Setting::EnvironmentNee => "ratio + environment_nee".into(),
            Setting::ClassicRoulette => "ratio + rr_threshold=1".into(),
            Setting::Majorant { mode, merge } => match mode {
                DdaMode::Global => "global".into(),
                DdaMode::Hierarchy => format!("hierarchy merge={merge}"),
                DdaMode::Uniform => format!("uniform 16³ merge={merge}"),
            },
            Setting::Storage(s) => match s {
                Storage::F32 => "f32".into(),
                Storage::F16 => "f16".into(),
            },
            Setting::Step(s) => format!("step={s}"),
            Setting::Adaptive => "adaptive".into(),
            Setting::Guiding => "guiding".into(),
        }
    }

    /// Whether the expected image is the one of the scene as written (so the default
    /// reference applies; f16 is measured against it on purpose).
    pub fn shares_reference(&self) -> bool {
        !matches!(self, Setting::Step(_))
    }
}

/// The scene-file name of an estimator.
pub fn estimator_name(e: Estimator) -> &'static str {
    match e {
        Estimator::Ratio => "ratio",
        Estimator::ResidualRatio => "residual_ratio",
        Estimator::Delta => "delta",
    }
}

/// What a scene file contains, as far as the benchmark needs to know.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traits {
    /// `integrator.type == "path"`.
    pub path: bool,
    /// `integrator.type == "emission_absorption"`.
    pub emission_absorption: bool,
    /// At least one `[[medium]]` of type `grid`.
    pub grid_media: bool,
    /// Every medium is homogeneous or height fog (closed-form transmittance).
    pub closed_form: bool,
    /// At least one `[grids.*]` source (f16 storage applies).
    pub grid_sources: bool,
    /// At least one constant environment light (`type = "environment"` without a map).
    pub constant_environment: bool,
    /// At least one `[[surface]]`.
    pub surfaces: bool,
}

fn parse(text: &str) -> Result<DocumentMut> {
    text.parse::<DocumentMut>()
        .map_err(|e| Error::Invalid(format!("benchmark: the scene is not valid TOML: {e}")))
}

/// Read a scene's [`Traits`].
pub fn traits(text: &str) -> Result<Traits> {
    let doc = parse(text)?;
    let kind = doc
        .get("integrator")
        .and_then(|i| i.get("type"))
        .and_then(Item::as_str)
        .unwrap_or("emission_absorption");
    let media: Vec<String> = doc
        .get("medium")
        .and_then(Item::as_array_of_tables)
        .map(|a| {
            a.iter()
                .map(|t| {
                    t.get("type")
                        .and_then(Item::as_str)
                        .unwrap_or("")
                        .to_string()
                })
                .collect()
        })
        .unwrap_or_default();
    let grid_sources = doc
        .get("grids")
        .and_then(Item::as_table_like)
        .is_some_and(|t| !t.is_empty());
    let constant_environment = doc
        .get("light")
        .and_then(Item::as_array_of_tables)
        .is_some_and(|a| {
            a.iter().any(|t| {
                t.get("type").and_then(Item::as_str) == Some("environment")
                    && !t.contains_key("map")
            })
        });
    let surfaces = doc
        .get("surface")
        .and_then(Item::as_array_of_tables)
        .is_some_and(|a| !a.is_empty());
    Ok(Traits {
        constant_environment,
        surfaces,
        path: kind == "path",
        emission_absorption: kind == "emission_absorption",
        grid_media: media.iter().any(|m| m == "grid"),
        closed_form: !media.is_empty()
            && media
                .iter()
                .all(|m| m == "homogeneous" || m == "height_fog"),
        grid_sources,
    })
}

fn integrator(doc: &mut DocumentMut) -> Result<&mut Table> {
    doc.get_mut("integrator")
        .and_then(Item::as_table_mut)
        .ok_or_else(|| Error::Invalid("benchmark: the scene has no [integrator] table".into()))
}

/// `integrator.transmittance = e` with `closed_form = false` (so the estimator is really used);
/// returns the integrator table for further keys.
fn estimator(doc: &mut DocumentMut, e: Estimator) -> Result<&mut Table> {
    let t = integrator(doc)?;
    t["transmittance"] = value(estimator_name(e));
    t["closed_form"] = value(false);
    Ok(t)
}

/// The scene text with `setting` applied (unchanged for [`Setting::Default`] and
/// [`Setting::Adaptive`], which is a render option).
pub fn apply(text: &str, setting: Setting) -> Result<String> {
    let mut doc = parse(text)?;
    match setting {
        Setting::Default | Setting::Adaptive => return Ok(text.to_string()),
        Setting::Estimator(e) => {
            estimator(&mut doc, e)?;
        }
        Setting::ClosedForm => {
            integrator(&mut doc)?["closed_form"] = value(true);
        }
        Setting::EnvironmentNee => {
            estimator(&mut doc, Estimator::Ratio)?["environment_nee"] = value(true);
        }
        Setting::ClassicRoulette => {
            estimator(&mut doc, Estimator::Ratio)?["rr_threshold"] = value(1.0);
        }
        Setting::Guiding => {
            integrator(&mut doc)?["guiding"] = value(true);
        }
        Setting::Step(s) => {
            integrator(&mut doc)?["step"] = value(s);
        }
        Setting::Majorant { mode, merge } => {
            let media = doc
                .get_mut("medium")
                .and_then(Item::as_array_of_tables_mut)
                .ok_or_else(|| Error::Invalid("benchmark: the scene has no [[medium]]".into()))?;
            for m in media.iter_mut() {
                if m.get("type").and_then(Item::as_str) != Some("grid") {
                    continue;
                }
                let mut table = toml_edit::InlineTable::new();
                let mode = match mode {
                    DdaMode::Global => "global",
                    DdaMode::Hierarchy => "hierarchy",
                    DdaMode::Uniform => "uniform",
                };
                table.insert("mode", mode.into());
                // f32 → f64 through the decimal text, so 0.1 stays 0.1 in the file.
                let merge: f64 = format!("{merge}").parse().unwrap_or(0.0);
                table.insert("merge", merge.into());
                m["majorant"] = value(table);
            }
        }
        Setting::Storage(s) => {
            let name = match s {
                Storage::F32 => "f32",
                Storage::F16 => "f16",
            };
            let grids = doc
                .get_mut("grids")
                .and_then(Item::as_table_like_mut)
                .ok_or_else(|| Error::Invalid("benchmark: the scene has no [grids]".into()))?;
            for (_, g) in grids.iter_mut() {
                let Some(g) = g.as_table_like_mut() else {
                    continue;
                };
                if g.get("type").and_then(Item::as_str) == Some("procedural") {
                    if let Some(bake) = g.get_mut("bake").and_then(Item::as_table_like_mut) {
                        bake.insert("storage", value(name));
                    }
                } else {
                    g.insert("storage", value(name));
                }
            }
        }
    }
    Ok(doc.to_string())
}

/// The studies that apply to a scene with these traits, each a list of settings (the first is
/// the one the others are compared with).
pub fn studies(t: &Traits) -> Vec<(super::Study, Vec<Setting>)> {
    use super::Study;
    let mut out = Vec::new();
    if t.path {
        let mut s = vec![
            Setting::Estimator(Estimator::Ratio),
            Setting::Estimator(Estimator::ResidualRatio),
            Setting::Estimator(Estimator::Delta),
        ];
        if t.closed_form {
            s.push(Setting::ClosedForm);
        }
        if t.constant_environment {
            s.push(Setting::EnvironmentNee);
        }
        if t.surfaces {
            s.push(Setting::ClassicRoulette);
        }
        out.push((Study::Estimator, s));
    }
    if t.grid_media {
        out.push((
            Study::Majorant,
            vec![
                Setting::Majorant {
                    mode: DdaMode::Hierarchy,
                    merge: 0.1,
                },
                Setting::Majorant {
                    mode: DdaMode::Hierarchy,
                    merge: 0.0,
                },
                Setting::Majorant {
                    mode: DdaMode::Hierarchy,
                    merge: 0.3,
                },
                Setting::Majorant {
                    mode: DdaMode::Uniform,
                    merge: 0.0,
                },
                Setting::Majorant {
                    mode: DdaMode::Global,
                    merge: 0.0,
                },
            ],
        ));
    }
    if t.grid_sources {
        out.push((
            Study::Storage,
            vec![
                Setting::Storage(Storage::F32),
                Setting::Storage(Storage::F16),
            ],
        ));
    }
    if t.emission_absorption && t.grid_sources {
        out.push((
            Study::Step,
            [2.0, 1.0, 0.5, 0.25].map(Setting::Step).to_vec(),
        ));
    }
    if t.path {
        out.push((Study::Guiding, vec![Setting::Default, Setting::Guiding]));
        out.push((Study::Adaptive, vec![Setting::Default, Setting::Adaptive]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const FLOOR: &str = r#"
[integrator]
type = "path"

[[medium]]
type = "homogeneous"

[[light]]
type = "environment"
radiance = 1.0

[[surface]]
type = "plane"
"#;

    #[test]
    fn a_scene_with_a_surface_gets_the_classic_roulette_row() {
        let t = traits(FLOOR).unwrap();
        assert!(t.surfaces && t.constant_environment && t.closed_form);
        let rows = studies(&t);
        let estimators = &rows[0].1;
        assert!(estimators.contains(&Setting::ClassicRoulette));
        let text = apply(FLOOR, Setting::ClassicRoulette).unwrap();
        let doc = parse(&text).unwrap();
        let i = &doc["integrator"];
        assert_eq!(i["rr_threshold"].as_float(), Some(1.0));
        assert_eq!(i["transmittance"].as_str(), Some("ratio"));
        assert_eq!(i["closed_form"].as_bool(), Some(false));
        // Without a surface the row is left out.
        let bare = FLOOR.split("[[surface]]").next().unwrap();
        let t = traits(bare).unwrap();
        assert!(!t.surfaces);
        assert!(!studies(&t)[0].1.contains(&Setting::ClassicRoulette));
    }
}
