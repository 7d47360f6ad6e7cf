//! Volume path guiding: a learned, piecewise-constant distribution of the incident radiance at
//! scattering events, which the path tracer mixes with its phase function when it samples a
//! direction (the idea of Müller et al. 2017 and, for volumes, Herholz et al. 2019; the
//! structure here is simpler: a k-d tree over space, a fixed histogram over directions).
//!
//! Why: in thin fog lit by a sun behind the camera, most of the light a scattering event sees
//! arrives from near the sun (light already scattered forward once), while the phase function
//! sends the path on, away from it; the rare phase samples that turn towards the sun carry much
//! of the image's multiple scattering, and the image is speckled. A direction distribution
//! learned from a first set of paths sends some of the samples where the light is.
//!
//! How much of them: [`GUIDE_FRACTION`], 1/8. With 1/2, dense forward-scattering media got
//! worse (`cloud`: about 3× the error at equal samples): every guided event's weight
//! `phase / mixture` lies in [0, 1/(1 − α)] instead of being 1, and along a path of tens of
//! events those weights multiply; where the light is nearly isotropic (deep in a cloud) the
//! histogram has nothing to add to the phase function. 1/4, 1/8 and 1/16 were measured too;
//! 1/8 was best or within noise of it on the four bundled path-traced scenes.
//!
//! Structure. Space: a k-d tree whose inner nodes halve their box across its longest side, and
//! whose leaves hold at most [`LEAF_RECORDS`] training records. Directions: [`DirHist`], an
//! equal-area grid of [`BINS_Z`] × [`BINS_PHI`] cells over (cos θ, φ), each cell's probability
//! the leaf's estimate of the radiance arriving through it (plus a small uniform floor).
//!
//! Unbiasedness. Sampling picks the guide with probability [`GUIDE_FRACTION`] and the phase
//! function otherwise, and weighs the sample by `phase / (α·guide + (1 − α)·phase)`: one-sample
//! MIS over the two techniques, unbiased for any guide, and the weight never exceeds
//! 1/(1 − α) (so a poor guide costs variance, never fireflies). Light sampling's MIS takes the
//! same mixture pdf. The guide is trained before the first pass from paths with their own seed,
//! a fixed number of them, merged in a fixed order: the image stays a function of the scene,
//! seed and sample count alone (thread count, tiles, passes, crops and farm parts do not change
//! it).
//!
//! Directions are world-space unit vectors pointing away from the scattering point, towards
//! where the light comes from (the `wi` convention of `crate::phase`).
//!
//! Parameters: `guiding` (bool, default false) in the path tracer's `[integrator]`; the sizes
//! above are constants ([`TRAINING_PATHS`], [`LEAF_RECORDS`], [`BINS_Z`], [`BINS_PHI`],
//! [`GUIDE_FRACTION`]).
//!
//! Scene snippet: `[integrator] type = "path", guiding = true`.

mod train;

pub use train::{train, train_until, Record, Recorder, Training, TrainingRecorder, TRAINING_PATHS};

use crate::math::Vec3;
use crate::sampler::distribution::Distribution1D;

/// Cells of the directional histogram along cos θ.
pub const BINS_Z: usize = 8;
/// Cells of the directional histogram along φ.
pub const BINS_PHI: usize = 16;
/// Cells of the directional histogram.
pub const BINS: usize = BINS_Z * BINS_PHI;
/// Most training records in a leaf of the spatial tree.
pub const LEAF_RECORDS: usize = 4000;
/// Deepest leaf of the spatial tree.
const MAX_TREE_DEPTH: u32 = 24;
/// The share of each leaf's distribution spread uniformly over the sphere.
const UNIFORM_FLOOR: f64 = 0.02;
/// Probability α of sampling the guide instead of the phase function.
pub const GUIDE_FRACTION: f64 = 0.125;

/// The histogram cell of unit direction `w`: `BINS_Z` bands of equal height in cos θ = z, each
/// cut into `BINS_PHI` sectors of π/8 in φ (counter-clockwise from +x, so sector `k` is
/// φ ∈ [kπ/8, (k+1)π/8)). The sector comes from comparisons, not `atan2`: this runs for every
/// light sample and phase sample of a guided event.
#[inline]
pub fn bin_of(w: Vec3) -> usize {
    const _: () = assert!(
        BINS_PHI == 16,
        "the sector comparisons below assume 16 sectors"
    );
    const T1: f64 = std::f64::consts::SQRT_2 - 1.0; // tan(π/8)
    const T3: f64 = std::f64::consts::SQRT_2 + 1.0; // tan(3π/8)
    let iz = (((w.z + 1.0) * 0.5 * BINS_Z as f64) as usize).min(BINS_Z - 1);
    // The quadrant, and the components along its first axis (a) and its second (o), both ≥ 0.
    let (q, a, o) = match (w.x >= 0.0, w.y >= 0.0) {
        (true, true) => (0, w.x, w.y),
        (false, true) => (1, w.y, -w.x),
        (false, false) => (2, -w.x, -w.y),
        (true, false) => (3, -w.y, w.x),
    };
    let sub = (o >= a * T1) as usize + (o >= a) as usize + (o >= a * T3) as usize;
    iz * BINS_PHI + 4 * q + sub
}

/// A distribution over directions, piecewise constant on [`BINS`] equal-area cells: a
/// [`Distribution1D`] over the cells in `bin_of` order.
#[derive(Clone, Debug, PartialEq)]
pub struct DirHist {
    cells: Distribution1D,
}

/// Density per steradian of a cell of probability 1.
const PER_SR: f64 = BINS as f64 / (4.0 * std::f64::consts::PI);

impl DirHist {
    /// The distribution proportional to `weights` plus a uniform floor (`UNIFORM_FLOOR`);
    /// `None` when the weights sum to zero (or are not finite).
    pub fn from_weights(weights: &[f64; BINS]) -> Option<DirHist> {
        let total: f64 = weights.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return None;
        }
        let floored = weights
            .map(|w| (1.0 - UNIFORM_FLOOR) * w.max(0.0) / total + UNIFORM_FLOOR / BINS as f64);
        Some(DirHist {
            cells: Distribution1D::new(&floored).ok()?,
        })
    }

    /// Solid-angle pdf of direction `w` (unit).
    #[inline]
    pub fn pdf(&self, w: Vec3) -> f64 {
        self.cells.pmf(bin_of(w)) * PER_SR
    }

    /// A direction for the numbers `u` in `[0, 1)²`, with its pdf: a cell by its probability,
    /// then a uniform point of the cell (cos θ and φ uniform in it, which is uniform in solid
    /// angle).
    #[inline]
    pub fn sample(&self, u: (f64, f64)) -> (Vec3, f64) {
        // Every cell has the floor's weight, so sampling cannot fail.
        let s = self.cells.sample(u.0).expect("positive weights");
        let b = s.index;
        // The sample's position inside its cell, reused for cos θ.
        let r = (s.x * BINS as f64 - b as f64).clamp(0.0, 1.0 - f64::EPSILON);
        let (iz, ip) = (b / BINS_PHI, b % BINS_PHI);
        let z = -1.0 + 2.0 * (iz as f64 + r) / BINS_Z as f64;
        let phi = (ip as f64 + u.1) * (2.0 * std::f64::consts::PI / BINS_PHI as f64);
        let sin = (1.0 - z * z).max(0.0).sqrt();
        let w = Vec3::new(sin * phi.cos(), sin * phi.sin(), z);
        (w, self.cells.pmf(b) * PER_SR)
    }
}

/// A node of the spatial tree: an inner node splits at `split` along `axis` (children `child`
/// and `child + 1`); a leaf (`axis == LEAF`) names its histogram (`child`, or `u32::MAX`: no
/// guide there).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    axis: u8,
    split: f64,
    child: u32,
}

const LEAF: u8 = 3;
const NO_GUIDE: u32 = u32::MAX;

/// The learned guide: a k-d tree over space with a [`DirHist`] per leaf.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    nodes: Vec<Node>,
    leaves: Vec<DirHist>,
}

impl Guide {
    /// Build from training records (their order decides nothing but ties, so a fixed order
    /// gives a fixed guide). `None` without records.
    pub fn build(records: &mut [Record]) -> Option<Guide> {
        if records.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for r in records.iter() {
            lo = lo.min(r.p);
            hi = hi.max(r.p);
        }
        let mut g = Guide {
            nodes: vec![Node {
                axis: LEAF,
                split: 0.0,
                child: NO_GUIDE,
            }],
            leaves: Vec::new(),
        };
        g.build_node(0, records, lo, hi, 0);
        Some(g)
    }

    fn build_node(&mut self, at: usize, recs: &mut [Record], lo: Vec3, hi: Vec3, depth: u32) {
        let ext = hi - lo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let split = 0.5 * (lo[axis] + hi[axis]);
        if recs.len() > LEAF_RECORDS && depth < MAX_TREE_DEPTH && ext[axis] > 0.0 {
            let n_left = partition(recs, |r| r.p[axis] < split);
            if n_left > 0 && n_left < recs.len() {
                let child = self.nodes.len();
                let leaf = Node {
                    axis: LEAF,
                    split: 0.0,
                    child: NO_GUIDE,
                };
                self.nodes.push(leaf);
                self.nodes.push(leaf);
                self.nodes[at] = Node {
                    axis: axis as u8,
                    split,
                    child: child as u32,
                };
                let (left, right) = recs.split_at_mut(n_left);
                let (mut hi_l, mut lo_r) = (hi, lo);
                hi_l[axis] = split;
                lo_r[axis] = split;
                self.build_node(child, left, lo, hi_l, depth + 1);
                self.build_node(child + 1, right, lo_r, hi, depth + 1);
                return;
            }
        }
        let mut w = [0f64; BINS];
        for r in recs.iter() {
            w[r.bin as usize] += r.value as f64;
        }
        if let Some(h) = DirHist::from_weights(&w) {
            self.nodes[at].child = self.leaves.len() as u32;
            self.leaves.push(h);
        }
    }

    /// The directional distribution at `p` (`None` where the training found no light).
    #[inline]
    pub fn at(&self, p: Vec3) -> Option<&DirHist> {
        let mut n = self.nodes[0];
        while n.axis != LEAF {
            let right = p[n.axis as usize] >= n.split;
            n = self.nodes[n.child as usize + right as usize];
        }
        self.leaves.get(n.child as usize)
    }

    /// Leaves with a distribution (for reports and tests).
    pub fn leaves(&self) -> usize {
        self.leaves.len()
    }
}

/// Move the records satisfying `left` to the front (keeping no order); returns their count.
fn partition(recs: &mut [Record], left: impl Fn(&Record) -> bool) -> usize {
    let mut i = 0;
    for j in 0..recs.len() {
        if left(&recs[j]) {
            recs.swap(i, j);
            i += 1;
        }
    }
    i
}
