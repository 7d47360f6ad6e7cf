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

pub use brume::scene::data_bytes;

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
