//! End-to-end tests of `shoal check`: exit codes, JSON keys, and its
//! estimates against what the runs do.

mod common;

use common::*;
use serde_json::Value;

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
    // Text mode names every condition. Fig. 6's conditions hold, but the
    // run ends 1.30 m off against its 1 m band: not expected to settle,
    // exit 1 all the same.
    let o = shoal(&["check", "paper/fig6"]);
    assert_eq!(o.status.code(), Some(1));
    let t = stdout(&o);
    assert!(t.contains("beta > phi_a * max_i (M^-1 1)_i"));
    assert!(
        !t.contains("[FAIL]") && t.contains("NOT EXPECTED TO SETTLE"),
        "{t}"
    );
    assert!(
        t.contains("verdict   all conditions hold, but the run is NOT EXPECTED"),
        "{t}"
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
fn the_sampled_sign_band_estimate_is_within_a_factor_3_of_the_late_band() {
    let tmp = tempfile::tempdir().unwrap();
    // Scenarios with exact sgn that settle (laws B, C, S, A): bundled, and
    // INFANTE's two with their boundary layers taken out.
    let exact = ["infante/survey-law-b", "infante/straight-law-a"]
        .map(|sc| with_exact_sign(sc, tmp.path()));
    for sc in [
        "paper/fig5",
        "paper/fig6",
        "paper/fig7-paper-gains",
        &exact[0],
        &exact[1],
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
    docs_state(
        "docs/theory.md",
        &format!("1.8 m/s leaves {:.0} % of surge", 100.0 * m),
    );
}

/// The bundled INFANTE lawn-mower surveys in the leader's frame ask for more
/// thrust in their turns than the vehicle has: `check` fails them, and
/// their runs do not settle (the figures docs/theory.md §10 gives).
#[test]
fn the_leader_frame_lawn_mower_surveys_fail_the_thrust_check_and_their_runs_confirm_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut rms, mut sway) = (Vec::new(), Vec::new());
    for sc in [
        "infante/survey-law-b",
        "infante/acoustic-law-b",
        "infante/switching-law-s",
    ] {
        let o = shoal(&["check", sc, "--json"]);
        assert_eq!(o.status.code(), Some(1), "{sc}");
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        let ff = j["conditions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == "feed-forward within thrust limits")
            .unwrap_or_else(|| panic!("{sc}: {j}"));
        assert_eq!(ff["verdict"], "fails", "{sc}: {ff}");
        let axes = j["actuators"]["feedforward"].as_array().unwrap();
        let v = axes.iter().find(|a| a["axis"] == "sway").unwrap();
        sway.push(v["tau_ff_max"].as_f64().unwrap());
        let (_, s) = run_into(sc, tmp.path(), &["--no-plots"]);
        let s = s.unwrap();
        assert_eq!(s["outcome"]["settled"], false, "{sc}");
        rms.push(s["metrics"]["rms_error"].as_f64().unwrap());
    }
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::MAX, 0.0_f64), |(l, h), &x| (l.min(x), h.max(x)))
    };
    let ((r0, r1), (s0, s1)) = (range(&rms), range(&sway));
    docs_state(
        "docs/theory.md",
        &format!(
            "the sway feed-forward {:.0}–{:.0} times its 800 N limit",
            s0 / 800.0,
            s1 / 800.0
        ),
    );
    docs_state("docs/theory.md", &format!("(rms error {r0:.0}–{r1:.0} m;"));
}

#[test]
fn an_unknown_current_is_weighed_against_beta() {
    let tmp = tempfile::tempdir().unwrap();
    // The condition is the exact sign term's: law A on INFANTE without the
    // thin boundary layer it ships with.
    let sc = with_exact_sign("infante/straight-law-a", tmp.path());
    let verdict = |current: &str| {
        let set = format!("environment.current={current}");
        let o = shoal(&["check", &sc, "--json", "--set", &set]);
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
        &sc,
        tmp.path(),
        &["--no-plots", "--set", "environment.current=[0.3, 0.2]"],
    );
    assert_eq!(s.unwrap()["outcome"]["settled"], true);
    // Twice as strong: beyond beta = 0.05 m/s^2, and the run does not settle.
    let (strong, d_strong) = verdict("[0.6, 0.4]");
    assert_eq!(strong.as_deref(), Some("fails"));
    assert!(d_strong > 0.05 && d_strong > d_weak, "{d_weak} {d_strong}");
    let (_, s) = run_into(
        &sc,
        tmp.path(),
        &["--no-plots", "--set", "environment.current=[0.6, 0.4]"],
    );
    assert_eq!(s.unwrap()["outcome"]["settled"], false);
}

/// `shoal check` exits 0 only for runs that settle, and its estimates never
/// say a run that settles will not: on every bundled scenario up to 10⁴
/// followers.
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
        let warned = !j["settle_warnings"].as_array().unwrap().is_empty()
            || !j["hold_warnings"].as_array().unwrap().is_empty();
        let (_, summary) = run_into(&sc, tmp.path(), &["--no-plots"]);
        let settled = summary.unwrap()["outcome"]["settled"] == true;
        let verdict = j["verdict"].as_str().unwrap();
        assert_eq!(o.status.code(), Some((verdict != "holds") as i32), "{sc}");
        assert_eq!(verdict == "fails", j["all_hold"] == false, "{sc}");
        assert!(
            settled || o.status.code() == Some(1),
            "{sc} does not settle, and check exits 0"
        );
        assert!(
            !(settled && warned),
            "{sc} settles, and an estimate says it will not: {j}"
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
    docs_state(
        "docs/theory.md",
        &format!("{est:.1} m against {band:.1} m measured on `infante/mild-law-c`"),
    );
}

#[test]
fn check_estimates_the_run_time_from_a_pilot() {
    // A run shorter than the pilot is timed whole.
    let o = shoal(&["check", "paper/fig5", "--json"]);
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let e = &j["run_time_estimate"];
    assert_eq!(e["whole_loop_timed"], true, "{e}");
    assert_eq!(e["pilot_steps"], e["total_steps"]);
    assert_eq!(e["pilot_steps"], 30000);
    let f = |k: &str| e[k].as_f64().unwrap();
    assert!((f("total_s") - (f("setup_s") + f("loop_s") + f("write_s"))).abs() < 1e-9);
    assert!(f("write_s") > 0.0 && f("loop_s") > 0.0);
    // A long one is timed over the pilot and scaled.
    let o = shoal(&[
        "check",
        "paper/fig5",
        "--json",
        "--set",
        "time.duration=1e5",
        "--set",
        "time.record_interval=100",
    ]);
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let e = &j["run_time_estimate"];
    let f = |k: &str| e[k].as_f64().unwrap();
    assert_eq!(e["whole_loop_timed"], false, "{e}");
    assert_eq!(e["total_steps"], 10_000_000);
    assert!(f("pilot_steps") < 1e7 && f("pilot_s") >= 0.3, "{e}");
    assert!(
        (f("loop_s") - f("pilot_s") * 1e7 / f("pilot_steps")).abs() < 1e-6 * f("loop_s"),
        "{e}"
    );
    assert!(f("pilot_reached_t") > 0.0 && f("pilot_reached_t") < 1e5);
    // The text says it; --no-pilot leaves it out.
    let o = shoal(&["check", "paper/fig5"]);
    assert!(stdout(&o).contains("run time  about"), "{}", stdout(&o));
    let o = shoal(&["check", "paper/fig5", "--no-pilot", "--json"]);
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(j.get("run_time_estimate").is_none());
    // A run diverging inside the pilot says so.
    let o = shoal(&["check", "paper/fig5-h0.3-unstable", "--json"]);
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let e = &j["run_time_estimate"];
    assert_eq!(e["diverged_in_pilot"], true);
    assert_eq!(e["loop_s"], e["pilot_s"], "the loop ends at the divergence");
    // summary.json's copy of the check holds no timing.
    let tmp = tempfile::tempdir().unwrap();
    let (_, s) = run_into("paper/fig5", tmp.path(), &["--no-plots"]);
    assert!(s.unwrap()["conditions"].get("run_time_estimate").is_none());
}

/// β = 1e300 passes the theorem's conditions (β > φ_a), but one held sign
/// command moves a follower 1.8e299 m: the sign-band condition fails, the
/// pilot sees the run diverge, and no line prints hundreds of digits.
#[test]
fn an_absurd_beta_fails_check_in_readable_numbers() {
    let o = shoal(&["check", "paper/fig5", "--set", "law.beta=1e300"]);
    assert_eq!(o.status.code(), Some(1));
    let t = stdout(&o);
    assert!(t.contains("beta = 1e300"), "{t}");
    let band = t
        .lines()
        .find(|l| l.contains("sign band below divergence_bound"))
        .unwrap_or_else(|| panic!("{t}"));
    assert!(
        band.contains("[FAIL]") && band.contains("1.8000e299 m"),
        "{band}"
    );
    assert!(t.contains("pilot     the run DIVERGES"), "{t}");
    assert!(t.contains("verdict   some conditions FAIL"), "{t}");
    let longest = t.lines().map(str::len).max().unwrap();
    assert!(longest < 400, "a line of {longest} characters:\n{t}");
    // The bundled gains keep the band far inside the bound.
    let o = shoal(&["check", "paper/fig5", "--json", "--no-pilot"]);
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let c = j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "sign band below divergence_bound")
        .unwrap_or_else(|| panic!("{j}"));
    assert_eq!(c["holds"], true);
    assert!(
        c["detail"]
            .as_str()
            .unwrap()
            .contains("0.3600 m at h = 0.3 s"),
        "{c}"
    );
    assert_eq!(j["verdict"], "holds");
    // And the run stops as diverged at once (the figure docs/theory.md §10 gives).
    let tmp = tempfile::tempdir().unwrap();
    let (o, s) = run_into(
        "paper/fig5",
        tmp.path(),
        &["--no-plots", "--set", "law.beta=1e300"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let outcome = &s.unwrap()["outcome"];
    assert_eq!(outcome["status"], "diverged", "{outcome}");
    let t = outcome["t"].as_f64().unwrap();
    docs_state("docs/theory.md", &format!("diverged at t = {t} s"));
}
