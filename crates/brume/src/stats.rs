//! Cheap per-thread counters of the work estimators do (density lookups, tentative collisions,
//! σt/σmaj at free flights' tentative collisions) and of majorant violations (tentative
//! collisions where σt exceeds the majorant by more than [`VIOLATION_EPS`] relative) and of
//! path vertices, flushed into global totals once per tile.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// Relative slack before σt > σmaj counts as a violation (covers f32 rounding of interpolants).
pub const VIOLATION_EPS: f64 = 1e-5;

thread_local! {
    static LOOKUPS: Cell<u64> = const { Cell::new(0) };
    static COLLISIONS: Cell<u64> = const { Cell::new(0) };
    static FLIGHT_COLLISIONS: Cell<u64> = const { Cell::new(0) };
    static RATIO_SUM: Cell<f64> = const { Cell::new(0.0) };
    static VIOLATIONS: Cell<u64> = const { Cell::new(0) };
    static WORST: Cell<f64> = const { Cell::new(0.0) };
    static CUT: Cell<u64> = const { Cell::new(0) };
    static SCATTERINGS: Cell<u64> = const { Cell::new(0) };
    static SURFACE_EVENTS: Cell<u64> = const { Cell::new(0) };
}

static TOTAL_LOOKUPS: AtomicU64 = AtomicU64::new(0);
static TOTAL_COLLISIONS: AtomicU64 = AtomicU64::new(0);
static TOTAL_FLIGHT_COLLISIONS: AtomicU64 = AtomicU64::new(0);
/// σt/σmaj summed, in units of 1e-6 (fixed point, so it can be an atomic integer).
static TOTAL_RATIO_MICRO: AtomicU64 = AtomicU64::new(0);
static TOTAL_VIOLATIONS: AtomicU64 = AtomicU64::new(0);
/// Bits of the largest σt/σmaj seen at a violation (non-negative f64s order like their bits).
static TOTAL_WORST_BITS: AtomicU64 = AtomicU64::new(0);
static TOTAL_CUT: AtomicU64 = AtomicU64::new(0);
static TOTAL_SCATTERINGS: AtomicU64 = AtomicU64::new(0);
static TOTAL_SURFACE_EVENTS: AtomicU64 = AtomicU64::new(0);

/// This thread's lookups since its last [`flush`] (differences of it measure one sample's work).
#[inline]
pub fn thread_lookups() -> u64 {
    LOOKUPS.with(|c| c.get())
}

/// Count one medium property lookup.
#[inline]
pub fn count_lookup() {
    LOOKUPS.with(|c| c.set(c.get() + 1));
}

/// Count one tentative collision of a free flight with σt/σmaj = `ratio` (hero channel).
#[inline]
pub fn count_collision(ratio: f64) {
    COLLISIONS.with(|c| c.set(c.get() + 1));
    FLIGHT_COLLISIONS.with(|c| c.set(c.get() + 1));
    RATIO_SUM.with(|c| c.set(c.get() + ratio));
}

/// Count one tentative collision of a transmittance estimate. Its σt/σmaj is not part of
/// [`Totals::mean_tightness`]: ratio tracking walks looser bounds on purpose (see
/// [`crate::majorant::Depth`]).
#[inline]
pub fn count_shadow_collision() {
    COLLISIONS.with(|c| c.set(c.get() + 1));
}

/// Count a tentative collision where σt exceeds the majorant: `ratio` = σt/σmaj (> 1, or +∞
/// when σmaj = 0).
#[inline]
pub fn count_violation(ratio: f64) {
    VIOLATIONS.with(|c| c.set(c.get() + 1));
    let r = if ratio.is_nan() { f64::INFINITY } else { ratio };
    WORST.with(|c| c.set(c.get().max(r)));
}

/// Count one scattering event inside a medium (a path vertex; pbrt-v4 counts the same as
/// "Volume interactions").
#[inline]
pub fn count_scattering() {
    SCATTERINGS.with(|c| c.set(c.get() + 1));
}

/// Count one path vertex on a surface (pbrt-v4's "Surface interactions").
#[inline]
pub fn count_surface_event() {
    SURFACE_EVENTS.with(|c| c.set(c.get() + 1));
}

/// Count one walk cut at [`crate::tracking::MAX_TENTATIVE`] tentative collisions.
#[cold]
pub fn count_cut() {
    CUT.with(|c| c.set(c.get() + 1));
}

/// Whether `sigma_t` exceeds `sigma_maj` beyond the rounding slack.
#[inline(always)]
pub fn is_violation(sigma_t: f64, sigma_maj: f64) -> bool {
    sigma_t > sigma_maj * (1.0 + VIOLATION_EPS)
}

/// Move this thread's counts into the global totals.
pub fn flush() {
    let l = LOOKUPS.with(|c| c.replace(0));
    let n = COLLISIONS.with(|c| c.replace(0));
    let nf = FLIGHT_COLLISIONS.with(|c| c.replace(0));
    let r = RATIO_SUM.with(|c| c.replace(0.0));
    let v = VIOLATIONS.with(|c| c.replace(0));
    let w = WORST.with(|c| c.replace(0.0));
    let cut = CUT.with(|c| c.replace(0));
    TOTAL_SCATTERINGS.fetch_add(SCATTERINGS.with(|c| c.replace(0)), Ordering::Relaxed);
    TOTAL_SURFACE_EVENTS.fetch_add(SURFACE_EVENTS.with(|c| c.replace(0)), Ordering::Relaxed);
    if cut > 0 {
        TOTAL_CUT.fetch_add(cut, Ordering::Relaxed);
    }
    TOTAL_LOOKUPS.fetch_add(l, Ordering::Relaxed);
    TOTAL_COLLISIONS.fetch_add(n, Ordering::Relaxed);
    TOTAL_FLIGHT_COLLISIONS.fetch_add(nf, Ordering::Relaxed);
    TOTAL_RATIO_MICRO.fetch_add((r * 1e6) as u64, Ordering::Relaxed);
    if v > 0 {
        TOTAL_VIOLATIONS.fetch_add(v, Ordering::Relaxed);
        TOTAL_WORST_BITS.fetch_max(w.max(0.0).to_bits(), Ordering::Relaxed);
    }
}

/// Global totals since the last [`reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Totals {
    pub lookups: u64,
    /// Tentative collisions of free flights and transmittance estimates.
    pub collisions: u64,
    /// Those of free flights alone.
    pub flight_collisions: u64,
    /// Mean σt/σmaj over free flights' tentative collisions (1 = perfectly tight majorant:
    /// no null collision is wasted).
    pub mean_tightness: f64,
    /// Tentative collisions where σt exceeded σmaj (handled unbiasedly, but a sign of a bad
    /// bound: noisier estimates).
    pub violations: u64,
    /// The largest σt/σmaj among those (0 when there were none).
    pub worst_violation: f64,
    /// Walks (free flights, transmittance estimates) cut at
    /// [`crate::tracking::MAX_TENTATIVE`] tentative collisions and ended as if absorbed: a
    /// majorant far too loose for delta tracking; the image is darker than it should be there.
    pub cut_walks: u64,
    /// Path vertices in media and on surfaces (path tracer).
    pub scatterings: u64,
    pub surface_events: u64,
}

/// Read the global totals (call [`flush`] on every thread first).
pub fn totals() -> Totals {
    let collisions = TOTAL_COLLISIONS.load(Ordering::Relaxed);
    let flights = TOTAL_FLIGHT_COLLISIONS.load(Ordering::Relaxed);
    let ratio = TOTAL_RATIO_MICRO.load(Ordering::Relaxed) as f64 * 1e-6;
    Totals {
        lookups: TOTAL_LOOKUPS.load(Ordering::Relaxed),
        collisions,
        flight_collisions: flights,
        mean_tightness: if flights > 0 {
            ratio / flights as f64
        } else {
            0.0
        },
        violations: TOTAL_VIOLATIONS.load(Ordering::Relaxed),
        worst_violation: f64::from_bits(TOTAL_WORST_BITS.load(Ordering::Relaxed)),
        cut_walks: TOTAL_CUT.load(Ordering::Relaxed),
        scatterings: TOTAL_SCATTERINGS.load(Ordering::Relaxed),
        surface_events: TOTAL_SURFACE_EVENTS.load(Ordering::Relaxed),
    }
}

/// Zero the global totals.
pub fn reset() {
    flush();
    TOTAL_LOOKUPS.store(0, Ordering::Relaxed);
    TOTAL_COLLISIONS.store(0, Ordering::Relaxed);
    TOTAL_FLIGHT_COLLISIONS.store(0, Ordering::Relaxed);
    TOTAL_RATIO_MICRO.store(0, Ordering::Relaxed);
    TOTAL_VIOLATIONS.store(0, Ordering::Relaxed);
    TOTAL_WORST_BITS.store(0, Ordering::Relaxed);
    TOTAL_CUT.store(0, Ordering::Relaxed);
    TOTAL_SCATTERINGS.store(0, Ordering::Relaxed);
    TOTAL_SURFACE_EVENTS.store(0, Ordering::Relaxed);
}
