//! End-to-end tests of `shoal sweep` and `shoal sweep-merge`.

mod common;

use common::{docs_state, shoal};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn base() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper/fig5.toml")
        .display()
        .to_string()
}

fn sweep_file(dir: &Path, duration: f64, seeds: usize) -> PathBuf {
    sweep_file_dt(dir, duration, seeds, 0.01)
}

fn sweep_file_dt(dir: &Path, duration: f64, seeds: usize, dt: f64) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"t\"\nbase = {:?}\nset = [\"time.duration={duration}\", \"time.dt={dt}\"]\nseeds = {seeds}\nmetrics = [\"final_error\", \"rms_error\"]\n\n[[axis]]\nkey = \"law.beta\"\nvalues = [1.0, 2.0, 3.0]\n\n[[axis]]\nkey = \"time.h\"\nvalues = [0.1, 0.3]\n",
            base()
        ),
    )
    .unwrap();
    p
}

/// `results.csv` without its timing columns `loop_wall_time_s` and
/// `wall_time_s` (the only ones that are not a function of the inputs).
fn results(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let timing: Vec<usize> = ["loop_wall_time_s", "wall_time_s"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| !timing.contains(k))
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn run_sweep(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ];
    args.extend_from_slice(extra);
    shoal(&args)
}

#[test]
fn expansion_is_the_cartesian_product_in_a_stable_order() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 10.0, 2);
    let out = tmp.path().join("out");
    let o = run_sweep(&f, &out, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = results(&out);
    assert_eq!(
        rows[0],
        "run,point,law.beta,time.h,seed,final_error,rms_error,diverged,violated"
    );
    assert_eq!(rows.len(), 1 + 3 * 2 * 2);
    // First axis slowest, then the second, then seeds.
    let cols: Vec<Vec<&str>> = rows[1..].iter().map(|r| r.split(',').collect()).collect();
    let key: Vec<(&str, &str, &str)> = cols.iter().map(|c| (c[2], c[3], c[4])).collect();
    assert_eq!(
        &key[..5],
        &[
            ("1.0", "0.1", "0"),
            ("1.0", "0.1", "1"),
            ("1.0", "0.3", "0"),
            ("1.0", "0.3", "1"),
            ("2.0", "0.1", "0")
        ]
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 6);
    assert!(summary
        .lines()
        .next()
        .unwrap()
        .contains("final_error_ci95_hi"));
}

#[test]
fn sweep_mistakes_are_located() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 10.0, 1);
    let text = std::fs::read_to_string(&f).unwrap();
    // (text, field named, line pointed at: the marker's, or for an axis the
    // second [[axis]] table's)
    let second_axis = |t: &str| {
        t.lines()
            .enumerate()
            .filter(|(_, l)| l.starts_with("[[axis]]"))
            .nth(1)
            .unwrap()
            .0
            + 1
    };
    let cases = [
        (
            text.replace("key = \"time.h\"", "key = \"time.hh\""),
            "axis.1",
            None,
        ),
        (
            text.replace("seeds = 1", "seeds = 1\nseedz = 2"),
            "seedz",
            Some("seedz = 2"),
        ),
        (
            text.replace("\"rms_error\"", "\"rms_eror\""),
            "metrics.1",
            Some("metrics ="),
        ),
        (
            text.replace("values = [0.1, 0.3]", "values = [0.1, 0.075]"),
            "axis.1",
            None,
        ),
    ];
    for (bad, field, marker) in cases {
        std::fs::write(&f, &bad).unwrap();
        let o = run_sweep(&f, &tmp.path().join("o"), &[]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{err}");
        let line = match marker {
            Some(m) => bad.lines().position(|l| l.contains(m)).unwrap() + 1,
            None => second_axis(&bad),
        };
        assert!(
            err.contains(&format!("s.toml:{line}:")),
            "{field}: expected line {line}: {err}"
        );
        assert!(err.contains(field), "{err}");
        assert!(
            !tmp.path().join("o").exists(),
            "bad input created an output directory"
        );
    }
}

#[test]
fn results_do_not_depend_on_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 20.0, 2);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    assert!(run_sweep(&f, &a, &["--jobs", "1"]).status.success());
    assert!(run_sweep(&f, &b, &["--jobs", "2"]).status.success());
    assert_eq!(results(&a), results(&b));
}

#[test]
fn a_killed_sweep_resumes_to_the_same_result() {
    let tmp = tempfile::tempdir().unwrap();
    // Runs of ~50 ms each (dt = 1 ms), so the kill lands mid-sweep.
    let f = sweep_file_dt(tmp.path(), 300.0, 4, 0.001);
    let full = tmp.path().join("full");
    assert!(run_sweep(&f, &full, &["--jobs", "2"]).status.success());
    let out = tmp.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args([
            "sweep",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--no-plots",
            "--jobs",
            "1",
        ])
        .spawn()
        .unwrap();
    let runs = out.join("runs");
    let started = std::time::Instant::now();
    loop {
        let n = std::fs::read_dir(&runs)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                    .count()
            })
            .unwrap_or(0);
        if n >= 2 || started.elapsed().as_secs() > 60 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let finished_before_kill = child.try_wait().unwrap().is_some();
    let _ = child.kill();
    let _ = child.wait();
    let done = std::fs::read_dir(&runs)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
        .count();
    // Timing decides how far it got; whatever it got, an incomplete sweep
    // has no results table.
    if !finished_before_kill && done < 24 {
        assert!(
            !out.join("results.csv").exists(),
            "a killed sweep must not write results.csv"
        );
    }
    // Whatever was finished is whole; resuming completes the rest.
    let o = run_sweep(&f, &out, &["--resume", "--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&full), results(&out));
}

#[test]
fn shards_merge_to_the_unsharded_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 20.0, 2);
    let whole = tmp.path().join("whole");
    assert!(run_sweep(&f, &whole, &[]).status.success());
    let shards: Vec<PathBuf> = (0..3)
        .map(|i| tmp.path().join(format!("shard{i}")))
        .collect();
    let children: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(i, d)| {
            Command::new(env!("CARGO_BIN_EXE_shoal"))
                .args([
                    "sweep",
                    f.to_str().unwrap(),
                    "--out",
                    d.to_str().unwrap(),
                    "--quiet",
                    "--no-plots",
                    "--shard",
                    &format!("{i}/3"),
                ])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["sweep-merge"];
    let names: Vec<String> = shards.iter().map(|d| d.display().to_string()).collect();
    args.extend(names.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = shoal(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&whole), results(&merged));
    // Overlaps and gaps are refused.
    let o = shoal(&[
        "sweep-merge",
        &names[0],
        &names[0],
        &names[1],
        &names[2],
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("appears in both"));
    let o = shoal(&[
        "sweep-merge",
        &names[0],
        &names[1],
        "--out",
        tmp.path().join("y").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
}

#[test]
fn every_metric_gets_its_plot() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 2.0, 1);
    let out = tmp.path().join("out");
    let o = shoal(&[
        "sweep",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in [
        "final_error_heatmap",
        "rms_error_heatmap",
        "diverged_heatmap",
    ] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{name}.{ext}"));
            assert!(
                p.metadata().is_ok_and(|m| m.len() > 1000),
                "{}",
                p.display()
            );
        }
    }
    // The colour bar's label names the metric.
    let svg = std::fs::read_to_string(out.join("rms_error_heatmap.svg")).unwrap();
    assert!(
        svg.matches("rms_error").count() >= 2,
        "title and colour bar"
    );
}

#[test]
fn a_directory_of_shards_merges_and_a_dry_run_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 5.0, 2);
    let whole = tmp.path().join("whole");
    assert!(run_sweep(&f, &whole, &[]).status.success());
    let parent = tmp.path().join("shards");
    for i in 0..3 {
        let d = parent.join(format!("shard-{i}"));
        let o = run_sweep(&f, &d, &["--shard", &format!("{i}/3")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // The merged folder may sit among the shards: it is left out next time.
    let merged = parent.join("merged");
    for _ in 0..2 {
        let o = shoal(&[
            "sweep-merge",
            parent.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(results(&whole), results(&merged));
    }
    let o = shoal(&[
        "sweep-merge",
        tmp.path().join("nothing-here").to_str().unwrap(),
        "--out",
        tmp.path().join("m2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    // A dry run counts the shard's runs and times a pilot, and writes nothing.
    let dry = tmp.path().join("dry");
    let o = shoal(&[
        "sweep",
        f.to_str().unwrap(),
        "--dry-run",
        "--shard",
        "1/3",
        "--out",
        dry.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("shard 1/3: 4 of 12 runs") && text.contains("pilot run"),
        "{text}"
    );
    assert!(!dry.exists());
    // Inside a Slurm job, --jobs follows SLURM_CPUS_PER_TASK.
    let o = Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args(["sweep", f.to_str().unwrap(), "--dry-run"])
        .env("SLURM_CPUS_PER_TASK", "3")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("with --jobs 3"), "{text}");
}

/// `shoal sweep` with its address space capped at 4 GB (`ulimit -v`),
/// from the workspace root.
#[cfg(unix)]
fn sweep_capped(file: &Path, extra: &str) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 4194304; exec \"$0\" sweep \"$1\" --quiet --no-plots {extra}"
        ))
        .arg(env!("CARGO_BIN_EXE_shoal"))
        .arg(file)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn huge_sweeps_are_refused_by_their_count_before_anything_is_built() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), 10.0, 1);
    let text = std::fs::read_to_string(&f).unwrap();
    let range = "start = 0.1\nstop = 0.3\nsteps = 1000000000";
    let cases = [
        // A mistyped count on one axis.
        (
            text.replace("values = [0.1, 0.3]", range),
            "axis.1.steps",
            "steps = 1000000000",
            "1000000000 values",
        ),
        // A grid each of whose axes is fine, but not their product.
        (
            text.replace(
                "values = [1.0, 2.0, 3.0]",
                "start = 1.0\nstop = 3.0\nsteps = 2000",
            )
            .replace(
                "values = [0.1, 0.3]",
                "start = 0.1\nstop = 0.3\nsteps = 1000",
            ),
            "axis.1.steps",
            "steps = 1000",
            "2000000 runs",
        ),
        // Seeds.
        (
            text.replace("seeds = 1", "seeds = 1000000000"),
            "seeds",
            "seeds = 1000000000",
            "6000000000 runs",
        ),
    ];
    for (bad, field, marker, count) in cases {
        std::fs::write(&f, &bad).unwrap();
        for extra in ["", "--dry-run"] {
            let o = sweep_capped(&f, extra);
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            assert_eq!(o.status.code(), Some(2), "{field} {extra}: {err}");
            let line = bad.lines().position(|l| l.contains(marker)).unwrap() + 1;
            assert!(
                err.contains(&format!("s.toml:{line}:")),
                "line {line}: {err}"
            );
            assert!(err.contains(field) && err.contains(count), "{err}");
            assert!(
                err.contains("GB to list them") && err.contains("at most 1000000"),
                "{err}"
            );
        }
    }
}

/// The shipped β × h map of Fig. 5 (docs/sweeps.md): every run at a period
/// beyond the ZOH bound `check` computes diverges, every run inside it
/// does not.
#[test]
fn the_beta_h_map_of_fig5_diverges_exactly_beyond_the_zoh_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bh");
    let o = shoal(&[
        "sweep",
        "sweeps/beta-h-fig5",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = shoal(&["check", "paper/fig5", "--json", "--no-pilot"]);
    let j: serde_json::Value = serde_json::from_slice(&c.stdout).unwrap();
    let bound = j["zoh"]["max_stable_h"].as_f64().unwrap();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (period, diverged) = (col("time.h"), col("diverged"));
    let mut first_diverging = f64::MAX;
    for row in r.records().map(|x| x.unwrap()) {
        let hh: f64 = row[period].parse().unwrap();
        assert_eq!(&row[diverged] == "true", hh > bound, "h = {hh}: {row:?}");
        if hh > bound {
            first_diverging = first_diverging.min(hh);
        }
    }
    docs_state(
        "docs/sweeps.md",
        &format!("every run with h ≥ {first_diverging} s diverges, as the ZOH bound h < 2/(αλ_max) = {bound:.3} s predicts"),
    );
}
