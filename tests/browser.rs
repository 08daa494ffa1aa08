//! The replay in a real browser: headless Chromium (Debian's `chromium`)
//! opens `replay.html` for `remus/survey`, `paper/fig5` and the
//! 1000-vehicle swarm; the page's self-test (`#selftest`, in
//! src/replay/web/replay.js) moves the slider and times frames.
//!
//! Needs Chromium, so it is ignored by `cargo test`; `tests/browser/run.sh`
//! (called by `.ci/run`) installs it when missing and runs these with
//! `--ignored`. `SHOAL_CHROMIUM` names another binary.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Longest a browser may take for one page.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(120);

/// A sanity bound on one frame's drawing (ms). The target, 50 ms for the
/// 1000-vehicle swarm, is reported, not asserted (timed assertions fail
/// on loaded machines); docs/performance.md has the measurements.
const SANE_FRAME_MS: f64 = 1000.0;

fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("SHOAL_CHROMIUM") {
        return p.into();
    }
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        let found = std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join(name))
                .find(|p| p.is_file())
        });
        if let Some(p) = found {
            return p;
        }
    }
    panic!("no Chromium: install Debian's `chromium` (tests/browser/run.sh does) or set SHOAL_CHROMIUM");
}

/// Runs the browser headless on `url` with `args`, its profile in
/// `profile`, killed if it overruns.
fn browse(profile: &Path, args: &[&str], url: &str) -> Output {
    let mut child = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--window-size=1280,900",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting chromium");
    let start = Instant::now();
    // Drain the pipes while waiting (a page dump is megabytes).
    let out = std::thread::scope(|s| {
        let stdout = child.stdout.take().unwrap();
        let stderr = child.stderr.take().unwrap();
        let read = |mut r: Box<dyn std::io::Read + Send>| {
            s.spawn(move || {
                let mut v = Vec::new();
                let _ = r.read_to_end(&mut v);
                v
            })
        };
        let (o, e) = (read(Box::new(stdout)), read(Box::new(stderr)));
        let status = loop {
            if let Some(st) = child.try_wait().unwrap() {
                break st;
            }
            if start.elapsed() > BROWSER_TIMEOUT {
                let _ = child.kill();
                break child.wait().unwrap();
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        Output {
            status,
            stdout: o.join().unwrap(),
            stderr: e.join().unwrap(),
        }
    });
    assert!(
        start.elapsed() <= BROWSER_TIMEOUT,
        "chromium overran {BROWSER_TIMEOUT:?} on {url}"
    );
    out
}

/// The console messages of a browser's log, bar Chromium's advice on
/// canvas read-backs (the self-test reads pixels on purpose).
fn console_messages(stderr: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter(|l| l.contains("CONSOLE"))
        .filter(|l| !l.contains("willReadFrequently"))
        .map(String::from)
        .collect()
}

/// The number of frames the page embeds.
fn embedded_frames(page: &Path) -> u64 {
    let d = replay_data(&std::fs::read_to_string(page).unwrap());
    d["frames"]["count"].as_u64().unwrap()
}

/// The fraction of a PNG's pixels that are not the page's white.
fn ink(png_path: &Path) -> f64 {
    let decoder = png::Decoder::new(std::fs::File::open(png_path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let total = px.len() / channels;
    let inked = px
        .chunks_exact(channels)
        .filter(|p| p[..3].iter().any(|&c| c < 245))
        .count();
    inked as f64 / total as f64
}

fn replay_in_browser(scenario: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (o, _) = run_into(scenario, dir.path(), &["--html", "--no-plots"]);
    assert!(o.status.success(), "{scenario}: {}", text(&o));
    let out = out_dir(dir.path(), scenario);
    let page = out.join("replay.html");
    let url = format!("file://{}", page.display());
    let profile = dir.path().join("profile");

    // The self-test: frames held, the slider changes the drawing, timing.
    let o = browse(&profile, &["--dump-dom"], &format!("{url}#selftest"));
    let dom = String::from_utf8_lossy(&o.stdout);
    let open = r#"<pre id="selftest">"#;
    let start = dom.find(open).unwrap_or_else(|| {
        panic!(
            "{scenario}: no self-test result; log:\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    }) + open.len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let r: Value = serde_json::from_str(&dom[start..end]).unwrap();
    assert_eq!(
        r["errors"],
        serde_json::json!([]),
        "{scenario}: page errors"
    );
    let console = console_messages(&o.stderr);
    assert!(console.is_empty(), "{scenario}: console: {console:#?}");
    assert_eq!(
        r["frames"].as_u64(),
        Some(embedded_frames(&page)),
        "{scenario}"
    );
    assert!(r["frames"].as_u64().unwrap() >= 2);
    assert_eq!(r["frame_after_slider"], r["frames"].as_u64().unwrap() - 1);
    let changed = r["changed_fraction"].as_f64().unwrap();
    assert!(
        changed > 1e-3,
        "{scenario}: the slider changed {changed} of the pixels"
    );
    let inked = r["ink_fraction"].as_f64().unwrap();
    assert!(inked > 0.01, "{scenario}: canvas {inked} inked");
    let ms = r["draw_ms_median"].as_f64().unwrap();
    eprintln!(
        "{scenario}: {} frames of {} agents; a frame drawn in {ms:.1} ms (median of 15, max {:.1} ms) on a {} x {} canvas",
        r["frames"], r["agents"], r["draw_ms_max"].as_f64().unwrap(), r["canvas"][0], r["canvas"][1]
    );
    assert!(ms < SANE_FRAME_MS, "{scenario}: {ms} ms per frame");

    // A real screenshot, half-way through: not blank.
    let shot = dir.path().join("shot.png");
    let half = r["frames"].as_u64().unwrap() / 2;
    let o = browse(
        &profile,
        &[&format!("--screenshot={}", shot.display())],
        &format!("{url}#frame={half}"),
    );
    assert!(
        shot.is_file(),
        "{scenario}: no screenshot; log:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let inked = ink(&shot);
    assert!(inked > 0.02, "{scenario}: screenshot {inked} inked");
    let console = console_messages(&o.stderr);
    assert!(console.is_empty(), "{scenario}: console: {console:#?}");
}

#[test]
#[ignore = "needs Chromium: tests/browser/run.sh"]
fn remus_survey_replays_in_a_browser() {
    replay_in_browser("remus/survey");
}

#[test]
#[ignore = "needs Chromium: tests/browser/run.sh"]
fn fig5_replays_in_a_browser() {
    replay_in_browser("paper/fig5");
}

#[test]
#[ignore = "needs Chromium: tests/browser/run.sh"]
fn a_1000_vehicle_swarm_replays_in_a_browser() {
    replay_in_browser("swarm/law-s-1000");
}
