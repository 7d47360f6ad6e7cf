//! Range and consistency checks on a parsed scene, before anything is built.

use super::desc::*;
pub use crate::param::Problem;
use crate::param::{finite, finite3, non_negative_rgb, positive, problem};

fn grid_name(d: &SceneDesc, key: &str, name: &str) -> Result<(), Problem> {
    if d.grids.contains_key(name) {
        return Ok(());
    }
    let names: Vec<&str> = d.grids.keys().map(|s| s.as_str()).collect();
    let hint = match super::locate::nearest(name, names.iter().copied()) {
        Some(n) => format!("; did you mean `{n}`?"),
        None if names.is_empty() => "; the scene defines no [grids.NAME] table".to_string(),
        None => format!("; grids: {}", names.join(", ")),
    };
    Err(problem(key, format!("no grid named `{name}`{hint}")))
}

/// Check everything that serde cannot: ranges, finiteness, degenerate cameras.
pub fn validate(d: &SceneDesc) -> Result<(), Problem> {
    if d.render.spp == 0 {
        return Err(problem("render.spp", "must be ≥ 1"));
    }
    if let Some(name) = &d.name {
        // The default output is NAME.exr in the current folder: a name must not lead elsewhere.
        if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\', '\0']) {
            return Err(problem(
                "name",
                format!(
                    "`{name}` is not a file name (no path separators; the default output is \
                     NAME.exr in the current folder — set render.output to write elsewhere)"
                ),
            ));
        }
    }
    if let Some(m) = &d.render.max_memory {
        m.bytes().map_err(|e| problem("render.max_memory", e))?;
    }
    let [w, h] = d.film.resolution;
    if w == 0 || h == 0 || w > 65536 || h > 65536 {
        return Err(problem(
            "film.resolution",
            format!("each side must be in 1..=65536, got [{w}, {h}]"),
        ));
    }
    if !d.film.exposure.is_finite() {
        return Err(problem("film.exposure", "must be finite"));
    }
    for (name, g) in &d.grids {
        let p = g.placement();
        let key = |k: &str| format!("grids.{name}.{k}");
        if p.scale.iter().any(|s| !s.is_finite() || *s == 0.0) {
            return Err(problem(
                key("scale"),
                format!("must be finite and non-zero, got {:?}", p.scale),
            ));
        }
        finite3(&key("rotate"), &p.rotate)?;
        finite3(&key("translate"), &p.translate)?;
    }
    if let Some(r) = &d.render.frames {
        if let Err(e) = super::frames::FrameSpec::parse(r) {
            return Err(problem("render.frames", e.to_string()));
        }
    }
    if let Some(([open, close], fps)) = super::motion::shutter_of(&d.camera) {
        if !(open.is_finite() && close.is_finite() && open <= close) {
            return Err(problem(
                "camera.shutter",
                format!("must be [open, close] with open ≤ close, got [{open}, {close}]"),
            ));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(problem(
                "camera.fps",
                format!("must be finite and > 0, got {fps}"),
            ));
        }
    }
    d.camera.check()?;
    if matches!(d.camera, CameraDesc::IrradianceMeter { .. })
        && !matches!(d.integrator, IntegratorDesc::Path { .. })
    {
        return Err(problem(
            "camera.type",
            "an irradiance meter needs integrator type = \"path\"",
        ));
    }
    non_negative_rgb("background.color", &d.background.color)?;
    let grid = |key: &str, name: &str| grid_name(d, key, name);
    for (i, m) in d.media.iter().enumerate() {
        let k = format!("medium[{i}]");
        m.check(&k, &grid)?;
        if matches!(m, MediumDesc::HeightFog(_))
            && matches!(d.integrator, IntegratorDesc::EmissionAbsorption { .. })
        {
            return Err(problem(
                format!("{k}.type"),
                "height_fog needs integrator type = \"path\" (emission_absorption handles homogeneous media only so far)",
            ));
        }
    }
    if let IntegratorDesc::Path {
        max_depth,
        rr_threshold,
        gradient_shading,
        ..
    } = &d.integrator
    {
        if *max_depth == 0 {
            return Err(problem("integrator.max_depth", "must be ≥ 1"));
        }
        if !(rr_threshold.is_finite() && *rr_threshold > 0.0) {
            return Err(problem(
                "integrator.rr_threshold",
                format!("must be finite and > 0, got {rr_threshold}"),
            ));
        }
        if let Some(g) = gradient_shading {
            if !(g.weight.is_finite() && (0.0..=1.0).contains(&g.weight)) {
                return Err(problem(
                    "integrator.gradient_shading.weight",
                    format!("must be in [0, 1], got {}", g.weight),
                ));
            }
            if !(g.scale.is_finite() && g.scale >= 0.0) {
                return Err(problem(
                    "integrator.gradient_shading.scale",
                    format!("must be finite and ≥ 0, got {}", g.scale),
                ));
            }
        }
    }
    for (i, l) in d.lights.iter().enumerate() {
        l.check(&format!("light[{i}]"))?;
    }
    for (i, s) in d.surfaces.iter().enumerate() {
        s.check(&format!("surface[{i}]"))?;
    }
    let shaded_volume = d.volume.is_some()
        && matches!(
            d.integrator,
            IntegratorDesc::EmissionAbsorption {
                shading: Some(_),
                ..
            }
        );
    if matches!(d.integrator, IntegratorDesc::EmissionAbsorption { .. })
        && ((!d.lights.is_empty() && !shaded_volume) || !d.surfaces.is_empty())
    {
        let key = if d.lights.is_empty() {
            "surface"
        } else {
            "light"
        };
        return Err(problem(
            key,
            "lights and surfaces need integrator type = \"path\" (emission_absorption ignores them)",
        ));
    }
    validate_viz(d)
}

fn window(key: &str, w: &Option<[f64; 2]>) -> Result<(), Problem> {
    match w {
        Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(problem(
            key,
            format!("must be finite with lo < hi, got [{lo}, {hi}]"),
        )),
        _ => Ok(()),
    }
}

fn validate_shading(s: &Option<ShadingDesc>) -> Result<(), Problem> {
    let Some(s) = s else { return Ok(()) };
    for (k, v) in [
        ("ambient", s.ambient),
        ("diffuse", s.diffuse),
        ("specular", s.specular),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(problem(
                format!("integrator.shading.{k}"),
                format!("must be finite and ≥ 0, got {v}"),
            ));
        }
    }
    positive("integrator.shading.shininess", s.shininess)
}

/// Strictly increasing first entries of `rows` (a transfer function's values).
fn increasing<const N: usize>(key: &str, rows: &[[f64; N]]) -> Result<(), Problem> {
    if rows.is_empty() {
        return Err(problem(key, "needs at least one point"));
    }
    for (i, r) in rows.iter().enumerate() {
        if let Some(x) = r.iter().find(|x| !x.is_finite()) {
            return Err(problem(
                format!("{key}[{i}]"),
                format!("must be finite, got {x}"),
            ));
        }
        if i > 0 && r[0] <= rows[i - 1][0] {
            return Err(problem(
                format!("{key}[{i}]"),
                format!(
                    "values must be strictly increasing: {} follows {}",
                    r[0],
                    rows[i - 1][0]
                ),
            ));
        }
        if r[N - 1] < 0.0 {
            return Err(problem(
                format!("{key}[{i}]"),
                format!("opacity must be ≥ 0, got {}", r[N - 1]),
            ));
        }
    }
    Ok(())
}

fn validate_transfer(t: &TransferDesc) -> Result<(), Problem> {
    let k = "volume.transfer";
    let given = [t.points.is_some(), t.file.is_some(), t.colormap.is_some()];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(problem(
            k,
            "give exactly one of `points`, `file` or `colormap` (with `range` and `opacity`)",
        ));
    }
    if let Some(p) = &t.points {
        increasing(&format!("{k}.points"), p)?;
        for (i, r) in p.iter().enumerate() {
            if r[1..4].iter().any(|c| *c < 0.0) {
                return Err(problem(
                    format!("{k}.points[{i}]"),
                    format!("colour must be ≥ 0, got {:?}", &r[1..4]),
                ));
            }
        }
    }
    if t.colormap.is_some() {
        let Some(range) = t.range else {
            return Err(problem(format!("{k}.colormap"), "needs `range = [lo, hi]`"));
        };
        window(&format!("{k}.range"), &Some(range))?;
        match &t.opacity {
            None => {
                return Err(problem(
                    format!("{k}.colormap"),
                    "needs an opacity curve `opacity = [[value, opacity], ...]`",
                ))
            }
            Some(o) => increasing(&format!("{k}.opacity"), o)?,
        }
    } else if t.range.is_some() || t.opacity.is_some() {
        let key = if t.range.is_some() {
            "range"
        } else {
            "opacity"
        };
        return Err(problem(format!("{k}.{key}"), "only used with `colormap`"));
    }
    Ok(())
}

/// The `[volume]` table and the visualisation integrators.
fn validate_viz(d: &SceneDesc) -> Result<(), Problem> {
    if let Some(v) = &d.volume {
        grid_name(d, "volume.grid", &v.grid)?;
        if let Some(t) = &v.transfer {
            validate_transfer(t)?;
        }
    }
    let viz = match &d.integrator {
        IntegratorDesc::EmissionAbsorption {
            step,
            epsilon,
            shading,
            shadows,
        } => {
            positive("integrator.step", *step)?;
            if !(epsilon.is_finite() && (0.0..1.0).contains(epsilon)) {
                return Err(problem(
                    "integrator.epsilon",
                    format!("must be in [0, 1), got {epsilon}"),
                ));
            }
            validate_shading(shading)?;
            if *shadows && shading.is_none() {
                return Err(problem("integrator.shadows", "needs `shading`"));
            }
            if let Some(v) = &d.volume {
                if v.transfer.is_none() {
                    return Err(problem(
                        "volume",
                        "emission_absorption of a [volume] needs `transfer`",
                    ));
                }
                if !d.media.is_empty() {
                    return Err(problem(
                        "medium",
                        "emission_absorption renders either the [volume] or the [[medium]] tables, not both",
                    ));
                }
            }
            None
        }
        IntegratorDesc::Path { .. } => None,
        IntegratorDesc::Isosurface {
            isovalues, shading, ..
        } => {
            if isovalues.is_empty() {
                return Err(problem(
                    "integrator.isovalues",
                    "needs at least one isovalue",
                ));
            }
            for (i, h) in isovalues.iter().enumerate() {
                finite(&format!("integrator.isovalues[{i}].value"), h.value)?;
                non_negative_rgb(&format!("integrator.isovalues[{i}].color"), &h.color)?;
            }
            validate_shading(shading)?;
            Some("isosurface")
        }
        IntegratorDesc::Xray {
            window: w,
            beer_lambert,
            ..
        } => {
            window("integrator.window", w)?;
            if let Some(k) = beer_lambert {
                if !(k.is_finite() && *k >= 0.0) {
                    return Err(problem(
                        "integrator.beer_lambert",
                        format!("must be finite and ≥ 0, got {k}"),
                    ));
                }
            }
            Some("xray")
        }
        IntegratorDesc::Mip { window: w, .. } => {
            window("integrator.window", w)?;
            Some("mip")
        }
    };
    if let Some(name) = viz {
        if d.volume.is_none() {
            return Err(problem(
                "integrator.type",
                format!("{name} needs a [volume] table naming a grid"),
            ));
        }
        if !d.media.is_empty() || !d.surfaces.is_empty() {
            let key = if d.media.is_empty() {
                "surface"
            } else {
                "medium"
            };
            return Err(problem(
                key,
                format!("{name} renders the [volume] grid only; remove the [[{key}]] tables"),
            ));
        }
    }
    Ok(())
}
