//! End-to-end tests of interrupts: SIGINT (Ctrl-C) and SIGTERM sent to a
//! real `shoal run` child process stop it, exit 130, and leave what it
//! recorded in `DIR.incomplete/` with a summary marked interrupted.
#![cfg(unix)]

mod common;

use common::*;
use std::path::Path;
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

/// `paper/fig5` for ten million seconds (10⁹ steps: hours), recorded
/// sparsely (every 30 s) so that the output-size check lets it start.
const LONG: &[&str] = &[
    "run",
    "paper/fig5",
    "--no-plots",
    "--quiet",
    "--set",
    "time.duration=1e7",
    "--set",
    "time.record_interval=30",
];

/// Starts `shoal run … --out DIR` through `sh` with `prefix` run first
/// (e.g. `trap '' INT`, as a shell does for a background job).
fn start(out: &Path, prefix: &str) -> Child {
    let mut args: Vec<&str> = LONG.to_vec();
    args.extend(["--out", out.to_str().unwrap()]);
    Command::new("sh")
        .arg("-c")
        .arg(format!("{prefix} exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_shoal"))
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .spawn()
        .unwrap()
}

/// Waits until the run is simulating (its time series has rows), then a
/// little longer.
fn wait_until_running(staging: &Path) {
    let csv = staging.join("timeseries.csv");
    let start = Instant::now();
    while std::fs::metadata(&csv).map_or(0, |m| m.len()) < 2000 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// The child's exit, or a failure (after killing it) if it outlives
/// `limit` — generous: a loaded machine is not what is tested here.
fn wait(child: &mut Child, limit: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("still running {limit:?} after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// What an interrupted run leaves: no `DIR`, and in `DIR.incomplete/` a
/// summary saying interrupted at the time reached, with the time series up
/// to that time.
fn assert_kept_partial(out: &Path, staging: &Path) {
    assert!(
        !out.exists(),
        "an interrupted run is not passed off as complete"
    );
    let j = json(&staging.join("summary.json"));
    assert_eq!(j["outcome"]["status"], "interrupted", "{j}");
    assert_eq!(j["complete"], false);
    let t_end = j["t_end"].as_f64().unwrap();
    assert!(t_end > 30.0 && t_end < 1e7, "{t_end}");
    assert_eq!(j["outcome"]["t"].as_f64(), Some(t_end));
    // The steps are the time reached at dt = 0.01 s.
    let steps = j["steps"].as_f64().unwrap();
    assert!(
        (steps * 0.01 - t_end).abs() < 1e-6 * t_end,
        "{steps} vs {t_end}"
    );
    let csv = std::fs::read_to_string(staging.join("timeseries.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        last_t <= t_end && last_t > t_end - 30.0 - 1e-9,
        "{last_t} vs {t_end}"
    );
    // Every record is whole: as many fields as the header.
    let width = csv.lines().next().unwrap().split(',').count();
    assert!(csv.lines().all(|l| l.split(',').count() == width));
}

#[test]
fn sigint_stops_a_run_and_keeps_what_it_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let staging = tmp.path().join("r.incomplete");
    // SIGINT ignored on entry, as for a background job of a
    // non-interactive shell: the handler must take it anyway.
    let mut child = start(&out, "trap '' INT;");
    wait_until_running(&staging);
    signal(&child, "-INT");
    let status = wait(&mut child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_kept_partial(&out, &staging);
}

#[test]
fn sigterm_stops_a_run_as_sigint_does() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let staging = tmp.path().join("r.incomplete");
    let mut child = start(&out, "");
    wait_until_running(&staging);
    signal(&child, "-TERM");
    let status = wait(&mut child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert_kept_partial(&out, &staging);
}

#[test]
fn a_second_signal_exits_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let staging = tmp.path().join("r.incomplete");
    let mut child = start(&out, "");
    wait_until_running(&staging);
    signal(&child, "-INT");
    signal(&child, "-INT");
    let status = wait(&mut child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert!(!out.exists());
}

#[test]
fn sigint_stops_check_of_a_million_vehicle_swarm() {
    // The analysis of law S at 10⁶ followers takes seconds (12 s on the
    // reference machine); there is nothing to keep, so it exits at once.
    let mut child = Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args(["check", "bench/law-s-radius-1000000"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "check ended too soon to test"
    );
    signal(&child, "-INT");
    let status = wait(&mut child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{status:?}");
}
