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
//!   [`DEFAULT_MAX_OUTPUT_BYTES`] unless `--max-output-gb` raises it (or
//!   `time.record_interval` decimates). `shoal check` prints the estimate.

/// Peak memory per follower (bytes): measured 2.1 kB for law B on a
/// 10⁵-vehicle ring (209 MB peak resident), doubled for denser graphs,
/// vessels and the switching laws' neighbour structures.
pub const BYTES_PER_FOLLOWER: u64 = 4096;

/// Average size of one `timeseries.csv` field with its separator (bytes):
/// measured 16 B on the paper's figures (shortest round-trip decimals).
pub const BYTES_PER_CSV_FIELD: u64 = 17;

/// `timeseries.csv` larger than this (bytes) is refused unless the user
/// raises the limit: 2 GB, about 25 s of writing at the measured 80 MB/s.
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
