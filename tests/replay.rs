//! End-to-end tests of `replay.html` (`shoal run --html`, `shoal view`):
//! the data the page embeds is the run's time series after the documented
//! decimation (src/replay/mod.rs), and the page is self-contained.

mod common;

use base64::Engine as _;
use common::*;
use serde_json::Value;
use std::path::Path;

/// The page's frames: `[frame][agent][field]` flattened, as f32.
fn frames(d: &Value) -> Vec<f32> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(d["frames"]["data"].as_str().unwrap())
        .unwrap();
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// `timeseries.csv` as `(header, rows)`.
fn table(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Checks the page of the run in `dir` against its time series: frames at
/// every stride-th record and the last, positions, errors and angles equal
/// (as f32), and the error envelope holding every record's value.
fn check_against_series(dir: &Path, stride: usize, attitude: &str) {
    let page = std::fs::read_to_string(dir.join("replay.html")).unwrap();
    let d = replay_data(&page);
    let (header, rows) = table(dir);
    let col = |n: &str| header.iter().position(|h| h == n);
    let agents = d["agents"].as_u64().unwrap() as usize;
    assert_eq!(agents, d["n_followers"].as_u64().unwrap() as usize + 1);
    let records = rows.len() / agents;
    assert_eq!(d["records"].as_u64().unwrap() as usize, records);
    let mut want: Vec<usize> = (0..records).step_by(stride).collect();
    if *want.last().unwrap() != records - 1 {
        want.push(records - 1);
    }
    let n = d["frames"]["count"].as_u64().unwrap() as usize;
    assert_eq!(n, want.len(), "frame count");
    assert_eq!(d["attitude"], attitude);
    let v = frames(&d);
    let fields = d["frames"]["fields"].as_array().unwrap().len();
    assert_eq!(v.len(), n * agents * fields);
    let t: Vec<f64> = d["frames"]["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let names = ["x", "y", "z", "ex", "ey", "ez"];
    for (f, &k) in want.iter().enumerate() {
        assert_eq!(t[f], rows[k * agents][0], "time of frame {f}");
        for a in 0..agents {
            let row = &rows[k * agents + a];
            let got = &v[(f * agents + a) * fields..][..fields];
            for (i, name) in names.iter().enumerate() {
                let expect = col(name).map_or(0.0, |c| row[c]) as f32;
                assert_eq!(got[i], expect, "{name} of agent {a} at frame {f}");
            }
            if let Some(c) = col("psi") {
                assert_eq!(got[8], row[c] as f32, "psi of agent {a} at frame {f}");
            }
            if let (Some(phi), Some(theta)) = (col("phi"), col("theta")) {
                assert_eq!(got[6], row[phi] as f32, "phi of agent {a} at frame {f}");
                assert_eq!(got[7], row[theta] as f32, "theta of agent {a} at frame {f}");
            }
        }
    }
    // The error band: every record's worst follower error lies in its
    // bucket, and the band's extremes are the series' own.
    let (ex, ey, ez) = (col("ex").unwrap(), col("ey").unwrap(), col("ez"));
    let worst: Vec<f64> = (0..records)
        .map(|k| {
            (1..agents)
                .map(|a| {
                    let r = &rows[k * agents + a];
                    (r[ex] * r[ex] + r[ey] * r[ey] + ez.map_or(0.0, |c| r[c] * r[c])).sqrt()
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let num = |k: &str| -> Vec<f64> {
        d["error"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (hi, lo) = (num("hi"), num("lo"));
    let top = worst.iter().cloned().fold(0.0, f64::max);
    let band_top = hi.iter().cloned().fold(0.0, f64::max);
    assert_eq!(band_top, top, "the band keeps the largest error");
    let bottom = worst.iter().cloned().fold(f64::INFINITY, f64::min);
    let band_bottom = lo.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(band_bottom, bottom, "and the smallest");
    assert!(hi.len() <= 2000);
}

#[test]
fn a_planar_replay_embeds_the_time_series() {
    let dir = tempfile::tempdir().unwrap();
    let (o, _) = run_into("paper/fig5", dir.path(), &["--html", "--no-plots"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = out_dir(dir.path(), "paper/fig5");
    check_against_series(&out, 1, "course");
    let page = std::fs::read_to_string(out.join("replay.html")).unwrap();
    // Self-contained: nothing to fetch.
    for needle in ["http://", "https://", "<script src", "<link "] {
        assert!(!page.contains(needle), "{needle}");
    }
    assert!(page.len() < 4_000_000, "{} bytes", page.len());
}

#[test]
fn frames_are_decimated_by_a_whole_stride_keeping_the_last() {
    // 1001 agents × 101 records × 9 numbers is over the 750 000 budget:
    // every second record, 0, 2, …, 100.
    let dir = tempfile::tempdir().unwrap();
    let ring = "bench/law-b-ring-1000";
    let (o, _) = run_into(
        ring,
        dir.path(),
        &[
            "--html",
            "--no-plots",
            "--set",
            "time.duration=100",
            "--set",
            "time.record_interval=1",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = out_dir(dir.path(), ring);
    check_against_series(&out, 2, "course");
    // At the frame budget the page stays under the size README.md gives.
    let page = std::fs::metadata(out.join("replay.html")).unwrap().len();
    assert!((2_000_000..4_000_000).contains(&page), "{page} bytes");
    docs_state(
        "README.md",
        "at most 750 000 numbers of frames, under 4 MB whatever the run",
    );
}

#[test]
fn a_vessel_replay_carries_its_heading_and_view_rewrites_it() {
    let dir = tempfile::tempdir().unwrap();
    let infante = "infante/survey-law-b";
    let (o, _) = run_into(
        infante,
        dir.path(),
        &["--no-plots", "--set", "time.duration=200"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = out_dir(dir.path(), infante);
    assert!(!out.join("replay.html").exists());
    // `view` writes the page for a run made without --html.
    let o = shoal(&["view", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(stdout(&o).contains("replay.html"));
    check_against_series(&out, 1, "heading");
}

#[test]
fn a_spatial_replay_has_depth() {
    let dir = tempfile::tempdir().unwrap();
    let (o, _) = run_into(
        "remus/survey",
        dir.path(),
        &["--html", "--no-plots", "--set", "time.duration=300"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = out_dir(dir.path(), "remus/survey");
    let d = replay_data(&std::fs::read_to_string(out.join("replay.html")).unwrap());
    assert_eq!(d["spatial"], true);
    // REMUS records its roll, pitch and yaw: the hulls are drawn with them.
    check_against_series(&out, 1, "attitude");
    // Depth is positive down and the survey runs at 22–30 m.
    let v = frames(&d);
    let z_leader = v[2];
    assert!(z_leader > 20.0 && z_leader < 31.0, "{z_leader}");
}

#[test]
fn view_refuses_what_is_not_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = shoal(&["view", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not a run's output directory (no timeseries.csv)"),
        "{}",
        stderr(&o)
    );
    // A damaged time series is named with its line.
    std::fs::write(dir.path().join("summary.json"), r#"{"n_followers": 1}"#).unwrap();
    std::fs::write(
        dir.path().join("timeseries.csv"),
        "t,agent,x,y,vx,vy,ex,ey\n0,0,0,0,1,0,0,0\n0,1,1,1,1,0,oops,0\n",
    )
    .unwrap();
    let o = shoal(&["view", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("timeseries.csv:3: `oops` is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("replay.html").exists());
}
