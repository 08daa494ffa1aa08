//! End-to-end: formations in current fields (docs/theory.md
//! §4, "Currents and their estimation"): the bundled INFANTE surveys with and
//! without the on-board estimator, the double gyre, how much current the
//! design holds, determinism over threads, and the messages for mistakes in
//! `[environment] current` and `[vehicle.estimator]`.

mod common;
use common::{
    docs_state, json, max_error_after, series_on_one_and_two_threads, shoal, stderr, text,
};
use std::path::Path;

/// The end of the surveys' first leg (600 m at 1.5–2.2 m/s) (s).
const FIRST_LEG: f64 = 330.0;

fn run(scenario: &str, out: &Path, extra: &[&str]) {
    assert_eq!(run_code(scenario, out, extra), Some(0));
}

/// `shoal run scenario --quiet` into `out`: its exit code.
fn run_code(scenario: &str, out: &Path, extra: &[&str]) -> Option<i32> {
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
    o.status.code()
}

/// The largest distance between the current a follower meets and its
/// estimate, at or after `from` (s).
fn estimate_lag_after(dir: &Path, from: f64) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (t, agent) = (col("t"), col("agent"));
    let (cx, cy, ex, ey) = (col("cx"), col("cy"), col("cx_est"), col("cy_est"));
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| &x[agent] != "0" && x[t].parse::<f64>().unwrap() >= from)
        .map(|x| {
            let f = |k: usize| x[k].parse::<f64>().unwrap();
            (f(cx) - f(ex)).hypot(f(cy) - f(ey))
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_survey_holds_its_formation_in_an_unknown_tide_with_the_on_board_estimate() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("tide");
    run("infante/survey-tidal-dvl", &out, &["--no-plots"]);
    let late = max_error_after(&out, FIRST_LEG);
    assert!(late <= 5.0, "{late} m after the first leg");
    let lag = estimate_lag_after(&out, 120.0);
    assert!(lag < 1e-3, "estimate off by {lag} m/s after two minutes");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["diverged"], false);
    // check: every condition holds, and it says who knows the current.
    let o = shoal(&["check", "infante/survey-tidal-dvl", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["all_hold"], true);
    let line = j["current"].as_str().unwrap();
    assert!(
        line.contains("estimated on board") && line.contains("0.3"),
        "{line}"
    );
    assert!(j["current_warning"].is_null());
}

#[test]
fn without_the_estimate_the_same_tide_breaks_the_formation_and_check_warns() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("unknown");
    // Lost, the vehicles slip sideways with the sway thruster pinned, and
    // the surge force swings from limit to limit as their headings wander:
    // a chatter violation, exit 1.
    let code = run_code("infante/survey-tidal-unknown", &out, &["--no-plots"]);
    assert_eq!(code, Some(1));
    let s = json(&out.join("summary.json"));
    let v = &s["outcome"]["violations"];
    assert_eq!(
        (v[0]["kind"].as_str(), v[0]["actuator"].as_str()),
        (Some("chatter"), Some("tau_u")),
        "{v}"
    );
    let final_error = s["metrics"]["final_error"].as_f64().unwrap();
    assert!(final_error > 100.0, "{final_error}");
    docs_state(
        "docs/theory.md",
        &format!("the run ends {final_error:.0} m off"),
    );
    let o = shoal(&["check", "infante/survey-tidal-unknown"]);
    let t = text(&o);
    // The feed-forward and the sign term's amplitude exceed the sway limit
    // at the turns, so β against the disturbance decides nothing: undecided,
    // exit 1 (docs/theory.md §10).
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("[??  ] beta > unknown current's disturbance") && t.contains("the run decides"),
        "{t}"
    );
    assert!(
        t.contains("warning   the controllers do not know up to 0.3"),
        "{t}"
    );
    assert!(t.contains("[vehicle.estimator]"), "{t}");
    // The figures docs/theory.md §4 and §10 quote from this check, and the
    // disturbance estimate at the 0.05 m/s the survey already loses.
    let after = |t: &str, key: &str| -> f64 {
        let rest = &t[t.find(key).unwrap_or_else(|| panic!("{key}: {t}")) + key.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    let need = after(&t, "amplitude need ");
    let disturbance = after(&t, "disturbance acceleration (estimate) = ");
    docs_state(
        "docs/theory.md",
        &format!("(sway {need:.0} N of 800 N at a turn)"),
    );
    docs_state(
        "docs/theory.md",
        &format!("a disturbance estimate of {disturbance:.3} m/s² against its β = 0.12 in an unknown 0.3 m/s tide"),
    );
    let slow = text(&shoal(&[
        "check",
        "infante/survey-tidal-unknown",
        "--set",
        "environment.current.amplitude=0.05",
    ]));
    let disturbance = after(&slow, "disturbance acceleration (estimate) = ");
    docs_state(
        "docs/theory.md",
        &format!("a disturbance estimate of {disturbance:.3} m/s² at 0.05 m/s"),
    );
    // No estimator, no estimate columns; the true current is recorded.
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.ends_with(",fr,cx,cy"), "{header}");
}

#[test]
fn each_follower_estimates_the_double_gyre_where_it_is() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("gyre");
    run("infante/survey-gyre-dvl", &out, &[]);
    let late = max_error_after(&out, FIRST_LEG);
    assert!(late <= 5.0, "{late} m after the first leg");
    let lag = estimate_lag_after(&out, 60.0);
    assert!(lag < 0.03, "estimate off by {lag} m/s");
    // The followers meet different currents at the same instant.
    let mut r = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let at_600: Vec<f64> = rows
        .iter()
        .filter(|x| &x[0] == "600" && &x[1] != "0")
        .map(|x| x[20].parse().unwrap())
        .collect();
    let spread = at_600.iter().cloned().fold(f64::MIN, f64::max)
        - at_600.iter().cloned().fold(f64::MAX, f64::min);
    assert!(at_600.len() == 5 && spread > 0.02, "{at_600:?}");
    // Looked at by a person once; here: it is drawn.
    assert!(out.join("current.png").exists());
    // The figures docs/theory.md §4 gives: how fast the current changes
    // along a track, the formation held with T = 5 s, lost with T = 30 s.
    let rate = current_rate(&out);
    docs_state(
        "docs/theory.md",
        &format!("changing at up to {rate:.1e} m/s² along its track"),
    );
    docs_state(
        "docs/theory.md",
        &format!("T = 5 s holds the formation within {late:.1} m after the first leg (estimates within 0.03 m/s)"),
    );
    let slow = tmp.path().join("gyre-30");
    run(
        "infante/survey-gyre-dvl",
        &slow,
        &["--no-plots", "--set", "vehicle.estimator.time_constant=30"],
    );
    let strays = per_follower_max_after(&slow, FIRST_LEG);
    let (lo, hi) = strays
        .iter()
        .fold((f64::MAX, 0.0_f64), |(l, h), &e| (l.min(e), h.max(e)));
    docs_state(
        "docs/theory.md",
        &format!("T = 30 s lets it stray {lo:.0}–{hi:.0} m"),
    );
}

/// Each follower's largest position error at or after `from` (s).
fn per_follower_max_after(dir: &Path, from: f64) -> Vec<f64> {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (t, agent, ex, ey) = (col("t"), col("agent"), col("ex"), col("ey"));
    let mut worst = std::collections::BTreeMap::<String, f64>::new();
    for x in r.records().map(|x| x.unwrap()) {
        if &x[agent] != "0" && x[t].parse::<f64>().unwrap() >= from {
            let f = |k: usize| x[k].parse::<f64>().unwrap();
            let e = worst.entry(x[agent].to_string()).or_default();
            *e = e.max(f(ex).hypot(f(ey)));
        }
    }
    worst.into_values().collect()
}

/// The fastest change of the current a follower meets along its track
/// (m/s²), between consecutive records.
fn current_rate(dir: &Path) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (t, agent, cx, cy) = (col("t"), col("agent"), col("cx"), col("cy"));
    let mut last = std::collections::HashMap::<String, [f64; 3]>::new();
    let mut fastest = 0.0_f64;
    for x in r.records().map(|x| x.unwrap()) {
        let f = |k: usize| x[k].parse::<f64>().unwrap();
        let now = [f(t), f(cx), f(cy)];
        if let Some(p) = last.insert(x[agent].to_string(), now) {
            if now[0] > p[0] {
                fastest = fastest.max((now[1] - p[1]).hypot(now[2] - p[2]) / (now[0] - p[0]));
            }
        }
    }
    fastest
}

#[test]
fn the_estimate_holds_a_0_3_m_s_current_from_every_direction() {
    // What sweeps/current-infante-dvl.toml maps (docs/theory.md §4): the
    // formation back within 5 m by the end of the first leg for every
    // direction at 0.3 m/s; without the estimate, not even at 0.1 m/s.
    let tmp = tempfile::tempdir().unwrap();
    for d in [0, 45, 90, 135, 180, 225, 270, 315] {
        let dir = format!("environment.current.direction={d}.0");
        let out = tmp.path().join(format!("dvl{d}"));
        run(
            "infante/survey-tidal-dvl",
            &out,
            &[
                "--no-plots",
                "--set",
                &dir,
                "--set",
                "metrics.settle_band=5.0",
            ],
        );
        let s = json(&out.join("summary.json"));
        let settled = s["metrics"]["settling_time"].as_f64();
        assert!(
            settled.is_some_and(|t| t <= FIRST_LEG),
            "{d} deg: {settled:?}"
        );
    }
    let out = tmp.path().join("unknown");
    run(
        "infante/survey-tidal-unknown",
        &out,
        &[
            "--no-plots",
            "--set",
            "environment.current.amplitude=0.1",
            "--set",
            "environment.current.direction=45.0",
        ],
    );
    assert!(max_error_after(&out, FIRST_LEG) > 5.0);
}

#[test]
fn a_swarm_in_a_current_field_is_bit_identical_on_one_and_two_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("swarm-gyre.toml");
    std::fs::write(
        &file,
        r#"
description = "single integrators drifting in a tide and a double gyre, law F"
seed = 3
[time]
duration = 20.0
dt = 0.05
h = 0.1
record_interval = 5.0
[vehicle]
model = "single_integrator"
[followers]
layout = "grid"
n = 3000
spacing = 10.0
origin = [0.0, 0.0]
[formation]
frame = "earth"
from_initial = true
[graph]
kind = "knn"
k = 4
leader_nearest = 5
[law]
kind = "F"
alpha = 0.5
beta = 0.2
[leader]
kind = "constant_velocity"
start = [0.0, 0.0]
velocity = [0.5, 0.0]
[[environment.current]]
kind = "tidal"
amplitude = 0.1
direction = 90
period = 600.0
[[environment.current]]
kind = "double_gyre"
speed = 0.2
scale = 300.0
epsilon = 0.2
period = 60.0
"#,
    )
    .unwrap();
    let [one, two] = series_on_one_and_two_threads(&file, tmp.path());
    assert!(one == two, "time series differ between 1 and 2 threads");
    let csv = String::from_utf8(one).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",uy,cx,cy"));
}

#[test]
fn mistakes_in_currents_and_estimators_name_the_field_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/infante/survey-tidal-dvl.toml"),
    )
    .unwrap();
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            "kind = \"tidal\"",
            "kind = \"tide\"",
            "environment.current.kind",
            "`tide` is not one of: constant, shear, tidal, double_gyre",
        ),
        (
            "amplitude = 0.3\n",
            "",
            "environment.current.amplitude",
            "is required",
        ),
        (
            "direction = 30.0\n",
            "direction = 30.0\nspeed = 1.0\n",
            "environment.current.speed",
            "unknown field for kind = \"tidal\"",
        ),
        (
            "amplitude = 0.3",
            "amplitude = \"fast\"",
            "environment.current.amplitude",
            "must be a number",
        ),
        (
            "kind = \"dvl\"",
            "kind = \"usbl\"",
            "vehicle.estimator.kind",
            "`usbl` is not one of: dvl",
        ),
        (
            "time_constant = 10.0",
            "time_constant = -1.0",
            "vehicle.estimator.time_constant",
            "must be finite and > 0",
        ),
    ];
    for (k, (from, to, field, message)) in cases.iter().enumerate() {
        assert!(base.contains(from), "{from}");
        let path = tmp.path().join(format!("bad{k}.toml"));
        std::fs::write(&path, base.replacen(from, to, 1)).unwrap();
        let o = shoal(&["check", path.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(field) && e.contains(message), "{e}");
        // file:line:column names where.
        assert!(e.contains(&format!("bad{k}.toml:")), "{e}");
    }
    // A fixed estimate beside an estimator is a contradiction.
    let both = base.replacen("k_v = 0.5", "k_v = 0.5\ncurrent_estimate = [0.1, 0.0]", 1);
    let path = tmp.path().join("both.toml");
    std::fs::write(&path, both).unwrap();
    let o = shoal(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("conflicts with vehicle.estimator"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_remus_survey_holds_in_an_unknown_tide_with_its_dvl_estimate_and_breaks_without() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("remus-tide");
    run("remus/survey-tidal-dvl", &out, &["--no-plots"]);
    // The first leg of remus/survey: 600 m at 1.5 m/s.
    let held = max_error_after(&out, 400.0);
    assert!(held <= 5.0, "{held} m after the first leg");
    let lag = estimate_lag_after(&out, 120.0);
    assert!(lag < 0.01, "estimate off by {lag} m/s after two minutes");
    docs_state(
        "docs/theory.md",
        &format!(
            "within {held:.1} m after the first leg, the estimate within 1 cm/s after two minutes"
        ),
    );
    let o = shoal(&["check", "remus/survey-tidal-dvl", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["all_hold"], true);
    assert!(j["current"]
        .as_str()
        .unwrap()
        .contains("estimated on board"));
    assert!(j["current_warning"].is_null());
    // Without the estimate: the formation breaks, and check warns.
    let out = tmp.path().join("remus-unknown");
    run("remus/survey-tidal-unknown", &out, &["--no-plots"]);
    let late = max_error_after(&out, 400.0);
    assert!(late > 50.0, "{late} m: the unknown tide should break it");
    for quote in [
        format!("the followers stray up to {late:.0} m"),
        format!("tide {held:.1} m with the DVL estimate, {late:.0} m without"),
        format!("expected not to hold, and it strays {late:.0} m"),
    ] {
        docs_state("docs/theory.md", &quote);
    }
    let o = shoal(&["check", "remus/survey-tidal-unknown"]);
    let t = text(&o);
    assert!(
        t.contains("warning   the guidance does not know the current"),
        "{t}"
    );
    // The guidance's authority against the tide's 0.26 m/s along x:
    // (0.3 - 0.26) / 5 s = 0.008 m/s^2, below the turns' 0.017 m/s^2.
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("NOT EXPECTED TO HOLD: the guidance does not know the current, 0.259808 m/s of it along x"),
        "{t}"
    );
    assert!(
        t.contains("= 0.008038 m/s^2, below the 0.017263 m/s^2"),
        "{t}"
    );
    docs_state("docs/theory.md", "(turns ask 0.0173 m/s² along x) the 0.3 m/s tide towards 30° leaves (0.3 − 0.26)/5 = 0.008 m/s²");
}

/// The guided-vehicle estimate on both sides of its threshold
/// (docs/theory.md §12): half the tide (0.15 m/s, 0.13 along x) leaves the
/// guidance 0.034 m/s^2 against the current; check passes and the run holds
/// 5 m after the first leg. Along y at 0.25 m/s it leaves 0.01 m/s^2; check
/// says it will not hold, and the run strays.
#[test]
fn the_guided_current_estimate_separates_a_tide_that_holds_from_one_that_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    for (set, holds) in [
        (
            [
                "environment.current.amplitude=0.15",
                "environment.current.direction=30",
            ],
            true,
        ),
        (
            [
                "environment.current.amplitude=0.25",
                "environment.current.direction=90",
            ],
            false,
        ),
    ] {
        let mut args = vec!["check", "remus/survey-tidal-unknown"];
        for s in &set {
            args.extend(["--set", s]);
        }
        let c = shoal(&args);
        assert_eq!(
            c.status.code(),
            Some(if holds { 0 } else { 1 }),
            "{set:?}: {}",
            text(&c)
        );
        let out = tmp.path().join(set[0].replace('=', "-"));
        let mut extra = vec!["--no-plots"];
        for s in &set {
            extra.extend(["--set", s]);
        }
        run("remus/survey-tidal-unknown", &out, &extra);
        let late = max_error_after(&out, 400.0);
        assert_eq!(late <= 5.0, holds, "{set:?}: {late} m after the first leg");
    }
    // Where the sweep finds the estimate wrong: it predicts a hold, and the
    // run strays (the figures docs/theory.md §12 gives).
    for (direction, speed, quote) in [
        (
            "45",
            "0.3",
            "0.3 m/s towards 45° ((0.3 − 0.212)/5 = 0.0176 m/s² against 0.0173; {} m)",
        ),
        (
            "90",
            "0.2",
            "0.2 m/s towards 90° ({} m against the 5 m band)",
        ),
    ] {
        let set = [
            format!("environment.current.amplitude={speed}"),
            format!("environment.current.direction={direction}"),
        ];
        let c = shoal(&[
            "check",
            "remus/survey-tidal-unknown",
            "--set",
            &set[0],
            "--set",
            &set[1],
        ]);
        assert_eq!(c.status.code(), Some(0), "{set:?}: {}", text(&c));
        let out = tmp.path().join(format!("miss-{direction}"));
        run(
            "remus/survey-tidal-unknown",
            &out,
            &["--no-plots", "--set", &set[0], "--set", &set[1]],
        );
        let late = max_error_after(&out, 400.0);
        assert!(late > 5.0, "{set:?}: {late} m");
        let late = if late < 10.0 {
            format!("{late:.1}")
        } else {
            format!("{late:.0}")
        };
        docs_state("docs/theory.md", &quote.replace("{}", &late));
    }
}

#[test]
fn a_formation_that_strays_after_the_first_leg_has_not_settled() {
    // remus/survey-tidal-unknown ends back on its points (the last leg runs
    // with the tide) but strays hundreds of metres on the legs before: not
    // settled, the follower and time named. With the current estimated
    // (remus/survey-tidal-dvl) it holds the 5 m band after the first leg.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("unknown");
    run("remus/survey-tidal-unknown", &out, &["--no-plots"]);
    let s = json(&out.join("summary.json"));
    let o = &s["outcome"];
    assert_eq!(o["settled"], false, "{o}");
    assert_eq!(o["followers_outside_band"], 0, "ends inside: {o}");
    let after = o["settle_after"].as_f64().unwrap();
    assert!(
        (after - 300.0).abs() < 1e-6,
        "the first leg: 450 m at 1.5 m/s"
    );
    let t = o["strayed"]["t"].as_f64().unwrap();
    assert!(t > after + 1000.0, "{o}");
    assert!(s["metrics"]["settling_time"].is_null());
    let p = o["problems"][0].as_str().unwrap();
    assert!(
        p.contains("after the transient") && p.contains("5 m band"),
        "{p}"
    );
    let out = tmp.path().join("dvl");
    run("remus/survey-tidal-dvl", &out, &["--no-plots"]);
    let s = json(&out.join("summary.json"));
    assert_eq!(s["outcome"]["settled"], true, "{}", s["outcome"]);
    assert!(s["metrics"]["settling_time"].as_f64().unwrap() < after);
    assert!(s["outcome"]["strayed"].is_null());
    // settle_after set in the file moves the window.
    let out = tmp.path().join("late");
    run(
        "remus/survey-tidal-unknown",
        &out,
        &["--no-plots", "--set", "metrics.settle_after=2400"],
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["outcome"]["settled"], true, "{}", s["outcome"]);
}

/// `sweeps/current-remus-unknown.toml` against `check`'s estimate, point by
/// point: where the estimate is right and where not (the figures
/// docs/theory.md §12 and docs/sweeps.md give).
#[test]
fn the_remus_current_map_and_the_guided_estimate_agree_where_the_docs_say() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("map");
    let o = shoal(&[
        "sweep",
        "sweeps/current-remus-unknown",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (speed, dir, settled) = (
        col("environment.current.amplitude"),
        col("environment.current.direction"),
        col("settling_time"),
    );
    let (mut right, mut wrong, mut held_up_to) = (0, Vec::new(), [0.0_f64; 2]);
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    for row in &rows {
        let (v, d): (f64, f64) = (row[speed].parse().unwrap(), row[dir].parse().unwrap());
        let held = !row[settled].is_empty();
        let (a, b) = (
            format!("environment.current.amplitude={v}"),
            format!("environment.current.direction={d}"),
        );
        let c = shoal(&[
            "check",
            "remus/survey-tidal-unknown",
            "--no-pilot",
            "--set",
            &a,
            "--set",
            &b,
        ]);
        let predicted = c.status.code() == Some(0);
        if predicted == held {
            right += 1;
        } else {
            wrong.push((v, d));
        }
        // Along x (0°) and y (90°): the fastest tide held, all slower ones held too.
        for (k, axis) in [0.0, 90.0].iter().enumerate() {
            let slower_held = rows
                .iter()
                .filter(|x| {
                    x[dir].parse::<f64>().unwrap() == *axis && x[speed].parse::<f64>().unwrap() <= v
                })
                .all(|x| !x[settled].is_empty());
            if d == *axis && slower_held {
                held_up_to[k] = held_up_to[k].max(v);
            }
        }
    }
    assert_eq!(
        wrong,
        [(0.2, 90.0), (0.3, 45.0)],
        "points where check is wrong"
    );
    let total = rows.len();
    docs_state(
        "docs/theory.md",
        &format!("it is right on {right} of the {total} points"),
    );
    docs_state(
        "docs/sweeps.md",
        &format!("estimate of that limit is right on {right} of its {total} points"),
    );
    docs_state(
        "docs/sweeps.md",
        &format!(
            "holds 5 m after the first leg up to {} m/s along x, {} m/s along y",
            held_up_to[0], held_up_to[1]
        ),
    );
}
