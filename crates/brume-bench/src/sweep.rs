//! Error against time: one series per setting, rendering a ladder of sample counts (each a
//! separate render with its own seed) and comparing each image with the reference.

use super::reference::{compare, Reference};
use super::setting::{apply, Setting};
use super::Study;
use brume::render::{render, RenderOptions};
use brume::scene::Scene;
use brume::Result;
use std::path::Path;
use std::time::Instant;

/// One render of a ladder.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunPoint {
    /// Samples per pixel (mean, for adaptive sampling).
    pub spp: u32,
    /// Render seconds (the pass loop; scene building excluded).
    pub seconds: f64,
    /// Camera samples taken.
    pub samples: u64,
    /// Mean squared error against the reference, its noise subtracted
    /// ([`super::reference::ImageError`]).
    pub mse: f64,
    pub rmse: f64,
    pub rel_rmse: f64,
    /// Per-pixel relative RMSE ([`super::reference::ImageError::pixel_rel_rmse`]).
    pub pixel_rel_rmse: f64,
    /// The film's own estimate of it ([`brume::film::Film::error_summary`]), which
    /// `--target-error` stops on and the EXR header records.
    pub estimated_rel_rmse: f64,
    /// Medium property lookups per camera sample.
    pub lookups_per_sample: f64,
    /// Mean σt/σmaj over tentative collisions (0 when there were none).
    pub tightness: f64,
}

impl RunPoint {
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.seconds.max(1e-9)
    }

    /// 1/(MSE·seconds): estimators compared at equal time (higher is better).
    pub fn efficiency(&self) -> f64 {
        1.0 / (self.mse * self.seconds.max(1e-9))
    }
}

/// The runs of one setting.
#[derive(Clone, Debug)]
pub struct Series {
    pub study: Study,
    pub setting: Setting,
    pub label: String,
    pub points: Vec<RunPoint>,
    /// Seconds to parse, validate and build the scene (grids baked or read, majorants built).
    pub build_seconds: f64,
    /// [`super::memory::data_bytes`] of the built scene.
    pub data_bytes: usize,
    /// Further runs at the top of the ladder with other seeds (the adaptive study: a ratio of
    /// two single renders moves by a few per cent from seed to seed).
    pub repeats: Vec<RunPoint>,
}

impl Series {
    /// The runs at rung `i` of the ladder: its own run, and the repeats at the top rung.
    pub fn runs_at(&self, i: usize) -> impl Iterator<Item = &RunPoint> {
        let top = i + 1 == self.points.len();
        self.points
            .get(i)
            .into_iter()
            .chain(self.repeats.iter().filter(move |_| top))
    }

    /// The run with the most samples (the most reliable error estimate).
    pub fn last(&self) -> RunPoint {
        self.points.last().copied().unwrap_or_default()
    }
}

/// What a ladder renders.
pub struct Ladder<'a> {
    pub source: &'a Path,
    pub size: (u32, u32),
    pub spps: &'a [u32],
    pub threads: Option<usize>,
    /// Extra renders at the top sample count ([`Series::repeats`]).
    pub repeats: u32,
}

/// Render `text` under `setting` at every sample count of the ladder and measure each image
/// against `reference`.
pub fn run_series(
    text: &str,
    study: Study,
    setting: Setting,
    ladder: &Ladder,
    reference: &Reference,
    log: &dyn Fn(&str),
) -> Result<Series> {
    let edited = apply(text, setting)?;
    let t0 = Instant::now();
    let mut scene = Scene::from_str(&edited, ladder.source)?;
    let build_seconds = t0.elapsed().as_secs_f64();
    scene.width = ladder.size.0;
    scene.height = ladder.size.1;
    let data_bytes = super::memory::data_bytes(&scene);
    let label = setting.label();
    let mut points = Vec::with_capacity(ladder.spps.len());
    let mut repeats = Vec::new();
    let top = ladder.spps.last().copied().unwrap_or(1);
    let runs = ladder
        .spps
        .iter()
        .map(|&spp| (spp, false))
        .chain((0..ladder.repeats).map(|_| (top, true)));
    for (i, (spp, repeat)) in runs.enumerate() {
        let out = render(
            &scene,
            &RenderOptions {
                spp,
                seed: 1 + i as u64,
                threads: ladder.threads,
                adaptive: setting == Setting::Adaptive,
                ..Default::default()
            },
        )?;
        let err = compare(&out.film, reference)?;
        let samples = out.samples.max(1);
        let p = RunPoint {
            spp: out.spp,
            seconds: out.seconds,
            samples: out.samples,
            mse: err.mse,
            rmse: err.rmse,
            rel_rmse: err.rel_rmse,
            pixel_rel_rmse: err.pixel_rel_rmse,
            estimated_rel_rmse: out.film.error_summary().rel_rmse,
            lookups_per_sample: out.stats.lookups as f64 / samples as f64,
            tightness: out.stats.mean_tightness,
        };
        log(&format!(
            "{label:>22} {spp:>5} spp {:>8.3} s  rel. RMSE {:.4}  {:.1} lookups/sample",
            p.seconds, p.rel_rmse, p.lookups_per_sample
        ));
        if repeat {
            repeats.push(p);
        } else {
            points.push(p);
        }
    }
    Ok(Series {
        study,
        setting,
        label,
        points,
        build_seconds,
        data_bytes,
        repeats,
    })
}

/// A power law `log e = a + b·log t` fitted by least squares through the points `(t, e)`;
/// `None` with fewer than two usable points.
pub fn fit_loglog(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(t, e)| *t > 0.0 && *e > 0.0 && t.is_finite() && e.is_finite())
        .map(|(t, e)| (t.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_power_law() {
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&t: &f64| (t, 3.0 * t.powf(-0.5)))
            .collect();
        let (a, b) = fit_loglog(&pts).unwrap();
        assert!((a - 3f64.ln()).abs() < 1e-12 && (b + 0.5).abs() < 1e-12);
        assert!(fit_loglog(&pts[..1]).is_none());
    }
}
