//! Limits checked before the work starts: the machine's memory, the thread
//! count, the number of steps a run may take.
//!
//! A problem too big for the machine is refused with its size, the bytes it
//! would need and what to change, before anything is allocated; a value whose
//! only effect can be an endless run is refused with its range.

use thiserror::Error;

/// A problem that does not fit the machine.
#[derive(Debug, Error, Clone, PartialEq)]
#[error(
    "{what} would need about {needed} of memory, more than this machine's {available}; {advice}",
    needed = bytes_text(*.bytes),
    available = bytes_text(*.available)
)]
pub struct TooLarge {
    /// What was to be allocated, e.g. "4.2e12 particles".
    pub what: String,
    /// The bytes it would need.
    pub bytes: u64,
    /// The machine's memory.
    pub available: u64,
    /// The key or flag to change.
    pub advice: String,
}

/// Bytes as text in binary units, e.g. `24.0 GiB`.
pub fn bytes_text(bytes: u64) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} bytes") } else { format!("{value:.1} {}", UNITS[unit]) }
}

/// The memory this process may use: the machine's physical memory, or the
/// control group's limit if lower (read from `/proc/meminfo` and
/// `/sys/fs/cgroup/memory.max`); `None` where neither can be read.
pub fn machine_memory() -> Option<u64> {
    static MEMORY: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *MEMORY.get_or_init(|| {
        let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            kib.checked_mul(1024)
        });
        let group =
            std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().and_then(|t| t.trim().parse::<u64>().ok());
        match (total, group) {
            (Some(t), Some(g)) => Some(t.min(g)),
            (t, g) => t.or(g),
        }
    })
}

/// Refuses `bytes` for `what` if they exceed the machine's memory.
pub fn check_memory(what: impl Into<String>, bytes: u64, advice: impl Into<String>) -> Result<(), TooLarge> {
    check_memory_against(what, bytes, advice, machine_memory())
}

/// [`check_memory`] against a given amount of memory (`None`: unknown, accept).
pub fn check_memory_against(
    what: impl Into<String>,
    bytes: u64,
    advice: impl Into<String>,
    available: Option<u64>,
) -> Result<(), TooLarge> {
    match available {
        Some(available) if bytes > available => {
            Err(TooLarge { what: what.into(), bytes, available, advice: advice.into() })
        }
        _ => Ok(()),
    }
}

/// The number of cores, as the operating system reports them (at least 1).
pub fn cores() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// The most worker threads accepted: eight per core.
pub fn max_threads() -> usize {
    8 * cores()
}

/// The fewest steps a run may be allowed to need is not limited, the most is:
/// a time step below `end_time / MAX_STEPS` is refused (`integrator.max_dt`)
/// or stops the run (a step that collapsed).
pub const MAX_STEPS: f64 = 1e9;

/// The most frames a run may write.
pub const MAX_FRAMES: f64 = 1e6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_well_and_the_limit_refuses() {
        assert_eq!(bytes_text(512), "512 bytes");
        assert_eq!(bytes_text(3 * 1024 * 1024 * 1024), "3.0 GiB");
        assert_eq!(bytes_text(u64::MAX), "16.0 EiB");
        let err = check_memory_against("10 particles", 2048, "raise `particles.spacing`", Some(1024)).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("10 particles") && text.contains("2.0 KiB") && text.contains("1.0 KiB"), "{text}");
        assert!(text.contains("particles.spacing"), "{text}");
        assert!(check_memory_against("x", 10, "", Some(1024)).is_ok());
        assert!(check_memory_against("x", u64::MAX, "", None).is_ok());
    }

    #[test]
    fn this_machine_is_read() {
        let memory = machine_memory();
        if cfg!(target_os = "linux") {
            let m = memory.expect("Linux has /proc/meminfo");
            assert!(m > 1 << 26, "{m} bytes");
        }
        assert!(max_threads() >= 8 && cores() >= 1);
    }
}
