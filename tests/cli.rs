//! End-to-end tests of the `shoal` binary on the bundled scenarios and on a
//! table of malformed ones.

mod common;

use common::{late_band, shoal, stderr, stdout};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run_into(scenario: &str, dir: &Path, extra: &[&str]) -> (Output, Option<Value>) {
    let out = dir.join(scenario.replace('/', "_"));
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .map(|s| serde_json::from_str(&s).unwrap());
    (o, summary)
}

fn out_dir(dir: &Path, scenario: &str) -> PathBuf {
    dir.join(scenario.replace('/', "_"))
}

fn bundled() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut out = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let rel = p.strip_prefix(&root).unwrap().with_extension("");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out.sort();
    out
}

const SUMMARY_KEYS: &[&str] = &[
    "scenario",
    "law",
    "n_followers",
    "steps",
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
        let (run, lp) = (&s["run_wall_time_s"], &s["wall_time_s"]);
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
    assert!((j["zoh"]["max_stable_h"].as_f64().unwrap() - 0.1375).abs() < 1e-3);
    assert!((j["zoh"]["spectral_radius"].as_f64().unwrap() - 3.74).abs() < 0.01);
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
fn check_exit_codes_and_json_keys() {
    let o = shoal(&["check", "paper/fig5", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for k in [
        "lambda_min",
        "lambda_max",
        "gamma_max",
        "components_without_leader",
        "conditions",
        "k1",
        "k2",
        "finite_time_bound",
        "zoh",
    ] {
        assert!(j.get(k).is_some(), "check --json lacks {k}");
    }
    assert!((j["lambda_min"].as_f64().unwrap() - 5.447).abs() < 1e-3);
    assert!(j["zoh"].get("spectral_radius").is_some() && j["zoh"].get("max_stable_h").is_some());
    for c in j["conditions"].as_array().unwrap() {
        assert!(c["name"].is_string() && c["holds"].is_boolean() && c["detail"].is_string());
    }
    // Fig. 4: law A's theorem does not apply to an accelerating leader.
    let o = shoal(&["check", "paper/fig4"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("leader acceleration zero"));
    assert!(stdout(&o).contains("not conclusive"));
    // Text mode names every condition.
    let o = shoal(&["check", "paper/fig6"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("beta > phi_a * max_i (M^-1 1)_i"));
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

const GOOD: &str = r#"
[time]
duration = 10.0
dt = 0.01
h = 0.1

[followers]
positions = [[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]]

[graph]
kind = "ring"
leader = [1.0, 1.0, 1.0]

[law]
kind = "B"
alpha = 1.0
beta = 1.0
gamma = 0.1

[leader]
kind = "constant_velocity"
velocity = [1.0, 0.0]
"#;

/// (name, scenario text, expected field, text of the line the error must point at)
fn mistakes() -> Vec<(&'static str, String, &'static str, &'static str)> {
    let c_text = GOOD
        .replace(
            "kind = \"B\"\nalpha = 1.0\nbeta = 1.0\ngamma = 0.1",
            "kind = \"C\"\nalpha = 1.0\nbeta = 1.0",
        )
        .replace("[graph]\nkind = \"ring\"\nleader = [1.0, 1.0, 1.0]\n", "");
    vec![
        (
            "malformed toml",
            GOOD.replace("dt = 0.01", "dt = = 0.01"),
            "",
            "dt = = 0.01",
        ),
        (
            "unknown key",
            GOOD.replace("dt = 0.01", "dt = 0.01\nstep = 0.1"),
            "step",
            "step = 0.1",
        ),
        (
            "wrong type",
            GOOD.replace("beta = 1.0", "beta = \"big\""),
            "law.beta",
            "beta = \"big\"",
        ),
        (
            "duplicate key",
            GOOD.replace("dt = 0.01", "dt = 0.01\ndt = 0.02"),
            "dt",
            "dt = 0.02",
        ),
        (
            "fraction where a count is due",
            GOOD.replace("[followers]", "[followers]\nn = 2.5"),
            "followers.n",
            "n = 2.5",
        ),
        (
            "key of another law",
            GOOD.replace("gamma = 0.1", "gamma = 0.1\nradius = 5.0"),
            "law.radius",
            "radius = 5.0",
        ),
        (
            "dt does not divide h",
            GOOD.replace("dt = 0.01", "dt = 0.03"),
            "time.dt",
            "dt = 0.03",
        ),
        (
            "n inconsistent",
            GOOD.replace("[followers]", "[followers]\nn = 4"),
            "followers.n",
            "n = 4",
        ),
        ("law C without R", c_text, "law.radius", "[law]"),
        (
            "negative beta",
            GOOD.replace("beta = 1.0", "beta = -1.0"),
            "law.beta",
            "beta = -1.0",
        ),
        (
            "nan",
            GOOD.replace("duration = 10.0", "duration = nan"),
            "time.duration",
            "duration = nan",
        ),
        (
            "graph cannot reach the leader",
            GOOD.replace("leader = [1.0, 1.0, 1.0]", "leader = [0.0, 0.0, 0.0]"),
            "graph",
            "[graph]",
        ),
        (
            "unknown law",
            GOOD.replace("kind = \"B\"", "kind = \"Q\""),
            "law.kind",
            "kind = \"Q\"",
        ),
        (
            "leader links count",
            GOOD.replace("leader = [1.0, 1.0, 1.0]", "leader = [1.0, 1.0]"),
            "graph.leader",
            "leader = [1.0, 1.0]",
        ),
        (
            "edge out of range",
            GOOD.replace(
                "kind = \"ring\"",
                "kind = \"edges\"\nedges = [[1, 2], [2, 7]]",
            ),
            "graph.edges.1",
            "edges = [[1, 2], [2, 7]]",
        ),
        (
            "loss of 1",
            GOOD.to_string() + "\n[channel]\nloss = 1.0\n",
            "channel.loss",
            "loss = 1.0",
        ),
        (
            "a fleet larger than memory",
            GOOD.replace(
                "positions = [[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]]",
                "layout = \"grid\"\nn = 1000000000000\nspacing = 1.0",
            ),
            "followers.n",
            "n = 1000000000000",
        ),
        (
            "second-order law on a single integrator",
            GOOD.to_string() + "\n[vehicle]\nmodel = \"single_integrator\"\n",
            "vehicle.model",
            "model = \"single_integrator\"",
        ),
    ]
}

#[test]
fn malformed_scenarios_exit_2_with_file_line_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good.toml");
    std::fs::write(&good, GOOD).unwrap();
    let o = shoal(&["check", good.to_str().unwrap()]);
    assert!(
        o.status.code() != Some(2),
        "the reference file must be valid: {}",
        stderr(&o)
    );
    for (name, text, field, marker) in mistakes() {
        let line = text
            .lines()
            .position(|l| l.contains(marker))
            .expect("marker present")
            + 1;
        let path = tmp.path().join(format!("{}.toml", name.replace(' ', "_")));
        std::fs::write(&path, &text).unwrap();
        let out = tmp.path().join(format!("out-{}", name.replace(' ', "_")));
        for cmd in ["run", "check"] {
            let mut args = vec![cmd, path.to_str().unwrap()];
            if cmd == "run" {
                args.extend(["--out", out.to_str().unwrap(), "--quiet"]);
            }
            let o = shoal(&args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name} ({cmd}): {err}");
            let loc = format!("{}:{line}:", path.display());
            assert!(
                err.contains(&loc),
                "{name} ({cmd}): expected {loc} in: {err}"
            );
            if !field.is_empty() {
                assert!(
                    err.contains(field),
                    "{name} ({cmd}): expected field {field} in: {err}"
                );
            }
            assert!(!err.contains("panicked"), "{name}: {err}");
            assert!(
                !out.exists(),
                "{name}: an output directory was created for bad input"
            );
        }
    }
}

#[test]
fn set_overrides_and_seed_apply() {
    let tmp = tempfile::tempdir().unwrap();
    let (o, s) = run_into(
        "paper/fig5",
        tmp.path(),
        &[
            "--set",
            "law.beta=3.0",
            "--seed",
            "9",
            "--no-plots",
            "--set",
            "time.duration=30",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = s.unwrap();
    assert_eq!(s["seed"], 9);
    assert_eq!(s["duration"], 30.0);
    let detail = s["conditions"]["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "beta > phi_a")
        .unwrap()["detail"]
        .clone();
    assert!(detail.as_str().unwrap().contains("beta = 3"), "{detail}");
    let o = shoal(&["check", "paper/fig5", "--set", "law.nonsense=1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nonsense"));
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
fn an_unknown_scenario_name_lists_the_bundled_ones_nearby() {
    let o = shoal(&["run", "paper/fig9", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("paper/fig9") && err.contains("paper/fig5") && err.contains("paper/fig7"),
        "{err}"
    );
}

#[test]
fn check_reports_only_the_gains_a_law_has_in_aligned_rows() {
    let o = shoal(&["check", "paper/fig7-paper-gains"]);
    let text = stdout(&o);
    let law = text.lines().find(|l| l.starts_with("law ")).unwrap();
    assert!(
        law.contains("alpha = 0.1") && law.contains("radius = 800"),
        "{law}"
    );
    assert!(!law.contains("gamma"), "law C has no gamma: {law}");
    // Verdict columns line up whatever the verdict.
    let o = shoal(&["check", "paper/fig4"]);
    let text = stdout(&o);
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("  [")).collect();
    assert!(rows.iter().any(|r| r.contains("[FAIL]")) && rows.iter().any(|r| r.contains("[ok  ]")));
    let name_col = |r: &str| r.find(']').unwrap();
    assert!(
        rows.iter().all(|r| name_col(r) == name_col(rows[0])),
        "{rows:?}"
    );
}

#[test]
fn graph_errors_number_followers_from_one() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("loop.toml");
    let text = GOOD.replace(
        "kind = \"ring\"",
        "kind = \"edges\"\nedges = [[1, 2], [3, 3]]",
    );
    std::fs::write(&path, &text).unwrap();
    let o = shoal(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("edge 2: self loop at follower 3"), "{err}");
    assert!(err.contains("graph.edges.1"), "{err}");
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
    let (o, summary) = run_into(
        "infante/switching-law-s",
        tmp.path(),
        &["--set", "law.radius=40", "--no-plots"],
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
    // The terminal says it too.
    let o = shoal(&[
        "run",
        "infante/switching-law-s",
        "--set",
        "law.radius=40",
        "--no-plots",
        "--out",
        tmp.path().join("again").to_str().unwrap(),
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
fn the_sampled_sign_band_estimate_is_within_a_factor_3_of_the_late_band() {
    let tmp = tempfile::tempdir().unwrap();
    // Bundled scenarios with exact sgn that settle (laws B, C, S, A).
    for sc in [
        "paper/fig5",
        "paper/fig6",
        "paper/fig7-paper-gains",
        "infante/survey-law-b",
        "infante/straight-law-a",
    ] {
        let o = shoal(&["check", sc, "--json"]);
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        let est = j["sign_band_estimate"]["metres"].as_f64().expect(sc);
        let (_, _) = run_into(sc, tmp.path(), &["--no-plots"]);
        let band = late_band(&tmp.path().join(sc.replace('/', "_")));
        let ratio = band / est;
        assert!(
            (1.0 / 3.0..=3.0).contains(&ratio),
            "{sc}: late band {band} m, estimate {est} m"
        );
    }
    // A boundary layer has no such band: no estimate.
    let o = shoal(&["check", "infante/mild-law-c", "--json"]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["sign_band_estimate"].is_null());
    assert_eq!(j["zoh_layer"]["verdict"], "stable");
}

#[test]
fn a_formation_beyond_the_thrust_limits_fails_check_and_does_not_track() {
    let tmp = tempfile::tempdir().unwrap();
    // INFANTE's top speed at 800 N of surge is about 4.8 m/s.
    let fast = ["--set", "leader.velocity=[5.5, 0.0]"];
    let mut args = vec!["check", "infante/straight-law-a", "--json"];
    args.extend_from_slice(&fast);
    let o = shoal(&args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let cond = j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "feed-forward within thrust limits")
        .expect("the condition is reported")
        .clone();
    assert_eq!(cond["verdict"], "fails", "{cond}");
    assert!(
        cond["detail"].as_str().unwrap().starts_with("surge needs"),
        "{cond}"
    );
    let surge = &j["actuators"]["feedforward"][0];
    assert_eq!(surge["axis"], "surge");
    assert!(
        surge["tau_ff_max"].as_f64().unwrap() > 800.0 && surge["margin"].as_f64().unwrap() < 0.0
    );
    let mut extra = vec!["--no-plots"];
    extra.extend_from_slice(&fast);
    let (_, summary) = run_into("infante/straight-law-a", tmp.path(), &extra);
    let s = summary.unwrap();
    assert_eq!(s["outcome"]["settled"], false);
    assert!(s["metrics"]["final_error"].as_f64().unwrap() > 100.0);
    // At the scenario's own 1.8 m/s the same check passes with a margin.
    let o = shoal(&["check", "infante/straight-law-a", "--json"]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = j["actuators"]["feedforward"][0]["margin"].as_f64().unwrap();
    assert!(m > 0.5 && m < 1.0, "{m}");
}

#[test]
fn an_unknown_current_is_weighed_against_beta() {
    let tmp = tempfile::tempdir().unwrap();
    let verdict = |current: &str| {
        let set = format!("environment.current={current}");
        let o = shoal(&["check", "infante/straight-law-a", "--json", "--set", &set]);
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        let c = j["conditions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == "beta > unknown current's disturbance")
            .map(|c| c["verdict"].as_str().unwrap().to_string());
        (c, j["actuators"]["current_disturbance"].as_f64().unwrap())
    };
    // Known (none): no condition. Weak: holds, and the run settles.
    assert_eq!(verdict("[0.0, 0.0]"), (None, 0.0));
    let (weak, d_weak) = verdict("[0.3, 0.2]");
    assert_eq!(weak.as_deref(), Some("holds"));
    let (_, s) = run_into(
        "infante/straight-law-a",
        tmp.path(),
        &["--no-plots", "--set", "environment.current=[0.3, 0.2]"],
    );
    assert_eq!(s.unwrap()["outcome"]["settled"], true);
    // Twice as strong: beyond beta = 0.05 m/s^2, and the run does not settle.
    let (strong, d_strong) = verdict("[0.6, 0.4]");
    assert_eq!(strong.as_deref(), Some("fails"));
    assert!(d_strong > 0.05 && d_strong > d_weak, "{d_weak} {d_strong}");
    let (_, s) = run_into(
        "infante/straight-law-a",
        tmp.path(),
        &["--no-plots", "--set", "environment.current=[0.6, 0.4]"],
    );
    assert_eq!(s.unwrap()["outcome"]["settled"], false);
}

#[test]
fn every_bundled_scenario_that_does_not_settle_is_flagged_by_check() {
    let tmp = tempfile::tempdir().unwrap();
    let mut seen = 0;
    for sc in bundled() {
        // The bench files above 10^4 followers take seconds each: left to
        // the digest check; the sweep files are not scenarios.
        let large = sc.ends_with("-100000") || sc.ends_with("-1000000");
        if sc.starts_with("sweeps/") || large {
            continue;
        }
        let o = shoal(&["check", &sc, "--json"]);
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        let flagged = j["all_hold"] == false
            || !j["settle_warnings"].as_array().unwrap().is_empty()
            || j["current_warning"].is_string();
        let (_, summary) = run_into(&sc, tmp.path(), &["--no-plots"]);
        let settled = summary.unwrap()["outcome"]["settled"] == true;
        assert!(
            settled || flagged,
            "{sc} does not settle, and check flags nothing"
        );
        seen += 1;
    }
    assert!(seen >= 15, "{seen}");
}

#[test]
fn the_boundary_layer_residual_estimate_is_within_a_factor_3_of_the_late_band() {
    let tmp = tempfile::tempdir().unwrap();
    let o = shoal(&["check", "infante/mild-law-c", "--json"]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let est = j["layer_band_estimate"].as_f64().unwrap();
    run_into("infante/mild-law-c", tmp.path(), &["--no-plots"]);
    let band = late_band(&tmp.path().join("infante_mild-law-c"));
    assert!(
        (1.0 / 3.0..=3.0).contains(&(band / est)),
        "late band {band} m, estimate {est} m"
    );
}
