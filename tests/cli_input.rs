//! End-to-end tests of bad input: a table of malformed scenarios (exit 2
//! with file, line and field), overrides, unknown names.

mod common;

use common::*;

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
            "record interval between two steps",
            GOOD.replace("h = 0.1", "h = 0.1
record_interval = 0.015"),
            "time.record_interval",
            "record_interval = 0.015",
        ),
        (
            "settle_after beyond the run",
            GOOD.replace("[law]", "[metrics]\nsettle_after = 10.0\n\n[law]"),
            "metrics.settle_after",
            "settle_after = 10.0",
        ),
        (
            "h longer than the run",
            GOOD.replace("duration = 10.0", "duration = 0.05"),
            "time.h",
            "h = 0.1",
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
            "a channel stage of unknown kind",
            GOOD.to_string() + "\n[[channel.stages]]\nkind = \"tdma\"\n",
            "channel.stages.0.kind",
            "kind = \"tdma\"",
        ),
        (
            "a burst that never ends",
            GOOD.to_string()
                + "\n[channel]\nloss = 0.1\n\n[[channel.stages]]\nkind = \"loss\"\nloss = 0.1\n\n[[channel.stages]]\nkind = \"gilbert_elliott\"\np_gb = 0.1\np_bg = 0.0\n",
            "channel.stages.1.p_bg",
            "p_bg = 0.0",
        ),
        (
            "a key the stage does not take",
            GOOD.to_string() + "\n[[channel.stages]]\nkind = \"loss\"\nloss = 0.1\nburst = 3\n",
            "channel.stages.0.burst",
            "burst = 3",
        ),
        (
            "a stage without its value",
            GOOD.to_string() + "\n[[channel.stages]]\nkind = \"latency\"\n",
            "channel.stages.0.latency",
            "[[channel.stages]]",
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

/// Command-line mistakes are refused before any work, exit 2, with the
/// option named.
#[test]
fn command_line_mistakes_are_refused_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, "keep me").unwrap();
    let o = shoal(&[
        "run",
        "paper/fig5",
        "--no-plots",
        "--quiet",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr(&o).contains("--out") && stderr(&o).contains("is a file"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    assert!(
        !dir.path().join("not-a-dir.incomplete").exists(),
        "nothing simulated"
    );
    let out = dir.path().join("run");
    let o = shoal(&[
        "run",
        "paper/fig5",
        "--animate",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(stderr(&o).contains("--animate"), "{}", text(&o));
    assert!(!out.exists());
    for cmd in [
        vec![
            "sweep",
            "scenarios/sweeps/beta-h-fig5.toml",
            "--dry-run",
            "--jobs",
            "0",
        ],
        vec!["tune", "paper/fig5", "--jobs", "0"],
    ] {
        let o = shoal(&cmd);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {}", text(&o));
        assert!(stderr(&o).contains("--jobs"), "{cmd:?}: {}", text(&o));
    }
}
