//! What this machine has for a new run, and how the figures are written.

use std::fmt;

pub(super) const KIB: u64 = 1024;
pub(super) const MIB: u64 = 1024 * KIB;
pub(super) const GIB: u64 = 1024 * MIB;

/// What is assumed available when `/proc/meminfo` cannot be read.
pub const ASSUMED_AVAILABLE: u64 = 16 * GIB;

/// The memory a new run can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Available {
    pub bytes: u64,
    /// Where the figure comes from: `MemAvailable`, a cgroup limit, or
    /// assumed.
    pub source: &'static str,
}

impl fmt::Display for Available {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", bytes(self.bytes), self.source)
    }
}

/// This machine's available memory: `MemAvailable` from `/proc/meminfo`,
/// or what a cgroup v2 limit leaves if that is less; [`ASSUMED_AVAILABLE`]
/// if neither can be read.
pub fn available() -> Available {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| mem_available(&t));
    let cgroup = cgroup_room(
        std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().as_deref(),
        std::fs::read_to_string("/sys/fs/cgroup/memory.current").ok().as_deref(),
    );
    match (meminfo, cgroup) {
        (Some(m), Some(c)) if c < m => Available { bytes: c, source: "cgroup memory.max" },
        (Some(m), _) => Available { bytes: m, source: "MemAvailable" },
        (None, Some(c)) => Available { bytes: c, source: "cgroup memory.max" },
        (None, None) => Available { bytes: ASSUMED_AVAILABLE, source: "assumed: /proc/meminfo unreadable" },
    }
}

/// `MemAvailable:  24004984 kB` in bytes.
pub(super) fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let mut words = line.split_whitespace();
    let value: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => value.checked_mul(KIB),
        None => Some(value),
        Some(_) => None,
    }
}

/// What a cgroup v2 limit leaves: `memory.max - memory.current`, `None`
/// without a limit (`max`) or unreadable files.
pub(super) fn cgroup_room(max: Option<&str>, current: Option<&str>) -> Option<u64> {
    let max: u64 = max?.trim().parse().ok()?;
    let current: u64 = current?.trim().parse().ok()?;
    Some(max.saturating_sub(current))
}

/// `4,000,000`.
pub fn count(v: u64) -> String {
    let digits = v.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// `31.9 GiB`, `800.0 KiB`, `512 bytes`.
pub fn bytes(v: u64) -> String {
    const UNITS: [(u64, &str); 4] = [(GIB * 1024, "TiB"), (GIB, "GiB"), (MIB, "MiB"), (KIB, "KiB")];
    for (unit, name) in UNITS {
        if v >= unit {
            // Display only: the rounding of a u64 to f64 does not matter.
            return format!("{:.1} {name}", v as f64 / unit as f64);
        }
    }
    format!("{v} bytes")
}
