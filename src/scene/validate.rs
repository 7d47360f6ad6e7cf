//! Range and consistency checks on a parsed scene, before anything is built.

use super::desc::*;

/// One problem: the key path (`medium[0].sigma_a`) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub key: String,
    pub message: String,
}

fn problem(key: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        key: key.into(),
        message: message.into(),
    }
}

fn finite3(key: &str, v: &[f64; 3]) -> Result<(), Problem> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(problem(key, format!("must be finite, got {v:?}")))
    }
}

fn non_negative_rgb(key: &str, c: &RgbDesc) -> Result<(), Problem> {
    if c.0.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(problem(
            key,
            format!("must be finite and ≥ 0, got {:?}", c.0),
        ))
    }
}

fn validate_shape(key: &str, s: &ShapeDesc) -> Result<(), Problem> {
    match s {
        ShapeDesc::Cuboid { min, max } => {
            finite3(&format!("{key}.min"), min)?;
            finite3(&format!("{key}.max"), max)?;
            if (0..3).any(|i| min[i] > max[i]) {
                return Err(problem(
                    format!("{key}.max"),
                    format!("must be ≥ min on every axis (min {min:?}, max {max:?})"),
                ));
            }
        }
        ShapeDesc::Sphere { center, radius } => {
            finite3(&format!("{key}.center"), center)?;
            if !(radius.is_finite() && *radius > 0.0) {
                return Err(problem(
                    format!("{key}.radius"),
                    format!("must be finite and > 0, got {radius}"),
                ));
            }
        }
        ShapeDesc::Everywhere {} => {}
    }
    Ok(())
}

/// Check everything that serde cannot: ranges, finiteness, degenerate cameras.
pub fn validate(d: &SceneDesc) -> Result<(), Problem> {
    if d.render.spp == 0 {
        return Err(problem("render.spp", "must be ≥ 1"));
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
    let (position, look_at, up) = match &d.camera {
        CameraDesc::Perspective {
            position,
            look_at,
            up,
            fov,
        } => {
            if !(fov.is_finite() && *fov > 0.0 && *fov < 180.0) {
                return Err(problem(
                    "camera.fov",
                    format!("must be in (0, 180) degrees, got {fov}"),
                ));
            }
            (position, look_at, up)
        }
        CameraDesc::Orthographic {
            position,
            look_at,
            up,
            width,
        } => {
            if !(width.is_finite() && *width > 0.0) {
                return Err(problem(
                    "camera.width",
                    format!("must be finite and > 0, got {width}"),
                ));
            }
            (position, look_at, up)
        }
    };
    finite3("camera.position", position)?;
    finite3("camera.look_at", look_at)?;
    finite3("camera.up", up)?;
    let p = glam::DVec3::from_array(*position);
    let l = glam::DVec3::from_array(*look_at);
    let u = glam::DVec3::from_array(*up);
    if crate::camera::LookAt::new(p, l, u).is_none() {
        return Err(problem(
            "camera.look_at",
            "must differ from position, and up must not be parallel to the view direction",
        ));
    }
    non_negative_rgb("background.color", &d.background.color)?;
    for (i, m) in d.media.iter().enumerate() {
        let k = format!("medium[{i}]");
        match m {
            MediumDesc::Homogeneous {
                shape,
                sigma_a,
                sigma_s,
                emission,
            } => {
                validate_shape(&format!("{k}.shape"), shape)?;
                non_negative_rgb(&format!("{k}.sigma_a"), sigma_a)?;
                non_negative_rgb(&format!("{k}.sigma_s"), sigma_s)?;
                non_negative_rgb(&format!("{k}.emission"), emission)?;
            }
        }
    }
    Ok(())
}
