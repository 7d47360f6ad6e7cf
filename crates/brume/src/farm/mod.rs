//! Rendering on a farm: a frame's samples split into parts rendered anywhere
//! (`brume render --samples A..B --part`), merged bit-identically ([`merge`]), and plans that
//! run the parts and merges on Slurm or any other manager ([`plan`]).
//!
//! Why merges are exact: a sample is a pure function of (scene, seed, pixel, sample index, the
//! strata layout `spp`), and the film's sums are fixed-point integers ([`crate::film::exact`]),
//! so parts covering `[0, N)` add up to the very integers one machine rendering `N` samples
//! holds — whatever the split and the order of the parts.

pub mod merge;
pub mod plan;
