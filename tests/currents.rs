//! End-to-end: formations in current fields (docs/theory.md
//! §4, "Currents and their estimation"): the bundled INFANTE surveys with and
//! without the on-board estimator, the double gyre, how much current the
//! design holds, determinism over threads, and the messages for mistakes in
//! `[environment] current` and `[vehicle.estimator]`.

mod common;
use common::{json, max_error_after, series_on_one_and_two_threads, shoal, stderr, text};
use std::path::Path;

/// The end of the surveys' first leg (600 m at 1.5–2.2 m/s) (s).
const FIRST_LEG: f64 = 330.0;

fn run(scenario: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    assert!(o.status.success(), "{}", text(&o));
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
    run("infante/survey-tidal-unknown", &out, &["--no-plots"]);
    let s = json(&out.join("summary.json"));
    let final_error = s["metrics"]["final_error"].as_f64().unwrap();
    assert!(final_error > 100.0, "{final_error}");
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
    let late = max_error_after(&out, 400.0);
    assert!(late <= 5.0, "{late} m after the first leg");
    let lag = estimate_lag_after(&out, 120.0);
    assert!(lag < 0.01, "estimate off by {lag} m/s after two minutes");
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

/// Why the INFANTE survey loses an unknown current (docs/theory.md §10): at
/// 0.1 m/s it strays 63 m after the first leg, and holds with unlimited
/// thrust, h = 0.1 s or a steady leader speed — the exact sign term's
/// chatter clipped at the thrusters, not a lack of β.
#[test]
fn the_infante_survey_loses_an_unknown_current_to_thrust_clipping() {
    let tmp = tempfile::tempdir().unwrap();
    let tide = "environment.current.amplitude=0.1";
    for (extra, want, tol) in [
        (None, 63.2, 0.5),
        (Some("vehicle.unlimited=true"), 2.9, 0.1),
        (Some("time.h=0.1"), 0.4, 0.1),
        (Some("leader.speed_max=1.5"), 2.6, 0.1),
    ] {
        let out = tmp.path().join(extra.unwrap_or("plain").replace('=', "-"));
        let mut args = vec!["--no-plots", "--set", tide];
        if let Some(e) = extra {
            args.extend(["--set", e]);
        }
        run("infante/survey-tidal-unknown", &out, &args);
        let late = max_error_after(&out, 330.0);
        assert!(
            (late - want).abs() < tol,
            "{extra:?}: {late} m after the first leg"
        );
    }
}
