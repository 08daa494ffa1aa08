//! End-to-end tests of `shoal run`, `list` and `sweep` on the bundled
//! scenarios: outputs, accuracy, exit codes, determinism, limits.

mod common;

use common::*;
use serde_json::Value;
use std::process::{Command, Output};

const SUMMARY_KEYS: &[&str] = &[
    "scenario",
    "law",
    "n_followers",
    "steps",
    "loop_wall_time_s",
    "wall_time_s",
    "run_wall_time_s",
    "agent_steps_per_s",
    "diverged",
    "metrics",
    "per_agent",
    "conditions",
];

#[test]
fn every_bundled_scenario_runs_and_writes_the_documented_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let list = bundled();
    assert!(list.len() >= 10, "{list:?}");
    for sc in &list {
        if sc.starts_with("bench/") || sc.starts_with("sweeps/") {
            continue; // benchmark inputs (benches/) and sweep files (tests/sweep.rs)
        }
        // Shorten the long and the large ones; the paper figures run in full.
        let short: &[&str] = if sc.starts_with("swarm/") {
            &["--set", "time.duration=4", "--no-plots"]
        } else if sc.starts_with("infante/") {
            &["--set", "time.duration=200"]
        } else {
            &[]
        };
        let (o, summary) = run_into(sc, tmp.path(), short);
        let code = o.status.code().unwrap();
        let expected = if sc.ends_with("unstable") { 1 } else { 0 };
        assert_eq!(code, expected, "{sc}: exit {code}, stderr {}", stderr(&o));
        let s = summary.unwrap_or_else(|| panic!("{sc}: no summary.json"));
        for k in SUMMARY_KEYS {
            assert!(s.get(k).is_some(), "{sc}: summary.json lacks `{k}`");
        }
        // The whole command takes at least as long as its loop.
        let (run, lp) = (&s["run_wall_time_s"], &s["loop_wall_time_s"]);
        assert_eq!(
            s["wall_time_s"], s["loop_wall_time_s"],
            "{sc}: the old name"
        );
        assert!(
            run.as_f64().unwrap() >= lp.as_f64().unwrap(),
            "{sc}: {run} < {lp}"
        );
        for k in [
            "rms_error",
            "max_error",
            "final_error",
            "settling_time",
            "min_distance",
        ] {
            assert!(s["metrics"].get(k).is_some(), "{sc}: metrics lacks `{k}`");
        }
        assert_eq!(s["complete"], true);
        let dir = out_dir(tmp.path(), sc);
        let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(header.starts_with("t,agent,x,y"), "{sc}: {header}");
        for col in ["vx", "vy", "ex", "ey"] {
            assert!(header.split(',').any(|c| c == col), "{sc}: no column {col}");
        }
        let n = s["n_followers"].as_u64().unwrap() as usize;
        let rows = csv.lines().count() - 1;
        assert_eq!(
            rows % (n + 1),
            0,
            "{sc}: rows are whole frames of n + 1 agents"
        );
        assert!(
            !csv.contains("NaN") && !csv.contains("inf"),
            "{sc}: non-finite values in the CSV"
        );
        assert!(!dir
            .with_file_name(format!(
                "{}.incomplete",
                dir.file_name().unwrap().to_string_lossy()
            ))
            .exists());
        if !short.contains(&"--no-plots") {
            for p in ["trajectories", "error_x", "error_y"] {
                for ext in ["png", "svg"] {
                    let f = dir.join(format!("{p}.{ext}"));
                    assert!(
                        f.metadata().map(|m| m.len() > 1000).unwrap_or(false),
                        "{sc}: missing {}",
                        f.display()
                    );
                }
            }
        }
        let law = s["law"].as_str().unwrap();
        if law == "B" {
            assert!(
                s["bound"]["k1"].is_number() && s["bound"]["k2"].is_number(),
                "{sc}"
            );
        }
        if law == "S" || law == "C" {
            let c = &s["connectivity"];
            for k in [
                "min_lambda_min",
                "fraction_positive_definite",
                "min_slack",
                "breaks",
            ] {
                assert!(c.get(k).is_some(), "{sc}: connectivity lacks {k}");
            }
        }
        if s["vehicle"] == "infante" {
            assert!(
                header.contains("psi") && header.contains("fu"),
                "{sc}: {header}"
            );
            assert!(dir.join("forces.png").exists(), "{sc}");
        }
    }
}

#[test]
fn paper_figures_reach_their_stated_accuracy() {
    let tmp = tempfile::tempdir().unwrap();
    // Fig. 5 (law B): measured final 0.28 m, rms 8.4 m; thresholds leave room
    // for chattering at h = 0.3 s.
    let (o, s) = run_into("paper/fig5", tmp.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = s.unwrap();
    assert!(
        s["metrics"]["final_error"].as_f64().unwrap() < 1.0,
        "{}",
        s["metrics"]
    );
    assert!(s["metrics"]["rms_error"].as_f64().unwrap() < 10.0);
    assert!(s["metrics"]["settling_time"].as_f64().unwrap() < 30.0);
    let dir = out_dir(tmp.path(), "paper/fig5");
    for p in ["velocity_error_x", "velocity_error_y", "bound"] {
        assert!(dir.join(format!("{p}.png")).exists(), "{p}");
    }
    // Fig. 6 (law S): measured final 1.3 m; the graph stays leader-connected.
    let (o, s) = run_into("paper/fig6", tmp.path(), &[]);
    assert!(o.status.success());
    let s = s.unwrap();
    assert!(
        s["metrics"]["final_error"].as_f64().unwrap() < 3.0,
        "{}",
        s["metrics"]
    );
    assert_eq!(s["connectivity"]["fraction_positive_definite"], 1.0);
    assert!(s["connectivity"]["min_lambda_min"].as_f64().unwrap() > 0.5);
    // Fig. 7 (law C) with the paper's gains: no maintained edge breaks;
    // tracking is coarse at h = 0.3 s (measured rms 45 m, see the file;
    // tests/tune.rs covers the tuned paper/fig7).
    let (o, s) = run_into("paper/fig7-paper-gains", tmp.path(), &[]);
    assert!(o.status.success());
    let s = s.unwrap();
    assert_eq!(s["connectivity"]["breaks"].as_array().unwrap().len(), 0);
    assert!(s["connectivity"]["min_slack"].as_f64().unwrap() > 100.0);
    assert!(
        s["metrics"]["rms_error"].as_f64().unwrap() < 60.0,
        "{}",
        s["metrics"]
    );
    // ... and tracks in the continuous-time limit.
    let (o, s) = run_into(
        "paper/fig7-paper-gains",
        tmp.path(),
        &["--set", "time.h=0.01", "--no-plots"],
    );
    assert!(o.status.success());
    assert!(s.unwrap()["metrics"]["final_error"].as_f64().unwrap() < 10.0);
    // Fig. 4 (law A, accelerating leader): bounded, with a residual error.
    let (o, s) = run_into("paper/fig4", tmp.path(), &["--no-plots"]);
    assert!(o.status.success());
    let s = s.unwrap();
    assert!(s["metrics"]["final_error"].as_f64().unwrap() > 0.5);
    assert!(s["metrics"]["final_error"].as_f64().unwrap() < 20.0);
}

#[test]
fn the_unstable_file_is_flagged_by_check_and_diverges_in_run() {
    let o = shoal(&["check", "paper/fig5-h0.3-unstable", "--json"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let zoh = j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "ZOH stable at h")
        .unwrap();
    assert_eq!(zoh["holds"], false);
    let max_h = j["zoh"]["max_stable_h"].as_f64().unwrap();
    assert!((max_h - 0.1375).abs() < 1e-3);
    // The figure README.md and docs/theory.md §6 give (truncated, not rounded: the
    // largest stable period is below it).
    let printed = format!("{:.3}", (max_h * 1000.0).floor() / 1000.0);
    docs_state("README.md", &format!("2/λ_max(M) ≈ {printed} s"));
    docs_state("docs/theory.md", &format!("stable h ≈ {printed} s"));
    let rho = j["zoh"]["spectral_radius"].as_f64().unwrap();
    assert!((rho - 3.74).abs() < 0.01);
    docs_state("docs/theory.md", &format!("ρ(Φ) ≈ {rho:.2} at h = 0.3"));
    let tmp = tempfile::tempdir().unwrap();
    let (o, s) = run_into("paper/fig5-h0.3-unstable", tmp.path(), &["--no-plots"]);
    assert_eq!(o.status.code(), Some(1));
    let s = s.unwrap();
    assert_eq!(s["diverged"], true);
    assert_eq!(s["outcome"]["status"], "diverged");
}

#[test]
fn the_terminal_report_says_whether_the_errors_settled() {
    let tmp = tempfile::tempdir().unwrap();
    let report = |scenario: &str| {
        let out = out_dir(tmp.path(), scenario);
        let o = shoal(&[
            "run",
            scenario,
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = stdout(&o);
        text.lines()
            .find(|l| l.starts_with("error "))
            .unwrap_or_else(|| panic!("no error line in:\n{text}"))
            .to_string()
    };
    // Fig. 5 ends 0.28 m from the leader, inside the 1 m band...
    let line = report("paper/fig5");
    assert!(line.contains("settled (band 1 m) by 9.11 s"), "{line}");
    // ... Fig. 4 ends 2 m away: still outside it at the end of the run.
    let line = report("paper/fig4");
    assert!(line.contains("not settled (band 1 m)"), "{line}");
    assert!(!line.contains(" by "), "{line}");
}

#[test]
fn list_names_the_bundled_scenarios() {
    let o = shoal(&["list"]);
    assert!(o.status.success());
    let s = stdout(&o);
    for name in [
        "paper/fig4",
        "paper/fig5",
        "paper/fig6",
        "paper/fig7",
        "paper/fig5-h0.3-unstable",
        "swarm/law-s-1000",
    ] {
        let line = s
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{name} not listed"));
        assert!(line.len() > name.len() + 10, "{name} has no description");
    }
}

#[test]
fn same_seed_same_output() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    for d in [&a, &b] {
        let o = shoal(&[
            "run",
            "infante/acoustic-law-b",
            "--out",
            d.to_str().unwrap(),
            "--quiet",
            "--no-plots",
            "--set",
            "time.duration=100",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let ca = std::fs::read(a.join("timeseries.csv")).unwrap();
    let cb = std::fs::read(b.join("timeseries.csv")).unwrap();
    assert!(ca == cb, "timeseries differ between identical runs");
}

/// Runs `shoal args` with its standard output closed before it writes.
fn with_closed_stdout(args: &[&str]) -> Output {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the shoal binary runs");
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn a_closed_pipe_ends_quietly_without_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig5");
    for args in [
        vec!["list"],
        vec!["check", "paper/fig5", "--json"],
        vec!["check", "paper/fig5"],
        vec![
            "run",
            "paper/fig5",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let o = with_closed_stdout(&args);
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
    }
    // The run's outputs were complete before the summary was printed.
    assert!(out.join("summary.json").exists());
}

#[test]
fn sweeps_take_bundled_names_and_a_shard_reports_its_share() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sw");
    let o = shoal(&[
        "sweep",
        "sweeps/beta-h-fig5",
        "--shard",
        "0/40",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("shard 0/40: 2 of 42 runs"),
        "{}",
        stdout(&o)
    );
    // The same directory for another sweep is bad input: exit 2.
    let o = shoal(&[
        "sweep",
        "sweeps/loss-seeds-infante",
        "--shard",
        "0/400",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("different sweep"));
}

#[test]
fn the_seed_reaches_random_layouts() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("random.toml");
    let text = GOOD.replace(
        "positions = [[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]]",
        "layout = \"random\"\nn = 3\nwidth = 50.0\nheight = 50.0",
    );
    std::fs::write(&path, &text).unwrap();
    let first_rows = |seed: &str, name: &str| {
        let out = tmp.path().join(name);
        let o = shoal(&[
            "run",
            path.to_str().unwrap(),
            "--seed",
            seed,
            "--no-plots",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        csv.lines().take(5).collect::<Vec<_>>().join("\n")
    };
    let a = first_rows("1", "a");
    assert_eq!(a, first_rows("1", "b"), "same seed, same start");
    assert_ne!(a, first_rows("2", "c"), "--seed must move a random layout");
}

#[test]
fn a_formation_from_the_initial_shape_needs_no_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("shape.toml");
    std::fs::write(&path, format!("{GOOD}\n[formation]\nfrom_initial = true\n")).unwrap();
    let out = tmp.path().join("out");
    let o = shoal(&[
        "run",
        path.to_str().unwrap(),
        "--no-plots",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The followers keep their initial offsets: no error at t = 0.
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["metrics"]["max_error"].as_f64().unwrap() < 0.5, "{s}");
}

#[test]
fn a_run_whose_outputs_exceed_the_limit_is_refused_before_it_starts() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("long.toml");
    let text = GOOD.replace("duration = 10.0", "duration = 1e9");
    std::fs::write(&path, &text).unwrap();
    let out = tmp.path().join("out");
    let o = shoal(&[
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("time.record_interval") && err.contains("TB"),
        "{err}"
    );
    assert!(!out.exists() && !tmp.path().join("out.incomplete").exists());
    // `check` says how large the outputs will be.
    let o = shoal(&["check", path.to_str().unwrap()]);
    assert!(
        stdout(&o).contains("timeseries.csv about 4.00e10 rows"),
        "{}",
        stdout(&o)
    );
    // The user may raise the limit: a small run under a tiny limit is
    // refused, under the default it runs.
    std::fs::write(&path, GOOD).unwrap();
    let o = shoal(&[
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
        "--max-output-gb",
        "0.00001",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = shoal(&[
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_completed_run_that_does_not_track_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    // Law S with a sensing radius too short to keep the column connected.
    // Its followers 2 and 3 also pass 5.9 m apart, inside the 6.3 m safety
    // distance (a violation: tests/safety.rs), and the lost followers' sway
    // force reverses in 6 % of the samples (a chatter violation); neither
    // watched here, the run completes and says what it did not track.
    let (o, summary) = run_into(
        "infante/switching-law-s",
        tmp.path(),
        &[
            "--set",
            "law.radius=40",
            "--set",
            "safety.distance=0",
            "--set",
            "safety.chatter=1",
            "--no-plots",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary.expect("summary.json written");
    let out = &s["outcome"];
    assert_eq!(out["status"], "completed");
    assert_eq!(out["settled"], false);
    let lost = out["leader_lost_t"].as_f64().expect("leader lost");
    assert!(lost > 0.0 && lost < 1500.0, "{out}");
    assert_eq!(out["leader_reachable_at_end"], false);
    assert!(
        out["followers_outside_band"].as_u64().unwrap() >= 1,
        "{out}"
    );
    let problems = out["problems"].as_array().unwrap();
    assert!(
        problems
            .iter()
            .any(|p| p.as_str().unwrap().starts_with("leader lost")),
        "{out}"
    );
    assert!(s["metrics"]["settling_time"].is_null());
    // The terminal says it too; with the default safety distance the
    // violation comes first, then what it did not track.
    let o = shoal(&[
        "run",
        "infante/switching-law-s",
        "--set",
        "law.radius=40",
        "--no-plots",
        "--out",
        tmp.path().join("again").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("outcome    VIOLATED"), "{text}");
    assert!(text.contains("- separation: followers 2 and 3"), "{text}");
    assert!(text.contains("leader lost"), "{text}");
    let o = shoal(&[
        "run",
        "infante/switching-law-s",
        "--set",
        "law.radius=40",
        "--set",
        "safety.distance=0",
        "--set",
        "safety.chatter=1",
        "--no-plots",
        "--out",
        tmp.path().join("unwatched").to_str().unwrap(),
    ]);
    let text = stdout(&o);
    assert!(text.contains("NOT TRACKING"), "{text}");
    assert!(text.contains("leader lost"), "{text}");

    // A run cut short before settling: completed, not settled.
    let (o, summary) = run_into(
        "paper/fig5",
        tmp.path(),
        &["--set", "time.duration=5", "--no-plots"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = &summary.unwrap()["outcome"];
    assert_eq!(
        (out["settled"].clone(), out["leader_lost_t"].clone()),
        (Value::Bool(false), Value::Null)
    );
    // And a run that tracks reports no problem.
    let (_, summary) = run_into("paper/fig5", tmp.path(), &["--no-plots"]);
    let out = &summary.unwrap()["outcome"];
    assert_eq!(out["settled"], true);
    assert_eq!(out["problems"].as_array().unwrap().len(), 0);
}

#[test]
fn listed_channel_stages_act_in_order_after_the_keys() {
    let tmp = tempfile::tempdir().unwrap();
    // Gilbert's burst model with π_B = 0.1 / (0.1 + 0.4) = 0.2 on every
    // link, after a latency of one sample.
    let text = GOOD.to_string()
        + "\n[channel]\nlatency = 0.1\n\n[[channel.stages]]\nkind = \"gilbert_elliott\"\np_gb = 0.1\np_bg = 0.4\n";
    let path = tmp.path().join("bursts.toml");
    std::fs::write(&path, &text).unwrap();
    let (o, s) = run_into(path.to_str().unwrap(), tmp.path(), &["--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let p = &s.unwrap()["packets"];
    let (sent, lost) = (p["sent"].as_f64().unwrap(), p["lost"].as_f64().unwrap());
    // 3 followers × 3 links × 100 samples (less the first, still in flight).
    assert_eq!(sent, 9.0 * 99.0, "{p}");
    let rate = lost / sent;
    assert!((rate - 0.2).abs() < 0.08, "loss rate {rate}: {p}");
    // The latency stage acts: no packet is younger than one sample.
    assert!(p["max_age_s"].as_f64().unwrap() >= 0.1 - 1e-9, "{p}");
    // `--set` reaches tables, not array entries: it says so, exit 2.
    let (o, _) = run_into(
        path.to_str().unwrap(),
        &tmp.path().join("set"),
        &["--no-plots", "--set", "channel.stages.0.p_gb=0.0"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("channel.stages.0.p_gb"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_run_estimated_over_the_wall_time_limit_is_refused_after_its_pilot() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("long");
    // fig5 for 10⁶ s: 10⁸ steps, seconds of loop; a limit of 0.01 s.
    let o = shoal(&[
        "run",
        "paper/fig5",
        "--set",
        "time.duration=1e6",
        "--set",
        "time.record_interval=1000",
        "--no-plots",
        "--quiet",
        "--max-hours",
        "3e-6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("would take about") && e.contains("--max-hours") && e.contains("time.duration"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
    assert!(
        !tmp.path().join("long.incomplete").exists(),
        "no partial outputs left"
    );
    // A bad limit is named.
    let o = shoal(&["run", "paper/fig5", "--max-hours=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-hours"), "{}", stderr(&o));
    // Under the limit (and with none) the same command runs.
    let (o, s) = run_into(
        "paper/fig4",
        tmp.path(),
        &["--no-plots", "--max-hours", "0"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(s.unwrap()["complete"], true);
}
