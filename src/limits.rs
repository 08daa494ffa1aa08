//! Size limits, checked before anything is allocated or written: a
//! scenario whose fleet cannot fit in this machine's memory, or whose
//! `timeseries.csv` would exceed the output limit, is refused as bad input
//! (exit 2) with the numbers, instead of aborting on a failed allocation or
//! filling the disk.
//!
//! * Fleet: about [`BYTES_PER_FOLLOWER`] of memory per follower at the
//!   peak (scenario, graph, spectra, engine); refused when the estimate is
//!   above the machine's physical memory (`MemTotal` in `/proc/meminfo`;
//!   no check where that cannot be read).
//! * Output: `timeseries.csv` holds one row per recorded instant and agent
//!   (leader included), about [`BYTES_PER_CSV_FIELD`] bytes per field;
//!   `shoal run` refuses an estimate above
//!   [`DEFAULT_MAX_OUTPUT_BYTES`](crate::DEFAULT_MAX_OUTPUT_BYTES) unless `--max-output-gb` raises it (or
//!   `time.record_interval` decimates). `shoal check` prints the estimate.
//! * Wall time: `shoal run` refuses a run its own first
//!   [`PILOT`](crate::PILOT) of loop time says will take longer than
//!   [`DEFAULT_MAX_WALL_S`](crate::DEFAULT_MAX_WALL_S) unless `--max-hours` raises it; `shoal check`
//!   runs that pilot alone and prints the estimate.

/// A run estimated to take longer than this (s) is refused unless the user
/// raises the limit: 1 h. Every bundled scenario takes under a minute; an
/// hour is far more often a mistyped `time.duration` or `time.dt` than a
/// run someone meant, and a run that is meant asks for it in one flag.
pub const DEFAULT_MAX_WALL_S: f64 = 3600.0;

/// Peak memory per follower (bytes): measured 2.1 kB for law B on a
/// 10⁵-vehicle ring (209 MB peak resident), doubled for denser graphs,
/// vessels and the switching laws' neighbour structures.
pub const BYTES_PER_FOLLOWER: u64 = 4096;

/// Average size of one `timeseries.csv` field with its separator (bytes):
/// measured 16 B on the paper's figures (shortest round-trip decimals).
pub const BYTES_PER_CSV_FIELD: u64 = 17;

/// Rate `timeseries.csv` is written at (bytes/s): measured 80 MB/s on this
/// project's 2-core machine (formatting included), for the estimates.
pub const WRITE_BYTES_PER_S: f64 = 80e6;

/// `timeseries.csv` larger than this (bytes) is refused unless the user
/// raises the limit: 2 GB, about 25 s of writing at [`WRITE_BYTES_PER_S`](crate::WRITE_BYTES_PER_S).
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 2_000_000_000;

/// What `timeseries.csv` will hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputEstimate {
    /// Rows (recorded instants × agents, leader included).
    pub rows: f64,
    /// Bytes, estimated.
    pub bytes: f64,
}

/// The size of `timeseries.csv` for `n` followers in `p` coordinates,
/// recorded every `record_interval` seconds over `duration` (the first
/// and the last instant included).
pub fn timeseries(n: usize, p: usize, duration: f64, record_interval: f64) -> OutputEstimate {
    let frames = (duration / record_interval).floor() + 2.0;
    let fields = if p == 2 { 12.0 } else { 20.0 };
    let rows = frames * (n as f64 + 1.0);
    OutputEstimate {
        rows,
        bytes: rows * fields * BYTES_PER_CSV_FIELD as f64,
    }
}

/// Loop time a run is timed over before its wall time is estimated: 0.3 s,
/// three of the engine's chunks (enough for the chunk size to settle) and
/// short enough to add nothing a person notices to `shoal check`.
pub const PILOT: std::time::Duration = std::time::Duration::from_millis(300);

/// What a pilot measured, and the whole loop's estimate from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopEstimate {
    /// Steps taken when it was made (all of them when the run ended inside
    /// the pilot).
    pub steps: u64,
    /// Steps of the whole run.
    pub total: u64,
    /// Wall time those steps took (s).
    pub elapsed_s: f64,
    /// The whole loop's estimated wall time (s).
    pub loop_s: f64,
}

impl LoopEstimate {
    pub(crate) fn of(steps: u64, total: u64, elapsed_s: f64) -> Self {
        Self {
            steps,
            total,
            elapsed_s,
            loop_s: elapsed_s * total as f64 / steps.max(1) as f64,
        }
    }
}

/// `shoal check`'s estimate of a run's wall time ([`crate::estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEstimate {
    /// Building the engine and the fleet (s), measured.
    pub setup_s: f64,
    /// The pilot, and the loop's estimate from it.
    pub pilot: LoopEstimate,
    /// Simulated time the pilot reached (s).
    pub reached_t: f64,
    /// Whether the run diverged inside the pilot (the estimate is then the
    /// time to the divergence, not to the end).
    pub diverged: bool,
    /// Writing `timeseries.csv` (s): its estimated size at
    /// [`WRITE_BYTES_PER_S`](crate::WRITE_BYTES_PER_S).
    pub write_s: f64,
    /// `setup_s + pilot.loop_s + write_s` (s); the theorem check and the
    /// plots come on top.
    pub total_s: f64,
}

/// A wall time for people: seconds below two minutes, then minutes, then
/// hours (three significant figures).
pub fn duration_text(s: f64) -> String {
    let three = |v: f64| {
        let d = if v > 0.0 {
            (2 - v.log10().floor() as i32).clamp(0, 6) as usize
        } else {
            0
        };
        format!("{v:.d$}")
    };
    if s < 120.0 {
        format!("{} s", three(s))
    } else if s < 7200.0 {
        format!("{} min", three(s / 60.0))
    } else {
        format!("{} h", three(s / 3600.0))
    }
}

/// Physical memory of this machine (bytes), if known.
pub fn memory_total() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Whether a fleet of `n` followers fits in `memory` bytes (the reason if
/// not).
pub fn fleet_fits(n: usize, memory: Option<u64>) -> Result<(), String> {
    let need = n as f64 * BYTES_PER_FOLLOWER as f64;
    match memory {
        Some(m) if need > m as f64 => Err(format!(
            "{n} followers need about {} of memory ({} per follower); this machine has {}",
            bytes(need),
            bytes(BYTES_PER_FOLLOWER as f64),
            bytes(m as f64)
        )),
        _ => Ok(()),
    }
}

/// A count: whole below 10⁹, in scientific notation above.
pub fn count(c: f64) -> String {
    if c < 1e9 {
        format!("{c:.0}")
    } else {
        format!("{c:.2e}")
    }
}

/// `bytes` in B, kB, MB, GB or TB (decimal units, 3 significant figures).
pub fn bytes(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    // Three significant figures, trailing zeros dropped.
    let decimals = (2 - v.max(1.0).log10().floor() as i32).clamp(0, 2) as usize;
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    format!("{s} {}", units[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_counts_rows_of_every_agent_and_instant() {
        // fig5: 300 s recorded every 0.3 s (1001 instants, +1 margin), 5
        // followers and the leader; measured 6006 rows and 1.13 MB.
        let e = timeseries(5, 2, 300.0, 0.3);
        assert_eq!(e.rows, 1002.0 * 6.0);
        assert!(e.bytes > 1.13e6 && e.bytes < 1.5e6, "{}", e.bytes);
        // duration = 1e9 at dt: beyond the default limit by far.
        assert!(timeseries(5, 2, 1e9, 0.3).bytes > 1e3 * DEFAULT_MAX_OUTPUT_BYTES as f64);
    }

    #[test]
    fn a_fleet_beyond_memory_is_refused_with_the_numbers() {
        let gib24 = 24 * (1 << 30);
        assert!(fleet_fits(1_000_000, Some(gib24)).is_ok());
        let e = fleet_fits(100_000_000, Some(gib24)).unwrap_err();
        assert!(
            e.contains("410 GB") && e.contains("25.8 GB") && e.contains("4.1 kB"),
            "{e}"
        );
        assert!(fleet_fits(100_000_000, None).is_ok());
    }

    #[test]
    fn sizes_read_in_decimal_units() {
        assert_eq!(bytes(512.0), "512 B");
        assert_eq!(bytes(2e9), "2 GB");
        assert_eq!(bytes(1.134e6), "1.13 MB");
    }
}
