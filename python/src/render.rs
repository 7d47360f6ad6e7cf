//! `render(scene, ...)`: the library's render loop on a worker thread, with the GIL released.
//!
//! The calling thread waits for it in short slices, and between slices (with the GIL) it calls
//! the progress callback and `Python::check_signals`. Python runs signal handlers only in the
//! main thread, so this is what makes Ctrl-C work: the handler raises `KeyboardInterrupt` here,
//! the render's stop flag is set, the render stops at the next pass boundary, and the exception
//! is raised with the partial result attached (`exc.result`). An exception from the callback
//! stops the render the same way.

use crate::scene::Scene;
use crate::{guard, panic_message, to_py, BrumeError};
use brume::film::layers::{ImageMeta, AOV_NAMES};
use brume::render::RenderOptions;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// A finished (or stopped) render: the film and what the render loop reported.
#[pyclass(module = "brume._brume", frozen)]
pub struct RenderOutput {
    film: brume::film::Film,
    tone: brume::film::ToneSettings,
    aovs: Vec<String>,
    meta: ImageMeta,
    /// Samples per pixel reached (the mean for adaptive renders).
    #[pyo3(get)]
    spp: u32,
    /// Samples per pixel asked for.
    #[pyo3(get)]
    spp_requested: u32,
    /// Wall-clock seconds of the render loop.
    #[pyo3(get)]
    seconds: f64,
    /// Camera samples taken.
    #[pyo3(get)]
    samples: u64,
    /// Samples that were NaN or infinite (added as zero).
    #[pyo3(get)]
    nonfinite: u64,
    /// Whether the render stopped early (time limit, Ctrl-C, callback).
    #[pyo3(get)]
    interrupted: bool,
    /// Whether `target_error` was reached.
    #[pyo3(get)]
    reached_target: bool,
    /// Medium lookups (density evaluations) in the whole render.
    #[pyo3(get)]
    lookups: u64,
    /// Tentative collisions in the whole render.
    #[pyo3(get)]
    collisions: u64,
    /// Mean σt/σmaj over tentative collisions.
    #[pyo3(get)]
    mean_tightness: f64,
}

#[pymethods]
impl RenderOutput {
    /// Width and height in pixels.
    #[getter]
    fn resolution(&self) -> (u32, u32) {
        (self.film.width, self.film.height)
    }
    /// The seed used.
    #[getter]
    fn seed(&self) -> u64 {
        self.meta.seed
    }
    /// The AOVs accumulated.
    #[getter]
    fn aov_names(&self) -> Vec<String> {
        self.aovs.clone()
    }
    /// Estimated relative RMSE of the image (NaN below 2 spp).
    #[getter]
    fn rel_rmse(&self) -> f64 {
        self.film.error_summary().rel_rmse
    }
    /// The same over the pixels that see a medium or a surface.
    #[getter]
    fn rel_rmse_medium(&self) -> f64 {
        self.film.error_summary().rel_rmse_medium
    }
    /// Medium lookups per camera sample.
    #[getter]
    fn lookups_per_sample(&self) -> f64 {
        self.lookups as f64 / self.samples.max(1) as f64
    }
    /// The image planes as `(name, float32 bytes)`, row-major, top row first: `R G B A`,
    /// `stderr.R/G/B`, then the AOV channels (`depth.Z`, `albedo.R/G/B`, `transmittance.R/G/B`).
    fn planes<'py>(&self, py: Python<'py>) -> Vec<(String, Bound<'py, PyBytes>)> {
        let planes = py.allow_threads(|| brume::film::layers::planes(&self.film, &self.aovs));
        planes
            .into_iter()
            .map(|(n, v)| {
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
                (n, PyBytes::new(py, &bytes))
            })
            .collect()
    }
    /// Write the linear EXR the CLI writes (RGBA, `stderr`, AOV layers, `brume/*` attributes).
    fn write_exr(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guard(|| {
            let img = brume::film::layers::to_exr(&self.film, &self.aovs, &self.meta);
            py.allow_threads(|| brume::film::write_exr(&img, &path))
                .map_err(|e| to_py(py, e, false))
        })
    }
    /// Write the tone-mapped PNG preview with the scene's `[film]` exposure and tone map.
    fn write_png(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guard(|| {
            py.allow_threads(|| brume::film::write_png(&self.film, &self.tone, &path))
                .map_err(|e| to_py(py, e, false))
        })
    }
    fn __repr__(&self) -> String {
        format!(
            "<brume.RenderResult {}×{}, {} spp{}, {:.2} s, rel. RMSE {:.4}>",
            self.film.width,
            self.film.height,
            self.spp,
            if self.interrupted {
                " (stopped early)"
            } else {
                ""
            },
            self.seconds,
            self.film.error_summary().rel_rmse
        )
    }
}

/// The scene at another image size, as `film.resolution = [w, h]` would have built it (the
/// camera takes the size per ray); the film must fit the memory budget of the machine or the
/// process.
fn resized(
    py: Python<'_>,
    s: &Arc<brume::scene::Scene>,
    (w, h): (u32, u32),
    aovs: bool,
) -> PyResult<Arc<brume::scene::Scene>> {
    if !(1..=65536).contains(&w) || !(1..=65536).contains(&h) {
        return Err(PyValueError::new_err(format!(
            "resolution: each side must be in 1..=65536, got ({w}, {h})"
        )));
    }
    if (w, h) == (s.width, s.height) {
        return Ok(s.clone());
    }
    if matches!(
        s.camera,
        brume::camera::Camera::RadianceMeter { .. } | brume::camera::Camera::IrradianceMeter { .. }
    ) {
        return Err(PyValueError::new_err(
            "resolution: a radiance or irradiance meter renders one pixel",
        ));
    }
    let film = brume::grid::budget::film_bytes(w, h, aovs);
    brume::grid::budget::MemoryBudget::system_default()
        .check(&format!("the {w}×{h} film"), film)
        .map_err(|e| to_py(py, e, true))?;
    let mut c = brume::scene::Scene::clone(s);
    c.width = w;
    c.height = h;
    Ok(Arc::new(c))
}

/// Render `scene`. Arguments left as None take the scene's `[render]` values (spp, seed) or
/// the library's defaults; `resolution = (w, h)` renders at another image size (the scene is
/// unchanged). `progress(spp_done, spp_total)` is called from the calling thread after passes
/// (at most every 50 ms).
#[pyfunction]
#[pyo3(signature = (scene, *, spp = None, seed = None, threads = None, time_limit = None,
    target_error = None, adaptive = false, aovs = Vec::new(), progress = None, resolution = None))]
#[allow(clippy::too_many_arguments)]
pub fn render(
    py: Python<'_>,
    scene: &Scene,
    spp: Option<u32>,
    seed: Option<u64>,
    threads: Option<usize>,
    time_limit: Option<f64>,
    target_error: Option<f64>,
    adaptive: bool,
    aovs: Vec<String>,
    progress: Option<Bound<'_, PyAny>>,
    resolution: Option<(u32, u32)>,
) -> PyResult<RenderOutput> {
    guard(|| {
        let s = match resolution {
            Some(r) => resized(py, &scene.inner, r, !aovs.is_empty())?,
            None => scene.inner.clone(),
        };
        for a in &aovs {
            if !AOV_NAMES.contains(&a.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "unknown AOV `{a}` (expected one of {})",
                    AOV_NAMES.join(", ")
                )));
            }
        }
        if !aovs.is_empty() && !matches!(s.integrator, brume::integrator::Integrator::Path(_)) {
            return Err(PyValueError::new_err(
                "aovs need the path integrator (integrator type = \"path\")",
            ));
        }
        if spp == Some(0) {
            return Err(PyValueError::new_err("spp must be at least 1"));
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        if let Some(t) = time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(PyValueError::new_err(format!(
                "time_limit must be a positive number of seconds, got {t}"
            )));
        }
        if let Some(t) = target_error.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(PyValueError::new_err(format!(
                "target_error must be positive, got {t}"
            )));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let done_spp = Arc::new(AtomicU32::new(0));
        let opts = RenderOptions {
            spp: spp.unwrap_or(s.spp),
            seed: seed.unwrap_or(s.seed),
            threads,
            time_limit,
            progress: None,
            stop: Some(stop.clone()),
            target_error,
            checkpoint: None,
            checkpoint_interval: f64::INFINITY,
            scene_hash: 0,
            resume: None,
            aovs: !aovs.is_empty(),
            adaptive,
            progress_spp: Some(done_spp.clone()),
            ..Default::default()
        };
        let total = opts.spp;
        let (tx, rx) = mpsc::channel::<()>();
        // Sync, so the wait can run without the GIL.
        let rx = std::sync::Mutex::new(rx);
        let worker = {
            let (s, opts) = (s.clone(), opts.clone());
            std::thread::Builder::new()
                .name("brume-render".into())
                .spawn(move || {
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        brume::render::render(&s, &opts)
                    }));
                    let _ = tx.send(());
                    r
                })
                .map_err(|e| BrumeError::new_err(format!("cannot start the render thread: {e}")))?
        };
        let mut pending: Option<PyErr> = None;
        let mut reported = u32::MAX;
        let mut report = |pending: &mut Option<PyErr>| {
            let now = done_spp.load(Ordering::Relaxed);
            if let (Some(cb), None) = (&progress, pending.as_ref()) {
                if now != reported {
                    reported = now;
                    if let Err(e) = cb.call1((now, total)) {
                        stop.store(true, Ordering::SeqCst);
                        *pending = Some(e);
                    }
                }
            }
        };
        loop {
            let finished = py.allow_threads(|| {
                let rx = rx.lock().unwrap_or_else(|p| p.into_inner());
                !matches!(
                    rx.recv_timeout(Duration::from_millis(50)),
                    Err(mpsc::RecvTimeoutError::Timeout)
                )
            });
            report(&mut pending);
            if pending.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::SeqCst);
                    pending = Some(e);
                }
            }
            if finished {
                break;
            }
        }
        let joined = py.allow_threads(|| worker.join());
        let out = match joined {
            Ok(Ok(r)) => r.map_err(|e| to_py(py, e, false))?,
            Ok(Err(p)) | Err(p) => {
                return Err(BrumeError::new_err(format!(
                    "internal error in the render (a bug in brume, please report it): {}",
                    panic_message(&p)
                )))
            }
        };
        report(&mut pending);
        let scene_name = s
            .source
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let result = RenderOutput {
            tone: s.tone,
            aovs,
            meta: ImageMeta {
                spp: out.spp,
                seed: opts.seed,
                seconds: out.seconds,
                scene: scene_name,
            },
            spp: out.spp,
            spp_requested: total,
            seconds: out.seconds,
            samples: out.samples,
            nonfinite: out.nonfinite,
            interrupted: out.interrupted,
            reached_target: out.reached_target,
            lookups: out.stats.lookups,
            collisions: out.stats.collisions,
            mean_tightness: out.stats.mean_tightness,
            film: out.film,
        };
        if let Some(e) = pending {
            // The partial result travels with the exception.
            let obj = Py::new(py, result)?;
            let _ = e.value(py).setattr("result", obj);
            return Err(e);
        }
        Ok(result)
    })
}
