//! The render loop behind [`super::render`], in parts that each do one thing:
//! - [`Plan`]: what the options ask for (window, sample range, strata), checked once;
//! - [`starting_film`]: a fresh film, or a checkpoint's, checked against the plan;
//! - [`Checkpoints`]: writes the state at an interval and at the end;
//! - [`Limits`]: the stop flag and the time limit, asked between passes and inside them;
//! - [`Run::uniform_passes`], then [`Run::adaptive_passes`]: the two phases of a render.
//!
//! Invariants (see the module docs of `render`): a pass that is cut is discarded, so the film
//! holds whole passes only; every pixel's samples are summed in sample order.

use super::{adaptive, still_needed, target_estimate, Pass, RenderOptions, RenderOutput};
use super::{crop_window, MAX_THREADS};
use crate::film::Film;
use crate::scene::Scene;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// What a render covers, derived from its options and checked.
struct Plan {
    /// Samples per pixel of the whole render.
    total: u32,
    /// The image window `[x0, y0, x1, y1]` the film covers.
    window: [u32; 4],
    /// The sample count the sub-pixel strata are laid out for.
    strata: u32,
    /// Samples `[first_sample, end_sample)` of every pixel.
    first_sample: u32,
    end_sample: u32,
}

impl Plan {
    fn new(scene: &Scene, opts: &RenderOptions) -> crate::Result<Plan> {
        let total = opts.spp.max(1);
        let window = crop_window(opts.crop, scene.width, scene.height)?;
        let (first_sample, end_sample) = opts.samples.unwrap_or((0, total));
        if first_sample >= end_sample
            || end_sample > total
            || (opts.adaptive && opts.samples.is_some())
        {
            return Err(crate::Error::Invalid(format!(
                "samples {first_sample}..{end_sample}: need A < B ≤ spp ({total}), and a uniform render"
            )));
        }
        Ok(Plan {
            total,
            window,
            strata: opts.strata_spp.unwrap_or(total).max(1),
            first_sample,
            end_sample,
        })
    }

    fn size(&self) -> (u32, u32) {
        let [x0, y0, x1, y1] = self.window;
        (x1 - x0, y1 - y0)
    }

    fn origin(&self) -> (u32, u32) {
        (self.window[0], self.window[1])
    }

    fn pixels(&self) -> u64 {
        let (w, h) = self.size();
        w as u64 * h as u64
    }

    /// Samples per pixel this render takes (the uniform passes take them in runs).
    fn passes(&self) -> u32 {
        self.end_sample - self.first_sample
    }
}

/// How long a uniform pass should take, seconds: long enough that the pass's fixed costs
/// (starting the workers, the idle tail while the last tiles finish, adding into the film) are
/// small against it, short enough for a live progress bar and checkpoints on time.
const PASS_SECONDS: f64 = 0.1;

/// Most samples a uniform pass holds at once (its samples wait in memory until every tile is
/// done, so that a cut pass can be discarded whole).
const PASS_SAMPLES: u64 = 1 << 19;

/// What bounds the samples per pixel of the next uniform pass.
struct PassBounds {
    /// Samples per pixel done, and where the uniform passes end.
    done: u32,
    end: u32,
    /// The previous pass's count (0 before the first).
    previous: u32,
    pixels: u64,
    /// Seconds per sample per pixel so far (`None` before the first pass).
    per_sample: Option<f64>,
    /// Seconds left before the time limit.
    seconds_left: Option<f64>,
    /// Whether the target error is checked after every pass (from 2·BATCHES spp on).
    target_checks: bool,
}

/// Samples per pixel of the next uniform pass: one first, then as many as take about
/// [`PASS_SECONDS`] (at most twice the previous pass), within the samples left, the time left,
/// [`PASS_SAMPLES`], and, with a target error, so that the target is checked at 2·BATCHES spp and
/// then at least every eighth of the samples done (overshooting it by at most that much).
/// Always at least one and at most the samples left. The image does not depend on it.
fn pass_count(b: &PassBounds) -> u32 {
    let left = b.end.saturating_sub(b.done).max(1);
    let Some(per) = b.per_sample.filter(|p| *p > 0.0) else {
        return 1;
    };
    let mut k = (PASS_SECONDS / per).floor().min(f64::from(u32::MAX)) as u32;
    k = k.min(b.previous.max(1).saturating_mul(2));
    k = k.min((PASS_SAMPLES / b.pixels.max(1)).min(u32::MAX as u64) as u32);
    if let Some(t) = b.seconds_left {
        k = k.min((t.max(0.0) / per).floor().min(f64::from(u32::MAX)) as u32);
    }
    if b.target_checks {
        let floor = 2 * crate::film::BATCHES as u32;
        k = k.min(if b.done < floor {
            floor - b.done
        } else {
            b.done / 8
        });
    }
    k.clamp(1, left)
}

/// The worker pool (`threads` clamped to [`MAX_THREADS`]: thousands of workers take seconds to
/// start and cannot go faster than the cores).
fn thread_pool(threads: Option<usize>) -> crate::Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.clamp(1, MAX_THREADS));
    }
    builder
        .build()
        .map_err(|e| crate::Error::Invalid(format!("cannot start worker threads: {e}")))
}

/// The film the render starts from and the passes it already holds: a checkpoint's (checked
/// against the render) or a new one.
fn starting_film(opts: &RenderOptions, plan: &Plan) -> crate::Result<(Film, u32)> {
    let (fw, fh) = plan.size();
    let Some((f, d, lookups)) = &opts.resume else {
        let film = Film::new(fw, fh);
        let film = if opts.aovs { film.with_aovs() } else { film };
        return Ok((film.starting_at(plan.first_sample), 0));
    };
    if lookups.is_some() != opts.adaptive {
        return Err(crate::Error::Invalid(format!(
            "the checkpoint is from {} render; resume it {} --adaptive",
            if lookups.is_some() {
                "an adaptive"
            } else {
                "a uniform"
            },
            if lookups.is_some() { "with" } else { "without" }
        )));
    }
    if lookups
        .as_ref()
        .is_some_and(|l| l.len() != f.pixels().len())
    {
        return Err(crate::Error::Invalid(
            "the checkpoint's lookup counts do not match its film".into(),
        ));
    }
    if f.width != fw || f.height != fh {
        return Err(crate::Error::Invalid(format!(
            "the checkpoint is {}×{} but the render is {fw}×{fh}",
            f.width, f.height
        )));
    }
    Ok((f.clone(), *d))
}

/// Writes checkpoints (when the options name a file): every `checkpoint_interval` seconds at
/// pass boundaries, and once at the end.
struct Checkpoints<'a> {
    scene: &'a Scene,
    opts: &'a RenderOptions,
    plan: &'a Plan,
    last: Instant,
}

impl Checkpoints<'_> {
    fn save(&self, film: &Film, done: u32, cost: &[u64]) -> crate::Result<()> {
        let (Some(path), opts, plan) = (&self.opts.checkpoint, self.opts, self.plan) else {
            return Ok(());
        };
        let meta = crate::film::CheckpointMeta {
            kind: crate::film::FileKind::Checkpoint,
            brume_version: env!("CARGO_PKG_VERSION").into(),
            build_id: crate::film::filmfile::BUILD_ID.into(),
            build_commit: crate::film::filmfile::BUILD_COMMIT.into(),
            width: film.width,
            height: film.height,
            window: plan.window,
            frame_size: Some([self.scene.width, self.scene.height]),
            seed: opts.seed,
            strata_spp: plan.strata,
            samples: [plan.first_sample, plan.first_sample + done],
            done,
            scene_hash: opts.scene_hash,
            inputs: opts.inputs.clone(),
            frame: None,
            scene_file: String::new(),
            tone: None,
            aov_layers: Vec::new(),
            seconds: 0.0,
            total_samples: 0,
            aovs: film.has_aovs(),
            adaptive: opts.adaptive,
        };
        crate::film::write_checkpoint(path, film, &meta, opts.adaptive.then_some(cost))
    }

    /// Write a checkpoint when the interval has passed since the last one.
    fn periodic(&mut self, film: &Film, done: u32, cost: &[u64]) -> crate::Result<()> {
        if self.opts.checkpoint.is_some()
            && self.last.elapsed().as_secs_f64() >= self.opts.checkpoint_interval
        {
            self.save(film, done, cost)?;
            self.last = Instant::now();
        }
        Ok(())
    }
}

/// The stop flag and the time limit.
#[derive(Clone, Copy)]
struct Limits<'a> {
    opts: &'a RenderOptions,
    start: Instant,
}

impl Limits<'_> {
    fn stop_requested(&self) -> bool {
        self.opts
            .stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Asked inside passes (per tile, per adaptive pixel): a stop or the time limit cuts the
    /// pass, which is then discarded.
    fn cut(&self) -> bool {
        self.stop_requested()
            || self
                .opts
                .time_limit
                .is_some_and(|l| self.start.elapsed().as_secs_f64() >= l)
    }

    /// Whether a step predicted to take `next` more seconds would end past the time limit.
    fn over_time(&self, next: f64) -> bool {
        self.opts
            .time_limit
            .is_some_and(|l| self.start.elapsed().as_secs_f64() + next > l)
    }

    fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// The state of one render while its passes run.
struct Run<'a> {
    scene: &'a Scene,
    opts: &'a RenderOptions,
    plan: &'a Plan,
    limits: Limits<'a>,
    checkpoints: Checkpoints<'a>,
    film: Film,
    /// Medium lookups per pixel, summed over its samples (adaptive sampling only).
    cost: Vec<u64>,
    /// Samples in the film, and what it held at the start.
    taken: u64,
    taken0: u64,
    cost0: u64,
    /// Samples per pixel done by uniform passes (the mean spp once adaptive passes ran).
    done: u32,
    nonfinite: u64,
    interrupted: bool,
    reached_target: bool,
}

impl Run<'_> {
    /// Tell the progress display (if any) the samples per pixel done and a status line.
    fn show(&self, spp: u64, status: &str) {
        if let Some(p) = &self.opts.progress {
            p.0.update(spp, status);
        }
    }

    fn report_progress(&self, spp: u32) {
        if let Some(p) = &self.opts.progress_spp {
            p.store(spp, Ordering::Relaxed);
        }
    }

    /// Adaptive sampling: a uniform floor of 2·BATCHES spp (so every pixel has an error
    /// estimate) before the adaptive passes.
    fn adaptive_floor(&self) -> u32 {
        self.plan.total.min(2 * crate::film::BATCHES as u32)
    }

    /// Uniform passes from the film's pass count on, until the plan's end, the adaptive floor,
    /// the target error, the time limit or a stop.
    fn uniform_passes(&mut self) -> crate::Result<()> {
        let first = self.done;
        let pixels = self.plan.pixels();
        let mut count = 0;
        let mut buffers = Vec::new();
        while self.done < self.plan.passes() {
            let s = self.done;
            // Seconds per sample per pixel so far (none before the first pass).
            let per_sample = (s > first).then(|| self.limits.seconds() / (s - first) as f64);
            if let Some(per) = per_sample {
                if self.limits.over_time(per) || self.limits.stop_requested() {
                    self.interrupted = true;
                    break;
                }
            }
            if self.opts.adaptive && s >= self.adaptive_floor() {
                break;
            }
            count = pass_count(&PassBounds {
                done: s,
                end: if self.opts.adaptive {
                    self.adaptive_floor()
                } else {
                    self.plan.passes()
                },
                previous: count,
                pixels,
                per_sample,
                seconds_left: self.opts.time_limit.map(|l| l - self.limits.seconds()),
                target_checks: self.opts.target_error.is_some(),
            });
            let limits = self.limits;
            let cut = move || limits.cut();
            let pass = Pass {
                scene: self.scene,
                seed: self.opts.seed,
                strata: self.plan.strata,
                origin: self.plan.origin(),
                cut: &cut,
            };
            let cost = self.opts.adaptive.then_some(&mut self.cost[..]);
            match pass.run(&mut self.film, cost, count, &mut buffers) {
                Some(n) => self.nonfinite += n,
                None => {
                    self.interrupted = true;
                    break;
                }
            }
            self.taken += pixels * count as u64;
            self.done = s + count;
            self.checkpoints
                .periodic(&self.film, self.done, &self.cost)?;
            let secs = self.limits.seconds().max(1e-9);
            self.report_progress(self.done);
            let mut msg = format!(
                "{:.2} Msamples/s",
                (self.done as u64 * pixels) as f64 / secs / 1e6
            );
            if let Some(target) = self.opts.target_error {
                if self.done as usize >= 2 * crate::film::BATCHES {
                    let est = target_estimate(&self.film);
                    // Predict the passes, and so the time, still needed to reach the target.
                    let eta = still_needed(est, target, self.done as f64) * secs / self.done as f64;
                    msg = format!("{msg}  rel. RMSE {est:.4} → {target} in ~{eta:.0} s");
                    if est <= target {
                        self.reached_target = true;
                        self.show(self.done as u64, &msg);
                        break;
                    }
                }
            }
            self.show(self.done as u64, &msg);
        }
        Ok(())
    }

    /// Adaptive passes over the pixels below their share of the budget spp × pixels (see
    /// [`adaptive::allocation`]), until it is spent, the target error is met, or the time limit
    /// or a stop ends them.
    fn adaptive_passes(&mut self) -> crate::Result<()> {
        let pixels = self.plan.pixels();
        let budget = self.plan.total as u64 * pixels;
        // The estimate after the last pass (adaptive passes with a target).
        let mut est = match self.opts.target_error {
            Some(_) if self.opts.adaptive => target_estimate(&self.film),
            _ => f64::NAN,
        };
        while self.opts.adaptive
            && !self.interrupted
            && !self.reached_target
            && self.taken < budget
            && self.done >= self.adaptive_floor()
        {
            // With a target, a pass takes at most the samples the 1/√samples law predicts are
            // still needed (at least an eighth of a pass), so the target is not overshot by a
            // whole growth step.
            //
            // The pixels' shares are then of the samples predicted for the whole render (those
            // taken plus those still needed), not of the cap spp × pixels: against a cap far
            // beyond the target every pixel stayed below its share and grew by the same factor,
            // so a render with a target was uniform over the pixels with any variance. Measured
            // (one seed each, against 4096-spp references): to the same target, 8–19 % fewer
            // samples on smoke, cloud, fog and explosion at equal or lower true MSE.
            let mut left = budget - self.taken;
            let mut shares_of = budget;
            if let Some(target) = self.opts.target_error.filter(|_| est.is_finite()) {
                let need = still_needed(est, target, self.taken as f64).ceil() as u64;
                left = left.min(need.max(pixels.div_ceil(8)));
                shares_of = self.taken + left;
            }
            let counts = adaptive::allocation(&self.film, &self.cost, shares_of, left);
            let chosen: u64 = counts.iter().map(|&k| k as u64).sum();
            if chosen == 0 {
                break;
            }
            // The pass's time, predicted from the seconds per unit of modelled cost so far.
            let spent = adaptive::cost_units(
                self.taken - self.taken0,
                self.cost.iter().sum::<u64>() - self.cost0,
            );
            let predicted = self.limits.seconds()
                * adaptive::predicted_fraction(&self.film, &counts, &self.cost, spent);
            if self.limits.over_time(predicted) || self.limits.stop_requested() {
                self.interrupted = true;
                break;
            }
            let limits = self.limits;
            let cut = move || limits.cut();
            match adaptive::run_pass(
                self.scene,
                self.opts.seed,
                self.plan.strata,
                &mut self.film,
                &counts,
                &mut self.cost,
                self.plan.origin(),
                &cut,
            ) {
                Some(n) => self.nonfinite += n,
                None => {
                    self.interrupted = true;
                    break;
                }
            }
            self.taken += chosen;
            let mean_spp = self.taken / pixels.max(1);
            self.report_progress(mean_spp as u32);
            let secs = self.limits.seconds().max(1e-9);
            let since = (self.taken - self.taken0) as f64;
            let mut msg = format!("{:.2} Msamples/s (adaptive)", since / secs / 1e6);
            if let Some(target) = self.opts.target_error {
                est = target_estimate(&self.film);
                let eta = still_needed(est, target, self.taken as f64) * secs / since.max(1.0);
                msg = format!("{msg}  rel. RMSE {est:.4} → {target} in ~{eta:.0} s");
                if est <= target {
                    self.reached_target = true;
                }
            }
            self.show(mean_spp, &msg);
            let at = (mean_spp as u32).max(self.done);
            self.checkpoints.periodic(&self.film, at, &self.cost)?;
        }
        if self.opts.adaptive {
            self.done = (self.taken / pixels.max(1)) as u32;
        }
        Ok(())
    }
}

/// See [`super::render`].
pub(super) fn render(scene: &Scene, opts: &RenderOptions) -> crate::Result<RenderOutput> {
    let pool = thread_pool(opts.threads)?;
    let plan = Plan::new(scene, opts)?;
    if let Some(p) = &opts.progress {
        p.0.start(plan.passes());
    }
    let start = Instant::now();
    // The guide (if the scene asks for one) is trained first; its time counts as the render's,
    // its work counters do not. A stop or the time limit during training leaves no guide and
    // no passes (a guide from part of the training would make the image depend on the clock).
    let limits = Limits { opts, start };
    let training = pool.install(|| crate::guide::train_until(scene, opts.seed, &|| limits.cut()));
    let (guided, guide_cut) = match training {
        crate::guide::Training::Guided(s) => (Some(*s), None),
        crate::guide::Training::Cut { paths } => (None, Some(paths)),
        crate::guide::Training::Unguided => (None, None),
    };
    let scene = guided.as_ref().unwrap_or(scene);
    crate::stats::reset();
    let (film, first) = starting_film(opts, &plan)?;
    let cost = match &opts.resume {
        Some((_, _, Some(l))) => l.clone(),
        _ => vec![
            0u64;
            if opts.adaptive {
                plan.pixels() as usize
            } else {
                0
            }
        ],
    };
    // Samples in the film (a resumed adaptive render has a different count per pixel).
    let taken: u64 = film.pixels().iter().map(|p| p.n as u64).sum();
    let cost0 = cost.iter().sum();
    let mut run = Run {
        scene,
        opts,
        plan: &plan,
        limits,
        checkpoints: Checkpoints {
            scene,
            opts,
            plan: &plan,
            last: Instant::now(),
        },
        film,
        cost,
        taken,
        taken0: taken,
        cost0,
        done: first,
        nonfinite: 0,
        interrupted: guide_cut.is_some(),
        reached_target: false,
    };
    let passes = pool.install(|| -> crate::Result<()> {
        if guide_cut.is_some() {
            return Ok(());
        }
        run.uniform_passes()?;
        run.adaptive_passes()
    });
    if let Some(p) = &opts.progress {
        p.0.finish();
    }
    passes?;
    // Stopped, on target or complete: the checkpoint holds the final state (a complete one
    // lets the render be continued to more samples).
    run.checkpoints.save(&run.film, run.done, &run.cost)?;
    Ok(RenderOutput {
        film: run.film,
        spp: run.done,
        seconds: start.elapsed().as_secs_f64(),
        samples: run.taken - run.taken0,
        nonfinite: run.nonfinite,
        interrupted: run.interrupted,
        stats: crate::stats::totals(),
        reached_target: run.reached_target,
        guide_cut,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> PassBounds {
        PassBounds {
            done: 10,
            end: 1000,
            previous: 4,
            pixels: 100,
            per_sample: Some(0.001),
            seconds_left: None,
            target_checks: false,
        }
    }

    #[test]
    fn pass_counts_start_at_one_grow_by_at_most_twice_and_stay_in_bounds() {
        assert_eq!(
            pass_count(&PassBounds {
                per_sample: None,
                ..bounds()
            }),
            1
        );
        // 0.1 s at 1 ms per sample per pixel is 100, but at most twice the previous 4.
        assert_eq!(pass_count(&bounds()), 8);
        let grown = PassBounds {
            previous: 1000,
            ..bounds()
        };
        assert_eq!(pass_count(&grown), 100);
        // The samples left, the time left and the memory bound.
        let near_end = PassBounds { end: 13, ..grown };
        assert_eq!(pass_count(&near_end), 3);
        let timed = PassBounds {
            seconds_left: Some(0.0305),
            ..grown
        };
        assert_eq!(pass_count(&timed), 30);
        let wide = PassBounds {
            pixels: 1 << 16,
            ..grown
        };
        assert_eq!(pass_count(&wide), 8);
        // Never zero, even when nothing fits.
        let late = PassBounds {
            seconds_left: Some(-1.0),
            pixels: 1 << 30,
            ..grown
        };
        assert_eq!(pass_count(&late), 1);
        // A target error is checked at 2·BATCHES spp, then every eighth of the samples done.
        let target = PassBounds {
            target_checks: true,
            ..grown
        };
        assert_eq!(pass_count(&target), 6);
        let later = PassBounds {
            done: 400,
            ..target
        };
        assert_eq!(pass_count(&later), 50);
    }

    /// A crop of the smoke scene rendered by passes of the given counts.
    fn film_of(counts: &[u32]) -> Film {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/smoke.toml");
        let mut scene = Scene::load(&path).unwrap();
        scene.width = 13; // not a multiple of the tile size
        scene.height = 11;
        let mut film = Film::new(9, 10).with_aovs();
        let mut buffers = Vec::new();
        let mut cost = vec![0u64; 90];
        let cut = || false;
        let pass = Pass {
            scene: &scene,
            seed: 5,
            strata: 6,
            origin: (2, 1),
            cut: &cut,
        };
        for &k in counts {
            pass.run(&mut film, Some(&mut cost), k, &mut buffers);
        }
        assert!(cost.iter().any(|&c| c > 0));
        film
    }

    #[test]
    fn passes_of_any_counts_give_the_same_film() {
        let a = film_of(&[1; 6]);
        assert!(a.pixels().iter().all(|p| p.n == 6));
        assert!(
            a.pixels().iter().any(|p| p.alpha > 0.0),
            "the crop sees the smoke"
        );
        for counts in [&[6][..], &[2, 4], &[3, 1, 2]] {
            let b = film_of(counts);
            assert_eq!(a.exact(), b.exact(), "{counts:?}");
            assert_eq!(a.aov_sums(), b.aov_sums(), "{counts:?}");
            assert_eq!(a.pixels(), b.pixels(), "{counts:?}");
        }
    }
}
