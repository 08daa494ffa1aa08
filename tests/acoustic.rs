//! End-to-end: the acoustic network (docs/theory.md §5, "Network"):
//! `remus/survey-acoustic` on TDMA with and without receiver prediction,
//! the network's figures in the summary, determinism over threads, and the
//! messages for mistakes in its `[channel]` keys.

mod common;
use common::{docs_state, json, max_error_after, series_on_one_and_two_threads, shoal, stderr};
use std::path::Path;

/// The end of the survey's first leg (600 m at 1.5 m/s) (s).
const FIRST_LEG: f64 = 400.0;

fn run(scenario: &str, out: &Path, set: &[&str]) -> serde_json::Value {
    run_ending(scenario, out, set, 0)
}

/// `run`, for a run whose outcome gives exit code `code` (1: a violation).
fn run_ending(scenario: &str, out: &Path, set: &[&str], code: i32) -> serde_json::Value {
    let mut args = vec![
        "run",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = shoal(&args);
    assert_eq!(o.status.code(), Some(code), "{}", stderr(&o));
    json(&out.join("summary.json"))
}

#[test]
fn remus_survey_on_tdma_holds_its_formation_with_prediction() {
    let dir = tempfile::tempdir().unwrap();
    let with = dir.path().join("with");
    let s = run("remus/survey-acoustic", &with, &[]);
    let net = &s["network"];
    // Five 3.112 s slots (1.012 s airtime, 0.1 s guard, 3 km at 1.5 km/s).
    let cycle = net["cycle_s"].as_f64().unwrap();
    assert!(cycle >= 10.0 && (cycle - 15.56).abs() < 1e-9, "{cycle}");
    assert_eq!(net["modem"], "whoi-psk-500");
    assert_eq!(net["prediction"], "constant_velocity");
    // One frame per follower per cycle over 2500 s, heard on the ring's ten
    // links; the leader is the plan (no frames). All within 60 m: none lost.
    let p = &s["packets"];
    let sent = p["sent"].as_u64().unwrap();
    assert!(
        (sent as f64 - 10.0 * 2500.0 / cycle).abs() <= 10.0,
        "{sent}"
    );
    assert_eq!(p["delivered"].as_u64().unwrap(), sent);
    for k in ["lost_collision", "lost_sending", "out_of_range"] {
        assert_eq!(net[k], 0, "{k}");
    }
    // Ages run up to a cycle plus the frame's travel and the sample.
    let max_age = p["max_age_s"].as_f64().unwrap();
    assert!(
        max_age >= cycle && max_age <= cycle + 3.112 + 1.0,
        "{max_age}"
    );
    let utilisation = net["utilisation"].as_f64().unwrap();
    assert!((utilisation - 1.012 / 3.112).abs() < 0.01, "{utilisation}");
    let with_error = max_error_after(&with, FIRST_LEG);
    assert!(with_error < 5.0, "{with_error}");

    // The same run holding each frame until the next: the followers chase
    // where their neighbours were up to a cycle ago (1.5 m/s · ~9 s mean
    // age), a standing error that prediction removes.
    let without = dir.path().join("without");
    let s0 = run(
        "remus/survey-acoustic",
        &without,
        &["channel.prediction=\"none\""],
    );
    let final_with = s["metrics"]["final_error"].as_f64().unwrap();
    let final_without = s0["metrics"]["final_error"].as_f64().unwrap();
    assert!(final_with < 0.01, "{final_with}");
    assert!(final_without > 2.0, "{final_without}");
    let without_error = max_error_after(&without, FIRST_LEG);
    assert!(
        without_error > with_error + 1.0,
        "{without_error} vs {with_error}"
    );
    docs_state(
        "docs/scenarios.md",
        &format!(
            "{:.1} m with prediction and {:.1} m without",
            with_error, without_error
        ),
    );
}

#[test]
fn an_acoustic_run_is_the_same_on_one_and_two_threads() {
    // 4096 point masses (the engine's parallel threshold) on a TDMA
    // network with losses: a 150 m rated range over a 100 m grid, and the
    // leader broadcast from its start at the grid's corner, in range of a
    // few followers only (250 m at most). The receivers' seeded streams
    // decide, whatever the thread count.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("net.toml");
    std::fs::write(
        &file,
        r#"
seed = 3
[time]
duration = 30.0
dt = 0.05
h = 0.1
record_interval = 5.0
[followers]
layout = "grid"
n = 4096
spacing = 100.0
origin = [0.0, 0.0]
[graph]
kind = "ring"
weight = 1.0
leader_all = 0.5
[law]
kind = "B"
alpha = 1.0
beta = 0.5
gamma = 0.2
[leader]
kind = "constant_velocity"
start = [0.0, 0.0]
velocity = [1.0, 0.0]
[metrics]
min_distance = false
[channel]
access = "tdma"
modem = "whoi-psk-5000"
rated_range = 150.0
max_range = 250.0
prediction = "constant_velocity"
leader = "broadcast"
"#,
    )
    .unwrap();
    let [one, two] = series_on_one_and_two_threads(&file, dir.path());
    assert_eq!(one, two);
    let s = run(file.to_str().unwrap(), &dir.path().join("s"), &[]);
    // A 0.818 s slot: in 30 s the leader and the first 36 followers send;
    // the leader's one frame reaches a handful of followers (some lost to
    // the budget at 200-250 m), the rest are beyond range.
    let net = &s["network"];
    assert_eq!(net["transmitted"], 37, "{net}");
    assert_eq!(net["leader"], "broadcast");
    assert!(net["lost_snr"].as_u64().unwrap() > 0, "{net}");
    assert!(net["out_of_range"].as_u64().unwrap() > 4000, "{net}");
    assert!(s["packets"]["delivered"].as_u64().unwrap() > 0);
}

#[test]
fn mistakes_in_the_network_keys_name_their_field() {
    let cases: &[(&str, &str)] = &[
        ("channel.bit_rate=-5", "channel.bit_rate"),
        ("channel.max_range=0", "channel.max_range"),
        ("channel.modem=\"nope\"", "channel.modem"),
        ("channel.access=\"carrier_pigeon\"", "channel.access"),
        ("channel.prediction=\"kalman\"", "channel.prediction"),
        ("channel.guard=-1", "channel.guard"),
        ("channel.frame_bytes=0", "channel.frame_bytes"),
    ];
    for (set, field) in cases {
        let o = shoal(&["check", "remus/survey-acoustic", "--set", set]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(field), "{set}: {err}");
    }
    // Network keys without a network; a propagation stage with one.
    for (set, field) in [
        ("channel.modem=\"whoi-psk-500\"", "channel.modem"),
        (
            "channel.prediction=\"constant_velocity\"",
            "channel.prediction",
        ),
    ] {
        let o = shoal(&["check", "remus/survey", "--set", set]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(field) && err.contains("tdma"), "{set}: {err}");
    }
    let o = shoal(&[
        "check",
        "remus/survey-acoustic",
        "--set",
        "channel.propagation=true",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("channel.propagation"), "{}", stderr(&o));
}

/// Five point masses on a ring of unit weights, leader links 1, law B
/// with α = 1, receivers predicting, on a TDMA network whose slot the
/// guard stretches.
const HELD: &str = r#"
description = "five point masses on TDMA: a cycle that resonates and one that does not"
seed = 1
[time]
duration = 600.0
dt = 0.05
h = 0.1
record_interval = 0.5
[followers]
positions = [[-10.0, 5.0], [-12.0, -6.0], [-25.0, 12.0], [-22.0, -14.0], [-35.0, 0.0]]
[formation]
frame = "earth"
offsets = [[-10.0, 10.0], [-10.0, -10.0], [-20.0, 20.0], [-20.0, -20.0], [-30.0, 0.0]]
[graph]
kind = "ring"
weight = 1.0
leader_all = 1.0
[law]
kind = "B"
alpha = 1.0
beta = 0.01
gamma = 0.01
[leader]
kind = "constant_velocity"
start = [0.0, 0.0]
velocity = [1.0, 0.0]
[channel]
access = "tdma"
modem = "whoi-psk-5000"
max_range = 50.0
prediction = "constant_velocity"
"#;

#[test]
fn check_says_which_cycle_the_gains_allow_and_the_runs_agree() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("held.toml");
    std::fs::write(&file, HELD).unwrap();
    let f = file.to_str().unwrap();
    // guard 1 s: a 7.92 s cycle, on which predicting over the copies' age
    // overshoots the formation's modes; guard 3 s: 17.92 s, which decays.
    let check = |guard: &str| {
        let set = format!("channel.guard={guard}");
        let o = shoal(&["check", f, "--set", &set]);
        let j = shoal(&["check", f, "--set", &set, "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
        (o, v)
    };
    let (o, v) = check("1.0");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("NOT EXPECTED TO SETTLE") && out.contains("7.92 s TDMA cycle"),
        "{out}"
    );
    assert_eq!(v["network"]["held_loop"]["decays"], false);
    let g = v["network"]["held_loop"]["growth_per_cycle_with_prediction"]
        .as_f64()
        .unwrap();
    assert!(g > 1.5, "{g}");
    // Holding the copies instead would decay on the same cycle.
    let g0 = v["network"]["held_loop"]["growth_per_cycle_without_prediction"]
        .as_f64()
        .unwrap();
    assert!(g0 < 1.0, "{g0}");
    let (o, v) = check("3.0");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(!out.contains("NOT EXPECTED"), "{out}");
    assert_eq!(v["network"]["held_loop"]["decays"], true);
    assert!((v["network"]["cycle_s"].as_f64().unwrap() - 17.92).abs() < 0.01);
    // The runs: the first grows to kilometres, the second settles.
    let grows = run(f, &dir.path().join("g1"), &["channel.guard=1.0"]);
    let settles = run(f, &dir.path().join("g3"), &["channel.guard=3.0"]);
    assert!(grows["metrics"]["final_error"].as_f64().unwrap() > 1000.0);
    assert_eq!(grows["outcome"]["settled"], false);
    assert_eq!(settles["outcome"]["settled"], true);
    assert!(settles["metrics"]["final_error"].as_f64().unwrap() < 0.1);
}

#[test]
fn infante_survey_on_tdma_holds_looser_and_worse_without_prediction() {
    let dir = tempfile::tempdir().unwrap();
    let with = dir.path().join("with");
    let s = run("infante/survey-tidal-tdma", &with, &[]);
    assert_eq!(s["outcome"]["status"], "completed", "{}", s["outcome"]);
    assert!((s["network"]["cycle_s"].as_f64().unwrap() - 15.56).abs() < 1e-9);
    // The first leg ends at 330 s (600 m at up to 2.2 m/s, and the start).
    let with_error = max_error_after(&with, 330.0);
    assert!(with_error < 13.5, "{with_error}");
    let without = dir.path().join("without");
    let s0 = run_ending(
        "infante/survey-tidal-tdma",
        &without,
        &["channel.prediction=\"none\""],
        1,
    );
    let without_error = max_error_after(&without, 330.0);
    assert!(without_error > 20.0, "{without_error}");
    assert_eq!(s0["outcome"]["status"], "violated", "{}", s0["outcome"]);
    docs_state(
        "docs/scenarios.md",
        &format!(
            "within {:.1} m with prediction and {:.1} m without (2.6 m on the ideal channel)",
            with_error, without_error
        ),
    );
    // `check` sees it coming: copies up to 20.6 s old, predicted through
    // turns of φ_a = 0.093 m/s², leave about 10 m, wider than the 5 m band.
    let o = shoal(&["check", "infante/survey-tidal-tdma"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("NOT EXPECTED TO SETTLE: neighbours' copies"),
        "{out}"
    );
    assert!(
        out.contains("held copies") && out.contains("(decays)"),
        "{out}"
    );
    assert_eq!(s["outcome"]["settled"], false);
    // And on the REMUS survey, where the leader turns at 0.015 m/s², it
    // expects what the run does (settled within its 5 m band).
    let o = shoal(&["check", "remus/survey-acoustic"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{out}");
}
