//! A memory budget shared by every grid of a scene (and the film): each source estimates the
//! bytes it will hold from its header or topology *before* allocating, and loading fails with an
//! error naming the grid, the estimate and the budget when it does not fit — instead of an
//! out-of-memory kill.
//!
//! Parameters: `limit` (bytes). [`MemoryBudget::system_default`] is the machine's RAM
//! (`MemTotal` of `/proc/meminfo`; unlimited where that is not available), or the process's
//! limit when lower (three quarters of `ulimit -v`, a cgroup's `memory.max`), so a film or grid
//! too big for a container is refused instead of aborting the process. [`parse_size`] reads `512M`, `2G`, `1.5GiB`, `4096`
//! (binary multiples: K = 1024).

use crate::{Error, Result};

/// Fixed bytes a grid holds whatever its size (brick map minimum, hash tables, name).
pub const GRID_FIXED_BYTES: u64 = 256 << 10;
/// Bytes per stored brick besides its values: brick map slot (dense map up to 4 slots per
/// brick, or a hash entry), the sorted entry list while building, a constant's value.
pub const BRICK_OVERHEAD_BYTES: u64 = 64;
/// Bytes per leaf held by `GridBuilder` while building (a boxed 512-value f32 leaf and its hash
/// entry), on top of the finished grid.
pub const BUILDER_LEAF_BYTES: u64 = 2048 + 64;

/// Where a budget's limit came from (for messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BudgetSource {
    /// `--max-memory` or `render.max_memory`.
    Explicit,
    /// The machine's RAM.
    SystemRam,
    /// The process's limit: `ulimit -v` (less a quarter for code, stacks and allocator slack)
    /// or a cgroup (container) memory limit, when lower than the RAM.
    ProcessLimit,
    /// No limit.
    Unlimited,
}

/// The budget and what is committed against it (see the module docs).
#[derive(Clone, Debug)]
pub struct MemoryBudget {
    limit: u64,
    used: u64,
    source: BudgetSource,
}

impl MemoryBudget {
    /// An explicit limit in bytes.
    pub fn new(limit: u64) -> Self {
        MemoryBudget {
            limit,
            used: 0,
            source: BudgetSource::Explicit,
        }
    }

    /// No limit at all.
    pub fn unlimited() -> Self {
        MemoryBudget {
            limit: u64::MAX,
            used: 0,
            source: BudgetSource::Unlimited,
        }
    }

    /// The machine's RAM, or the process's limit (`ulimit -v`, cgroup memory) when lower, or
    /// unlimited when none can be read.
    pub fn system_default() -> Self {
        Self::default_from(system_memory(), process_limit())
    }

    /// [`MemoryBudget::system_default`] from the machine's RAM and the process's limit.
    pub fn default_from(ram: Option<u64>, process: Option<u64>) -> Self {
        let (limit, source) = match (ram, process) {
            (Some(r), Some(p)) if p < r => (p, BudgetSource::ProcessLimit),
            (None, Some(p)) => (p, BudgetSource::ProcessLimit),
            (Some(r), _) => (r, BudgetSource::SystemRam),
            (None, None) => return Self::unlimited(),
        };
        MemoryBudget {
            limit,
            used: 0,
            source,
        }
    }

    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// Bytes committed so far.
    pub fn used(&self) -> u64 {
        self.used
    }

    pub fn source(&self) -> BudgetSource {
        self.source
    }

    /// Bytes still available.
    pub fn remaining(&self) -> u64 {
        self.limit.saturating_sub(self.used)
    }

    /// Ok when `bytes` more fit; otherwise an error naming `what`, the estimate and the budget.
    pub fn check(&self, what: &str, bytes: u64) -> Result<()> {
        if bytes <= self.remaining() {
            return Ok(());
        }
        let (name, hint) = match self.source {
            BudgetSource::Explicit => ("the memory budget", "raise --max-memory"),
            BudgetSource::SystemRam => ("the machine's memory", "this cannot fit in RAM"),
            BudgetSource::ProcessLimit => (
                "the process's memory limit (ulimit -v or the container's)",
                "raise the limit",
            ),
            BudgetSource::Unlimited => ("the address space", "this cannot be allocated"),
        };
        let others = if self.used > 0 {
            format!(" ({} already used by other grids)", format_bytes(self.used))
        } else {
            String::new()
        };
        Err(Error::Invalid(format!(
            "{what} needs an estimated {}, more than {name} of {}{others}; {hint} \
             (or use storage = \"f16\", a smaller resolution or a smaller film)",
            format_bytes(bytes),
            format_bytes(self.limit)
        )))
    }

    /// Records `bytes` as held from now on.
    pub fn commit(&mut self, bytes: u64) {
        self.used = self.used.saturating_add(bytes);
    }
}

/// `MemTotal` from `/proc/meminfo`, in bytes.
pub fn system_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line
        .trim_start_matches("MemTotal:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kib.checked_mul(1024)
}

/// The lowest of the address-space limit (`ulimit -v`, from `/proc/self/limits`, less a quarter
/// left for code, thread stacks and allocator slack) and the cgroup memory limit
/// ([`cgroup_limit`] under `/sys/fs/cgroup`), in bytes; `None` when there is none.
pub fn process_limit() -> Option<u64> {
    let address_space = std::fs::read_to_string("/proc/self/limits")
        .ok()
        .and_then(|t| address_space_limit(&t))
        .map(|b| b / 4 * 3);
    let cgroup = cgroup_limit(
        std::path::Path::new("/sys/fs/cgroup"),
        &std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default(),
    );
    match (address_space, cgroup) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    }
}

/// The soft `Max address space` of a `/proc/self/limits` text, in bytes (`None`: unlimited).
pub fn address_space_limit(limits: &str) -> Option<u64> {
    // "Max address space   <soft>   <hard>   bytes"
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line.trim_start_matches("Max address space")
        .split_whitespace()
        .next()?
        .parse::<u64>()
        .ok()
}

/// The lowest memory limit over the cgroups that hold a process whose `/proc/self/cgroup`
/// reads `self_cgroup`, with the cgroup file systems mounted at `root`: v2 (`0::/path`)
/// `memory.max` of the cgroup and each ancestor (under `root`, or `root/unified` in hybrid
/// mode), v1 (`N:…memory…:/path`) `memory/…/memory.limit_in_bytes` likewise, and the files at
/// the mount roots (a container's own cgroup when it has a cgroup namespace). `max`, and v1's
/// "no limit" (a huge page-rounded number), are no limit; missing files are skipped.
pub fn cgroup_limit(root: &std::path::Path, self_cgroup: &str) -> Option<u64> {
    let mut files = vec![
        root.join("memory.max"),
        root.join("unified/memory.max"),
        root.join("memory/memory.limit_in_bytes"),
    ];
    for line in self_cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        let (dirs, file) = if controllers.is_empty() {
            (vec![root.to_path_buf(), root.join("unified")], "memory.max")
        } else if controllers.split(',').any(|c| c == "memory") {
            (vec![root.join("memory")], "memory.limit_in_bytes")
        } else {
            continue;
        };
        // The cgroup itself, then each ancestor (a parent's limit bounds its children).
        let mut p = Some(std::path::Path::new(path.trim().trim_start_matches('/')));
        while let Some(rel) = p {
            for d in &dirs {
                files.push(d.join(rel).join(file));
            }
            p = rel.parent();
        }
    }
    files
        .iter()
        .filter_map(|f| std::fs::read_to_string(f).ok())
        .filter_map(|t| cgroup_value(&t))
        .min()
}

/// A cgroup memory-limit file's value in bytes; `None` for `max` or v1's "no limit".
pub fn cgroup_value(text: &str) -> Option<u64> {
    text.trim().parse::<u64>().ok().filter(|&b| b < 1 << 60)
}

/// `1.50 GiB (1610612736 bytes)`.
pub fn format_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} bytes")
    } else {
        format!("{v:.2} {} ({b} bytes)", UNITS[u])
    }
}

/// Parses a size: a number of bytes with an optional binary suffix `K`, `M`, `G`, `T` (also
/// `KB`/`KiB`, …; case-insensitive). Fractions are allowed with a suffix (`1.5G`).
pub fn parse_size(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let mult: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kb" | "kib" => 1 << 10,
        "m" | "mb" | "mib" => 1 << 20,
        "g" | "gb" | "gib" => 1 << 30,
        "t" | "tb" | "tib" => 1 << 40,
        u => {
            return Err(format!(
                "`{s}`: unknown unit `{u}` (expected a number of bytes with K, M, G or T)"
            ))
        }
    };
    let bad = || format!("`{s}` is not a size (e.g. 512M, 2G, 1048576)");
    if num.is_empty() {
        return Err(bad());
    }
    let bytes = if num.contains('.') {
        let v: f64 = num.parse().map_err(|_| bad())?;
        let b = v * mult as f64;
        if !(b.is_finite() && b < u64::MAX as f64) {
            return Err(bad());
        }
        b as u64
    } else {
        num.parse::<u64>()
            .ok()
            .and_then(|v| v.checked_mul(mult))
            .ok_or_else(bad)?
    };
    if bytes == 0 {
        return Err(format!("`{s}`: the budget must be more than 0 bytes"));
    }
    Ok(bytes)
}

/// Estimated bytes of a finished grid with `leaves` leaf bricks and `consts` other stored bricks
/// (or tiles) of `storage`.
pub fn grid_bytes(leaves: u64, consts: u64, storage: super::Storage) -> u64 {
    let per = match storage {
        super::Storage::F32 => 4,
        super::Storage::F16 => 2,
    };
    leaves
        .saturating_mul(512 * per)
        .saturating_add(
            leaves
                .saturating_add(consts)
                .saturating_mul(BRICK_OVERHEAD_BYTES),
        )
        .saturating_add(GRID_FIXED_BYTES)
}

/// Number of 8³ bricks covering a dense box of `dims` voxels.
pub fn brick_count(dims: [usize; 3]) -> u64 {
    dims.iter()
        .fold(1u64, |a, &d| a.saturating_mul(d.div_ceil(8) as u64))
}

/// Estimated bytes of the film and the output buffers of a `width × height` render (with AOVs:
/// their sums and layers too).
pub fn film_bytes(width: u32, height: u32, aovs: bool) -> u64 {
    let n = width as u64 * height as u64;
    let sums = (std::mem::size_of::<crate::film::PixelSum>()
        + std::mem::size_of::<crate::film::ExactPixel>()) as u64;
    // Output: RGBA f32, three error planes and the EXR encoder's copy of them.
    let out = 2 * (16 + 12);
    let aov = if aovs {
        std::mem::size_of::<crate::film::AovSum>() as u64 + 2 * 28 + 56
    } else {
        0
    };
    n.saturating_mul(sums + out + aov)
}

/// Estimated bytes of a checkpoint of a `width × height` film (its serialised sums and batch
/// sums, held while it is written or read).
pub fn checkpoint_bytes(width: u32, height: u32) -> u64 {
    let n = width as u64 * height as u64;
    let sums = std::mem::size_of::<crate::film::PixelSum>() as u64 + 8 * 12;
    n.saturating_mul(sums).saturating_add(4096)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("2G"), Ok(2 << 30));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("64 kb"), Ok(64 << 10));
        for bad in ["", "G", "12Q", "-1", "0", "1e3", "99999999999999999999"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_address_space_limit_is_read_from_proc_limits() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units\n\
                      Max stack size            8388608              unlimited            bytes\n\
                      Max address space         1073741824           unlimited            bytes\n";
        assert_eq!(address_space_limit(limits), Some(1 << 30));
        let unlimited = limits.replace("1073741824  ", "unlimited   ");
        assert_eq!(address_space_limit(&unlimited), None);
        assert_eq!(address_space_limit(""), None);
    }

    #[test]
    fn cgroup_limits_are_found_along_the_process_cgroup_and_its_ancestors() {
        let root = std::env::temp_dir().join(format!("brume-cgroup-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let write = |rel: &str, text: &str| {
            let f = root.join(rel);
            std::fs::create_dir_all(f.parent().unwrap()).unwrap();
            std::fs::write(f, text).unwrap();
        };
        assert_eq!(cgroup_value("max\n"), None);
        assert_eq!(cgroup_value("9223372036854771712\n"), None);
        assert_eq!(cgroup_value("536870912\n"), Some(512 << 20));
        assert_eq!(cgroup_value("garbage"), None);
        // Nothing mounted: no limit.
        assert_eq!(cgroup_limit(&root, "0::/a/b\n"), None);
        // v2: the cgroup says `max`, its parent 2 GiB, the grandparent 4 GiB: the parent's.
        write("user.slice/memory.max", "4294967296\n");
        write("user.slice/app.slice/memory.max", "2147483648\n");
        write("user.slice/app.slice/job/memory.max", "max\n");
        let v2 = "0::/user.slice/app.slice/job\n";
        assert_eq!(cgroup_limit(&root, v2), Some(2 << 30));
        // A limit on the process's own cgroup below its ancestors' wins.
        write("user.slice/app.slice/job/memory.max", "1073741824\n");
        assert_eq!(cgroup_limit(&root, v2), Some(1 << 30));
        // Another cgroup's limit does not apply.
        assert_eq!(cgroup_limit(&root, "0::/other\n"), None);
        // v1: the memory controller's hierarchy ("no limit" at its root); other controllers'
        // lines are ignored.
        write("memory/memory.limit_in_bytes", "9223372036854771712\n");
        write("memory/api/c3/memory.limit_in_bytes", "805306368\n");
        write("cpu/api/c3/memory.limit_in_bytes", "1024\n");
        let v1 = "5:cpu,cpuacct:/api/c3\n4:memory:/api/c3\n0::/\n";
        assert_eq!(cgroup_limit(&root, v1), Some(768 << 20));
        // A container with its own cgroup namespace sees its cgroup at the mount root.
        write("memory.max", "268435456\n");
        assert_eq!(cgroup_limit(&root, "0::/\n"), Some(256 << 20));
        std::fs::remove_dir_all(&root).unwrap();
        // The default budget takes the process limit when it is below the RAM.
        let b = MemoryBudget::default_from(Some(16 << 30), Some(256 << 20));
        assert_eq!(
            (b.limit(), b.source()),
            (256 << 20, BudgetSource::ProcessLimit)
        );
        let b = MemoryBudget::default_from(Some(16 << 30), Some(32 << 30));
        assert_eq!((b.limit(), b.source()), (16 << 30, BudgetSource::SystemRam));
        let b = MemoryBudget::default_from(None, None);
        assert_eq!(b.source(), BudgetSource::Unlimited);
    }
}
