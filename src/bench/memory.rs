//! Memory measures for the benchmark report.
//!
//! Two numbers, because they answer different questions:
//! - [`data_bytes`]: the heap bytes of the scene's grids (density, emission and the `[volume]`
//!   data of the visualisation integrators) and of their majorant hierarchies, counted by the data structures themselves — exact, the same on every
//!   machine, per configuration;
//! - [`peak_rss_kib`]: the process's peak resident set (`VmHWM` in `/proc/self/status`, Linux
//!   only; `None` elsewhere). It never goes down, so a configuration's own peak is only seen
//!   when it runs in a fresh process: the scaling study runs each of its configurations in a
//!   child process (`brume bench-child`) for that reason.

use crate::integrator::{Integrator, Volume};
use crate::medium::{GridEmission, Medium};
use crate::scene::Scene;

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

/// The process's peak resident set size in KiB, where the OS reports it.
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm(&status)
}

/// The `VmHWM:` line of a `/proc/PID/status` text, in KiB.
pub fn parse_vm_hwm(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.trim_start_matches("VmHWM:")
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_vm_hwm() {
        let s = "Name:\tbrume\nVmPeak:\t  9000 kB\nVmHWM:\t  1234 kB\nVmRSS:\t 1000 kB\n";
        assert_eq!(parse_vm_hwm(s), Some(1234));
        assert_eq!(parse_vm_hwm("Name: x\n"), None);
    }
}
