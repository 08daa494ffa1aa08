//! End-to-end: what counts as success besides tracking (docs/theory.md
//! §14): the followers' separation and the depth envelope, watched at every
//! sample, a violation named in the outcome with exit 1, and seen by
//! sweeps and `tune`.

mod common;
use common::{docs_state, json, shoal, text};
use serde_json::Value;
use std::path::Path;

/// Runs `scenario` into `out` with `extra` arguments: the exit code and
/// the summary.
fn run(scenario: &str, out: &Path, extra: &[&str]) -> (Option<i32>, Value) {
    let mut args = vec![
        "run",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    let summary = json(&out.join("summary.json"));
    (o.status.code(), summary)
}

#[test]
fn the_acoustic_infante_survey_lets_hulls_pass_closer_than_the_safety_distance_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let (sc, pair) = ("infante/acoustic-law-b", [3, 5]);
    let out = tmp.path().join("acoustic");
    let (code, s) = run(sc, &out, &[]);
    assert_eq!(code, Some(1), "{sc}: a violated run exits 1");
    let o = &s["outcome"];
    assert_eq!(o["status"], "violated", "{sc}: {o}");
    let v = &o["violations"][0];
    assert_eq!(v["kind"], "separation", "{v}");
    assert_eq!(v["agents"], serde_json::json!(pair), "{v}");
    // The default: 1.5 INFANTE hull lengths.
    assert_eq!(v["limit"], 6.323, "{v}");
    let (d, t) = (v["distance"].as_f64().unwrap(), v["t"].as_f64().unwrap());
    assert!(d < 6.323 && v["samples"].as_u64().unwrap() > 0, "{v}");
    assert!(v["message"]
        .as_str()
        .unwrap()
        .contains(&format!("followers {} and {}", pair[0], pair[1])));
    // The same figure in summary.json's safety and in metrics.
    assert_eq!(s["safety"]["min_separation"]["distance"].as_f64(), Some(d));
    assert_eq!(s["metrics"]["min_distance"].as_f64(), Some(d));
    docs_state(
        "docs/theory.md",
        &format!(
            "`{sc}`: followers {} and {} {d:.2} m apart at t = {t} s",
            pair[0], pair[1]
        ),
    );
    // Not watched: the same run completes (it still does not settle in
    // its turns, which is no violation).
    let off = tmp.path().join("acoustic-off");
    let (code, s) = run(sc, &off, &["--set", "safety.distance=0"]);
    assert_eq!(code, Some(0), "{sc} without a safety distance");
    assert_eq!(s["outcome"]["status"], "completed");
    assert!(s["safety"].is_null());
}

#[test]
fn every_other_vessel_and_remus_scenario_keeps_its_distance_and_envelope() {
    let tmp = tempfile::tempdir().unwrap();
    let mut closest = (f64::INFINITY, String::new());
    let mut others = f64::INFINITY;
    for sc in common::bundled() {
        let vessel = sc.starts_with("infante/") || sc.starts_with("remus/");
        if !vessel || sc.ends_with("acoustic-law-b") {
            continue;
        }
        let out = tmp.path().join(sc.replace('/', "_"));
        let (_, s) = run(&sc, &out, &[]);
        let kinds: Vec<&str> = s["outcome"]["violations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v["kind"].as_str().unwrap())
            .collect();
        assert!(
            !kinds.contains(&"separation") && !kinds.contains(&"depth"),
            "{sc}: {}",
            s["outcome"]
        );
        let w = &s["safety"];
        assert!(w["distance"].as_f64().unwrap() > 2.0, "{sc}: {w}");
        let d = w["min_separation"]["distance"].as_f64().unwrap();
        if sc.starts_with("remus/") {
            assert_eq!(w["depth_limits"], serde_json::json!([1.0, 100.0]), "{sc}");
            assert!(w["depth"]["shallowest"]["z"].as_f64().unwrap() > 1.0);
            assert_eq!(w["samples_outside_depth"], 0);
        }
        // The crossings come close by design (tests/safety_filter.rs).
        if sc.contains("crossing") {
            continue;
        }
        if d < closest.0 {
            others = others.min(closest.0);
            closest = (d, sc.clone());
        } else {
            others = others.min(d);
        }
    }
    // The leader-frame survey comes closest: above its 6.323 m.
    assert_eq!(closest.1, "infante/survey-law-b");
    assert!(closest.0 > 6.323, "{closest:?}");
    assert!(others > 12.0, "{others}");
    docs_state(
        "docs/theory.md",
        &format!(
            "`infante/survey-law-b` keeps {:.2} m; every other vessel and REMUS scenario more than 12 m",
            closest.0
        ),
    );
}

#[test]
fn a_follower_below_its_rated_depth_during_the_run_is_a_violation() {
    // remus/depth-change's formation points reach 35 m; its followers
    // overshoot them by 0.28 m on the way down (docs/theory.md §12). A
    // rated depth of 35.1 m admits the file and is broken in the run.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("dc");
    let o = shoal(&[
        "run",
        "remus/depth-change",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--set",
        "vehicle.envelope.rated_depth=35.1",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("outcome    VIOLATED"), "{t}");
    assert!(t.contains("depth envelope: follower 5 at 35.283 m"), "{t}");
    let s = json(&out.join("summary.json"));
    let v = &s["outcome"]["violations"][0];
    assert_eq!(
        (&v["kind"], &v["agent"]),
        (&"depth".into(), &5.into()),
        "{v}"
    );
    assert!(v["z"].as_f64().unwrap() > 35.1 && v["first"]["t"].as_f64() <= v["t"].as_f64());
    // The bundled envelope: no violation.
    let (code, s) = run("remus/depth-change", &tmp.path().join("ok"), &[]);
    assert_eq!(
        (code, &s["outcome"]["status"]),
        (Some(0), &"completed".into())
    );
}

#[test]
fn a_seabed_bounds_the_envelope_at_load_and_in_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    // remus/depth-change's formation points reach 35 m and its followers
    // overshoot them by 0.28 m: a seabed at 36.1 m (1 m of bottom
    // clearance: 35.1 m) admits the file and is broken in the run.
    let out = tmp.path().join("seabed");
    let (code, s) = run(
        "remus/depth-change",
        &out,
        &["--set", "environment.seabed=36.1"],
    );
    assert_eq!(code, Some(1));
    assert_eq!(s["safety"]["depth_limits"], serde_json::json!([1.0, 35.1]));
    let v = &s["outcome"]["violations"][0];
    assert_eq!(v["kind"], "depth", "{v}");
    assert!(v["z"].as_f64().unwrap() > 35.1, "{v}");
    // Deep enough: the rated depth again.
    let (code, s) = run(
        "remus/depth-change",
        &tmp.path().join("deep"),
        &["--set", "environment.seabed=500"],
    );
    assert_eq!(code, Some(0));
    assert_eq!(s["safety"]["depth_limits"], serde_json::json!([1.0, 100.0]));
    // At load: a formation point below the seabed's clearance, a seabed
    // with no water left, one that is not a depth, point masses, and a
    // planar fleet flying at or below it. Exit 2, naming the field.
    for (sc, set, field, says) in [
        (
            "remus/depth-change",
            "environment.seabed=35.5",
            "formation.offsets",
            "1 m above the seabed at 35.5 m",
        ),
        (
            "remus/survey",
            "environment.seabed=1.5",
            "environment.seabed",
            "leaves no water",
        ),
        (
            "remus/survey",
            "environment.seabed=-3",
            "environment.seabed",
            "> 0",
        ),
        (
            "paper/fig5",
            "environment.seabed=30",
            "environment.seabed",
            "point masses",
        ),
        (
            "infante/survey-tidal-dvl",
            "environment.seabed=15",
            "environment.depth",
            "seabed at 15 m",
        ),
    ] {
        let o = shoal(&["check", sc, "--set", set]);
        let e = text(&o);
        assert_eq!(o.status.code(), Some(2), "{sc} {set}: {e}");
        assert!(
            e.contains(&format!("field `{field}`")) && e.contains(says),
            "{e}"
        );
    }
}

#[test]
fn a_bad_safety_distance_names_its_field() {
    let o = shoal(&[
        "check",
        "infante/survey-law-b",
        "--set",
        "safety.distance=-1.0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = text(&o);
    assert!(
        e.contains("safety.distance") && e.contains("must be finite and > 0"),
        "{e}"
    );
    // A value of the wrong type through --set: the field, and in the file
    // the line of the table it lands in (the override adds the key).
    let o = shoal(&[
        "check",
        "infante/survey-law-b",
        "--set",
        "safety.distance=\"far\"",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = text(&o);
    assert!(e.contains("field `safety.distance`: invalid type"), "{e}");
    let o = shoal(&["check", "infante/survey-law-b", "--set", "time.h=\"far\""]);
    let e = text(&o);
    let h_line = 1 + std::fs::read_to_string("scenarios/infante/survey-law-b.toml")
        .unwrap()
        .lines()
        .position(|l| l.starts_with("h ="))
        .unwrap();
    assert!(
        e.contains(&format!(
            "survey-law-b.toml:{h_line}:1: field `time.h`: invalid type"
        )),
        "{e}"
    );
    // In a file: its line and column too.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("far.toml");
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/infante/survey-law-b.toml"),
    )
    .unwrap();
    let line = base.lines().count() + 2;
    std::fs::write(&file, format!("{base}\n[safety]\ndistance = \"far\"\n")).unwrap();
    let o = shoal(&["check", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = text(&o);
    assert!(
        e.contains(&format!(
            "far.toml:{}:12: field `safety.distance`: invalid type",
            line + 1
        )),
        "{e}"
    );
    let o = shoal(&["check", "infante/survey-law-b", "--set", "safety.radius=3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("radius"), "{}", text(&o));
}

#[test]
fn sweeps_count_violated_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("sep.toml");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/infante/acoustic-law-b.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"sep\"\nbase = \"{}\"\nseeds = 1\nmetrics = [\"min_distance\"]\n[[axis]]\nkey = \"safety.distance\"\nvalues = [3.0, 4.0, 6.0]\n",
            base.display()
        ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = shoal(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let violated: Vec<String> = r
        .records()
        .map(|x| x.unwrap()[col("violated")].to_string())
        .collect();
    // With the sweep's seed (0; the file's is 1) it passes 3.57 m apart:
    // within 4 m and 6 m, not within 3 m.
    assert_eq!(violated, ["false", "true", "true"]);
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary
        .lines()
        .next()
        .unwrap()
        .contains("diverged_fraction,violated_fraction"));
}

/// Two followers asked to hold the same point: every candidate that tracks
/// collides, so tune finds nothing to write.
#[test]
fn tune_never_writes_gains_whose_run_collides() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("same-point.toml");
    std::fs::write(
        &file,
        r#"
description = "two double integrators asked to hold one point"
[time]
duration = 60.0
dt = 0.05
h = 0.1
[followers]
positions = [[-40.0, 0.0], [40.0, 0.0]]
[graph]
kind = "edges"
edges = [[1, 2]]
leader = [1.0, 1.0]
[formation]
offsets = [[0.0, 0.0], [0.0, 0.0]]
[law]
kind = "B"
alpha = 1.0
beta = 1.0
gamma = 0.5
sign = "boundary_layer"
epsilon = 1.0
[leader]
kind = "constant_velocity"
velocity = [1.0, 0.0]
[safety]
distance = 2.0
"#,
    )
    .unwrap();
    let out = tmp.path().join("tune");
    let o = shoal(&[
        "tune",
        file.to_str().unwrap(),
        "--budget",
        "24",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    // Every candidate simulated collides (the others `check` rejects).
    let violated = hist.lines().filter(|l| l.contains(",violated,")).count();
    assert!(violated >= 5, "{hist}");
    assert!(!hist.lines().any(|l| l.contains(",ok,")), "{hist}");
    assert!(!out.join("tuned.toml").exists());
}

#[test]
fn the_separation_plot_marks_the_closest_pair_against_the_safety_distance() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plots");
    let o = shoal(&[
        "run",
        "infante/acoustic-law-b",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(out.join("separation.png").is_file());
    let svg = std::fs::read_to_string(out.join("separation.svg")).unwrap();
    for label in [
        "least separation",
        "d_s = 6.323 m",
        "violated",
        "followers 3, 5",
        "t = 362",
    ] {
        assert!(svg.contains(label), "separation.svg lacks {label:?}");
    }
    // Point masses have no hull: no safety distance by default, no panel.
    let fig5 = tmp.path().join("fig5");
    let o = shoal(&[
        "run",
        "paper/fig5",
        "--out",
        fig5.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!fig5.join("separation.png").exists());
}

/// The worst follower's fraction of the samples in which actuator `name`
/// reversed across more than half its range, from a summary.
fn reversing(s: &Value, name: &str) -> f64 {
    s["actuators"][name]["worst"]["fraction"].as_f64().unwrap()
}

/// The largest fraction over a summary's actuators, and its actuator.
fn worst_actuator(s: &Value) -> (f64, String) {
    let a = s["actuators"].as_object().unwrap();
    a.iter()
        .filter(|(_, v)| v.is_object())
        .map(|(k, v)| (v["worst"]["fraction"].as_f64().unwrap(), k.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn no_bundled_vessel_chatters_but_the_lost_survey_and_exact_signs_would() {
    let tmp = tempfile::tempdir().unwrap();
    let mut most = (0.0, String::new());
    for sc in common::bundled() {
        let vessel = sc.starts_with("infante/") || sc.starts_with("remus/");
        if !vessel {
            continue;
        }
        let out = tmp.path().join(sc.replace('/', "_"));
        let (_, s) = run(&sc, &out, &[]);
        assert_eq!(s["actuators"]["limit"], 0.05, "{sc}");
        let (f, name) = worst_actuator(&s);
        let chatter = s["outcome"]["violations"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v["kind"] == "chatter");
        // The one run over the limit is the one that shows a failure.
        if sc == "infante/survey-tidal-unknown" {
            assert!(chatter && name == "tau_u" && f > 0.05, "{sc}: {f} {name}");
            docs_state(
                "docs/theory.md",
                &format!(
                    "`infante/survey-tidal-unknown`'s surge force ({:.1} %)",
                    100.0 * f
                ),
            );
            continue;
        }
        assert!(!chatter && f <= 0.05, "{sc}: {name} reverses in {f}");
        if f > most.0 {
            most = (f, sc);
        }
    }
    docs_state(
        "docs/theory.md",
        &format!(
            "every bundled vessel actuator reverses in at most {:.1} % of the samples",
            100.0 * most.0
        ),
    );
    // The same law B surveys with an exact sgn: the yaw moment swings back
    // across half its range in a large part of the samples.
    let mut yaw = Vec::new();
    for sc in [
        "infante/survey-law-b",
        "infante/acoustic-law-b",
        "infante/survey-tidal-dvl",
        "infante/survey-gyre-dvl",
    ] {
        let file = common::with_exact_sign(sc, tmp.path());
        let out = tmp.path().join(format!("{}-exact", sc.replace('/', "_")));
        let (code, s) = run(&file, &out, &[]);
        assert_eq!(code, Some(1), "{sc} exact");
        yaw.push(reversing(&s, "tau_r"));
    }
    let (lo, hi) = yaw
        .iter()
        .fold((f64::MAX, 0.0_f64), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(lo > 0.25, "{yaw:?}");
    docs_state(
        "docs/theory.md",
        &format!(
            "reversed the yaw moment across half its range in {:.0}–{:.0} % of their samples",
            100.0 * lo,
            100.0 * hi
        ),
    );
    // The REMUS fleet with the weights it had: a weave, and a violation.
    let out = tmp.path().join("weave");
    let (code, s) = run(
        "remus/fleet-law-s",
        &out,
        &["--set", "law.b=0.004", "--set", "law.b0=0.08"],
    );
    assert_eq!(code, Some(1));
    let f = reversing(&s, "rudder");
    assert!(f > 0.1, "{f}");
    docs_state(
        "docs/theory.md",
        &format!("every 16 s ({:.1} % of the samples)", 100.0 * f),
    );
}

#[test]
fn chatter_is_reported_named_and_its_limit_settable() {
    let tmp = tempfile::tempdir().unwrap();
    let file = common::with_exact_sign("infante/survey-tidal-dvl", tmp.path());
    let out = tmp.path().join("exact");
    let o = shoal(&["run", &file, "--out", out.to_str().unwrap(), "--no-plots"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("outcome    VIOLATED"), "{t}");
    assert!(
        t.contains("chatter    samples reversing across half the range"),
        "{t}"
    );
    let s = json(&out.join("summary.json"));
    let v = &s["outcome"]["violations"];
    let kinds: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["actuator"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["tau_u", "tau_v", "tau_r"], "{v}");
    assert!(v[2]["message"]
        .as_str()
        .unwrap()
        .contains("tau_r reversed across more than half its range"));
    let a = &s["actuators"];
    assert_eq!(a["tau_v"]["range"], 1600.0);
    assert_eq!(a["tau_v"]["rate_limit"], 800.0);
    assert_eq!(a["tau_v"]["reversing"].as_array().unwrap().len(), 5);
    assert!(a["rate_limited_time"].as_f64().unwrap() > 0.0);
    // A limit of 1: reported, never a violation.
    let out = tmp.path().join("allowed");
    let (code, s) = run(&file, &out, &["--set", "safety.chatter=1"]);
    assert_eq!(code, Some(0));
    assert_eq!(s["outcome"]["status"], "completed");
    assert!(reversing(&s, "tau_r") > 0.25);
    // Out of range: exit 2 naming the field.
    let o = shoal(&[
        "check",
        "infante/survey-tidal-dvl",
        "--set",
        "safety.chatter=1.5",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("safety.chatter"), "{}", text(&o));
    let o = shoal(&[
        "check",
        "infante/survey-tidal-dvl",
        "--set",
        "vehicle.rate_limits=[800.0, 0.0, 1.0]",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("vehicle.rate_limits"), "{}", text(&o));
    // Point masses have no actuators: nothing reported.
    let out = tmp.path().join("fig5");
    let (_, s) = run("paper/fig5", &out, &[]);
    assert!(s["actuators"].is_null());
}
