//! Training the guide: [`TRAINING_PATHS`] camera paths, traced by the path tracer before the
//! first pass, record at each medium scattering event the direction they continued in and an
//! estimate of the radiance that came back along it; [`super::Guide::build`] turns the records
//! into the tree and its histograms.
//!
//! A record's `value` is `Li(wi) / pdf(wi)`: the radiance the rest of the path gathered,
//! divided by the path's throughput up to and including the event (so it is the light arriving
//! there, whatever came before), over the pdf the direction was sampled with. Summed over a
//! cell's records it estimates the radiance through that cell (times the number of samples),
//! unbiased whatever distribution the directions came from. The light the event's own
//! next-event estimate found is not included: light sampling already finds direct light, and
//! the guide's job is the light it misses.
//!
//! The training paths have their own seed (derived from the render's), camera positions spread
//! uniformly over the whole frame (a crop or a farm part trains the same guide as the full
//! frame), and are traced in chunks on rayon whose records are concatenated in chunk order.
//! [`train_until`] asks the render's stop flag and time limit before every path: a training
//! that is cut gives no guide at all (and the render takes no passes), so a guide — and the
//! image — never depends on when a stop came.

use super::{bin_of, Guide};
use crate::integrator::{Integrator, PathTracer};
use crate::math::{average, Rgb, Vec3};
use crate::render::{film_ray, SampleScene};
use crate::sampler::{mix64, Sampler};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

/// Camera paths traced to train the guide (a fixed number, so the guide does not depend on
/// time or threads).
pub const TRAINING_PATHS: u32 = 1 << 16;
/// Training paths per rayon job.
const CHUNK: u32 = 1024;
/// Most scattering events a training path records.
const MAX_VERTICES: usize = 64;

/// One training record: where, which direction cell, and `Li / pdf` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    pub p: Vec3,
    pub bin: u16,
    pub value: f32,
}

/// What the path tracer reports while it traces a path (a no-op when rendering).
pub trait Recorder {
    /// A medium scattering event at `p` sampled `wi` with pdf `pdf`; `weight` is the path's
    /// throughput after the event (MIS-weighted, averaged over channels) and `l` the radiance
    /// gathered so far, the event's own next-event estimate included.
    fn vertex(&mut self, p: Vec3, wi: Vec3, pdf: f64, weight: f64, l: Rgb);
    /// The path escaped after its last event, gathering `direct` (already in the radiance)
    /// from lights that next-event estimation samples.
    fn escaped(&mut self, direct: Rgb);
    /// The path ended having gathered `l`.
    fn finish(&mut self, l: Rgb);
}

/// The recorder of a render: records nothing.
impl Recorder for () {
    #[inline(always)]
    fn vertex(&mut self, _: Vec3, _: Vec3, _: f64, _: f64, _: Rgb) {}
    #[inline(always)]
    fn escaped(&mut self, _: Rgb) {}
    #[inline(always)]
    fn finish(&mut self, _: Rgb) {}
}

/// The recorder of a training path.
#[derive(Default)]
pub struct TrainingRecorder {
    /// This path's events so far: (p, wi, pdf, weight, l).
    pending: Vec<(Vec3, Vec3, f64, f64, Rgb)>,
    /// Direct light from sampled lights the path gathered when it escaped after its last event.
    direct: Rgb,
    pub records: Vec<Record>,
}

impl Recorder for TrainingRecorder {
    fn vertex(&mut self, p: Vec3, wi: Vec3, pdf: f64, weight: f64, l: Rgb) {
        if self.pending.len() < MAX_VERTICES {
            self.pending.push((p, wi, pdf, weight, l));
        }
    }

    fn escaped(&mut self, direct: Rgb) {
        self.direct = direct;
    }

    fn finish(&mut self, l: Rgb) {
        let last = self.pending.len().wrapping_sub(1);
        let direct = std::mem::replace(&mut self.direct, Rgb::ZERO);
        for (i, (p, wi, pdf, weight, l_then)) in self.pending.drain(..).enumerate() {
            // Light sampling already finds the direct light of the last event.
            let gathered = if i == last {
                l - l_then - direct
            } else {
                l - l_then
            };
            let value = average(gathered) / weight / pdf;
            if value.is_finite() && weight > 0.0 && pdf > 0.0 {
                self.records.push(Record {
                    p,
                    bin: bin_of(wi) as u16,
                    value: value.max(0.0) as f32,
                });
            }
        }
    }
}

/// The scene with a trained guide in its path tracer, when guiding applies: a path tracer
/// with `guiding` on, some medium, and a camera that sees through a frame (not a meter).
/// Runs on the current rayon pool.
pub fn train(scene: &Scene, seed: u64) -> Option<Scene> {
    match train_until(scene, seed, &|| false) {
        Training::Guided(s) => Some(*s),
        Training::Unguided | Training::Cut { .. } => None,
    }
}

/// What [`train_until`] gave.
#[derive(Clone, Debug)]
pub enum Training {
    /// Guiding does not apply, or the training found no light: render unguided.
    Unguided,
    /// The scene with its trained guide.
    Guided(Box<Scene>),
    /// `cut` asked to stop before every training path was traced (`paths` of
    /// [`TRAINING_PATHS`] were): no guide, and the render is to take no passes — a guide from
    /// some of the paths would make the image depend on when the stop came.
    Cut { paths: u32 },
}

/// [`train`], asking `cut` (the render's stop flag and time limit) before every training path:
/// the guide is all [`TRAINING_PATHS`] or nothing, so an image never depends on the clock.
pub fn train_until(scene: &Scene, seed: u64, cut: &(dyn Fn() -> bool + Sync)) -> Training {
    let Integrator::Path(tracer) = &scene.integrator else {
        return Training::Unguided;
    };
    if !tracer.guiding
        || tracer.guide.is_some()
        || scene.media.is_empty()
        || scene.camera.is_meter()
    {
        return Training::Unguided;
    }
    let key = mix64(seed ^ 0x6a09_e667_f3bc_c908);
    let traced = AtomicU32::new(0);
    let chunks: Vec<Option<Vec<Record>>> = (0..TRAINING_PATHS.div_ceil(CHUNK))
        .into_par_iter()
        .with_max_len(1)
        .map(|c| train_chunk(scene, tracer, key, c, cut, &traced))
        .collect();
    if chunks.iter().any(Option::is_none) {
        return Training::Cut {
            paths: traced.into_inner(),
        };
    }
    let mut records: Vec<Record> = chunks.into_iter().flatten().flatten().collect();
    let Some(guide) = Guide::build(&mut records) else {
        return Training::Unguided;
    };
    let mut guided = scene.clone();
    if let Integrator::Path(t) = &mut guided.integrator {
        t.guide = Some(Arc::new(guide));
    }
    Training::Guided(Box::new(guided))
}

/// The records of one chunk's paths; `None` when `cut` stopped it.
fn train_chunk(
    scene: &Scene,
    tracer: &PathTracer,
    key: u64,
    chunk: u32,
    cut: &(dyn Fn() -> bool + Sync),
    traced: &AtomicU32,
) -> Option<Vec<Record>> {
    let mut rec = TrainingRecorder::default();
    let mut scratch = SampleScene::default();
    let end = ((chunk + 1) * CHUNK).min(TRAINING_PATHS);
    let mut done = true;
    for i in chunk * CHUNK..end {
        if cut() {
            done = false;
            break;
        }
        let mut sampler = Sampler::for_pixel(key, i, u32::MAX, 0);
        let (u, v) = sampler.next_2d();
        let (fx, fy) = (u * scene.width as f64, v * scene.height as f64);
        let (ray, at) = film_ray(scene, &mut scratch, fx, fy, || sampler.next_f64());
        tracer.trace_recorded(at, &ray, &mut sampler, &mut rec);
        traced.fetch_add(1, Ordering::Relaxed);
    }
    // Into the totals, which the render resets after training: its work counters count its
    // own samples only.
    crate::stats::flush();
    done.then_some(rec.records)
}
