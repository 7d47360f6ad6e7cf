//! Heap bytes of a scene's data: its grids (density, emission and the `[volume]` data of the
//! visualisation integrators) and their majorant hierarchies, counted by the data structures
//! themselves — exact, the same on every machine. The CLI prints it in its memory report; the
//! benchmark reports it per configuration.

use super::Scene;
use crate::integrator::{Integrator, Volume};
use crate::medium::{GridEmission, Medium};

fn volume_bytes(v: &Volume) -> usize {
    v.grid.memory_bytes() + v.ranges.memory_bytes()
}

/// Heap bytes of the grids and majorant structures of the scene's media and `[volume]` (each
/// shared grid counted once per medium that names it).
pub fn data_bytes(scene: &Scene) -> usize {
    let volume = match &scene.integrator {
        Integrator::RayMarch(r) => r.volume.as_ref().map_or(0, volume_bytes),
        Integrator::Isosurface(i) => volume_bytes(&i.volume),
        Integrator::Xray(x) => volume_bytes(&x.volume),
        Integrator::Mip(m) => volume_bytes(&m.volume),
        Integrator::EmissionAbsorption(_) | Integrator::Path(_) => 0,
    };
    volume
        + scene
            .media
            .iter()
            .map(|m| match m {
                Medium::Grid(g) => {
                    let emission = match &g.emission {
                        GridEmission::Grid { grid, .. } | GridEmission::Blackbody { grid, .. } => {
                            grid.memory_bytes()
                        }
                        GridEmission::None | GridEmission::Constant(_) => 0,
                    };
                    g.density.memory_bytes() + g.ranges.memory_bytes() + emission
                }
                Medium::RgbGrid(g) => {
                    let channel = |c: &crate::medium::Channel| match c {
                        crate::medium::Channel::Grid { grid, ranges } => {
                            grid.memory_bytes() + ranges.memory_bytes()
                        }
                        crate::medium::Channel::Constant(_) => 0,
                    };
                    let emission = g.emission.as_ref().map_or(0, |e| {
                        e.grids
                            .iter()
                            .map(|grid| grid.memory_bytes())
                            .sum::<usize>()
                    });
                    g.sigma_a
                        .iter()
                        .chain(&g.sigma_s)
                        .map(channel)
                        .sum::<usize>()
                        + emission
                }
                Medium::Homogeneous(_) | Medium::HeightFog(_) | Medium::Cloud(_) => 0,
            })
            .sum::<usize>()
}
