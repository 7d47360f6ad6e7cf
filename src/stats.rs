//! Cheap per-thread counters of the work estimators do (density lookups, tentative collisions,
//! σt/σmaj at tentative collisions), flushed into global totals once per tile.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

thread_local! {
    static LOOKUPS: Cell<u64> = const { Cell::new(0) };
    static COLLISIONS: Cell<u64> = const { Cell::new(0) };
    static RATIO_SUM: Cell<f64> = const { Cell::new(0.0) };
}

static TOTAL_LOOKUPS: AtomicU64 = AtomicU64::new(0);
static TOTAL_COLLISIONS: AtomicU64 = AtomicU64::new(0);
/// σt/σmaj summed, in units of 1e-6 (fixed point, so it can be an atomic integer).
static TOTAL_RATIO_MICRO: AtomicU64 = AtomicU64::new(0);

/// Count one medium property lookup.
#[inline]
pub fn count_lookup() {
    LOOKUPS.with(|c| c.set(c.get() + 1));
}

/// Count one tentative collision with σt/σmaj = `ratio` (hero channel).
#[inline]
pub fn count_collision(ratio: f64) {
    COLLISIONS.with(|c| c.set(c.get() + 1));
    RATIO_SUM.with(|c| c.set(c.get() + ratio));
}

/// Move this thread's counts into the global totals.
pub fn flush() {
    let l = LOOKUPS.with(|c| c.replace(0));
    let n = COLLISIONS.with(|c| c.replace(0));
    let r = RATIO_SUM.with(|c| c.replace(0.0));
    TOTAL_LOOKUPS.fetch_add(l, Ordering::Relaxed);
    TOTAL_COLLISIONS.fetch_add(n, Ordering::Relaxed);
    TOTAL_RATIO_MICRO.fetch_add((r * 1e6) as u64, Ordering::Relaxed);
}

/// Global totals since the last [`reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Totals {
    pub lookups: u64,
    pub collisions: u64,
    /// Mean σt/σmaj over tentative collisions (1 = perfectly tight majorant).
    pub mean_tightness: f64,
}

/// Read the global totals (call [`flush`] on every thread first).
pub fn totals() -> Totals {
    let collisions = TOTAL_COLLISIONS.load(Ordering::Relaxed);
    let ratio = TOTAL_RATIO_MICRO.load(Ordering::Relaxed) as f64 * 1e-6;
    Totals {
        lookups: TOTAL_LOOKUPS.load(Ordering::Relaxed),
        collisions,
        mean_tightness: if collisions > 0 {
            ratio / collisions as f64
        } else {
            0.0
        },
    }
}

/// Zero the global totals.
pub fn reset() {
    flush();
    TOTAL_LOOKUPS.store(0, Ordering::Relaxed);
    TOTAL_COLLISIONS.store(0, Ordering::Relaxed);
    TOTAL_RATIO_MICRO.store(0, Ordering::Relaxed);
}
