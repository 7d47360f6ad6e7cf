//! The layers of a finished image, as the CLI's EXR and the Python API's arrays hold them:
//! `R G B A` (the mean), `stderr.R/G/B` (per-pixel standard errors from the batch means) and
//! the requested AOVs (`depth.Z`, `albedo.R/G/B`, `transmittance.R/G/B`), each a row-major f32
//! plane, top row first; and the EXR header attributes (`brume/spp`, `brume/seed`,
//! `brume/render_seconds`, `brume/version`, `brume/scene`, `brume/rel_rmse`).

use super::{ExrImage, ExrMeta, Film};

/// The AOV names a render can add (`--aov`, `aovs=[...]`).
pub const AOV_NAMES: [&str; 3] = ["depth", "albedo", "transmittance"];

/// What the header records about the render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImageMeta {
    /// Samples per pixel reached (the mean for adaptive renders).
    pub spp: u32,
    pub seed: u64,
    pub seconds: f64,
    /// The scene file's name.
    pub scene: String,
}

/// The named f32 planes of `film`: RGBA, standard errors and the AOVs in `aovs` (names from
/// [`AOV_NAMES`]; unknown names are skipped, the callers reject them first).
pub fn planes(film: &Film, aovs: &[String]) -> Vec<(String, Vec<f32>)> {
    let rgba = film.rgba_f32();
    let channel = |i: usize| rgba.iter().map(|p| p[i]).collect::<Vec<f32>>();
    let [se_r, se_g, se_b] = film.std_error_planes();
    let mut out: Vec<(String, Vec<f32>)> = vec![
        ("R".into(), channel(0)),
        ("G".into(), channel(1)),
        ("B".into(), channel(2)),
        ("A".into(), channel(3)),
        ("stderr.R".into(), se_r),
        ("stderr.G".into(), se_g),
        ("stderr.B".into(), se_b),
    ];
    let aov = film.aov_means();
    for a in aovs {
        match a.as_str() {
            "depth" => out.push(("depth.Z".into(), aov.iter().map(|v| v.0 as f32).collect())),
            "albedo" | "transmittance" => {
                for (k, c) in ["R", "G", "B"].iter().enumerate() {
                    let data = aov
                        .iter()
                        .map(|v| (if a == "albedo" { v.1 } else { v.2 })[k] as f32)
                        .collect();
                    out.push((format!("{a}.{c}"), data));
                }
            }
            _ => {}
        }
    }
    out
}

/// The EXR image of `film` with the layers of [`planes`] and the header of `meta`.
pub fn to_exr(film: &Film, aovs: &[String], meta: &ImageMeta) -> ExrImage {
    ExrImage {
        width: film.width as usize,
        height: film.height as usize,
        channels: planes(film, aovs),
        attributes: vec![
            ("brume/spp".into(), ExrMeta::Int(meta.spp as i32)),
            ("brume/seed".into(), ExrMeta::Text(meta.seed.to_string())),
            ("brume/render_seconds".into(), ExrMeta::Float(meta.seconds)),
            (
                "brume/version".into(),
                ExrMeta::Text(env!("CARGO_PKG_VERSION").into()),
            ),
            ("brume/scene".into(), ExrMeta::Text(meta.scene.clone())),
            (
                "brume/rel_rmse".into(),
                ExrMeta::Float(film.error_summary().rel_rmse),
            ),
        ],
    }
}
