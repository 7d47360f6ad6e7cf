//! brume — a physically based renderer for participating media.
//!
//! Data flows one way: scene file → [`scene::desc`] (serde) → validated, built [`scene::Scene`]
//! (grids loaded once, majorants derived once) → [`integrator`] per pixel sample → [`film::Film`]
//! → EXR / PNG. See `ARCHITECTURE.md` for invariants and conventions.
//!
//! Conventions used everywhere:
//! - World space is right-handed, y is up, lengths are in scene units (metres by convention).
//! - Geometry and transport use `f64` ([`math::Vec3`]); stored voxel data is `f32` (or `f16`).
//! - Colours are linear sRGB / Rec.709 primaries ([`math::Rgb`]).
//! - Directions: `wo` points *away* from a scattering point towards where the light goes (towards
//!   the camera along the path); `wi` points away from the point towards where light comes from.
//!   Both are unit vectors. A ray travelling along `d` has `wo = -d` at the next vertex.
#![forbid(unsafe_code)]

pub mod camera;
pub mod error;
pub mod farm;
pub mod film;
pub mod grid;
pub mod guide;
pub mod hash;
pub mod input;
pub mod integrator;
pub mod light;
pub mod majorant;
pub mod math;
pub mod medium;
pub mod param;
pub mod pbrt;
pub mod phase;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod shape;
pub mod spectrum;
pub mod stats;
pub mod surface;
pub mod tracking;
pub mod transfer;
pub mod vdb;

pub use error::{Error, Result};
